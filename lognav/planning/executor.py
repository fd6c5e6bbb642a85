"""Executor: follow a global plan segment by segment, planning each one locally on live depth.

Per control step (one depth frame): turn towards the next waypoint if it is out of view, render
the depth image, fold it into the robot's live occupancy map, ask the local planner for a path to
the waypoint (in the robot frame), check it, drive its first ``step_m`` metres. The learned
planner (:class:`~lognav.planning.local_planner.LocalPlanner`) plans by default; during a *local
replan* the grid planner plans on the live map instead, which remembers obstacles the current
frame cannot show (closer than the camera's minimum depth, or out of view).

Trouble is detected and reported to the caller (the agent, :mod:`lognav.agent`), which decides how
to escalate: ``fear`` (the learned planner's collision probability is high or its path crosses an
observed obstacle), ``collision`` (the base was stopped), ``no_progress`` (the waypoint came no
nearer over ``progress_window`` steps), ``segment_timeout`` (too many steps on one segment),
``revisit`` (the robot keeps returning to one place). The executor holds no ground truth: it
acts through :class:`~lognav.sim.env.Env` actions and sees only their results.

Frames: world frame [m, rad] unless named ``*_robot`` (``x`` forward, ``y`` left).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import ndimage
from skimage.graph import MCP_Geometric

from ..grid import wrap_angle
from ..memory.occupancy import OCCUPIED, OccupancyMap
from ..memory.topology import TopoGraph
from ..sim.env import Env, Look, MoveTo, SetHeading, StepResult
from .global_plan import GlobalPlan, GlobalPlanConfig, PlanError, plan_global
from .grid import planning_mask, smooth_path
from .local_planner import LocalPlanner, densify, robot_to_world, world_to_robot

TROUBLES = ("fear", "collision", "no_progress", "segment_timeout", "revisit")
"""Kinds of trouble the executor reports."""


@dataclass(frozen=True)
class ExecutorConfig:
    """Segment following and trouble detection."""

    step_m: float = 0.25
    """Distance driven per control step (one depth frame) [m]."""
    waypoint_tolerance: float = 0.4
    """An entrance waypoint counts as passed this close [m]."""
    goal_tolerance: float = 0.25
    """The approach point counts as reached this close [m] (iPlanner: 0.25 m)."""
    view_half_angle_deg: float = 30.0
    """A waypoint farther than this from the heading is turned to before planning [deg]."""
    fear_threshold: float = 0.5
    """Fear above this is trouble."""
    obstacle_clearance: float = 0.16
    """A local path closer than this to an obstacle of the live map is unsafe [m]."""
    progress_window: int = 16
    """No progress: the waypoint distance fell by less than ``min_progress`` over this many steps."""
    min_progress: float = 0.3
    """[m], see ``progress_window``."""
    max_segment_steps: int = 80
    """Steps on one segment before ``segment_timeout``."""
    revisit_radius: float = 0.3
    """Places closer than this count as the same for ``revisit`` [m]."""
    max_revisits: int = 8
    """Steps within ``revisit_radius`` of one earlier position (on one segment) before ``revisit``."""
    local_replan_steps: int = 12
    """Steps the grid planner drives after a local replan before the learned planner takes over again."""
    planner: str = "learned"
    """``"learned"`` (the iPlanner-style network), ``"grid"`` (the live-map grid planner only: the
    classical ablation) or ``"point"`` (point navigation: drive straight at the waypoint, turning
    aside from obstacles seen on the live map: the paper's local-planning ablation)."""


@dataclass
class Status:
    """What :meth:`Executor.navigate` reports back."""

    event: str
    """``"arrived"``, one of :data:`TROUBLES`, or ``"step_limit"`` / ``"episode_over"``."""
    segment: int
    """Index of the waypoint being approached."""
    position: np.ndarray
    """(2,) float [m]."""
    detail: str = ""

    def to_dict(self) -> dict:
        return {"event": self.event, "segment": self.segment, "position": np.round(self.position, 3).tolist(),
                "detail": self.detail}


@dataclass
class ExecutionLog:
    """Counts and timings kept per task (the paper's real-world table)."""

    steps: int = 0
    local_replans: int = 0
    global_replans: int = 0
    troubles: dict = field(default_factory=dict)
    planner_calls: dict = field(default_factory=dict)
    step_seconds: list = field(default_factory=list)
    path: list = field(default_factory=list)
    local_paths: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"steps": self.steps, "local_replans": self.local_replans, "global_replans": self.global_replans,
                "troubles": dict(self.troubles), "planner_calls": dict(self.planner_calls),
                "step_ms_median": round(float(np.median(self.step_seconds)) * 1e3, 2) if self.step_seconds else None}


class Executor:
    """Runs a :class:`GlobalPlan` in an :class:`Env`.

    Parameters
    ----------
    env : Env
        Its camera renders the depth the planners read (render it at the planner's resolution or
        larger; the learned planner resizes).
    occupancy : OccupancyMap
        The robot's map; live depth is folded into it (pass a copy to keep the bundle's).
    graph : TopoGraph
    planner : LocalPlanner or None
        ``None`` with ``config.planner == "grid"``.
    config : ExecutorConfig
    plan_config : GlobalPlanConfig
    """

    def __init__(self, env: Env, occupancy: OccupancyMap, graph: TopoGraph, planner: LocalPlanner | None,
                 config: ExecutorConfig | None = None, plan_config: GlobalPlanConfig | None = None):
        self.env, self.occupancy, self.graph, self.planner = env, occupancy, graph, planner
        self.config = config or ExecutorConfig()
        self.plan_config = plan_config or GlobalPlanConfig()
        if self.config.planner == "learned" and planner is None:
            raise ValueError("ExecutorConfig.planner == 'learned' needs a LocalPlanner")
        self.log = ExecutionLog()
        self.plan: GlobalPlan | None = None
        self.segment = 0
        self.last: StepResult | None = None
        self.blocked_entrances: set = set()
        self.blocked_edges: set = set()
        self._grid_steps_left = 0
        self._segment_steps = 0
        self._history: list = []
        self.forbidden = np.zeros(occupancy.shape, bool)

    # -- planning ----------------------------------------------------------------------------------
    @property
    def pose(self):
        return self.last.pose

    def plan_to(self, p_end) -> GlobalPlan:
        """A fresh global plan from the current position to ``p_end``, avoiding what was found blocked."""
        self.p_end = np.asarray(p_end, float)
        self.plan = plan_global(self.graph, self.occupancy, self.pose.xy, self.p_end, self.plan_config,
                                avoid_entrances=self.blocked_entrances, avoid_edges=self.blocked_edges)
        self.segment = 0
        self._reset_segment()
        return self.plan

    def _reset_segment(self):
        self._segment_steps = 0
        self._history = []

    def replan_local(self) -> bool:
        """Let the grid planner drive the next steps on the live map; False if it finds no path to the waypoint."""
        self.log.local_replans += 1
        self._reset_segment()
        path = self._grid_path(self.plan.waypoints[self.segment])
        if path is None:
            return False
        self._grid_steps_left = self.config.local_replan_steps
        return True

    def blocked_here(self) -> tuple[str | None, tuple | None]:
        """The entrance (or through edge) the current segment uses: what a global replan avoids."""
        plan = self.plan
        if self.segment < len(plan.entrances):
            return plan.entrances[self.segment], None
        if plan.entrances:
            return plan.entrances[-1], None
        return None, None

    def replan_global(self):
        """Mark the current segment's entrance blocked and plan again (raises :class:`PlanError`)."""
        self.log.global_replans += 1
        entrance, edge = self.blocked_here()
        if entrance is not None:
            self.blocked_entrances.add(entrance)
        if edge is not None:
            self.blocked_edges.add(edge)
        return self.plan_to(self.p_end)

    def _grid_path(self, target) -> np.ndarray | None:
        """(n, 2) world waypoints to ``target`` on the live map, or None."""
        occ = self.occupancy
        frame = occ.frame
        cell = frame.to_cells(self.pose.xy)[0]
        if not frame.inside(cell[None])[0]:
            return None
        if self.forbidden.shape != occ.shape:
            self.forbidden = np.zeros(occ.shape, bool)  # the live map grew
        mask = planning_mask(occ.grid, self.forbidden, tuple(cell), radius=occ.config.agent_radius,
                             agent_radius=occ.config.agent_radius, resolution=occ.resolution)
        end = frame.to_cells(np.asarray(target, float))[0]
        if not frame.inside(end[None])[0]:
            return None
        mcp = MCP_Geometric(np.where(mask, 1.0, np.inf), fully_connected=True)
        dist, _ = mcp.find_costs([tuple(cell)])
        if not np.isfinite(dist[tuple(end)]):
            reach = np.argwhere(np.isfinite(dist))
            near = reach[np.argmin(np.linalg.norm(reach - end, axis=1))]
            if np.linalg.norm(near - end) * occ.resolution > self.config.waypoint_tolerance:
                return None
            end = near
        cells = np.asarray(mcp.traceback(tuple(int(v) for v in end)))
        return frame.to_world(smooth_path(cells, mask))[1:]

    def _point_step(self, target) -> np.ndarray | None:
        """Point navigation: the first of the waypoint's direction and ever larger turns aside
        (20 deg steps up to 90 deg) whose next two steps are clear on the live map."""
        here = self.pose.xy
        heading = float(np.arctan2(target[1] - here[1], target[0] - here[0]))
        reach = min(self.config.step_m, float(np.linalg.norm(target - here)))
        for offset in (0, 20, -20, 40, -40, 60, -60, 90, -90):
            a = heading + np.deg2rad(offset)
            d = np.array([np.cos(a), np.sin(a)])
            probe = here + d[None] * np.linspace(0.05, 2 * self.config.step_m, 8)[:, None]
            if not self._unsafe(probe):
                return (here + d * reach)[None]
        return None

    def _unsafe(self, path_world: np.ndarray) -> bool:
        occ = self.occupancy
        cells = occ.frame.to_cells(path_world)
        inside = occ.frame.inside(cells)
        cells = cells[inside]
        if not len(cells):
            return False
        grid = occ.grid
        r = int(np.ceil(self.config.obstacle_clearance / occ.resolution))
        lo, hi = np.maximum(cells.min(0) - r - 1, 0), np.minimum(cells.max(0) + r + 2, grid.shape)
        win = grid[lo[0]:hi[0], lo[1]:hi[1]] == OCCUPIED
        clearance = ndimage.distance_transform_edt(~win) * occ.resolution
        return bool((clearance[cells[:, 0] - lo[0], cells[:, 1] - lo[1]] < self.config.obstacle_clearance).any())

    # -- acting ------------------------------------------------------------------------------------
    def _act(self, action) -> StepResult:
        self.last = self.env.step(action)
        self.log.path.append(self.last.pose.xy.tolist())
        return self.last

    def _drive(self, path_world: np.ndarray) -> bool:
        """Drive along ``path_world`` up to ``step_m``; False on a collision."""
        travelled = 0.0
        for p in path_world:
            d = float(np.linalg.norm(p - self.pose.xy))
            if d < 1e-6:
                continue
            if travelled + d > self.config.step_m:
                p = self.pose.xy + (p - self.pose.xy) * ((self.config.step_m - travelled) / d)
                d = self.config.step_m - travelled
            res = self._act(MoveTo(tuple(float(v) for v in p)))
            if res.blocked:
                ahead = self.pose.xy + 0.1 * np.array([np.cos(self.pose.yaw), np.sin(self.pose.yaw)])
                cell = self.occupancy.frame.to_cells(ahead)[0]
                if self.forbidden.shape == self.occupancy.shape and self.occupancy.frame.inside(cell[None])[0]:
                    self.forbidden[tuple(cell)] = True
                return False
            travelled += d
            if travelled >= self.config.step_m - 1e-6 or res.done:
                break
        return True

    def _trouble(self, kind: str, detail: str = "") -> Status:
        self.log.troubles[kind] = self.log.troubles.get(kind, 0) + 1
        return Status(kind, self.segment, self.pose.xy.copy(), detail)

    def navigate(self, max_steps: int) -> Status:
        """Run control steps until arrival, trouble or ``max_steps`` (this call's budget)."""
        cfg = self.config
        for _ in range(max_steps):
            if self.last.done:
                return Status("episode_over", self.segment, self.pose.xy.copy(), self.last.why or "")
            target = self.plan.waypoints[self.segment]
            last_segment = self.segment == len(self.plan.waypoints) - 1
            dist = float(np.linalg.norm(target - self.pose.xy))
            if dist <= (cfg.goal_tolerance if last_segment else cfg.waypoint_tolerance):
                if last_segment:
                    return Status("arrived", self.segment, self.pose.xy.copy())
                self.segment += 1
                self._reset_segment()
                continue
            t0 = time.perf_counter()
            self.log.steps += 1
            self._segment_steps += 1
            bearing = wrap_angle(np.arctan2(target[1] - self.pose.y, target[0] - self.pose.x) - self.pose.yaw)
            if abs(bearing) > np.deg2rad(cfg.view_half_angle_deg):
                self._act(SetHeading(float(self.pose.yaw + bearing)))
            obs = self._act(Look()).observation
            self.occupancy.integrate(obs.depth, obs.intrinsics, obs.world_T_cam)
            goal_robot = world_to_robot(target, self.pose.xy, self.pose.yaw)[0]
            use_grid = cfg.planner == "grid" or self._grid_steps_left > 0
            if cfg.planner == "point" and not use_grid:
                path_world = self._point_step(target)
                self.log.planner_calls["point"] = self.log.planner_calls.get("point", 0) + 1
                if path_world is None:
                    self.log.step_seconds.append(time.perf_counter() - t0)
                    return self._trouble("fear", "every direction towards the waypoint is blocked on the live map")
            elif use_grid:
                self._grid_steps_left = max(0, self._grid_steps_left - 1)
                path_world = self._grid_path(target)
                self.log.planner_calls["grid"] = self.log.planner_calls.get("grid", 0) + 1
                if path_world is None or not len(path_world):
                    self.log.step_seconds.append(time.perf_counter() - t0)
                    return self._trouble("fear", "no path to the waypoint on the live map")
            else:
                local = self.planner.plan(obs.depth, goal_robot)
                self.log.planner_calls["learned"] = self.log.planner_calls.get("learned", 0) + 1
                path_world = robot_to_world(local.path, self.pose.xy, self.pose.yaw)
                # the learned path stops at the (clamped) goal; within reach, end exactly on the waypoint
                if dist <= cfg.step_m:
                    path_world = target[None]
                if len(self.log.local_paths) < 400:
                    self.log.local_paths.append({"step": self.log.steps, "pose": [self.pose.x, self.pose.y, self.pose.yaw],
                                                 "keypoints_robot": np.round(local.keypoints, 3).tolist(),
                                                 "fear": round(local.fear, 3)})
                if local.fear > cfg.fear_threshold or self._unsafe(path_world):
                    self.log.step_seconds.append(time.perf_counter() - t0)
                    return self._trouble("fear", f"fear {local.fear:.2f}" if local.fear > cfg.fear_threshold
                                         else "path crosses an observed obstacle")
            ok = self._drive(path_world)
            self.log.step_seconds.append(time.perf_counter() - t0)
            if not ok:
                return self._trouble("collision")
            self._history.append((self.pose.xy.copy(), float(np.linalg.norm(target - self.pose.xy))))
            if self._segment_steps > cfg.max_segment_steps:
                return self._trouble("segment_timeout", f"{self._segment_steps} steps on segment {self.segment}")
            if len(self._history) > cfg.progress_window:
                if self._history[-cfg.progress_window - 1][1] - self._history[-1][1] < cfg.min_progress:
                    return self._trouble("no_progress", f"waypoint distance {self._history[-1][1]:.2f} m")
            here = self.pose.xy
            near = sum(np.linalg.norm(p - here) < cfg.revisit_radius for p, _ in self._history[:-3])
            if near > cfg.max_revisits:
                return self._trouble("revisit")
        return Status("step_limit", self.segment, self.pose.xy.copy())


def live_map(occupancy: OccupancyMap) -> OccupancyMap:
    """A copy of the robot's map that folds live frames at the one stride rule (whatever their width)."""
    return OccupancyMap.from_arrays(occupancy.origin.copy(), occupancy.hits.copy(), occupancy.free_count.copy(),
                                    replace(occupancy.config, pixel_stride=None), overhead=occupancy.overhead.copy())


__all__ = ["TROUBLES", "ExecutorConfig", "Status", "ExecutionLog", "Executor", "live_map", "PlanError", "densify"]
