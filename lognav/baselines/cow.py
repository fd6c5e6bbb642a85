"""CoW: nearest-frontier exploration until the target is seen, then drive to it.

Gadre, Wortsman, Ilharco, Schmidt, Song: "CoWs on Pasture: Baselines and Benchmarks for
Language-Driven Zero-Shot Object Navigation", CVPR 2023 (arXiv 2203.10421).

Core idea: no training on navigation at all. A classical explorer (frontier-based, on an
occupancy map built from the robot's own depth) walks the house; every frame, an open-vocabulary
localiser (CLIP with saliency or patches, or OWL-ViT) looks for the target named by the text; at
the first detection whose confidence passes a threshold, exploration stops and the robot drives
to the localised point of the target and stops there.

What differs here
-----------------
* Exploration: :class:`lognav.explore.frontier.FrontierExplorer` with ``policy="nearest"``
  (Yamauchi's nearest frontier, CoW's "FBE") on a live :class:`~lognav.memory.occupancy.OccupancyMap`
  that starts empty every episode; a camera frame every 0.25 m or 30 deg of motion, the grain of
  habitat's discrete actions.
* Localisation: our towers (:func:`lognav.encoders.load_encoder`) in place of CLIP. The renderer's
  instance ids stand in for a class-agnostic segmenter (their category is never read): every
  visible segment is cropped (:func:`lognav.encoders.crops.crop_instance`), embedded by the image
  tower and compared with the goal text. The confidence (ours, as CoW thresholds its localiser's
  own score) is a softmax over the goal text and reference texts (the goal's phrase naming each
  other object category instead): a crop counts only where the goal explains it better than any
  other object would, since a raw cosine of our tower means little on its own (0.1-0.25 for a
  correct crop).
* Stop: on a confident segment, its back-projected depth pixels are the localised target; the
  robot plans on its own map to a cell within ``stop_distance`` of them and stops there.
* Image goals: not taken (the paper's table has no image row for CoW).
* The segments are perfect object masks and walls and floors are none (the renderer gives them
  instance 0), so CoW meets fewer false positives than behind a real segmenter; LOG-Nav's
  mapping crops the same masks, so the stand-in favours neither.
* Parameters (:class:`CowConfig`) are ours, not yet chosen on TUNE houses.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from scipy import ndimage

from ..categories import OBJECT_CATEGORIES
from ..encoders.crops import caption, crop_instance
from ..explore.config import ExplorationConfig
from ..explore.frontier import FrontierExplorer
from ..memory.occupancy import OccupancyMap
from ..planning.grid import planning_mask, smooth_path
from ..sim.camera import CameraConfig, Observation, backproject_grid
from ..sim.env import Action, EpisodeLog, StepResult
from . import EpisodeReport, Goal, HouseContext, execution_counts
from .params import tuned_config

NAME = "cow"
TASKS = ("objectnav", "instancenav_text")
PRIOR_MAP = False
SUMMARY = "CoW (Gadre et al., CVPR 2023): nearest-frontier exploration, stop at the first confident image-text detection"


@dataclass(frozen=True)
class CowConfig:
    """CoW's parameters (defaults ours; to be chosen on TUNE houses)."""

    threshold: float = 0.6
    """A segment is the target when the goal text's softmax share among the goal and the reference
    texts reaches this."""
    temperature: float = 0.03
    """Softmax temperature over the cosine similarities (our tower's cosines span about 0-0.3)."""
    same_text_cos: float = 0.65
    """The category caption nearest the goal text names the goal's category when their text
    cosine reaches this ("a chair" for "chair" or "the chair in the bedroom": 0.94, 0.70); it is
    then no reference (see :meth:`CowPolicy.set_goal`)."""
    min_pixels: int = 60
    """Segments with fewer visible pixels are not scored (too far or too cut off to judge) [px]."""
    min_hits: int = 1
    """Confident frames needed before exploration stops (1: CoW's first detection)."""
    stop_distance: float = 0.8
    """The robot stops this close (planar) to the nearest localised point of the target [m];
    below the 1.0 m success radius, which counts from the object's surface."""
    approach_replan: float = 0.5
    """While approaching, replan on the grown map (and the latest detection) every this far [m]."""
    max_approach_plans: int = 30
    """Plans towards a target before it is given up as unreachable."""
    max_set_aside: int = 3
    """Targets set aside as unreachable on the robot's map before the episode ends as stuck."""
    set_aside_radius: float = 1.0
    """Detections this close to a target set aside [m] (their points' centres) are ignored ..."""
    retry_after: float = 2.0
    """... until the robot has driven this far since [m] (the map has grown; it may be reachable now)."""
    keyframe_distance: float = 0.25
    """A frame every this far of driving [m] (habitat's forward step)."""
    keyframe_angle_deg: float = 30.0
    """... or this much of turning [deg] (habitat's turn)."""


class CowPolicy(FrontierExplorer):
    """CoW as a :class:`~lognav.baselines.NavigationPolicy`: the nearest-frontier explorer, with a
    detector looking at every frame it renders and an approach phase once the target is found.

    Parameters
    ----------
    encoder : lognav.encoders.Encoder
    camera : CameraConfig
        The live camera (its size sets the occupancy stride).
    config : CowConfig, optional
    """

    def __init__(self, encoder, camera: CameraConfig, config: CowConfig | None = None):
        self.cow = config or CowConfig()
        explore = ExplorationConfig(
            policy="nearest", width=camera.width, height=camera.height, hfov_deg=camera.hfov_deg,
            min_depth=camera.min_depth, max_depth=camera.max_depth, keyframe_distance=self.cow.keyframe_distance,
            keyframe_angle_deg=self.cow.keyframe_angle_deg,
            # the harness's step limit ends the episode, not the explorer's own budgets
            max_path_length=1e9, max_frames=10**9, max_decisions=10**9)
        super().__init__(explore)
        self._explore_config = explore  # every episode starts from it (a retry changes self.cfg)
        self.encoder = encoder
        self.goal: Goal | None = None
        self._goal_embeddings: np.ndarray | None = None  # (1 + k, d): the goal text, then the references
        self.references: list[str] = []  # the captions the goal competes with (set_goal)
        self._new_episode()

    # -- the goal ------------------------------------------------------------------------------
    def set_goal(self, goal: Goal) -> None:
        """The next episode's goal; text only (see the module docstring).

        The references are the goal's own phrase with its category swapped for each other
        category ("the table in the bedroom" beside "the bed in the bedroom"), so that a goal
        naming a room does not favour every object seen in a room; the goal's category is the
        category caption nearest the goal text (when their cosine reaches ``same_text_cos``).
        """
        if goal.text is None:
            raise ValueError(f"CoW takes text goals; the {goal.task} goal has none (an image goal?)")
        self.goal = goal
        goal_e = self.encoder.encode_text([goal.text])
        cos = self.encoder.encode_text([caption(c) for c in OBJECT_CATEGORIES]) @ goal_e[0]
        nearest = int(np.argmax(cos))
        own = OBJECT_CATEGORIES[nearest] if cos[nearest] >= self.cow.same_text_cos else None
        text = goal.text.lower()
        if own is not None and own in text:
            refs = [text.replace(own, c) for c in OBJECT_CATEGORIES if c != own]
        else:  # no category named in the text: plain captions of every category but the nearest
            refs = [caption(c) for c in OBJECT_CATEGORIES if c != own]
        self.references = refs
        self._goal_embeddings = np.vstack([goal_e, self.encoder.encode_text(refs)]).astype(np.float32)

    def confidences(self, crops: list) -> np.ndarray:
        """(n,) float in [0, 1]: the goal text's softmax share for each crop ((64, 64, 3) uint8)."""
        if not crops:
            return np.zeros(0)
        return self._goal_share(self.encoder.encode_image(crops))

    def _goal_share(self, embeddings: np.ndarray) -> np.ndarray:
        """(n,) float in [0, 1]: the goal text's softmax share for crop embeddings (n, d)."""
        z = embeddings @ self._goal_embeddings.T / self.cow.temperature  # (n, 1 + k) cosines, scaled
        z -= z.max(axis=1, keepdims=True)
        p = np.exp(z)
        return p[:, 0] / p.sum(axis=1)

    def segments(self, obs: Observation) -> list:
        """The frame's segments worth scoring: (h, w) bool masks of at least ``min_pixels`` pixels
        with some depth (the renderer's instance masks, used only as class-agnostic masks)."""
        ids, counts = np.unique(obs.instance, return_counts=True)
        masks = [obs.instance == i for i, n in zip(ids, counts) if i > 0 and n >= self.cow.min_pixels]
        return [m for m in masks if (obs.depth[m] > 0).any()]

    def detect(self, obs: Observation) -> tuple[float, np.ndarray | None]:
        """The most confident segment of one frame: (confidence, its points (k, 3) world frame [m]
        or None when no segment is scored).

        The crops are embedded once; :meth:`observe` sees them too (a subclass's semantic map).
        """
        segments = self.segments(obs)
        if not segments:
            self.observe(obs, [], np.zeros((0, getattr(self.encoder, "dim", 0)), np.float32), None, None)
            return 0.0, None
        embeddings = self.encoder.encode_image([crop_instance(obs.rgb, m) for m in segments])
        conf = self._goal_share(embeddings)
        p_world, valid, _, _ = backproject_grid(obs.depth, obs.intrinsics, obs.world_T_cam)
        self.observe(obs, segments, embeddings, p_world, valid)
        best = int(np.argmax(conf))
        return float(conf[best]), p_world[segments[best] & valid]

    def observe(self, obs: Observation, segments: list, embeddings: np.ndarray, p_world, valid) -> None:
        """What a frame shows beyond the target (nothing for CoW, which keeps no semantic map).

        Parameters
        ----------
        obs : Observation
        segments : list of (h, w) bool
        embeddings : (n, d) float32
            The image tower's embedding of each segment's crop.
        p_world : (h, w, 3) float or None
            World frame [m]: each pixel's back-projected point.
        valid : (h, w) bool or None
            Pixels with depth.
        """

    # -- the Policy interface ------------------------------------------------------------------
    def reset(self, first: StepResult) -> None:
        """Start an episode with an empty map and nothing detected (CoW keeps nothing across episodes)."""
        if self._goal_embeddings is None:
            raise RuntimeError("CowPolicy.reset before set_goal")
        FrontierExplorer.__init__(self, self._explore_config)  # a fresh explorer: empty map, no frontier history
        self._new_episode()
        super().reset(first)

    def _new_episode(self) -> None:
        self.target: np.ndarray | None = None  # (k, 3) world frame [m]: the localised target's points
        self.target_confidence = 0.0
        self.best_confidence = 0.0  # the highest confidence seen this episode, confident or not
        self.hits = 0
        self.found_at_frame: int | None = None
        self.frame_clock: list[float] = []  # wall time at each frame's arrival [s]: a step's time is their spacing
        self.set_aside: list = []  # ((2,) world [m], path length [m] when set aside) of unreachable targets
        self.t0 = time.perf_counter()

    def act(self, last: StepResult) -> Action:
        """The next action; every rendered frame is looked at for the target first."""
        if last is not None and last.observation is not None and self.stop_reason is None:
            self.frame_clock.append(time.perf_counter())
            conf, points = self.detect(last.observation)
            self.best_confidence = max(self.best_confidence, conf)
            if conf >= self.cow.threshold and points is not None and len(points) and not self._set_aside(points):
                self.hits += 1
                if self.hits >= self.cow.min_hits:
                    self.target = points
                    self.target_confidence = conf
        return super().act(last)

    def _episode(self):
        """Explore (the nearest-frontier explorer's own generator) until the target is found, then
        approach it; a target the robot's map offers no way to is set aside and exploring goes on
        (on the same map, without a second look round)."""
        cfg = self._explore_config
        while True:
            explore = super()._episode()
            action = next(explore)
            while self.target is None:
                last = yield action
                try:
                    action = explore.send(last)  # the explorer folds the frame into the map and picks a move
                except StopIteration as done:
                    self.cfg = cfg
                    reason, budget = done.value
                    return ("not_found" if reason == "no_frontier" else reason), budget
            explore.close()  # its pending move is never made
            outcome = yield from self._approach()
            if outcome[0] == "found" or len(self.set_aside) >= self.cow.max_set_aside:
                self.cfg = cfg
                return outcome
            self.set_aside.append((self.target[:, :2].mean(axis=0), self.path_length))
            self.target, self.hits = None, 0
            self.cfg = replace(cfg, initial_spin=False)

    def _set_aside(self, points: np.ndarray) -> bool:
        """Whether a detection at ``points`` (k, 3) [m] is near a target set aside within the last
        ``retry_after`` metres of driving."""
        centre = points[:, :2].mean(axis=0)
        return any(np.linalg.norm(centre - xy) <= self.cow.set_aside_radius and self.path_length - at < self.cow.retry_after
                   for xy, at in self.set_aside)

    def _approach(self):
        """Drive to within ``stop_distance`` of the localised target on the robot's own map, then stop."""
        from skimage.graph import MCP_Geometric

        occ, res = self.occ, self.occ.resolution
        self.found_at_frame = self.n_frames
        for _ in range(self.cow.max_approach_plans):
            grid = occ.grid
            target_cells = _cells(occ, self.target[:, :2])
            if not len(target_cells):
                return "unreachable", None
            near = np.ones(grid.shape, bool)
            near[target_cells[:, 0], target_cells[:, 1]] = False
            dist = ndimage.distance_transform_edt(near) * res  # planar distance to the target's points [m]
            here = self._robot_cell()
            if dist[here] <= self.cow.stop_distance:
                yield from self._face_target()
                return "found", None
            for radius in (self.plan_radius, occ.config.agent_radius):  # tight only where nothing else is free
                plan_ok = planning_mask(grid, _cells_mask(occ, self.bumped), here, radius, occ.config.agent_radius, res)
                cost, _ = (mcp := MCP_Geometric(np.where(plan_ok, 1.0, np.inf))).find_costs([here])
                reachable = plan_ok & np.isfinite(cost)
                if reachable.sum() > 1:
                    break
            goal = reachable & (dist <= self.cow.stop_distance)
            if not goal.any():
                # not reachable on what is seen yet: go where it is nearest, look again
                goal = reachable & (dist <= dist[reachable].min() + 1e-9) if reachable.any() else goal
            if not goal.any():
                return "unreachable", None
            cells = np.argwhere(goal)
            cell = tuple(cells[np.argmin(cost[goal])])
            if cell == here:
                return "unreachable", None  # nearer on this map is not possible
            chain = np.asarray(mcp.traceback(cell))
            waypoints = occ.to_world(smooth_path(chain, plan_ok))
            waypoints[0] = self.pose.xy
            yield from self._drive(waypoints, self.cow.approach_replan)
        return "unreachable", None

    def _face_target(self):
        d = self.target[:, :2].mean(axis=0) - self.pose.xy
        if np.linalg.norm(d) > 1e-6:
            yield from self._turn_to(float(np.arctan2(d[1], d[0])))

    # -- after the episode ----------------------------------------------------------------------
    def report(self, log: EpisodeLog) -> EpisodeReport:
        """How the episode ended (``log``: what :func:`~lognav.sim.env.run_policy` returned)."""
        p_end = None
        if self.target is not None:
            # the localised point: the target's observed point nearest the robot's stop
            nearest = self.target[np.argmin(np.linalg.norm(self.target[:, :2] - self.pose.xy, axis=1))]
            p_end = np.round(nearest, 3).tolist()
        why = log.last.why
        if self.stop_reason == "found":
            outcome, reason, failure = "arrived", "stopped at the detected target", None
        elif why == "max_steps":
            outcome, failure = "error", "timeout"
            reason = "step limit while approaching the target" if self.target is not None else "step limit while exploring"
        elif self.stop_reason == "not_found":
            outcome, reason, failure = "error", "explored every reachable frontier without a confident detection", "not_found"
        else:
            outcome, reason, failure = "error", f"the detected target could not be reached ({self.stop_reason})", "stuck"
        execution = execution_counts(self.n_frames, np.diff(self.frame_clock),
                                     planner_calls={"frontier": len(self.decisions)})
        return EpisodeReport(outcome, reason, failure, p_end, execution, round(time.perf_counter() - self.t0, 3),
                             None if self.target is None else round(self.target_confidence, 4))


def _cells(occ: OccupancyMap, xy: np.ndarray) -> np.ndarray:
    """(n, 2) int: the cells of world points ``xy`` (n, 2) [m] that lie inside the map."""
    rc = occ.to_cells(np.asarray(xy, float).reshape(-1, 2))
    ok = (rc[:, 0] >= 0) & (rc[:, 0] < occ.shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < occ.shape[1])
    return rc[ok]


def _cells_mask(occ: OccupancyMap, xy: np.ndarray) -> np.ndarray:
    mask = np.zeros(occ.shape, bool)
    rc = _cells(occ, xy)
    mask[rc[:, 0], rc[:, 1]] = True
    return mask


def make(context: HouseContext) -> CowPolicy:
    """The registry's factory: CoW for one house (``context.config``: a :class:`CowConfig` or None)."""
    return CowPolicy(context.encoder, context.camera, context.config or tuned_config(NAME, CowConfig))


__all__ = ["CowConfig", "CowPolicy", "make"]
