"""PixNav: a pixel-goal navigation skill, steered by a planner that picks one pixel of a panorama.

Cai et al.: "Bridging Zero-shot Object Navigation and Foundation Models through Pixel-Guided
Navigation Skill", ICRA 2024 (arXiv 2309.10309).

Core idea: no metric map at all. A pixel-goal skill (a transformer policy trained to reach the
scene point under a chosen pixel of its current view) does all the driving; a planner (an LLM,
shown a panoramic view with the detector's findings and the robot's history) picks which pixel
of which view to go for: the detected target's pixel when the target is seen, else the pixel of
the most promising region (a doorway, far open floor in the direction the LLM judges likely).
Look round, pick a pixel, go there; repeated until the target is reached.

What differs here
-----------------
* The panorama: each round the robot turns in place in ``panorama_frames`` steps (12 x 30 deg)
  with a :class:`~lognav.sim.env.Look` after each; every one is a camera frame and counts
  against the harness's frame limit like everyone's. The round's look round ends early at the
  first frame with a confident target (that frame already answers the planner's question).
* Detection: CoW's detector, reused as is (:meth:`lognav.baselines.cow.CowPolicy.detect` on a
  :class:`~lognav.baselines.cow.CowPolicy` kept only for it): our towers score the renderer's
  instance masks, used only as class-agnostic masks, against the goal text and reference texts.
  It looks at every frame, the skill's included (PixNav's detector runs on its views too).
* The planner (an LLM in the paper; a rule here, its stand-in): with a confident detection, the
  goal pixel is the target segment's pixel whose back-projected point lies nearest the robot.
  Without one, the candidates are the farthest floor pixel of every image column of every
  panorama frame (far open floor the camera sees: what PixNav's prompt asks the LLM to pick
  among), each back-projected and pulled ``goal_margin`` back towards the robot so that it lies
  in free space; the chosen one is the candidate farthest from everything in the episode's
  history (every position driven through, one per step, and every earlier goal): a crude
  "unexplored and far" judgement with no semantics, where PixNav's LLM reasons about rooms and
  objects. The history is what keeps it from oscillating between two goals. When no candidate
  lies ``min_novelty`` from it (all the floor in sight has been visited), the episode ends as not
  found before its ``rounds`` are spent.
* The skill: instead of the learned transformer, a controller that drives towards the
  back-projected point of the goal pixel using only live depth, the frames taken where the
  robot stands now (no map; the only memory is the goal point itself and the bumper contacts of
  the current goal): :class:`~lognav.sim.env.MoveTo` steps of at most ``step_length`` with a
  :class:`~lognav.sim.env.Look` after each. Before each step a look-ahead on that depth checks
  the robot's corridor (its radius plus ``clearance``) for the step ahead; an obstructed one is
  retried at headings ``sidestep_deg`` apart, nearest the bearing first, up to
  ``max_sidestep_deg`` off it (turning and looking first where no frame taken here shows that
  heading); a bumper contact is remembered as an obstacle point for the same goal. Depth below
  the sensor's minimum range reads 0, so a ray that should meet the floor within the depth
  range but returns nothing counts as blocked at the minimum depth (:func:`_obstacles`). It
  gives up on a pixel after ``give_up_frames`` frames, when every heading is obstructed, or after
  ``max_bumps`` contacts; the planner then looks round again from where it stands.
* Stop: within ``stop_distance`` (planar) of the nearest point of the detected target, it faces
  the target and stops (arrived). Fresh confident detections near the target replace its points
  as the robot closes in; a confident detection elsewhere is ignored once a target is chosen.
* Image goals: not taken (the paper's table has PixNav on ObjectNav only). InstanceNav text
  goals are taken as CoW takes them (the detector's reference texts carry the room phrase).
* Parameters (:class:`PixNavConfig`) are ours, not yet chosen on TUNE houses. Nothing is kept
  across episodes: :meth:`PixNavPolicy.reset` forgets the target, the history and every count.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..embodiment import EMBODIMENT
from ..grid import wrap_angle
from ..sim.camera import CameraConfig, Observation, backproject_grid
from ..sim.env import Action, EpisodeLog, Look, MoveTo, Rotate, SetHeading, StepResult, Stop
from . import EpisodeReport, Goal, HouseContext, execution_counts
from .cow import CowConfig, CowPolicy
from .params import tuned_config

NAME = "pixnav"
TASKS = ("objectnav", "instancenav_text")
PRIOR_MAP = False
SUMMARY = ("PixNav (Cai et al., ICRA 2024): a pixel-goal navigation skill; a planner picks the pixel of a "
           "panoramic, detected view to go for; no metric map")

FLOOR_TOLERANCE = 0.05
"""Back-projected points this close to the floor plane (z = 0) are floor [m]; higher ones, below
the robot's height, are obstacles."""

SAME_TARGET_RADIUS = 1.0
"""A confident detection whose points' centre lies this close (planar) to the target's is the
target seen again [m]; its points replace the target's."""


@dataclass(frozen=True)
class PixNavConfig:
    """PixNav's parameters (defaults ours; to be chosen on TUNE houses)."""

    panorama_frames: int = 12
    """Frames of one look round, turning 360 deg / this between them (12: habitat's 30 deg turn)."""
    step_length: float = 0.25
    """The skill's longest straight move between two frames [m] (habitat's forward step)."""
    stop_distance: float = 0.8
    """The robot stops this close (planar) to the nearest point of the detected target [m]; below
    the 1.0 m success radius, which counts from the object's surface."""
    give_up_frames: int = 40
    """Frames the skill spends on one goal pixel before the planner is asked again."""
    rounds: int = 15
    """Planner rounds (look round, pick a pixel, go) before the episode ends as not found (or
    stuck, with a target seen but not reached)."""
    reach_distance: float = 0.3
    """An exploration goal point counts as reached this close (planar) [m]."""
    goal_margin: float = 0.5
    """A far floor pixel's point is pulled this far back towards the robot [m]: the farthest floor
    pixel of a column usually lies at the foot of a wall."""
    min_goal_distance: float = 0.75
    """Exploration candidates nearer the robot than this (after the pull-back) are not offered [m]."""
    min_novelty: float = 0.5
    """The episode ends as not found when no candidate lies this far from the history [m]: all the
    floor in sight has been visited."""
    clearance: float = 0.05
    """The look-ahead corridor is the robot's radius plus this on either side [m]."""
    sidestep_deg: float = 15.0
    """When the straight way is obstructed, headings this much apart are tried, nearest the goal's
    bearing first, left before right [deg] ..."""
    max_sidestep_deg: float = 90.0
    """... up to this far off the bearing [deg]."""
    max_bumps: int = 3
    """Bumper contacts tolerated on one goal pixel; the next one makes the skill give it up."""
    detector: CowConfig = field(default_factory=CowConfig)
    """CoW's detector settings (its ``threshold``, ``temperature``, ``same_text_cos``,
    ``min_pixels``; the rest of :class:`~lognav.baselines.cow.CowConfig` is unused here)."""


@dataclass
class PixelGoal:
    """One planner decision: the pixel to go for and the point under it.

    Attributes
    ----------
    round : int
        The planner round (0-based).
    kind : str
        ``"target"`` (the detected target's pixel) or ``"explore"`` (the most promising far floor).
    frame : int
        The frame (1-based episode count) the pixel belongs to.
    pixel : tuple of int
        ``(v, u)``: row and column [px] in that frame.
    p_world : (2,) float
        World frame [m]: the planar point the skill drives to.
    score : float or None
        For ``"explore"``: the point's distance to the nearest entry of the history [m].
    outcome : str or None
        How the skill ended on it: ``"arrived"``, ``"reached"``, ``"detected"``, ``"gave_up"``,
        ``"blocked"``.
    """

    round: int
    kind: str
    frame: int
    pixel: tuple
    p_world: np.ndarray
    score: float | None = None
    outcome: str | None = None


class PixNavPolicy:
    """PixNav as a :class:`~lognav.baselines.NavigationPolicy`: look round, pick a pixel, drive to
    it on live depth; stop at the detected target.

    Parameters
    ----------
    encoder : lognav.encoders.Encoder
    camera : CameraConfig
        The live camera (its depth range tells the look-ahead where the floor must be seen).
    config : PixNavConfig, optional
    """

    def __init__(self, encoder, camera: CameraConfig, config: PixNavConfig | None = None):
        self.cfg = config or PixNavConfig()
        self.camera = camera
        # CoW's detector, reused through its policy (whose explorer never runs here)
        self.detector = CowPolicy(encoder, camera, self.cfg.detector)
        self.goal: Goal | None = None
        self._steps = None
        self._new_episode()

    # -- the goal ------------------------------------------------------------------------------
    def set_goal(self, goal: Goal) -> None:
        """The next episode's goal; text only (see the module docstring).

        Raises
        ------
        ValueError
            A goal without text (an image goal).
        """
        if goal.text is None:
            raise ValueError(f"PixNav takes text goals; the {goal.task} goal has none (an image goal?)")
        self.detector.set_goal(goal)
        self.goal = goal

    # -- the Policy interface ------------------------------------------------------------------
    def reset(self, first: StepResult) -> None:
        """Start an episode at ``first.pose`` knowing nothing (no target, no history, no counts)."""
        if self.goal is None:
            raise RuntimeError("PixNavPolicy.reset before set_goal")
        self._new_episode()
        self.pose = first.pose
        self.history = [first.pose.xy.copy()]
        self._steps = self._episode()

    def _new_episode(self) -> None:
        self.pose = None  # odometry
        self.history: list[np.ndarray] = []  # (2,) world [m]: positions driven through and goals chosen
        self.obs: Observation | None = None  # the latest frame
        self._obs_xy = None  # where it was taken
        self._here: list = []  # (camera yaw [rad], obstacles (n, 2) world [m]) of every frame taken here
        self.target: np.ndarray | None = None  # (k, 3) world [m]: the detected target's points
        self.target_confidence = 0.0
        self.best_confidence = 0.0  # the highest confidence seen this episode, confident or not
        self.found_at_frame: int | None = None
        self._target_view = None  # (frame, Observation) of the latest confident detection
        self.n_frames = 0
        self.path_length = 0.0  # odometry [m]
        self.plans: list[PixelGoal] = []
        self.troubles = {"obstructed": 0, "bumped": 0, "gave_up": 0, "blocked": 0}
        self.stop_reason: str | None = None
        self._seen_now = False  # the latest frame had a confident detection
        self._started = False
        self.frame_clock: list[float] = []  # wall time at each frame [s]
        self.t0 = time.perf_counter()

    def act(self, last: StepResult) -> Action:
        """The next action, given the result of the previous one (:class:`Stop` when done)."""
        if self._steps is None:
            raise RuntimeError("PixNavPolicy.act before reset")
        if last is not None and self.stop_reason is None:
            if last.moved > 1e-9:
                self.path_length += last.moved
                self.history.append(last.pose.xy.copy())
            self.pose = last.pose
        try:
            if self._started:
                return self._steps.send(last)
            self._started = True
            return next(self._steps)
        except StopIteration as done:
            self.stop_reason = done.value
        return Stop(self.stop_reason)

    # -- the rounds: look round, pick a pixel, go ----------------------------------------------
    def _episode(self):
        """The episode's generator of actions; returns the stop reason (``"found"``,
        ``"not_found"`` or ``"stuck"``)."""
        cfg = self.cfg
        turn = 2 * np.pi / cfg.panorama_frames
        for round_ in range(cfg.rounds):
            candidates = []  # per frame: (frame, (n, 2) pixels, (n, 2) points)
            for k in range(cfg.panorama_frames):
                if k:
                    yield Rotate(turn)
                yield from self._look()
                if self._seen_now:
                    break  # this frame shows the target: nothing else to choose among
                candidates.append(self._far_floor(self.obs))
            if self.target is not None:
                plan = self._target_goal(round_)
                self.plans.append(plan)
                plan.outcome = yield from self._skill(plan)
                if plan.outcome == "arrived":
                    centre = self.target[:, :2].mean(axis=0) - self.pose.xy
                    yield SetHeading(float(np.arctan2(centre[1], centre[0])))  # face it (PixNav's stop)
                    return "found"
                continue  # not reached from here: look round again where the skill left off
            plan = self._most_promising(round_, candidates)
            if plan is None or plan.score < cfg.min_novelty:
                return "not_found"  # no floor in sight that the robot has not been to
            self.plans.append(plan)
            self.history.append(plan.p_world.copy())  # the planner never sends it there again
            plan.outcome = yield from self._skill(plan)
        return "stuck" if self.target is not None else "not_found"

    def _look(self):
        """One frame: render, detect, remember; a confident segment becomes (or refreshes) the target."""
        obs = (yield Look()).observation
        self.n_frames += 1
        self.frame_clock.append(time.perf_counter())
        if self._obs_xy is None or np.linalg.norm(self._obs_xy - self.pose.xy) > 1e-6:
            self._here = []  # moved: the frames taken elsewhere say nothing about the way from here
        self.obs, self._obs_xy = obs, self.pose.xy.copy()
        forward = obs.world_T_cam[:3, 2]
        self._here.append((float(np.arctan2(forward[1], forward[0])), _obstacles(obs, self.camera)))
        conf, points = self.detector.detect(obs)
        self.best_confidence = max(self.best_confidence, conf)
        self._seen_now = False
        if conf < self.cfg.detector.threshold or points is None or not len(points):
            return
        centre = points[:, :2].mean(axis=0)
        if self.target is not None and np.linalg.norm(centre - self.target[:, :2].mean(axis=0)) > SAME_TARGET_RADIUS:
            return  # another candidate elsewhere: the chosen target stays
        if self.target is None:
            self.found_at_frame = self.n_frames
        self.target, self.target_confidence, self._seen_now = points, conf, True
        self._target_view = (self.n_frames, obs)

    def _target_goal(self, round_: int) -> PixelGoal:
        """The planner's choice when the target is known: its point nearest the robot."""
        nearest = self.target[np.argmin(np.linalg.norm(self.target[:, :2] - self.pose.xy, axis=1))]
        frame, obs = self._target_view
        return PixelGoal(round_, "target", frame, _pixel_of(nearest, obs), nearest[:2].copy())

    def _far_floor(self, obs: Observation):
        """Exploration candidates of one frame: the farthest floor pixel of every image column.

        Returns
        -------
        frame : int
        pixels : (n, 2) int
            ``(v, u)`` [px].
        points : (n, 2) float
            World frame [m]: each pixel's floor point pulled ``goal_margin`` back towards the robot.
        """
        cfg = self.cfg
        p_world, valid, v, u = backproject_grid(obs.depth, obs.intrinsics, obs.world_T_cam, stride=2)
        floor = valid & (np.abs(p_world[..., 2]) < FLOOR_TOLERANCE)
        planar = np.linalg.norm(p_world[..., :2] - self.pose.xy, axis=-1)  # (h', w') [m]
        far = np.where(floor, planar, -1.0)
        rows = np.argmax(far, axis=0)  # per column: the row of its farthest floor point
        cols = np.flatnonzero(far[rows, np.arange(far.shape[1])] > 0)
        rows = rows[cols]
        points = p_world[rows, cols, :2]
        away = points - self.pose.xy
        reach = np.linalg.norm(away, axis=1)
        points = self.pose.xy + away * ((reach - cfg.goal_margin) / np.maximum(reach, 1e-9))[:, None]
        keep = reach - cfg.goal_margin >= cfg.min_goal_distance
        return self.n_frames, np.c_[v[rows, cols], u[rows, cols]][keep], points[keep]

    def _most_promising(self, round_: int, candidates: list) -> PixelGoal | None:
        """The LLM planner's stand-in: the candidate farthest from everything in the history."""
        memory = np.asarray(self.history, float).reshape(-1, 2)
        best = None
        for frame, pixels, points in candidates:
            if not len(points):
                continue
            score = np.min(np.linalg.norm(points[:, None, :] - memory[None, :, :], axis=-1), axis=1)  # (n,) [m]
            i = int(np.argmax(score))
            if best is None or score[i] > best.score:
                best = PixelGoal(round_, "explore", frame, tuple(int(x) for x in pixels[i]), points[i].copy(),
                                 float(score[i]))
        return best

    # -- the pixel-goal skill --------------------------------------------------------------------
    def _skill(self, plan: PixelGoal):
        """Drive to ``plan``'s point on live depth; returns how it ended (see :class:`PixelGoal`).

        For a target goal the point follows the target (its point nearest the robot, refreshed by
        each detection); for an exploration goal the skill hands back as soon as the target is
        detected.
        """
        cfg = self.cfg
        start_frames, bumps = self.n_frames, []
        while True:
            xy = self.pose.xy
            if plan.kind == "target":
                aim = self.target[np.argmin(np.linalg.norm(self.target[:, :2] - xy, axis=1)), :2]
                dist = float(np.linalg.norm(aim - xy))
                if dist <= cfg.stop_distance:
                    return "arrived"
                step = min(cfg.step_length, dist - cfg.stop_distance + 0.1)  # end just inside the stop distance
            else:
                if self.target is not None:
                    return "detected"
                aim = plan.p_world
                dist = float(np.linalg.norm(aim - xy))
                if dist <= cfg.reach_distance:
                    return "reached"
                step = min(cfg.step_length, dist)
            if self.n_frames - start_frames >= cfg.give_up_frames:
                self.troubles["gave_up"] += 1
                return "gave_up"
            bearing = float(np.arctan2(aim[1] - xy[1], aim[0] - xy[0]))
            heading = yield from self._clear_heading(bearing, step, bumps)
            if heading is None:
                self.troubles["blocked"] += 1
                return "blocked"
            direction = np.array([np.cos(heading), np.sin(heading)])
            result = yield MoveTo(tuple(xy + step * direction))
            if result.blocked:
                # the bumper: the way on is shut where the look-ahead saw nothing (e.g. nearer than min depth)
                self.troubles["bumped"] += 1
                bumps.append(result.pose.xy + direction * (EMBODIMENT.radius + 0.05))
                if len(bumps) > cfg.max_bumps:
                    self.troubles["blocked"] += 1
                    return "blocked"
            yield from self._look()

    def _clear_heading(self, bearing: float, step: float, bumps: list):
        """The unobstructed heading nearest the bearing [rad] (offsets of ``sidestep_deg`` up to
        ``max_sidestep_deg``, left before right), or None.

        A heading no frame taken here looks along is turned to and looked along first (a frame);
        the obstacles are those of every frame taken here.
        """
        cfg = self.cfg
        n = int(np.floor(cfg.max_sidestep_deg / cfg.sidestep_deg + 1e-9))
        offsets = [0.0] + [s * np.deg2rad(k * cfg.sidestep_deg) for k in range(1, n + 1) for s in (1.0, -1.0)]
        for offset in offsets:
            heading = wrap_angle(bearing + offset)
            if not self._in_view(heading):
                look = heading
                if offset:  # aim past it: the next offsets on this side then need no frame of their own
                    past = min(np.deg2rad(self._spare_deg()), max(np.deg2rad(cfg.max_sidestep_deg) - abs(offset), 0.0))
                    look = wrap_angle(heading + np.sign(offset) * past)
                yield SetHeading(look)
                yield from self._look()
            if self._clear(heading, step, bumps):
                return heading
            self.troubles["obstructed"] += 1
        return None

    def _spare_deg(self) -> float:
        """How far off its optical axis a frame is trusted to show a heading's corridor [deg]."""
        return self.camera.hfov_deg / 2 - 15.0

    def _in_view(self, heading: float) -> bool:
        """Whether a frame taken here looks along ``heading`` [rad] with room to spare."""
        spare = np.deg2rad(self._spare_deg())
        return any(abs(wrap_angle(heading - yaw)) <= spare + 1e-9 for yaw, _ in self._here)

    def _clear(self, heading: float, step: float, bumps: list) -> bool:
        """Whether the frames taken here show the robot's corridor free for ``step`` [m] along
        ``heading`` [rad] (plus the robot's radius ahead).

        Obstacles (:func:`_obstacles`) of every frame taken here, and the bumper contacts
        ``bumps`` (world (2,) [m]) of this goal.
        """
        points = [obstacles for _, obstacles in self._here]
        if bumps:
            points.append(np.asarray(bumps, float).reshape(-1, 2))
        d = np.concatenate(points) - self.pose.xy
        c, s = np.cos(heading), np.sin(heading)
        ahead, side = d @ (c, s), d @ (-s, c)
        half = EMBODIMENT.radius + self.cfg.clearance
        return not np.any((ahead > 0) & (ahead < step + half) & (np.abs(side) < half))

    # -- after the episode ----------------------------------------------------------------------
    def report(self, log: EpisodeLog) -> EpisodeReport:
        """How the episode ended (``log``: what :func:`~lognav.sim.env.run_policy` returned)."""
        p_end = None
        if self.target is not None:
            nearest = self.target[np.argmin(np.linalg.norm(self.target[:, :2] - self.pose.xy, axis=1))]
            p_end = np.round(nearest, 3).tolist()
        if self.stop_reason == "found":
            outcome, reason, failure = "arrived", "stopped at the detected target", None
        elif log.last.why == "max_steps":
            outcome, failure = "error", "timeout"
            reason = ("frame limit while approaching the target" if self.target is not None
                      else "frame limit while looking for the target")
        elif self.stop_reason == "not_found":
            outcome, failure = "error", "not_found"
            if len(self.plans) >= self.cfg.rounds:
                reason = f"{self.cfg.rounds} planner rounds without a confident detection"
            else:
                reason = (f"no confident detection, and after {len(self.plans)} pixel goals no floor in sight lies "
                          f"{self.cfg.min_novelty} m from where the robot has been")
        else:
            outcome, failure = "error", "stuck"
            reason = "the detected target was seen but not reached"
        execution = execution_counts(self.n_frames, np.diff(self.frame_clock), troubles=dict(self.troubles),
                                     planner_calls={"pixel": len(self.plans)})
        return EpisodeReport(outcome, reason, failure, p_end, execution, round(time.perf_counter() - self.t0, 3),
                             None if self.target is None else round(self.target_confidence, 4))


def _obstacles(obs: Observation, camera: CameraConfig, stride: int = 2) -> np.ndarray:
    """(n, 2) float, world frame [m]: what blocks the robot in one depth frame.

    The back-projected points between the floor and the robot's height, and, on each ray that
    must meet the floor within the depth range but returned no depth, its point at the minimum
    depth: something nearer than that blocks the ray, and wherever it is on the ray, a corridor
    (convex, starting at the camera) that holds the point at the minimum depth holds it too, so
    these points never report an obstruction that is not there.
    """
    p_world, valid, v, u = backproject_grid(obs.depth, obs.intrinsics, obs.world_T_cam, stride)
    height = p_world[..., 2]
    solid = p_world[valid & (height > FLOOR_TOLERANCE) & (height < EMBODIMENT.height), :2]
    K, world_T_cam = obs.intrinsics, obs.world_T_cam
    rays = np.stack([(u + 0.5 - K[0, 2]) / K[0, 0], (v + 0.5 - K[1, 2]) / K[1, 1], np.ones(u.shape)], axis=-1)
    dirs = rays @ world_T_cam[:3, :3].T  # (h', w', 3) world: z-depth 1 along each ray
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = -world_T_cam[2, 3] / dirs[..., 2]  # the z-depth at which the ray meets z = 0 [m]
    blind = ~valid & (dirs[..., 2] < 0) & (t_floor >= camera.min_depth) & (t_floor <= camera.max_depth)
    near = world_T_cam[:2, 3] + camera.min_depth * dirs[blind][:, :2]
    return np.concatenate([solid, near])


def _pixel_of(p_world: np.ndarray, obs: Observation) -> tuple:
    """``(v, u)`` [px] of world point ``p_world`` (3,) [m] in ``obs`` (clipped to the image)."""
    cam_T_world = np.linalg.inv(obs.world_T_cam)
    p_cam = cam_T_world[:3, :3] @ p_world + cam_T_world[:3, 3]
    K = obs.intrinsics
    u = K[0, 0] * p_cam[0] / max(p_cam[2], 1e-6) + K[0, 2]
    v = K[1, 1] * p_cam[1] / max(p_cam[2], 1e-6) + K[1, 2]
    h, w = obs.depth.shape
    return int(np.clip(v, 0, h - 1)), int(np.clip(u, 0, w - 1))


def make(context: HouseContext) -> PixNavPolicy:
    """The registry's factory: PixNav for one house (``context.config``: a :class:`PixNavConfig` or None)."""
    return PixNavPolicy(context.encoder, context.camera, context.config or tuned_config(NAME, PixNavConfig))


__all__ = ["PixNavConfig", "PixNavPolicy", "PixelGoal", "make"]
