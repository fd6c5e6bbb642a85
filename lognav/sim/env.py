"""The environment and policy interfaces: a robot in a house, and whatever drives it.

:class:`Env` is the only holder of ground truth: the true navigable grid that collision-checks
every move (a blocked move stops short, like a bumper), the scene the camera renders, and the
what scores are computed against (:meth:`Env.start_component`). A :class:`Policy` sees only what a robot
would: the :class:`StepResult` of each action (odometry pose, whether the move was blocked, and
for a :class:`Look` the rendered :class:`~lognav.sim.camera.Observation`). The loop is
habitat-lab's ``Agent.reset / act`` and ``Benchmark``::

    env = Env(scene, CameraConfig(width=320, height=240))
    result = env.reset(start)
    policy.reset(result)
    while not result.done:
        result = env.step(policy.act(result))

(:func:`run_policy` is that loop.) Actions are small and continuous, so a velocity-driven base is
modelled by many of them: :class:`Rotate` and :class:`SetHeading` turn in place (never collide),
:class:`MoveTo` drives one straight collision-checked segment, :class:`Look` renders the camera
(panned relative to the base), :class:`Stop` ends the episode with a reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, Union

import numpy as np
from scipy import ndimage

from ..embodiment import EMBODIMENT
from ..grid import wrap_angle
from ..scenes.model import Scene
from ..scenes.navigability import NavGrid
from .camera import Camera, CameraConfig, Observation, camera_pose
from .robot import Pose2D, Robot


@dataclass(frozen=True)
class Rotate:
    """Turn the base in place by ``delta`` [rad], counter-clockwise positive."""

    delta: float
    """Turn [rad]."""


@dataclass(frozen=True)
class SetHeading:
    """Turn the base in place to the absolute heading ``yaw`` [rad]."""

    yaw: float
    """Heading [rad], world frame."""


@dataclass(frozen=True)
class MoveTo:
    """Drive straight to ``xy`` (the base faces the segment); stops short where the true grid blocks."""

    xy: tuple
    """Target, world frame [m]."""


@dataclass(frozen=True)
class Look:
    """Render the RGB-D camera, panned by ``pan`` [rad] relative to the base."""

    pan: float = 0.0
    """Camera yaw relative to the base [rad]."""


@dataclass(frozen=True)
class Stop:
    """End the episode."""

    reason: str = "stop"
    """Why (kept in the last result's ``why``)."""


Action = Union[Rotate, SetHeading, MoveTo, Look, Stop]


@dataclass
class StepResult:
    """What the robot learns from one action.

    Attributes
    ----------
    pose : Pose2D
        Odometry after the action (perfect in simulation), world frame [m, rad].
    moved : float
        Distance driven by this action [m].
    blocked : bool
        A :class:`MoveTo` stopped short of its target (bumper contact).
    observation : Observation or None
        The rendered frame, for a :class:`Look`.
    done : bool
        The episode is over (:class:`Stop`, or ``max_steps`` reached).
    why : str or None
        The reason it is over.
    """

    pose: Pose2D
    moved: float = 0.0
    blocked: bool = False
    observation: Observation | None = None
    done: bool = False
    why: str | None = None


class Env:
    """A robot in a house: renders its camera and collision-checks its moves against ground truth.

    Parameters
    ----------
    scene : Scene
    camera : CameraConfig, optional
        The robot's RGB-D camera (default: the paper's 640 x 480, 79 deg).
    grid : NavGrid, optional
        The true navigable grid, if already built.
    camera_height : float [m]
        Height of the camera on the base (:data:`lognav.embodiment.EMBODIMENT`).
    max_steps : int, optional
        End the episode after this many actions (``why = "max_steps"``).
    """

    def __init__(self, scene: Scene, camera: CameraConfig | None = None, grid: NavGrid | None = None,
                 camera_height: float = EMBODIMENT.camera_height, max_steps: int | None = None):
        self.scene = scene
        self._grid = grid if grid is not None else NavGrid(scene)
        self._camera = Camera(scene, camera or CameraConfig())
        self.camera_height = float(camera_height)
        self.max_steps = max_steps
        self._robot: Robot | None = None
        self.steps = 0

    def reset(self, start: Pose2D) -> StepResult:
        """Place the robot at ``start`` (raises :class:`~lognav.errors.PoseError` in an obstacle)."""
        self._robot = Robot(self._grid, start)
        self.steps = 0
        return StepResult(self._robot.pose)

    def _require_reset(self) -> Robot:
        if self._robot is None:
            raise RuntimeError("Env.step before Env.reset: place the robot first")
        return self._robot

    def step(self, action: Action) -> StepResult:
        """Carry out one action; see the action classes."""
        before = self._current_pose()
        self.steps += 1
        result = StepResult(before)
        if isinstance(action, Rotate):
            self._turn(wrap_angle(before.yaw + action.delta))
        elif isinstance(action, SetHeading):
            self._turn(float(action.yaw))
        elif isinstance(action, MoveTo):
            result.blocked = not self._drive(np.asarray(action.xy, float))
            result.moved = float(np.linalg.norm(self._current_pose().xy - before.xy))
        elif isinstance(action, Look):
            result.observation = self._camera.render(self.camera_pose(action.pan))
        elif isinstance(action, Stop):
            result.done, result.why = True, action.reason
        else:
            raise TypeError(f"unknown action {action!r}; expected Rotate, SetHeading, MoveTo, Look or Stop")
        result.pose = self._current_pose()
        if not result.done and self.max_steps is not None and self.steps >= self.max_steps:
            result.done, result.why = True, "max_steps"
        return result

    # -- how the base moves: kinematic here, simulated in lognav.sim.physics.PhysicsEnv -------------
    def _current_pose(self) -> Pose2D:
        return self._require_reset().pose

    def _turn(self, yaw: float) -> None:
        """Turn in place to ``yaw`` [rad] (never collides)."""
        robot = self._require_reset()
        robot.pose = Pose2D(robot.pose.x, robot.pose.y, float(yaw))

    def _drive(self, xy: np.ndarray) -> bool:
        """Drive straight to ``xy`` [m]; False where the true grid stopped it short."""
        return self._require_reset().follow([xy], max_segment=np.inf)

    def camera_pose(self, pan: float = 0.0) -> np.ndarray:
        """``world_T_cam`` of the robot's camera, panned by ``pan`` [rad]; rounded to 1e-6 as a
        recording stores it, so a map rebuilt from the recording equals the live one."""
        pose = self._current_pose()
        return np.round(camera_pose(pose.x, pose.y, wrap_angle(pose.yaw + pan), self.camera_height), 6)

    # -- scoring: ground truth, never shown to a policy --------------------------------------------
    @property
    def collisions(self) -> int:
        """Moves that were blocked so far."""
        return self._require_reset().collisions

    @property
    def true_path(self) -> np.ndarray:
        """(n, 2) float, world frame [m]: where the robot really went (start first)."""
        return np.asarray(self._require_reset().path, float).reshape(-1, 2)

    def start_component(self) -> tuple[np.ndarray, np.ndarray, float]:
        """The true traversable component the robot started in, for scoring (e.g.
        :func:`lognav.memory.occupancy.coverage`): ``(mask (rows, cols) bool, origin (2,) [m],
        resolution [m])``."""
        grid = self._grid
        labels, _ = ndimage.label(grid.traversable, structure=np.ones((3, 3)))
        start = grid.to_cell(self._require_reset().path[0])
        return labels == labels[start], grid.origin, grid.resolution


class Policy(Protocol):
    """What drives the robot: habitat-lab's ``Agent`` (``reset``, ``act``)."""

    def reset(self, first: StepResult) -> None:
        """Start an episode; ``first`` holds the start pose."""

    def act(self, last: StepResult) -> Action:
        """The next action, given the result of the previous one."""


@dataclass
class EpisodeLog:
    """What :func:`run_policy` returns."""

    last: StepResult
    """The final result (``done``, ``why``)."""
    steps: int = 0
    """Actions taken."""
    actions: dict = field(default_factory=dict)
    """Count per action type."""


def run_policy(env: Env, policy: Policy, start: Pose2D) -> EpisodeLog:
    """Run ``policy`` in ``env`` from ``start`` until the episode is done."""
    result = env.reset(start)
    policy.reset(result)
    log = EpisodeLog(result)
    while not result.done:
        action = policy.act(result)
        result = env.step(action)
        log.steps += 1
        log.actions[type(action).__name__] = log.actions.get(type(action).__name__, 0) + 1
    log.last = result
    return log
