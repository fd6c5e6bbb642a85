"""Autonomous frontier exploration of an unseen house, recording a posed RGB-D stream.

The robot knows nothing of the house. It builds an :class:`~lognav.memory.occupancy.OccupancyMap`
from the depth it renders, picks a frontier cluster of that map, plans a path on the cells it has
seen free and drives it; the frames rendered on the way are folded into the map and, when a folder
is given, written in the recording format of :mod:`lognav.io.recording`. It stops when no
reachable frontier is left or a budget runs out.

Ground truth is used for two things only, both through :class:`_GroundTruth`:

* moving the robot: :class:`~lognav.sim.robot.Robot` checks every move against the true
  :class:`~lognav.scenes.navigability.NavGrid` (a blocked move stops, like a bumper, and the planner
  replans);
* the report: :func:`~lognav.memory.occupancy.coverage` of the true navigable area.

Policies (``ExplorationConfig.policy``)
---------------------------------------
``"lognav"``
    The paper's (Sec. Experiments, Setups): "the robot drives continuously along the left frontier
    while keeping the camera oriented to the right. Frames frequency is set to 15 Hz. After
    traversing, the camera is reset to face forward." A frontier's cost is its geodesic distance
    plus ``left_weight * (1 - sin(bearing)) / 2``, the bearing of the planned path ``lookahead`` metres
    ahead measured from the robot's heading (counter-clockwise positive): a frontier on the left
    costs nothing extra, one straight ahead or behind half the weight, one on the right the whole
    weight, so the robot sweeps the house keeping the unexplored side on its left. While driving,
    the camera is panned ``camera_yaw_deg`` (to the right) of the direction of travel, looking into
    the space the robot passes; when a traversal ends the camera pans back to forward.
``"nearest"``
    Classic nearest-frontier exploration (Yamauchi 1997): the frontier cluster whose approach cell
    is the fewest metres of travel away on the observed map, the camera looking along the
    direction of travel.

Common to both: frontier clusters are free cells next to unknown ones (8-connected, at least
``min_frontier_cells``); a cluster is approached near its centroid (see ``_Explorer._goals``);
paths are minimum-length paths (skimage ``MCP_Geometric``) over the cells observed free with
``agent radius + plan_margin`` clearance from anything occupied *or unknown*, string-pulled into
straight pieces, and replanned on the grown map every ``replan_distance``. Both start with a
360 deg turn in place and end each traversal by turning to face the frontier they drove to;
frontier cells near it that are still there once looked at (faced, or after a 360 deg look for
those out of that view) cannot be resolved from the free space (under or behind furniture) and
are dropped. A move the ground truth blocks marks the cell the robot's centre could not enter
(a bumper contact), which later plans avoid.

Motion and frames
-----------------
Motion is simulated in ticks of ``1 / frame_rate_hz`` seconds: the robot drives ``speed`` metres per
second along straight pieces and turns in place at ``turn_rate_deg`` (the camera mount pans at the
same rate). Every tick is one frame of the paper's 15 Hz stream; a tick is rendered, mapped and
recorded (a *keyframe*) when the camera moved ``keyframe_distance`` or turned ``keyframe_angle_deg``
since the last keyframe, so the map and the recording need not ingest near-identical frames
(``keyframe_distance=0, keyframe_angle_deg=0`` keeps every 15 Hz frame). Time stamps ``t`` are the
stream's (tick / frame rate).

Frames entering the map are first rounded exactly as the recording stores them (depth to whole
millimetres, poses to 1e-6), so an occupancy map rebuilt from the recording folder alone
(:func:`occupancy_from_recording`) equals the one the robot built live.

Grid frame: that of the occupancy map, cell ``(row, col)`` centred at
``origin + ((col + 0.5) * res, (row + 0.5) * res)``.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

from ..grid import wrap_angle
from ..io.atomic import atomic_write_text
from ..io.recording import Frame, RecordingWriter, read_recording
from ..memory.occupancy import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    OccupancyConfig,
    OccupancyMap,
    coverage,
    recording_occupancy_config,
)
from ..scenes.model import Scene
from ..scenes.navigability import NavGrid
from ..sim.camera import AGENT_CAMERA_HEIGHT, Camera, CameraConfig, camera_pose
from ..sim.robot import Pose2D, Robot

__all__ = [
    "POLICIES",
    "STOP_REASONS",
    "Decision",
    "ExplorationConfig",
    "ExplorationResult",
    "explore",
    "occupancy_from_recording",
]

POLICIES = ("lognav", "nearest")
"""Names accepted by ``ExplorationConfig.policy``."""
STOP_REASONS = ("no_frontier", "budget")
"""Values of ``ExplorationResult.stop_reason``."""

BAD_GOAL_RADIUS = 0.25
"""Cells this close [m] to a failed approach are no longer chosen as goals."""
FOOTPRINT_SLACK_CELLS = 1.5
"""The robot's own footprint, where planning may cross unseen floor, is its radius plus this [cells]."""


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


class _Budget(Exception):
    """Raised inside the motion loop when a budget runs out."""

    def __init__(self, which: str):
        super().__init__(which)
        self.which = which


class _GroundTruth:
    """The only door to ground truth: collision-checked motion and the coverage report."""

    def __init__(self, scene: Scene, grid: NavGrid | None, start: Pose2D):
        self.grid = grid if grid is not None else NavGrid(scene)
        self.robot = Robot(self.grid, start)  # raises PoseError for a start in an obstacle

    def coverage(self, occupancy: OccupancyMap) -> float:
        """Observed share of the true traversable component the robot started in."""
        labels, _ = ndimage.label(self.grid.traversable, structure=np.ones((3, 3)))
        start = self.grid.to_cell(self.robot.path[0])
        return coverage(occupancy, labels == labels[start], self.grid.origin, self.grid.resolution)


# -- map analysis (observed map only) ---------------------------------------------------------------
def _disk(radius_cells: float) -> np.ndarray:
    r = int(np.ceil(radius_cells))
    yy, xx = np.mgrid[-r:r + 1, -r:r + 1]
    return (yy**2 + xx**2) <= radius_cells**2


def _stamp(mask: np.ndarray, cell, footprint: np.ndarray) -> np.ndarray:
    """``mask`` with ``footprint`` (odd square bool) centred at ``cell`` set True (clipped)."""
    r = footprint.shape[0] // 2
    out = np.zeros_like(mask)
    r0, c0 = cell[0] - r, cell[1] - r
    rs, cs = slice(max(r0, 0), min(r0 + 2 * r + 1, mask.shape[0])), slice(max(c0, 0), min(c0 + 2 * r + 1, mask.shape[1]))
    out[rs, cs] = footprint[rs.start - r0:rs.stop - r0, cs.start - c0:cs.stop - c0]
    return out


def _cells_of(occ: OccupancyMap, points: np.ndarray) -> np.ndarray:
    """(shape) bool: cells holding any of the world ``points`` (n, 2) [m] (outside ones dropped)."""
    mask = np.zeros(occ.shape, bool)
    if len(points):
        rc = occ.to_cells(np.asarray(points).reshape(-1, 2))
        ok = (rc[:, 0] >= 0) & (rc[:, 0] < occ.shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < occ.shape[1])
        mask[rc[ok, 0], rc[ok, 1]] = True
    return mask


def planning_mask(grid: np.ndarray, forbidden: np.ndarray, robot_cell, radius: float, agent_radius: float,
                  resolution: float) -> np.ndarray:
    """Cells the robot's centre may be planned through: observed free and ``radius`` clear.

    Parameters
    ----------
    grid : (rows, cols) int8, the observed occupancy (UNKNOWN, FREE, OCCUPIED)
    forbidden : (rows, cols) bool, cells the robot's centre cannot reach (bumper contacts: the
        robot was stopped on its way into them)
    robot_cell : (int, int), the robot's ``(row, col)``
    radius : float [m], clearance required from unknown and occupied cells
    agent_radius : float [m], clearance required from occupied cells in the footprint
    resolution : float [m]

    Returns
    -------
    (rows, cols) bool
        Unknown counts as blocked, except in the robot's own footprint (a disk of ``agent_radius``
        plus :data:`FOOTPRINT_SLACK_CELLS` round it), where only ``agent_radius`` clearance from
        occupied cells is asked: the robot can always leave a spot whose floor it has not seen
        (the floor under and right in front of the camera is out of its view).
    """
    occupied = grid == OCCUPIED
    ok = ndimage.distance_transform_edt(~(occupied | (grid == UNKNOWN))) * resolution > radius
    footprint = _stamp(ok, robot_cell, _disk(agent_radius / resolution + FOOTPRINT_SLACK_CELLS))
    if footprint.any():
        r0, c0 = np.nonzero(footprint)
        win = (slice(max(r0.min() - 20, 0), r0.max() + 21), slice(max(c0.min() - 20, 0), c0.max() + 21))
        clear = ndimage.distance_transform_edt(~occupied[win]) * resolution > agent_radius
        footprint[win] &= clear
    ok = (ok | footprint) & ~forbidden
    ok[robot_cell] = True  # the robot stands there (collision-checked by the ground truth)
    return ok


def frontier_mask(grid: np.ndarray, dead: np.ndarray, min_cells: int) -> tuple[np.ndarray, int]:
    """Frontier clusters: observed-free cells next to unknown ones, 8-connected, not dropped.

    Returns
    -------
    labels : (rows, cols) int, cluster id per cell (0 = none), only clusters of >= ``min_cells``
    n : int, the largest id
    """
    edge = (grid == FREE) & ndimage.binary_dilation(grid == UNKNOWN, structure=np.ones((3, 3))) & ~dead
    labels, n = ndimage.label(edge, structure=np.ones((3, 3)))
    if n == 0:
        return labels, 0
    sizes = np.bincount(labels.ravel())
    keep = sizes >= min_cells
    keep[0] = False
    remap = np.zeros(n + 1, int)
    remap[keep] = np.arange(1, keep.sum() + 1)
    return remap[labels], int(keep.sum())


def _spread(labels: np.ndarray, free: np.ndarray, steps: int, with_steps: bool = False):
    """Grow labels ``steps`` cells through ``free`` (8-connected): a geodesic neighbourhood.

    Parameters
    ----------
    labels : (rows, cols) int, seeds (> 0)
    free : (rows, cols) bool, where labels may grow
    steps : int

    Returns
    -------
    grown : (rows, cols) int
    reached : (rows, cols) int, only with ``with_steps``: the step at which each cell was reached
        (0 for the seeds, -1 where not reached)
    """
    out = labels.copy()
    reached = np.where(labels > 0, 0, -1)
    seeds = np.nonzero(labels > 0)
    if len(seeds[0]):
        # only free cells within `steps` of a seed can change: work on that window
        rr, cc = np.nonzero(free)
        rr, cc = np.r_[rr, seeds[0]], np.r_[cc, seeds[1]]
        lo_r = max(seeds[0].min() - steps, rr.min()) - 1
        hi_r = min(seeds[0].max() + steps, rr.max()) + 2
        lo_c = max(seeds[1].min() - steps, cc.min()) - 1
        hi_c = min(seeds[1].max() + steps, cc.max()) + 2
        win = (slice(max(lo_r, 0), hi_r), slice(max(lo_c, 0), hi_c))
        o, f, r = out[win], free[win], reached[win]  # views: written in place
        for k in range(1, steps + 1):
            grown = ndimage.grey_dilation(o, size=(3, 3))
            new = (o == 0) & f & (grown > 0)
            if not new.any():
                break
            o[new] = grown[new]
            r[new] = k
    return (out, reached) if with_steps else out


def _line_clear(mask: np.ndarray, a, b) -> bool:
    """Whether the straight segment between cells ``a`` and ``b`` stays on ``mask``."""
    n = int(np.ceil(np.hypot(b[0] - a[0], b[1] - a[1]) * 4)) + 1  # 4 samples per cell
    t = np.linspace(0.0, 1.0, n)
    r = np.round(a[0] + (b[0] - a[0]) * t).astype(int)
    c = np.round(a[1] + (b[1] - a[1]) * t).astype(int)
    return bool(mask[r, c].all())


def smooth_path(cells: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Greedy string pulling: keep a cell only where the straight shortcut would leave ``mask``.

    Parameters
    ----------
    cells : (n, 2) int, a connected ``(row, col)`` chain on ``mask``
    mask : (rows, cols) bool

    Returns
    -------
    (k, 2) int, the kept cells, first and last included
    """
    cells = np.asarray(cells)
    if len(cells) <= 2:
        return cells
    kept = [0]
    anchor = 0
    for j in range(2, len(cells)):
        if not _line_clear(mask, cells[anchor], cells[j]):
            anchor = j - 1
            kept.append(anchor)
    kept.append(len(cells) - 1)
    return cells[kept]


# -- the explorer -------------------------------------------------------------------------------------
@dataclass
class _Goal:
    cell: tuple  # where the robot drives to
    cost: float  # travel [m] (the policy's cost once chosen)
    chain: np.ndarray  # (n, 2) int cells, robot first
    label: int  # frontier cluster
    target_xy: np.ndarray  # (2,) world [m], the frontier point looked at on arrival


class _Explorer:
    """The exploring robot's state. It touches ground truth only through ``robot`` (collision-checked
    motion: ``follow``, ``pose``, its odometry ``path``); it plans on ``occ``, its own map."""

    def __init__(self, scene, cfg: ExplorationConfig, robot: Robot, writer, pbar):
        self.cfg = cfg
        self.robot = robot
        self.camera = Camera(scene, cfg.camera_config)
        self.occ = OccupancyMap(cfg.occupancy_config)
        self.writer = writer
        self.pbar = pbar
        self.pan = 0.0  # camera yaw relative to the base [rad]
        self.pan_target = 0.0
        self.ticks = 0
        self.n_frames = 0
        self.path_length = 0.0
        self.last_key = None  # (xy, yaw) of the last keyframe's camera
        self.dead = np.zeros((0, 2))  # world points of frontier cells given up on
        self.bumped = np.zeros((0, 2))  # world points the robot's centre was stopped from entering
        self.bad_goals = np.zeros((0, 2))  # goal cells from which a frontier target stayed hidden
        self.failed_targets = np.zeros((0, 2))  # those targets, one row per failed approach
        self.decisions: list[Decision] = []
        self.poses: list[np.ndarray] = []  # world_T_cam of every keyframe
        self.dt = 1.0 / cfg.frame_rate_hz
        self.step_m = cfg.speed * self.dt
        self.turn_step = np.deg2rad(cfg.turn_rate_deg) * self.dt
        res = self.occ.resolution
        self.plan_radius = self.occ.config.agent_radius + cfg.plan_margin
        self.reach_cells = int(round(cfg.frontier_reach / res))
        self.approach_cells = int(round(cfg.approach_reach / res))

    # -- frames -------------------------------------------------------------------------------
    def _camera_yaw(self) -> float:
        return wrap_angle(self.robot.pose.yaw + self.pan)

    def _capture(self, force: bool = False) -> None:
        cfg = self.cfg
        xy, yaw = self.robot.pose.xy, self._camera_yaw()
        if not force and self.last_key is not None:
            moved = np.linalg.norm(xy - self.last_key[0])
            turned = abs(wrap_angle(yaw - self.last_key[1]))
            if moved < cfg.keyframe_distance and turned < np.deg2rad(cfg.keyframe_angle_deg) - 1e-9:
                return
        if self.n_frames >= cfg.max_frames:
            raise _Budget("frames")
        # round the pose and depth exactly as the recording stores them (see the module docstring)
        world_T_cam = np.round(camera_pose(xy[0], xy[1], yaw, cfg.camera_height), 6)
        obs = self.camera.render(world_T_cam)
        depth_mm = np.clip(np.round(obs.depth * 1000.0), 0, 65535).astype(np.uint16)
        depth = depth_mm.astype(np.float32) / 1000.0
        self.occ.integrate(depth, obs.intrinsics, world_T_cam)
        if self.writer is not None:
            self.writer.add(Frame(obs.rgb, depth, world_T_cam, t=self.ticks * self.dt, masks=obs.instance))
        self.n_frames += 1
        self.poses.append(world_T_cam)
        self.last_key = (xy.copy(), yaw)
        self.pbar.update(1)

    def _tick(self) -> None:
        """One stream frame: the camera pans towards its target, then maybe a keyframe."""
        self.ticks += 1
        if self.pan != self.pan_target:
            delta = wrap_angle(self.pan_target - self.pan)
            self.pan = self.pan_target if abs(delta) <= self.turn_step else self.pan + np.sign(delta) * self.turn_step
        self._capture()

    # -- motion -------------------------------------------------------------------------------
    def _turn_to(self, yaw: float) -> None:
        """Turn in place to ``yaw`` [rad] at the turn rate."""
        while True:
            delta = wrap_angle(yaw - self.robot.pose.yaw)
            if abs(delta) < 1e-9:
                return
            step = np.clip(delta, -self.turn_step, self.turn_step)
            p = self.robot.pose
            self.robot.pose = Pose2D(p.x, p.y, wrap_angle(p.yaw + step))  # a pure rotation never collides
            self._tick()

    def _spin(self) -> None:
        """A full turn in place (counter-clockwise), ending at the start heading."""
        start = self.robot.pose.yaw
        turned = 0.0
        while turned < 2 * np.pi - 1e-9:
            step = min(self.turn_step, 2 * np.pi - turned)
            p = self.robot.pose
            self.robot.pose = Pose2D(p.x, p.y, wrap_angle(p.yaw + step))
            turned += step
            self._tick()
        p = self.robot.pose
        self.robot.pose = Pose2D(p.x, p.y, start)  # exactly the start heading again (no drift)

    def _settle_pan(self) -> None:
        """Stand still until the camera reached its pan target."""
        while self.pan != self.pan_target:
            self._tick()

    def _drive(self, waypoints: np.ndarray, limit: float) -> str:
        """Drive the polyline for at most ``limit`` metres.

        Returns ``"arrived"``, ``"replan"`` (the limit was reached) or ``"blocked"``.
        """
        driven = 0.0
        for wp in waypoints[1:]:
            delta = wp - self.robot.pose.xy
            dist = float(np.linalg.norm(delta))
            if dist < 1e-6:
                continue
            self._turn_to(float(np.arctan2(delta[1], delta[0])))
            start = self.robot.pose.xy
            n = max(1, int(np.ceil(dist / self.step_m)))
            for k in range(1, n + 1):
                before = self.robot.pose.xy
                ok = self.robot.follow([start + delta * (k / n)], max_segment=np.inf)
                moved = float(np.linalg.norm(self.robot.pose.xy - before))
                self.path_length += moved
                driven += moved
                self._tick()
                if not ok:
                    # bumper: the centre could not go on; forbid the cell it was moving into
                    ahead = self.robot.pose.xy + delta / dist * self.occ.resolution
                    self.bumped = np.vstack([self.bumped, ahead])
                    return "blocked"
                if self.path_length >= self.cfg.max_path_length:
                    raise _Budget("path_length")
                if driven >= limit:
                    return "replan"
        return "arrived"

    def _backtrack(self, distance: float) -> None:
        """Drive back along the robot's own trajectory for ``distance`` metres.

        The way it came is known to be passable (odometry, no ground truth), so this is how a
        robot that squeezed into a spot its map shows roomier than it is gets out again.
        """
        path = self.robot.path
        back, run = [path[-1]], 0.0
        for p in reversed(path[:-1]):
            run += float(np.linalg.norm(p - back[-1]))
            back.append(p)
            if run >= distance:
                break
        if len(back) > 1:
            self._drive(np.asarray(back), np.inf)

    # -- decisions ----------------------------------------------------------------------------
    def _robot_cell(self) -> tuple:
        return tuple(self.occ.to_cells(self.robot.pose.xy[None])[0])

    def _goals(self, tight: bool = False):
        """Candidate goals, one per reachable frontier cluster, and the cluster labels.

        Paths keep ``agent radius + plan_margin`` from occupied and unknown cells, or with
        ``tight`` only the agent radius (the fallback when nothing is reachable otherwise: a robot
        started in a tight spot must squeeze out).

        A cluster is approached at its *target*, the cluster cell nearest its centroid (Yamauchi
        1997 drives to the frontier's centroid: the nearest end of a long frontier, e.g. the shadow
        edge of a door jamb, often shows nothing new). The goal is the reachable traversable cell
        minimising ``travel + approach_weight * distance to the target`` (the latter through
        observed free space, at most ``approach_reach``); a cluster with no such cell is approached
        at its reachable cell nearest to the robot within ``frontier_reach`` of any of its cells.
        """
        from skimage.graph import MCP_Geometric

        occ, cfg = self.occ, self.cfg
        grid = occ.grid
        res = occ.resolution
        dead = _cells_of(occ, self.dead)
        bumped = _cells_of(occ, self.bumped)
        labels, n = frontier_mask(grid, dead, cfg.min_frontier_cells)
        self._near = np.zeros(grid.shape, int)
        if n == 0:
            return [], labels
        free = grid == FREE
        robot_cell = self._robot_cell()
        radius = self.occ.config.agent_radius if tight else self.plan_radius
        plan_ok = planning_mask(grid, bumped, robot_cell, radius, self.occ.config.agent_radius, res)
        self._plan_ok = plan_ok
        mcp = MCP_Geometric(np.where(plan_ok, 1.0, np.inf))
        cost, _ = mcp.find_costs([robot_cell])
        reachable = plan_ok & np.isfinite(cost)
        if len(self.bad_goals):
            reachable &= ~ndimage.binary_dilation(_cells_of(occ, self.bad_goals), structure=_disk(BAD_GOAL_RADIUS / res))
        # targets: per cluster the cell nearest the centroid
        cells = np.argwhere(labels > 0)
        lab = labels[cells[:, 0], cells[:, 1]]
        centroids = np.asarray(ndimage.center_of_mass(np.ones_like(labels), labels, np.arange(1, n + 1))).reshape(-1, 2)
        d_cent = np.hypot(*(cells - centroids[lab - 1]).T)
        order = np.lexsort((cells[:, 1], cells[:, 0], d_cent, lab))
        first = order[np.r_[True, lab[order][1:] != lab[order][:-1]]]
        targets = np.zeros(grid.shape, int)
        targets[cells[first, 0], cells[first, 1]] = lab[first]
        target_xy = dict(zip(lab[first].tolist(), occ.to_world(cells[first])))
        near_t, steps_t = _spread(targets, free, self.approach_cells, with_steps=True)
        self._near, steps_all = _spread(labels, free, max(self.approach_cells, self.reach_cells), with_steps=True)
        near_any = np.where(steps_all <= self.reach_cells, self._near, 0)
        goals = {}
        for near, extra in ((near_t, steps_t * res * cfg.approach_weight),
                            (near_any, np.full(grid.shape, cfg.approach_reach * cfg.approach_weight))):
            cand = reachable & (near > 0)
            if not cand.any():
                continue
            rows, cols = np.nonzero(cand)
            c_lab = near[rows, cols]
            score = cost[rows, cols] * res + extra[rows, cols]
            order = np.lexsort((cols, rows, score, c_lab))  # per label by score, ties by cell
            for i in order[np.r_[True, c_lab[order][1:] != c_lab[order][:-1]]]:
                if int(c_lab[i]) in goals:
                    continue
                cell = (int(rows[i]), int(cols[i]))
                goals[int(c_lab[i])] = _Goal(cell, float(cost[cell] * res), np.asarray(mcp.traceback(cell)),
                                             int(c_lab[i]), target_xy[int(c_lab[i])])
        return [goals[k] for k in sorted(goals)], labels

    def _goals_or_tight(self):
        goals, labels = self._goals()
        return (goals, labels) if goals else self._goals(tight=True)

    def _policy_cost(self, goal: _Goal) -> float:
        """The policy's cost of ``goal`` [m]: travel, plus for ``"lognav"`` the left-turn preference."""
        if self.cfg.policy == "nearest":
            return goal.cost
        # bearing of the path point `lookahead` metres ahead, from the heading (left positive)
        pts = self.occ.to_world(goal.chain)
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        along = np.r_[0.0, np.cumsum(seg)]
        k = int(np.searchsorted(along, min(self.cfg.lookahead, along[-1])))
        d = pts[min(k, len(pts) - 1)] - self.robot.pose.xy
        if np.linalg.norm(d) < 1e-6:
            return goal.cost + self.cfg.left_weight / 2
        bearing = wrap_angle(np.arctan2(d[1], d[0]) - self.robot.pose.yaw)
        return goal.cost + self.cfg.left_weight * (1.0 - np.sin(bearing)) / 2.0

    def _record_decision(self, goal: _Goal, waypoints, cost, kind) -> None:
        if len(self.decisions) >= self.cfg.max_decisions:
            raise _Budget("decisions")
        self.decisions.append(Decision(self.n_frames, self.robot.pose.xy.copy(), self.occ.to_world(goal.cell)[0],
                                       waypoints, float(cost), kind))

    def _waypoints(self, goal: _Goal) -> np.ndarray:
        kept = smooth_path(goal.chain, self._plan_ok)
        pts = self.occ.to_world(kept)
        pts[0] = self.robot.pose.xy  # start from where the robot is, not its cell centre
        return pts

    def _frontier_near(self, xy, steps: int) -> np.ndarray:
        """(n, 2) int: frontier cells at most ``steps`` cells from ``xy`` [m] through observed free space."""
        grid = self.occ.grid
        labels, n = frontier_mask(grid, _cells_of(self.occ, self.dead), self.cfg.min_frontier_cells)
        cell = tuple(self.occ.to_cells(np.asarray(xy)[None])[0])
        if n == 0 or not (0 <= cell[0] < grid.shape[0] and 0 <= cell[1] < grid.shape[1]):
            return np.zeros((0, 2), int)
        seed = np.zeros(grid.shape, int)
        seed[cell] = 1
        free = grid == FREE
        free[cell] = True
        reach = _spread(seed, free, steps)
        return np.argwhere((reach > 0) & (labels > 0))

    def _end_traversal(self) -> None:
        """The paper: "after traversing, the camera is reset to face forward"."""
        if self.cfg.policy == "lognav" and self.cfg.reset_camera:
            self.pan_target = 0.0
            self._settle_pan()

    def _visible(self, cells: np.ndarray, in_fov: bool) -> np.ndarray:
        """(n,) bool: which ``cells`` the robot sees: within ``max_depth`` over observed free cells,
        and with ``in_fov`` also inside the current camera's horizontal field of view."""
        d = self.occ.to_world(cells) - self.robot.pose.xy
        ok = np.hypot(d[:, 0], d[:, 1]) <= self.cfg.max_depth
        if in_fov:
            bearing = (np.arctan2(d[:, 1], d[:, 0]) - self._camera_yaw() + np.pi) % (2 * np.pi) - np.pi
            ok &= np.abs(bearing) <= np.deg2rad(self.cfg.hfov_deg) / 2
        free = self.occ.grid == FREE
        here = self._robot_cell()
        free[here] = True
        return np.array([bool(k) and _line_clear(free, here, c) for k, c in zip(ok, cells)], bool)

    def _arrive(self, goal: _Goal) -> None:
        """At a goal: camera forward, face the frontier target; drop what looking leaves unresolved.

        Frontier cells within ``frontier_reach`` of the target or of the robot that the robot sees
        (in line of sight over observed free cells, in the view it faced the target with or, when
        ``arrival_spin``, after a 360 deg look) and that stay frontier cannot be resolved from the
        free space (the unknown next to them is under or behind furniture): they are dropped. Cells
        it could not see are kept, but the goal cell is marked as a failed approach (excluded
        from later goals), and a target failed ``max_approaches`` times is dropped, so no goal is
        chosen twice for nothing.
        """
        self._end_traversal()
        d = goal.target_xy - self.robot.pose.xy
        if np.linalg.norm(d) > 1e-6:
            self._turn_to(float(np.arctan2(d[1], d[0])))
        self._capture(force=True)
        steps = self.reach_cells

        def near():
            cells = np.vstack([self._frontier_near(goal.target_xy, steps), self._frontier_near(self.robot.pose.xy, steps)])
            return np.unique(cells, axis=0)

        left = near()
        if len(left) == 0:
            return
        seen = self._visible(left, in_fov=True)
        if not seen.all() and self.cfg.arrival_spin:
            self._spin()
            left = near()
            seen = self._visible(left, in_fov=False)
        if seen.any():
            self.dead = np.vstack([self.dead, self.occ.to_world(left[seen])])
        if len(self._frontier_near(goal.target_xy, 2)) == 0:
            return  # the target is resolved or dropped
        # the target is still there, hidden from here: try it from elsewhere, a few times at most
        self.bad_goals = np.vstack([self.bad_goals, self.occ.to_world(goal.cell)])
        self.failed_targets = np.vstack([self.failed_targets, goal.target_xy])
        tries = np.linalg.norm(self.failed_targets - goal.target_xy, axis=1) <= 0.5
        if tries.sum() >= self.cfg.max_approaches:
            self.dead = np.vstack([self.dead, self.occ.to_world(self._frontier_near(goal.target_xy, steps))])

    def _keep_goal(self, goals, goal_xy) -> _Goal | None:
        """The traversal's goal with a fresh path, while it still lies next to a reachable frontier."""
        from skimage.graph import MCP_Geometric

        cell = tuple(self.occ.to_cells(goal_xy[None])[0])
        inside = 0 <= cell[0] < self.occ.shape[0] and 0 <= cell[1] < self.occ.shape[1]
        if not goals or not inside or not self._plan_ok[cell] or self._near[cell] == 0:
            return None
        same = [g for g in goals if g.label == self._near[cell]]
        if not same:
            return None
        if same[0].cell == cell:
            return same[0]
        mcp = MCP_Geometric(np.where(self._plan_ok, 1.0, np.inf))
        cost, _ = mcp.find_costs([self._robot_cell()], ends=[cell])
        if not np.isfinite(cost[cell]):
            return None
        return _Goal(cell, float(cost[cell] * self.occ.resolution), np.asarray(mcp.traceback(cell)), same[0].label,
                     same[0].target_xy)

    def run(self) -> tuple[str, str | None]:
        """Explore until no reachable frontier is left or a budget runs out: ``(stop_reason, budget)``."""
        cfg = self.cfg
        try:
            self._capture(force=True)
            if cfg.initial_spin:
                self._spin()
            goal_xy = None  # the current traversal's goal (world), None between traversals
            blocked = 0
            while True:
                goals, labels = self._goals_or_tight()
                chosen = self._keep_goal(goals, goal_xy) if goal_xy is not None else None
                kind = "replan"
                if chosen is None:
                    if goal_xy is not None:  # the frontier driven to got explored on the way
                        self._end_traversal()
                        goal_xy = None
                        goals, labels = self._goals_or_tight()
                    if not goals:
                        return "no_frontier", None
                    costs = [self._policy_cost(g) for g in goals]
                    chosen, kind, blocked = goals[int(np.argmin(costs))], "new", 0
                    chosen.cost = float(min(costs))
                waypoints = self._waypoints(chosen)
                self._record_decision(chosen, waypoints, chosen.cost, kind)
                goal_xy = self.occ.to_world(chosen.cell)[0]
                if cfg.policy == "lognav":
                    self.pan_target = np.deg2rad(cfg.camera_yaw_deg)
                status = self._drive(waypoints, cfg.replan_distance)
                if status == "blocked":
                    blocked += 1
                    if blocked >= 2:  # squeezed in: back out along the way it came, then replan
                        self._backtrack(cfg.backtrack_distance)
                    if blocked >= cfg.max_collisions_per_goal:  # give the cluster up
                        self.dead = np.vstack([self.dead, self.occ.to_world(np.argwhere(labels == chosen.label))])
                        self._end_traversal()
                        goal_xy = None
                elif status == "arrived":
                    self._arrive(chosen)
                    goal_xy = None
                self.pbar.set_postfix(path=f"{self.path_length:.0f}m", decisions=len(self.decisions), refresh=False)
        except _Budget as b:
            return "budget", b.which


def explore(scene: Scene, config: ExplorationConfig | None = None, recording_dir=None, seed: int = 0,
            progress: bool = True, start=None, grid: NavGrid | None = None) -> ExplorationResult:
    """Explore an unseen house from scratch with a frontier policy, recording posed RGB-D.

    Parameters
    ----------
    scene : Scene
        The house; its geometry is only rendered and collided with, never read by the planner.
    config : ExplorationConfig, optional
        Defaults to the paper's policy at 640 x 480.
    recording_dir : path, optional
        Write the keyframes there in the recording format (:mod:`lognav.io.recording`: RGB,
        millimetre depth, ``world_T_cam``, instance masks standing in for a class-agnostic
        segmenter), plus ``exploration.json`` (config, start, summary).
    seed : int
        Draws the start pose when ``start`` is not given; the run is a pure function of its
        arguments.
    progress : bool
        Show a tqdm bar of keyframes.
    start : Pose2D or (x, y, yaw), optional
        Start pose, world frame [m, rad]. Default: a traversable cell of the house's largest
        navigable component and a heading, both drawn from ``seed`` (the simulator placing the
        robot, like an episode start).
    grid : NavGrid, optional
        The ground-truth grid, if already built (saves its construction).

    Returns
    -------
    ExplorationResult

    Raises
    ------
    PoseError
        If ``start`` is inside an obstacle, too close to one, or outside the house.
    """
    from tqdm import tqdm

    cfg = config or ExplorationConfig()
    t0 = time.perf_counter()
    if grid is None:
        grid = NavGrid(scene)
    if start is None:
        rng = np.random.default_rng(seed)
        xy = grid.sample_positions(1, rng)[0]
        start = Pose2D(float(xy[0]), float(xy[1]), float(rng.uniform(-np.pi, np.pi)))
    elif not isinstance(start, Pose2D):
        x, y, yaw = (float(v) for v in start)
        start = Pose2D(x, y, yaw)
    truth = _GroundTruth(scene, grid, start)
    writer = None
    if recording_dir is not None:
        cam_cfg = cfg.camera_config
        writer = RecordingWriter(recording_dir, cam_cfg.intrinsics, cfg.width, cfg.height,
                                 (cfg.min_depth, cfg.max_depth), scene=scene.name)
    with tqdm(desc=f"explore {scene.name} ({cfg.policy})", unit="frame", disable=not progress, leave=False) as pbar:
        explorer = _Explorer(scene, cfg, truth.robot, writer, pbar)
        stop_reason, budget = explorer.run()
    result = ExplorationResult(
        path=np.asarray(explorer.robot.path, float).reshape(-1, 2), path_length=explorer.path_length,
        n_frames=explorer.n_frames, world_T_cams=np.asarray(explorer.poses, float).reshape(-1, 4, 4),
        n_stream_frames=explorer.ticks, robot_time_s=explorer.ticks * explorer.dt,
        coverage=truth.coverage(explorer.occ), occupancy=explorer.occ, recording=None,
        duration_s=0.0, stop_reason=stop_reason, budget=budget, decisions=explorer.decisions,
        collisions=explorer.robot.collisions, start=start, config=cfg, seed=int(seed), scene=scene.name)
    result.duration_s = time.perf_counter() - t0
    if writer is not None:
        result.recording = writer.close()
        info = {"config": cfg.to_dict(), "start": [start.x, start.y, start.yaw], "summary": result.summary(),
                "path": np.round(result.path, 4).tolist()}
        atomic_write_text(Path(recording_dir) / "exploration.json", json.dumps(info, indent=1))
    return result


def occupancy_from_recording(folder, config: OccupancyConfig | None = None, n_frames: int | None = None) -> OccupancyMap:
    """Rebuild an occupancy map from a recording folder alone (own or a real robot's).

    Parameters
    ----------
    folder : path, a recording folder (:mod:`lognav.io.recording`)
    config : OccupancyConfig, optional
        Defaults to the one :func:`explore` used (:func:`lognav.memory.occupancy.recording_occupancy_config`).
    n_frames : int, optional
        Only the first ``n_frames`` frames (the map a :class:`Decision` planned on).

    Returns
    -------
    OccupancyMap
    """
    rec = read_recording(folder)
    occ = OccupancyMap(config or recording_occupancy_config(rec))
    for i in range(len(rec) if n_frames is None else min(n_frames, len(rec))):
        frame = rec.frame(i)
        occ.integrate(frame.depth, rec.intrinsics, frame.world_T_cam)
    return occ
