"""What an exploration run returns: the planning decisions and the result with its summary."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..memory.occupancy import OccupancyMap
from ..sim.robot import Pose2D
from .config import ExplorationConfig

STOP_REASONS = ("no_frontier", "budget")
"""Values of ``ExplorationResult.stop_reason``."""


@dataclass
class Decision:
    """One planning decision (a goal choice or a replan), for inspection and tests.

    Attributes
    ----------
    n_frames : int
        Keyframes folded into the map when the decision was taken (the map it planned on is the
        one rebuilt from the first ``n_frames`` recorded frames).
    robot_xy : (2,) float, world [m]
    goal_xy : (2,) float, world [m], the cell the robot drove to
    waypoints : (k, 2) float, world [m], the planned polyline, ``robot_xy`` first
    cost : float
        The policy's cost of the chosen frontier [m].
    kind : str
        ``"new"`` (a new traversal) or ``"replan"``.
    """

    n_frames: int
    robot_xy: np.ndarray
    goal_xy: np.ndarray
    waypoints: np.ndarray
    cost: float
    kind: str


@dataclass
class ExplorationResult:
    """What an exploration produced.

    Attributes
    ----------
    path : (n, 2) float, world [m], the positions driven through, the start first
    path_length : float [m]
    n_frames : int, keyframes rendered, mapped (and recorded)
    world_T_cams : (n_frames, 4, 4) float, each keyframe's camera pose (as recorded: rounded to 1e-6)
    n_stream_frames : int, frames of the 15 Hz stream the motion spans (``robot_time_s * rate``)
    robot_time_s : float, simulated time of the motion [s]
    coverage : float, share of the true navigable area (the start's component) the map observed
    occupancy : OccupancyMap, built from the keyframes' depth only
    recording : Path or None, the recording folder when one was written
    duration_s : float, wall-clock time of the run [s]
    stop_reason : str, ``"no_frontier"`` or ``"budget"``
    budget : str or None, which budget stopped it: ``"path_length"``, ``"frames"`` or ``"decisions"``
    decisions : list of Decision
    collisions : int, moves the ground truth blocked
    start : Pose2D
    config : ExplorationConfig
    seed : int
    scene : str, scene name
    """

    path: np.ndarray
    path_length: float
    n_frames: int
    world_T_cams: np.ndarray
    n_stream_frames: int
    robot_time_s: float
    coverage: float
    occupancy: OccupancyMap
    recording: Path | None
    duration_s: float
    stop_reason: str
    budget: str | None
    decisions: list
    collisions: int
    start: Pose2D
    config: ExplorationConfig
    seed: int
    scene: str

    def summary(self) -> dict:
        """The scalar figures, JSON-friendly."""
        return {"scene": self.scene, "policy": self.config.policy, "seed": self.seed,
                "coverage": round(self.coverage, 4), "path_length_m": round(self.path_length, 2),
                "n_frames": self.n_frames, "n_stream_frames": self.n_stream_frames,
                "robot_time_s": round(self.robot_time_s, 1), "duration_s": round(self.duration_s, 2),
                "decisions": len(self.decisions), "collisions": self.collisions,
                "stop_reason": self.stop_reason, "budget": self.budget,
                "resolution": [self.config.width, self.config.height]}
