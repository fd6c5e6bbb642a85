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
from .global_plan import GlobalPlan, GlobalPlanConfig, PlanError, plan_global, reachable_mask
from .grid import disk, planning_mask, smooth_path, stamp
from .local_planner import LocalPlanner, densify, robot_to_world, world_to_robot

TROUBLES = ("fear", "collision", "no_progress", "segment_timeout", "revisit")
"""Kinds of trouble the executor reports."""


@dataclass(frozen=True)
class ExecutorConfig:
    """Segment following and trouble detection."""

    step_m: float = 0.25
    """Distance driven per control step (one depth frame) [m]."""
    waypoint_tolerance: float = 0.4
    """A corner waypoint (of a plan over the map where G had no route) counts as passed this close [m]."""
    entrance_tolerance: float = 0.2
    """An entrance's centre counts as reached this close [m]; then the robot drives through it,
    square to the wall, before it heads for the next waypoint (cutting a door's corner from a
    diagonal approach runs the base into the jamb, which the camera no longer sees)."""
    exit_depth: float = 0.35
    """The entrance counts as passed once the robot is this far beyond the wall line [m] (it aims
    ``exit_depth`` beyond it, on the side of the next waypoint)."""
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
    straight_within: float = 0.5
    """A waypoint this close is driven to in a straight line when the live map shows the line clear [m]."""
    max_detour_ratio: float = 1.5
    """A live-map path to a waypoint longer than ``max_detour_ratio`` times the straight distance
    plus ``max_detour_extra`` is no local path: going round that far is a global replan's choice."""
    max_detour_extra: float = 1.0
    """[m], see ``max_detour_ratio``."""
    bump_radius: float = 0.1
    """A collision forbids the robot's centre a disc of this radius just ahead of it [m]."""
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
        self.p_end: np.ndarray | None = None
        self.goal_outline: np.ndarray | None = None
        self.segment = 0
        self.last: StepResult | None = None
        self.blocked_entrances: set = set()
        self.blocked_edges: set = set()
        self._grid_steps_left = 0
        self._through_door = False
        self._segment_steps = 0
        self._history: list = []
        self.forbidden = np.zeros(occupancy.shape, bool)

    # -- planning ----------------------------------------------------------------------------------
    @property
    def pose(self):
        return self.last.pose

    def plan_to(self, p_end, outline=None) -> GlobalPlan:
        """A fresh global plan from the current position to ``p_end`` (with the goal's ``outline``,
        (k, 2) world frame [m], if known), avoiding what was found blocked."""
        return self.plan_to_nearest(np.asarray(p_end, float)[None], None if outline is None else [outline])

    def plan_to_nearest(self, goals, outlines=None) -> GlobalPlan:
        """A fresh plan to whichever of the goal points ``goals`` ((k, 3) or (k, 2), world frame [m])
        has the shortest plan (ObjectNav: any instance will do); raises the last :class:`PlanError`
        if none can be planned to. ``outlines``: per goal, its object's points in the plane
        ((m, 2) [m], :func:`~lognav.planning.global_plan.goal_outline`) or None."""
        goals = np.asarray(goals, float).reshape(len(goals), -1)
        outlines = list(outlines) if outlines is not None else [None] * len(goals)
        clearance = (self.occupancy.config.agent_radius if self.plan_config.clearance is None
                     else self.plan_config.clearance)
        reachable = reachable_mask(self.occupancy, self.pose.xy, clearance, self.plan_config.start_snap)
        best, error = None, None
        for goal, outline in zip(goals, outlines):
            try:
                plan = plan_global(self.graph, self.occupancy, self.pose.xy, goal, self.plan_config,
                                   avoid_entrances=self.blocked_entrances, avoid_edges=self.blocked_edges,
                                   reachable=reachable, outline=outline)
            except PlanError as exc:
                error = exc
                continue
            if best is None or plan.length < best[2].length:
                best = (goal, outline, plan)
        if best is None:
            raise error
        self.p_end, self.goal_outline, self.plan = best
        self.segment = 0
        self._reset_segment()
        return self.plan

    def _reset_segment(self):
        self._segment_steps = 0
        self._history = []
        self._through_door = False

    def _door(self, segment: int):
        """(centre (2,), unit normal (2,) pointing to the side the plan goes on, width [m]) of the
        entrance the waypoint ``segment`` is, or None (a corner or the approach point)."""
        plan = self.plan
        if plan.via != "graph" or segment >= len(plan.entrances):
            return None
        node = self.graph.graph.nodes[plan.entrances[segment]]
        centre = plan.waypoints[segment]
        yaw = float(node.get("yaw", 0.0))
        normal = np.array([-np.sin(yaw), np.cos(yaw)])
        # the far side: away from where this segment began (the previous waypoint or the plan's
        # start); the next waypoint can lie on the wall line itself (two doors off one corridor)
        before = plan.waypoints[segment - 1] if segment > 0 else plan.start
        ahead = -float(np.dot(before - centre, normal))
        if abs(ahead) < 0.05:
            ahead = float(np.dot(plan.waypoints[segment + 1] - centre, normal))
        return centre, normal * (1.0 if ahead >= 0 else -1.0), float(node.get("width", 1.0))

    def _target(self) -> tuple[np.ndarray, bool]:
        """The point to drive to now and whether the current waypoint counts as passed.

        An entrance is passed in two phases: to its centre (``entrance_tolerance``), then through it
        to ``exit_depth`` beyond the wall line."""
        cfg = self.config
        target = self.plan.waypoints[self.segment]
        here = self.pose.xy
        if self.segment == len(self.plan.waypoints) - 1:
            return target, float(np.linalg.norm(target - here)) <= cfg.goal_tolerance
        door = self._door(self.segment)
        if door is None:
            return target, float(np.linalg.norm(target - here)) <= cfg.waypoint_tolerance
        centre, normal, width = door
        depth = float(np.dot(here - centre, normal))
        offset = here - centre
        lateral = abs(float(normal[0] * offset[1] - normal[1] * offset[0]))  # along the wall line
        if depth >= cfg.exit_depth - 0.05 and lateral <= width / 2:
            return target, True  # through the gap (not merely beyond the wall line elsewhere)
        if not self._through_door and np.linalg.norm(centre - here) <= cfg.entrance_tolerance:
            self._through_door = True
        return (centre + normal * cfg.exit_depth if self._through_door else centre), False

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
        if not plan.entrances:
            return None, None
        # trouble right at an entrance already passed (its jamb) is that entrance's, not the next one's
        near = [(float(np.linalg.norm(plan.waypoints[i] - self.pose.xy)), e) for i, e in enumerate(plan.entrances)]
        d, nearest = min(near)
        if d <= 0.75:
            return nearest, None
        return plan.entrances[min(self.segment, len(plan.entrances) - 1)], None

    def replan_global(self):
        """Mark the current segment's entrance blocked and plan again (raises :class:`PlanError`)."""
        self.log.global_replans += 1
        entrance, edge = self.blocked_here()
        if entrance is not None:
            self.blocked_entrances.add(entrance)
        if edge is not None:
            self.blocked_edges.add(edge)
        return self.plan_to(self.p_end, self.goal_outline)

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
        straight = np.linalg.norm(np.asarray(target, float) - self.pose.xy)
        if dist[tuple(end)] * occ.resolution > max_local_path_length(self.config, straight):
            return None  # a detour that long is the global planner's to choose (another entrance)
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
        if self.forbidden.shape == occ.shape and self.forbidden[cells[:, 0], cells[:, 1]].any():
            return True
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
                self._forbid_ahead(p)
                return False
            travelled += d
            if travelled >= self.config.step_m - 1e-6 or res.done:
                break
        return True

    def _forbid_ahead(self, towards) -> None:
        """After a bump: the robot's centre may not enter a disc just ahead of it, in the direction it tried."""
        occ = self.occupancy
        if self.forbidden.shape != occ.shape:
            self.forbidden = np.zeros(occ.shape, bool)
        d = np.asarray(towards, float) - self.pose.xy
        n = float(np.linalg.norm(d))
        u = d / n if n > 1e-6 else np.array([np.cos(self.pose.yaw), np.sin(self.pose.yaw)])
        centre = occ.frame.to_cells(self.pose.xy + u * (self.config.bump_radius + occ.resolution))[0]
        self.forbidden |= stamp(self.forbidden, centre, disk(self.config.bump_radius / occ.resolution))
        robot = occ.frame.to_cells(self.pose.xy)[0]
        self.forbidden[tuple(robot)] = False  # where it stands stays its own

    def _trouble(self, kind: str, detail: str = "") -> Status:
        self.log.troubles[kind] = self.log.troubles.get(kind, 0) + 1
        return Status(kind, self.segment, self.pose.xy.copy(), detail)

    def navigate(self, max_steps: int) -> Status:
        """Run control steps until arrival, trouble or ``max_steps`` (this call's budget)."""
        cfg = self.config
        for _ in range(max_steps):
            if self.last.done:
                return Status("episode_over", self.segment, self.pose.xy.copy(), self.last.why or "")
            target, passed = self._target()
            dist = float(np.linalg.norm(target - self.pose.xy))
            if passed:
                if self.segment == len(self.plan.waypoints) - 1:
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
            elif (self._through_door or dist <= cfg.straight_within) and not self._unsafe(straight := robot_to_world(
                    densify(goal_robot[None], 0.05), self.pose.xy, self.pose.yaw)):
                # through a door square to its wall, and the last stretch to a waypoint: a straight line
                # the live map shows clear (the network is trained on goals beyond its first keypoint)
                path_world = straight
                self.log.planner_calls["straight"] = self.log.planner_calls.get("straight", 0) + 1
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


def max_local_path_length(config: ExecutorConfig, straight: float) -> float:
    """The longest path the live-map grid planner may take to a waypoint ``straight`` metres away [m]."""
    return config.max_detour_ratio * straight + config.max_detour_extra


def live_map(occupancy: OccupancyMap) -> OccupancyMap:
    """A copy of the robot's map that folds live frames at the one stride rule (whatever their width)."""
    return OccupancyMap.from_arrays(occupancy.origin.copy(), occupancy.hits.copy(), occupancy.free_count.copy(),
                                    replace(occupancy.config, pixel_stride=None), overhead=occupancy.overhead.copy())


__all__ = ["TROUBLES", "ExecutorConfig", "Status", "ExecutionLog", "Executor", "live_map", "PlanError", "densify"]
