"""Robot motion: a planar pose moved by discrete actions or by following waypoints.

Collision is checked against the ground-truth :class:`~lognav.scenes.navigability.NavGrid`, in which
the agent's radius is already accounted for: the robot's centre may only be on traversable cells.
A blocked move stops at the last free point along the way (no sliding), like a real base whose
bumper triggers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import PoseError
from ..grid import wrap_angle
from ..scenes.navigability import NavGrid
from .camera import AGENT_CAMERA_HEIGHT, camera_pose

FORWARD_STEP = 0.25
"""Habitat ObjectNav forward action [m]."""
TURN_ANGLE = np.deg2rad(30.0)
"""Habitat ObjectNav turn action [rad]."""


@dataclass
class Pose2D:
    """Planar robot pose: ``x, y`` world frame [m], ``yaw`` from +x counter-clockwise [rad]."""

    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])

    def world_T_cam(self, height: float = AGENT_CAMERA_HEIGHT, pitch: float = 0.0) -> np.ndarray:
        """Pose of a forward-looking camera mounted at ``height`` [m] on the robot."""
        return camera_pose(self.x, self.y, self.yaw, height, pitch)


@dataclass
class Robot:
    """A robot in a scene.

    Parameters
    ----------
    grid : NavGrid
        Ground-truth navigability (collision model).
    pose : Pose2D
        Start pose; must be traversable.
    check_step : float
        Collision check spacing along a move [m].

    Attributes
    ----------
    steps : int
        Actions or waypoint segments executed.
    path : list of (2,) float
        Positions visited, the start first [m].
    collisions : int
        Moves that were cut short by an obstacle.
    """

    grid: NavGrid
    pose: Pose2D
    check_step: float = 0.02
    steps: int = 0
    collisions: int = 0
    path: list = field(default_factory=list)

    def __post_init__(self):
        self.grid.check_position(self.pose.xy, "robot start")
        self.path = [self.pose.xy.copy()]

    @property
    def path_length(self) -> float:
        """Travelled distance so far [m]."""
        pts = np.asarray(self.path)
        return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()) if len(pts) > 1 else 0.0

    def _move_to(self, target_xy) -> bool:
        """Straight move towards ``target_xy``; returns False if it was blocked."""
        start = self.pose.xy
        delta = np.asarray(target_xy, float) - start
        dist = float(np.linalg.norm(delta))
        n = max(1, int(np.ceil(dist / self.check_step)))
        reached = start
        blocked = False
        for k in range(1, n + 1):
            p = start + delta * (k / n)
            if not self.grid.is_traversable(p):
                blocked = True
                break
            reached = p
        self.pose = Pose2D(float(reached[0]), float(reached[1]), self.pose.yaw)
        if np.linalg.norm(reached - start) > 1e-9:
            self.path.append(reached.copy())
        if blocked:
            self.collisions += 1
        return not blocked

    def step(self, action: str) -> bool:
        """Execute a discrete action.

        Parameters
        ----------
        action : {"move_forward", "turn_left", "turn_right", "stop"}

        Returns
        -------
        bool
            False if a forward move was blocked.
        """
        self.steps += 1
        if action == "move_forward":
            c, s = np.cos(self.pose.yaw), np.sin(self.pose.yaw)
            return self._move_to(self.pose.xy + FORWARD_STEP * np.array([c, s]))
        if action == "turn_left":
            self.pose = Pose2D(self.pose.x, self.pose.y, wrap_angle(self.pose.yaw + TURN_ANGLE))
            return True
        if action == "turn_right":
            self.pose = Pose2D(self.pose.x, self.pose.y, wrap_angle(self.pose.yaw - TURN_ANGLE))
            return True
        if action == "stop":
            return True
        raise ValueError(f"unknown action {action!r}; expected move_forward, turn_left, turn_right or stop")

    def follow(self, waypoints, max_segment: float = 0.25) -> bool:
        """Drive through ``waypoints`` in order, turning to face each segment.

        Parameters
        ----------
        waypoints : (n, 2) float, world frame [m]
        max_segment : float
            Longer segments are split into pieces of at most this length [m]; each piece counts
            as one step.

        Returns
        -------
        bool
            True if every waypoint was reached, False at the first blocked segment.
        """
        waypoints = np.asarray(waypoints, float).reshape(-1, 2)
        for wp in waypoints:
            delta = wp - self.pose.xy
            dist = float(np.linalg.norm(delta))
            if dist < 1e-9:
                continue
            yaw = float(np.arctan2(delta[1], delta[0]))
            self.pose = Pose2D(self.pose.x, self.pose.y, yaw)
            n = max(1, int(np.ceil(dist / max_segment)))
            start = self.pose.xy
            for k in range(1, n + 1):
                self.steps += 1
                if not self._move_to(start + delta * (k / n)):
                    return False
        return True


def start_pose_or_error(grid: NavGrid, x: float, y: float, yaw: float) -> Pose2D:
    """A :class:`Pose2D` after checking it is traversable (raises :class:`PoseError`)."""
    pose = Pose2D(float(x), float(y), float(yaw))
    grid.check_position(pose.xy, "start pose")
    return pose


__all__ = ["FORWARD_STEP", "TURN_ANGLE", "Pose2D", "Robot", "PoseError", "wrap_angle", "start_pose_or_error"]
