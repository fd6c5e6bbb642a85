"""Autonomous frontier exploration of an unseen house, recording a posed RGB-D stream.

The robot knows nothing of the house. It builds an :class:`~lognav.memory.occupancy.OccupancyMap`
from the depth it renders, picks a frontier cluster of that map, plans a path on the cells it has
seen free and drives it; the frames rendered on the way are folded into the map and, when a folder
is given, written in the recording format of :mod:`lognav.io.recording`. It stops when no
reachable frontier is left or a budget runs out.

The explorer is a :class:`lognav.sim.env.Policy` (:class:`FrontierExplorer`); ground truth lives
only in the :class:`lognav.sim.env.Env` it acts in, and is used for two things:

* moving the robot: every move is checked against the true
  :class:`~lognav.scenes.navigability.NavGrid` (a blocked move stops, like a bumper, and the planner
  replans);
* the report: :func:`~lognav.memory.occupancy.coverage` of the true navigable area
  (:meth:`lognav.sim.env.Env.start_component`), computed by :func:`explore`, not by the policy.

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
``min_frontier_cells``); a cluster is approached near its centroid (see ``FrontierExplorer._goals``);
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
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

from ..grid import wrap_angle
from ..io.atomic import atomic_write_text
from ..io.recording import Frame, RecordingWriter, read_recording
from ..memory.occupancy import (
    FREE,
    OccupancyConfig,
    OccupancyMap,
    coverage,
    recording_occupancy_config,
)
from ..planning.grid import (
    disk,
    frontier_mask,
    line_clear,
    planning_mask,
    smooth_path,
    spread,
)
from ..scenes.model import Scene
from ..scenes.navigability import NavGrid
from ..sim.env import Action, Env, Look, MoveTo, Rotate, SetHeading, StepResult, Stop
from ..sim.robot import Pose2D
from .config import POLICIES, ExplorationConfig
from .result import STOP_REASONS, Decision, ExplorationResult

__all__ = [
    "FrontierExplorer",
    "POLICIES",
    "STOP_REASONS",
    "Decision",
    "ExplorationConfig",
    "ExplorationResult",
    "explore",
    "occupancy_from_recording",
]

BAD_GOAL_RADIUS = 0.25
"""Cells this close [m] to a failed approach are no longer chosen as goals."""


class _Budget(Exception):
    """Raised inside the motion loop when a budget runs out."""

    def __init__(self, which: str):
        super().__init__(which)
        self.which = which


# -- map analysis (observed map only) ---------------------------------------------------------------
def _cells_of(occ: OccupancyMap, points: np.ndarray) -> np.ndarray:
    """(shape) bool: cells holding any of the world ``points`` (n, 2) [m] (outside ones dropped)."""
    mask = np.zeros(occ.shape, bool)
    if len(points):
        rc = occ.to_cells(np.asarray(points).reshape(-1, 2))
        ok = (rc[:, 0] >= 0) & (rc[:, 0] < occ.shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < occ.shape[1])
        mask[rc[ok, 0], rc[ok, 1]] = True
    return mask


# -- the explorer -------------------------------------------------------------------------------------
@dataclass
class _Candidates:
    """What one look at the map offers: the goals and the grids they were planned on."""

    goals: list  # of _Goal, one per reachable frontier cluster, by cluster id
    labels: np.ndarray  # (rows, cols) int, frontier cluster per cell (0 = none)
    plan_ok: np.ndarray | None  # (rows, cols) bool, where the robot's centre may be planned (None: no frontier)
    near: np.ndarray  # (rows, cols) int, the cluster each cell lies near (geodesically), 0 = none


class _NoProgress:
    """Stands in for a tqdm bar when none is given."""

    def update(self, n: int = 1) -> None:
        pass

    def set_postfix(self, **kwargs) -> None:
        pass


@dataclass
class _Goal:
    cell: tuple  # where the robot drives to
    cost: float  # travel [m] (the policy's cost once chosen)
    chain: np.ndarray  # (n, 2) int cells, robot first
    label: int  # frontier cluster
    target_xy: np.ndarray  # (2,) world [m], the frontier point looked at on arrival


class FrontierExplorer:
    """The exploration policy (:class:`lognav.sim.env.Policy`): it sees only the results of its
    actions (odometry, bumper, the frames it looks at) and plans on ``occ``, its own map.

    Its control flow is written as a generator (:meth:`_episode`) that yields one
    :mod:`lognav.sim.env` action at a time and resumes with its result; :meth:`act` drives it.

    Parameters
    ----------
    cfg : ExplorationConfig
    writer : RecordingWriter, optional
        Keyframes are recorded there.
    pbar : tqdm, optional
        Counts keyframes.
    """

    def __init__(self, cfg: ExplorationConfig, writer=None, pbar=None):
        self.cfg = cfg
        self.occ = OccupancyMap(cfg.occupancy_config)
        self.writer = writer
        self.pbar = pbar if pbar is not None else _NoProgress()
        self.pose: Pose2D | None = None  # odometry
        self.path: list[np.ndarray] = []  # odometry: positions visited, the start first [m]
        self.stop_reason: str | None = None
        self.budget: str | None = None
        self._episode_steps = None
        self._started = False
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
        return wrap_angle(self.pose.yaw + self.pan)

    def _capture(self, force: bool = False) -> None:
        cfg = self.cfg
        xy, yaw = self.pose.xy, self._camera_yaw()
        if not force and self.last_key is not None:
            moved = np.linalg.norm(xy - self.last_key[0])
            turned = abs(wrap_angle(yaw - self.last_key[1]))
            if moved < cfg.keyframe_distance and turned < np.deg2rad(cfg.keyframe_angle_deg) - 1e-9:
                return
        if self.n_frames >= cfg.max_frames:
            raise _Budget("frames")
        obs = (yield Look(self.pan)).observation
        world_T_cam = obs.world_T_cam  # rounded as the recording stores it (see the module docstring)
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
        yield from self._capture()

    # -- motion -------------------------------------------------------------------------------
    def _turn_to(self, yaw: float) -> None:
        """Turn in place to ``yaw`` [rad] at the turn rate."""
        while True:
            delta = wrap_angle(yaw - self.pose.yaw)
            if abs(delta) < 1e-9:
                return
            step = np.clip(delta, -self.turn_step, self.turn_step)
            yield Rotate(float(step))  # a pure rotation never collides
            yield from self._tick()

    def _spin(self) -> None:
        """A full turn in place (counter-clockwise), ending at the start heading."""
        start = self.pose.yaw
        turned = 0.0
        while turned < 2 * np.pi - 1e-9:
            step = min(self.turn_step, 2 * np.pi - turned)
            yield Rotate(float(step))
            turned += step
            yield from self._tick()
        yield SetHeading(start)  # exactly the start heading again (no drift)

    def _settle_pan(self) -> None:
        """Stand still until the camera reached its pan target."""
        while self.pan != self.pan_target:
            yield from self._tick()

    def _drive(self, waypoints: np.ndarray, limit: float) -> str:
        """Drive the polyline for at most ``limit`` metres.

        Returns ``"arrived"``, ``"replan"`` (the limit was reached) or ``"blocked"``.
        """
        driven = 0.0
        for wp in waypoints[1:]:
            delta = wp - self.pose.xy
            dist = float(np.linalg.norm(delta))
            if dist < 1e-6:
                continue
            yield from self._turn_to(float(np.arctan2(delta[1], delta[0])))
            start = self.pose.xy
            n = max(1, int(np.ceil(dist / self.step_m)))
            for k in range(1, n + 1):
                before = self.pose.xy
                ok = not (yield MoveTo(tuple(start + delta * (k / n)))).blocked
                moved = float(np.linalg.norm(self.pose.xy - before))
                self.path_length += moved
                driven += moved
                yield from self._tick()
                if not ok:
                    # bumper: the centre could not go on; forbid the cell it was moving into
                    ahead = self.pose.xy + delta / dist * self.occ.resolution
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
        path = self.path
        back, run = [path[-1]], 0.0
        for p in reversed(path[:-1]):
            run += float(np.linalg.norm(p - back[-1]))
            back.append(p)
            if run >= distance:
                break
        if len(back) > 1:
            yield from self._drive(np.asarray(back), np.inf)

    # -- decisions ----------------------------------------------------------------------------
    def _robot_cell(self) -> tuple:
        return tuple(self.occ.to_cells(self.pose.xy[None])[0])

    def _goals(self, tight: bool = False) -> _Candidates:
        """Candidate goals, one per reachable frontier cluster, with the grids they were planned on.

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
        if n == 0:
            return _Candidates([], labels, None, np.zeros(grid.shape, int))
        free = grid == FREE
        robot_cell = self._robot_cell()
        radius = self.occ.config.agent_radius if tight else self.plan_radius
        plan_ok = planning_mask(grid, bumped, robot_cell, radius, self.occ.config.agent_radius, res)
        mcp = MCP_Geometric(np.where(plan_ok, 1.0, np.inf))
        cost, _ = mcp.find_costs([robot_cell])
        reachable = plan_ok & np.isfinite(cost)
        if len(self.bad_goals):
            reachable &= ~ndimage.binary_dilation(_cells_of(occ, self.bad_goals), structure=disk(BAD_GOAL_RADIUS / res))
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
        near_t, steps_t = spread(targets, free, self.approach_cells, with_steps=True)
        near_cluster, steps_all = spread(labels, free, max(self.approach_cells, self.reach_cells), with_steps=True)
        near_any = np.where(steps_all <= self.reach_cells, near_cluster, 0)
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
        return _Candidates([goals[k] for k in sorted(goals)], labels, plan_ok, near_cluster)

    def _goals_or_tight(self) -> _Candidates:
        found = self._goals()
        return found if found.goals else self._goals(tight=True)

    def _policy_cost(self, goal: _Goal) -> float:
        """The policy's cost of ``goal`` [m]: travel, plus for ``"lognav"`` the left-turn preference."""
        if self.cfg.policy == "nearest":
            return goal.cost
        # bearing of the path point `lookahead` metres ahead, from the heading (left positive)
        pts = self.occ.to_world(goal.chain)
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        along = np.r_[0.0, np.cumsum(seg)]
        k = int(np.searchsorted(along, min(self.cfg.lookahead, along[-1])))
        d = pts[min(k, len(pts) - 1)] - self.pose.xy
        if np.linalg.norm(d) < 1e-6:
            return goal.cost + self.cfg.left_weight / 2
        bearing = wrap_angle(np.arctan2(d[1], d[0]) - self.pose.yaw)
        return goal.cost + self.cfg.left_weight * (1.0 - np.sin(bearing)) / 2.0

    def _record_decision(self, goal: _Goal, waypoints, cost, kind) -> None:
        if len(self.decisions) >= self.cfg.max_decisions:
            raise _Budget("decisions")
        self.decisions.append(Decision(self.n_frames, self.pose.xy.copy(), self.occ.to_world(goal.cell)[0],
                                       waypoints, float(cost), kind))

    def _waypoints(self, goal: _Goal, plan_ok: np.ndarray) -> np.ndarray:
        kept = smooth_path(goal.chain, plan_ok)
        pts = self.occ.to_world(kept)
        pts[0] = self.pose.xy  # start from where the robot is, not its cell centre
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
        reach = spread(seed, free, steps)
        return np.argwhere((reach > 0) & (labels > 0))

    def _end_traversal(self) -> None:
        """The paper: "after traversing, the camera is reset to face forward"."""
        if self.cfg.policy == "lognav" and self.cfg.reset_camera:
            self.pan_target = 0.0
            yield from self._settle_pan()

    def _visible(self, cells: np.ndarray, in_fov: bool) -> np.ndarray:
        """(n,) bool: which ``cells`` the robot sees: within ``max_depth`` over observed free cells,
        and with ``in_fov`` also inside the current camera's horizontal field of view."""
        d = self.occ.to_world(cells) - self.pose.xy
        ok = np.hypot(d[:, 0], d[:, 1]) <= self.cfg.max_depth
        if in_fov:
            bearing = (np.arctan2(d[:, 1], d[:, 0]) - self._camera_yaw() + np.pi) % (2 * np.pi) - np.pi
            ok &= np.abs(bearing) <= np.deg2rad(self.cfg.hfov_deg) / 2
        free = self.occ.grid == FREE
        here = self._robot_cell()
        free[here] = True
        return np.array([bool(k) and line_clear(free, here, c) for k, c in zip(ok, cells)], bool)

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
        yield from self._end_traversal()
        d = goal.target_xy - self.pose.xy
        if np.linalg.norm(d) > 1e-6:
            yield from self._turn_to(float(np.arctan2(d[1], d[0])))
        yield from self._capture(force=True)
        steps = self.reach_cells

        def near():
            cells = np.vstack([self._frontier_near(goal.target_xy, steps), self._frontier_near(self.pose.xy, steps)])
            return np.unique(cells, axis=0)

        left = near()
        if len(left) == 0:
            return
        seen = self._visible(left, in_fov=True)
        if not seen.all() and self.cfg.arrival_spin:
            yield from self._spin()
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

    def _keep_goal(self, found: _Candidates, goal_xy) -> _Goal | None:
        """The traversal's goal with a fresh path, while it still lies next to a reachable frontier."""
        from skimage.graph import MCP_Geometric

        cell = tuple(self.occ.to_cells(goal_xy[None])[0])
        inside = 0 <= cell[0] < self.occ.shape[0] and 0 <= cell[1] < self.occ.shape[1]
        if not found.goals or not inside or not found.plan_ok[cell] or found.near[cell] == 0:
            return None
        same = [g for g in found.goals if g.label == found.near[cell]]
        if not same:
            return None
        if same[0].cell == cell:
            return same[0]
        mcp = MCP_Geometric(np.where(found.plan_ok, 1.0, np.inf))
        cost, _ = mcp.find_costs([self._robot_cell()], ends=[cell])
        if not np.isfinite(cost[cell]):
            return None
        return _Goal(cell, float(cost[cell] * self.occ.resolution), np.asarray(mcp.traceback(cell)), same[0].label,
                     same[0].target_xy)

    # -- the Policy interface ----------------------------------------------------------------
    def reset(self, first: StepResult) -> None:
        """Start at ``first.pose`` with an empty map."""
        self.pose = first.pose
        self.path = [first.pose.xy.copy()]
        self.stop_reason = self.budget = None
        self._episode_steps = self._episode()
        self._started = False

    def act(self, last: StepResult) -> Action:
        """The next action, given the result of the previous one (:class:`Stop` when done)."""
        if self._episode_steps is None:
            raise RuntimeError("FrontierExplorer.act before reset")
        if self.stop_reason is None and last is not None:
            if last.moved > 1e-9:  # odometry: as the base reports it (Robot.path)
                self.path.append(last.pose.xy.copy())
            self.pose = last.pose
        try:
            if self._started:
                return self._episode_steps.send(last)
            self._started = True
            return next(self._episode_steps)
        except StopIteration as done:
            self.stop_reason, self.budget = done.value
        return Stop(self.stop_reason if self.budget is None else f"budget: {self.budget}")

    def _episode(self):
        """Explore until no reachable frontier is left or a budget runs out; returns
        ``(stop_reason, budget)``."""
        cfg = self.cfg
        try:
            yield from self._capture(force=True)
            if cfg.initial_spin:
                yield from self._spin()
            goal_xy = None  # the current traversal's goal (world), None between traversals
            blocked = 0
            while True:
                found = self._goals_or_tight()
                chosen = self._keep_goal(found, goal_xy) if goal_xy is not None else None
                kind = "replan"
                if chosen is None:
                    if goal_xy is not None:  # the frontier driven to got explored on the way
                        yield from self._end_traversal()
                        goal_xy = None
                        found = self._goals_or_tight()
                    if not found.goals:
                        return "no_frontier", None
                    costs = [self._policy_cost(g) for g in found.goals]
                    chosen, kind, blocked = found.goals[int(np.argmin(costs))], "new", 0
                    chosen.cost = float(min(costs))
                waypoints = self._waypoints(chosen, found.plan_ok)
                self._record_decision(chosen, waypoints, chosen.cost, kind)
                goal_xy = self.occ.to_world(chosen.cell)[0]
                if cfg.policy == "lognav":
                    self.pan_target = np.deg2rad(cfg.camera_yaw_deg)
                status = yield from self._drive(waypoints, cfg.replan_distance)
                if status == "blocked":
                    blocked += 1
                    if blocked >= 2:  # squeezed in: back out along the way it came, then replan
                        yield from self._backtrack(cfg.backtrack_distance)
                    if blocked >= cfg.max_collisions_per_goal:  # give the cluster up
                        self.dead = np.vstack([self.dead, self.occ.to_world(np.argwhere(found.labels == chosen.label))])
                        yield from self._end_traversal()
                        goal_xy = None
                elif status == "arrived":
                    yield from self._arrive(chosen)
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
    env = Env(scene, cfg.camera_config, grid, camera_height=cfg.camera_height)
    result = env.reset(start)  # raises PoseError for a start in an obstacle
    writer = None
    if recording_dir is not None:
        cam_cfg = cfg.camera_config
        writer = RecordingWriter(recording_dir, cam_cfg.intrinsics, cfg.width, cfg.height,
                                 (cfg.min_depth, cfg.max_depth), scene=scene.name)
    with tqdm(desc=f"explore {scene.name} ({cfg.policy})", unit="frame", disable=not progress, leave=False) as pbar:
        explorer = FrontierExplorer(cfg, writer, pbar)
        explorer.reset(result)
        while not result.done:
            result = env.step(explorer.act(result))
    stop_reason, budget = explorer.stop_reason, explorer.budget
    result = ExplorationResult(
        path=np.asarray(explorer.path, float).reshape(-1, 2), path_length=explorer.path_length,
        n_frames=explorer.n_frames, world_T_cams=np.asarray(explorer.poses, float).reshape(-1, 4, 4),
        n_stream_frames=explorer.ticks, robot_time_s=explorer.ticks * explorer.dt,
        coverage=coverage(explorer.occ, *env.start_component()), occupancy=explorer.occ, recording=None,
        duration_s=0.0, stop_reason=stop_reason, budget=budget, decisions=explorer.decisions,
        collisions=env.collisions, start=start, config=cfg, seed=int(seed), scene=scene.name)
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
