"""The exploration config: policy, motion, keyframes, camera, planning margins and budgets."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ..memory.occupancy import OccupancyConfig
from ..sim.camera import AGENT_CAMERA_HEIGHT, CameraConfig

POLICIES = ("lognav", "nearest")
"""Names accepted by ``ExplorationConfig.policy``."""


@dataclass(frozen=True)
class ExplorationConfig:
    """Exploration parameters; the defaults are the paper's where it gives them.

    The paper gives the policy (left frontier, camera to the right, reset forward after a
    traversal), the 15 Hz frame rate and the 640 x 480 resolution; every other default is ours,
    chosen on :data:`lognav.seeds.TUNE_HOUSE_SEEDS` (never on evaluation houses). Named variants
    are ``dataclasses.replace(ExplorationConfig(), ...)``, e.g. ``policy="nearest"``.
    """

    policy: str = "lognav"
    """``"lognav"`` (left-frontier following, camera to the right; the paper) or ``"nearest"``."""
    camera_yaw_deg: float = -30.0
    """Camera pan relative to the direction of travel while driving [deg], counter-clockwise
    positive (negative = to the right). The paper says "oriented to the right" without an angle;
    30 deg keeps the road ahead inside the 79 deg field of view. ``"lognav"`` only; ``"nearest"``
    looks forward."""
    reset_camera: bool = True
    """Pan the camera back to forward when a traversal ends (the paper). ``"lognav"`` only."""
    left_weight: float = 2.0
    """Extra cost [m] of a frontier on the robot's right over one on its left (``"lognav"``)."""
    lookahead: float = 1.0
    """Distance along the planned path [m] whose bearing decides "left" (``"lognav"``)."""
    frame_rate_hz: float = 15.0
    """Frame rate of the stream [Hz] (the paper, after iPlanner)."""
    speed: float = 0.5
    """Driving speed [m/s] (ours; the paper gives none); at 15 Hz one stream frame per 3.3 cm."""
    turn_rate_deg: float = 90.0
    """Turn-in-place rate of the base and pan rate of the camera [deg/s]."""
    keyframe_distance: float = 0.25
    """A stream frame becomes a keyframe (rendered, mapped, recorded) when the camera moved this
    far since the last keyframe [m]; 0 keeps every stream frame."""
    keyframe_angle_deg: float = 30.0
    """... or turned this much [deg]; 0 keeps every stream frame."""
    width: int = 640
    """Recorded image width [px] (the paper: 640 x 480); 160 x 120 maps ~15x faster."""
    height: int = 480
    """Recorded image height [px]."""
    hfov_deg: float = 79.0
    """Horizontal field of view [deg] (habitat ObjectNav)."""
    min_depth: float = 0.5
    """Closest valid depth [m]."""
    max_depth: float = 5.0
    """Farthest valid depth [m]."""
    camera_height: float = AGENT_CAMERA_HEIGHT
    """Camera height above the floor [m]."""
    occupancy: OccupancyConfig | None = None
    """Occupancy mapping parameters; ``None``: :meth:`OccupancyConfig.for_width` (160 depth
    columns per frame whatever the resolution)."""
    initial_spin: bool = True
    """Turn 360 deg in place before the first decision, to see around the start."""
    arrival_spin: bool = True
    """At a goal, turn 360 deg when frontier cells near it lay outside the view that faced the
    target, so that they are looked at before being dropped (without it they are kept)."""
    min_frontier_cells: int = 10
    """Frontier clusters smaller than this are ignored [cells] (0.5 m of frontier at 5 cm)."""
    frontier_reach: float = 0.8
    """Fallback: a frontier whose target cannot be approached is approached at a traversable cell
    at most this far from any of its cells through observed free space [m]; also the radius round
    the target and the robot within which frontier cells still seen after arriving are dropped."""
    approach_reach: float = 1.5
    """A frontier's target (its cell nearest the cluster centroid) is approached at a traversable cell
    at most this far from it through observed free space [m]."""
    approach_weight: float = 2.0
    """Metres of extra travel worth one metre closer to the target when choosing the goal cell."""
    plan_margin: float = 0.05
    """Clearance kept beyond the agent radius when planning on the observed map [m]."""
    replan_distance: float = 1.0
    """Replan on the updated map after driving this far [m]."""
    max_approaches: int = 3
    """A frontier target still hidden after this many approaches from different cells is dropped."""
    max_collisions_per_goal: int = 6
    """A goal whose paths were blocked this often is given up."""
    backtrack_distance: float = 0.5
    """From the second blocked move towards a goal on, the robot first backs out this far along
    its own trajectory [m]."""
    max_path_length: float = 400.0
    """Budget: distance driven [m]."""
    max_frames: int = 5000
    """Budget: keyframes."""
    max_decisions: int = 1000
    """Budget: planning decisions (every goal choice and every replan)."""

    def __post_init__(self):
        if self.policy not in POLICIES:
            raise ValueError(f"policy must be one of {POLICIES}, got {self.policy!r}")
        for name in ("frame_rate_hz", "speed", "turn_rate_deg", "width", "height", "frontier_reach",
                     "approach_reach", "replan_distance", "max_approaches", "max_collisions_per_goal"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        for name in ("keyframe_distance", "keyframe_angle_deg", "plan_margin", "max_path_length"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must not be negative, got {getattr(self, name)!r}")

    @property
    def occupancy_config(self) -> OccupancyConfig:
        """The :class:`OccupancyConfig` in use (see ``occupancy``)."""
        if self.occupancy is not None:
            return self.occupancy
        return OccupancyConfig.for_width(self.width)

    @property
    def camera_config(self) -> CameraConfig:
        """The recording camera."""
        return CameraConfig(self.width, self.height, self.hfov_deg, self.min_depth, self.max_depth)

    def to_dict(self) -> dict:
        """JSON-friendly copy, the occupancy config resolved."""
        out = asdict(self)
        out["occupancy"] = asdict(self.occupancy_config)
        return out
