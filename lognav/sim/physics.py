"""Deployment in physics: the Clearpath Husky of ``pybullet_data`` in the house, velocity-driven.

:class:`PhysicsEnv` is an :class:`~lognav.sim.env.Env` whose moves are simulated: the house's mesh
is a static collision body, the Husky (scaled to the robot's footprint, see ``scale``) a dynamic
one. A :class:`~lognav.sim.env.MoveTo` is driven as a differential-drive robot is: at the
control rate (15 Hz, the paper's camera rate) a pure-pursuit law turns the heading error into a
forward velocity and a yaw rate (clipped to ``max_speed`` / ``max_yaw_rate``), applied to the base
while pybullet steps at 240 Hz; the move ends at the target, or *blocked* when the robot stops
making progress (it pushes against something: physics contact, not a grid check). Turns are yaw
rates too. The camera renders from the simulated pose with the same raycaster as :class:`Env`, so
the whole agent runs unchanged on it.

Stated simplifications: the base is driven by its velocity (``resetBaseVelocity``: an ideal
velocity controller, no wheel slip model); the Husky is scaled down to the embodiment's 0.18 m
radius (a full-size Husky, 0.99 x 0.67 m, does not fit our 0.8 m doors with margin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..embodiment import EMBODIMENT
from ..grid import wrap_angle
from ..scenes.model import Scene
from ..scenes.navigability import NavGrid
from .camera import CameraConfig
from .env import Env, StepResult
from .pybullet_scene import PybulletScene
from .robot import Pose2D

HUSKY_LENGTH, HUSKY_WIDTH = 0.99, 0.67
"""Size of the full Husky's chassis [m]."""


@dataclass(frozen=True)
class PhysicsConfig:
    """The simulated base."""

    control_hz: float = 15.0
    """Rate of the velocity commands [Hz]."""
    sim_hz: float = 240.0
    """Physics rate [Hz]."""
    max_speed: float = 0.5
    """Forward speed limit [m/s]."""
    max_yaw_rate: float = 1.5
    """Yaw rate limit [rad/s]."""
    heading_gain: float = 2.5
    """Yaw rate per radian of heading error [1/s]."""
    position_tolerance: float = 0.04
    """A move ends this close to its target [m]."""
    heading_tolerance: float = 0.03
    """A turn ends this close to its heading [rad]."""
    turn_in_place: float = 0.6
    """A move whose target lies farther than this off the heading turns in place first [rad]."""
    stall_seconds: float = 1.0
    """A move is blocked when it gained less than ``stall_progress`` over this long [s]."""
    stall_progress: float = 0.03
    """[m], see ``stall_seconds``."""
    scale: float = 2 * EMBODIMENT.radius / np.hypot(HUSKY_LENGTH, HUSKY_WIDTH)
    """URDF scaling: the chassis' diagonal equals the robot's 0.36 m diameter."""


class PhysicsEnv(Env):
    """An :class:`Env` with the Husky simulated in pybullet (see the module docstring).

    Extra attributes: ``sim_time`` [s] of simulated motion, ``contacts`` (control ticks with a
    contact between the Husky and the house other than the floor).
    """

    def __init__(self, scene: Scene, camera: CameraConfig | None = None, grid: NavGrid | None = None,
                 physics: PhysicsConfig | None = None, max_steps: int | None = None):
        super().__init__(scene, camera, grid, max_steps=max_steps)
        import pybullet as p
        import pybullet_data

        self.physics = physics or PhysicsConfig()
        self._p = p
        self._world = PybulletScene(scene, collision=True)
        cid = self._world.client
        p.setGravity(0, 0, -9.81, physicsClientId=cid)
        p.setTimeStep(1.0 / self.physics.sim_hz, physicsClientId=cid)
        self._husky = p.loadURDF(f"{pybullet_data.getDataPath()}/husky/husky.urdf", [0, 0, 0.1],
                                 globalScaling=self.physics.scale, physicsClientId=cid)
        self._pose = None
        self._path: list = []
        self.sim_time = 0.0
        self.contacts = 0
        self._blocked_moves = 0

    def close(self) -> None:
        self._world.close()

    # -- state ---------------------------------------------------------------------------------------
    def _read_pose(self) -> Pose2D:
        p = self._p
        pos, orn = p.getBasePositionAndOrientation(self._husky, physicsClientId=self._world.client)
        yaw = p.getEulerFromQuaternion(orn)[2]
        return Pose2D(float(pos[0]), float(pos[1]), float(yaw))

    def reset(self, start: Pose2D) -> StepResult:
        p = self._p
        self._grid.check_position(start.xy, "robot start")
        quat = p.getQuaternionFromEuler([0, 0, start.yaw])
        p.resetBasePositionAndOrientation(self._husky, [start.x, start.y, 0.2 * self.physics.scale + 0.05], quat,
                                          physicsClientId=self._world.client)
        p.resetBaseVelocity(self._husky, [0, 0, 0], [0, 0, 0], physicsClientId=self._world.client)
        for _ in range(int(self.physics.sim_hz * 0.3)):  # settle on the floor
            p.stepSimulation(physicsClientId=self._world.client)
        self.steps, self.sim_time, self.contacts, self._blocked_moves = 0, 0.0, 0, 0
        self._pose = self._read_pose()
        self._path = [self._pose.xy.copy()]
        return StepResult(self._pose)

    def _tick(self, v: float, w: float) -> Pose2D:
        """One control period with forward speed ``v`` [m/s] and yaw rate ``w`` [rad/s]."""
        p, cid, cfg = self._p, self._world.client, self.physics
        for _ in range(int(round(cfg.sim_hz / cfg.control_hz))):
            yaw = self._read_pose().yaw
            lin, _ = p.getBaseVelocity(self._husky, physicsClientId=cid)
            p.resetBaseVelocity(self._husky, [v * np.cos(yaw), v * np.sin(yaw), lin[2]], [0, 0, w], physicsClientId=cid)
            p.stepSimulation(physicsClientId=cid)
        self.sim_time += 1.0 / cfg.control_hz
        if any(c[2] not in self._floor_bodies for c in p.getContactPoints(bodyA=self._husky, physicsClientId=cid)):
            self.contacts += 1
        self._pose = self._read_pose()
        self._path.append(self._pose.xy.copy())
        return self._pose

    @property
    def _floor_bodies(self) -> set:
        if not hasattr(self, "_floors"):
            self._floors = set()
            p, cid = self._p, self._world.client
            for body in self._world.body_ids:
                lo, hi = p.getAABB(body, physicsClientId=cid)
                if hi[2] - lo[2] < 0.02:  # flat parts: floor slabs
                    self._floors.add(body)
        return self._floors

    def _turn_to(self, yaw: float) -> None:
        cfg = self.physics
        for _ in range(int(cfg.control_hz * 2 * np.pi / cfg.max_yaw_rate) + 5):
            err = wrap_angle(yaw - self._pose.yaw)
            if abs(err) < cfg.heading_tolerance:
                break
            self._tick(0.0, float(np.clip(cfg.heading_gain * err, -cfg.max_yaw_rate, cfg.max_yaw_rate)))
        self._tick(0.0, 0.0)

    def _drive_to(self, xy) -> bool:
        cfg = self.physics
        target = np.asarray(xy, float)
        bearing = float(np.arctan2(*(target - self._pose.xy)[::-1]))
        if abs(wrap_angle(bearing - self._pose.yaw)) > cfg.turn_in_place:  # else pure pursuit steers on the way
            self._turn_to(bearing)
        window = max(2, int(cfg.stall_seconds * cfg.control_hz))
        dists = []
        limit = int(cfg.control_hz * (np.linalg.norm(target - self._pose.xy) / cfg.max_speed * 3 + 3))
        for _ in range(limit):
            delta = target - self._pose.xy
            dist = float(np.linalg.norm(delta))
            if dist < cfg.position_tolerance:
                self._tick(0.0, 0.0)
                return True
            err = wrap_angle(float(np.arctan2(delta[1], delta[0])) - self._pose.yaw)
            v = min(cfg.max_speed, dist * cfg.control_hz) * max(0.0, np.cos(err))
            w = float(np.clip(cfg.heading_gain * err, -cfg.max_yaw_rate, cfg.max_yaw_rate))
            self._tick(v, w)
            dists.append(dist)
            if len(dists) > window and dists[-window - 1] - dists[-1] < cfg.stall_progress:
                self._tick(0.0, 0.0)
                return False
        return False

    # -- the Env motion hooks -----------------------------------------------------------------------
    def _current_pose(self) -> Pose2D:
        if self._pose is None:
            raise RuntimeError("PhysicsEnv.step before reset: place the robot first")
        return self._pose

    def _turn(self, yaw: float) -> None:
        self._turn_to(yaw)

    def _drive(self, xy) -> bool:
        ok = self._drive_to(xy)
        self._blocked_moves += int(not ok)
        return ok

    @property
    def collisions(self) -> int:
        """Moves that ended blocked (the base stalled against something)."""
        return self._blocked_moves

    @property
    def true_path(self) -> np.ndarray:
        return np.asarray(self._path, float).reshape(-1, 2)

    def start_component(self):
        raise NotImplementedError("PhysicsEnv scores against the simulated path; use Env for coverage")
