"""One episode loop for every navigation method: the same episodes, goals, camera, step limit,
success rule and records.

Per house and method (:func:`run_method`): the method is made once for the house from the
registry (:func:`lognav.baselines.get_method`), the episodes of each task are sampled exactly as
:func:`lognav.eval.runner.run_house` samples them (:func:`~lognav.eval.episodes.make_episodes`, the
same seed), each goal is given as the runner gives it to LOG-Nav (the text, or the crop of a
320 x 240 goal view), and each episode runs in an :class:`~lognav.sim.env.Env` that renders the
same 160 x 120 live camera for all. Scoring is the runner's own
(:func:`lognav.eval.runner.score_episode`: geodesic success within 1.0 m of a goal instance's view
points), so a record of a peer and one of LOG-Nav differ only in what the method did. Each record
gains ``method`` and ``frames``. A method registered with ``oracle`` (``lognav_oracle``) is given
the true goal point and footprint instead, as ``run_house`` gives it with ``RunnerConfig.oracle``.

SPL's shortest length here is habitat's: the any-angle (taut) geodesic from the start to the
nearest success position (:func:`taut_shortest_length`, :meth:`lognav.scenes.navigability.NavGrid.taut_distance_to`),
for every method alike. The 16-connected grid's path, which the runner's episodes carry
(``Episode.shortest_length``), zigzags longer and so flatters SPL (measured on 80 episodes of
EVAL houses rows 10000-10001, home 10000 and ProcTHOR houses 0-1: 1.7% longer on average, 0-4.1%
per episode; 0 where the way is straight); each record keeps it
as ``shortest_length_grid_m`` and the SPL it gives as ``spl_grid``, so tables made with it can be
compared. :mod:`lognav.eval.runner`'s own records (``run_house``, the existing benchmarks) keep the
grid length in ``spl``: their committed results stay valid.

The step limit: :data:`MAX_STEPS` camera frames per episode, for every method. A frame is one
control step of LOG-Nav's executor (one depth frame, then at most 0.25 m of driving) and one
keyframe of a frontier explorer (every 0.25 m or 30 deg of motion): habitat's 500 actions of
0.25 m or 30 deg. One difference stays: LOG-Nav's executor turns towards its waypoint within a
step, while an explorer spends a frame per 30 deg of turning (it looks as it turns). The
environment refuses the frame after the last one and ends the episode (``why = "max_steps"``),
wherever the robot stands. Success is the runner's rule: where the robot ends, whether the
method stopped or ran out of frames.

Records are appended as episodes finish (JSON lines); a rerun skips the (method, episode) pairs
already in the file, so an interrupted run resumes and nothing runs twice. Records of an earlier
harness (SPL on the grid length, no ``spl_grid``) are rescored in place on a rerun, not rerun: SPL
needs only their success, path length and the episode.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..baselines import EpisodeRunner, Goal, HouseContext, NavigationPolicy, get_method
from ..determinism import torch_threads
from ..encoders import load_encoder
from ..errors import UsageError
from ..io.atomic import atomic_write_text
from ..scenes.navigability import NavGrid
from ..seeds import EPISODE_SEED
from ..sim.camera import Camera, CameraConfig
from ..sim.env import Env, Look, StepResult, run_policy
from ..sim.robot import Pose2D
from .episodes import TASKS, GoalGeometry, make_episodes
from .metrics import SUCCESS_DISTANCE, spl
from .runner import _append, _instruction, read_records, score_episode

MAX_STEPS = 500
"""Camera frames per episode (habitat ObjectNav's 500 actions; :class:`lognav.agent.loop.AgentLoopConfig`)."""


@dataclass(frozen=True)
class HarnessConfig:
    """An episode run of one method; the episode fields are :class:`lognav.eval.runner.RunnerConfig`'s."""

    tasks: tuple | None = None
    """Tasks to run; None: every task the method takes (of :data:`~lognav.eval.episodes.TASKS`)."""
    episodes_per_task: int = 20
    """Episodes per task per house."""
    episode_seed: int = EPISODE_SEED
    """Seed of episode sampling (the runner's)."""
    max_steps: int = MAX_STEPS
    """Camera frames per episode."""
    nav_width: int = 160
    """Live camera width [px], for every method."""
    nav_height: int = 120
    """Live camera height [px]."""
    map_width: int = 320
    """Exploration image width [px] of the prior map (methods with ``prior_map`` only)."""
    map_height: int = 240
    """Exploration image height [px] of the prior map."""
    field_steps: int | None = None
    """Training steps of the prior map's neural field; None: the mapping default (the paper's).
    Fewer only for smoke runs."""


class FrameLimitEnv(Env):
    """An :class:`Env` that ends the episode when a method asks for a frame beyond ``max_frames``.

    Parameters
    ----------
    *args, **kwargs
        Those of :class:`Env` (without ``max_steps``: the limit counts frames, not actions).
    max_frames : int
    """

    def __init__(self, *args, max_frames: int = MAX_STEPS, **kwargs):
        super().__init__(*args, **kwargs)
        self.max_frames = int(max_frames)
        self.frames = 0

    def reset(self, start: Pose2D) -> StepResult:
        self.frames = 0
        return super().reset(start)

    def step(self, action) -> StepResult:
        if isinstance(action, Look):
            if self.frames >= self.max_frames:
                # no frame is rendered: the episode is over where the robot stands
                return StepResult(self._current_pose(), done=True, why="max_steps")
            self.frames += 1
        return super().step(action)


def method_tasks(name: str, tasks=None) -> tuple:
    """The tasks to run ``name`` on: ``tasks`` checked against what it takes, or all it takes.

    Raises
    ------
    UsageError
        A task the method does not take, or one that does not exist.
    """
    spec = get_method(name)
    if tasks is None:
        return tuple(t for t in TASKS if t in spec.tasks)
    tasks = tuple(tasks)
    unknown = [t for t in tasks if t not in TASKS]
    if unknown:
        raise UsageError(f"unknown tasks {unknown}; expected some of {TASKS}")
    refused = [t for t in tasks if t not in spec.tasks]
    if refused:
        raise UsageError(f"method {name!r} does not take {refused}; it takes {list(spec.tasks)}")
    return tasks


def _goal(episode, scene, grid, geometry, camera: Camera, oracle: bool = False) -> Goal:
    """The goal as the runner gives it to LOG-Nav (:func:`lognav.eval.runner._instruction`); with
    ``oracle``, the true goal point and footprint instead."""
    ins = _instruction(episode, scene, grid, geometry, oracle, camera)
    return Goal(task=episode.task, text=ins.text, image=ins.image, any_instance=ins.any_instance,
                p_end=ins.p_end, outline=ins.outline)


def taut_shortest_length(episode, grid: NavGrid, geometry: GoalGeometry) -> float:
    """SPL's shortest length ``l`` of ``episode`` as habitat measures it [m].

    The any-angle geodesic over the traversable cells from the start to the nearest success
    position (a cell within :data:`~lognav.eval.metrics.SUCCESS_DISTANCE` of a goal instance
    under ``geometry``'s rule): the grid's shortest path string-pulled
    (:meth:`~lognav.scenes.navigability.NavGrid.taut_distance_to`); never longer than
    ``episode.shortest_length``.

    The path ends on a region cell's centre; its last leg is cut where the goal distance
    ``d`` (interpolated between samples along the leg) falls to 1.0 m, the region's edge, as the
    grid length ``d(start) - 1`` is measured (else the taut length would overshoot it by up to a
    cell), and bounded by that grid length.
    """
    field_ = geometry.goal_field(episode.goal_instance_ids)
    length, path = grid.taut_distance_to(episode.start[:2], field_ <= SUCCESS_DISTANCE)
    if len(path) < 2 or not np.isfinite(length):
        return float(length)
    a, b = path[-2], path[-1]
    leg = float(np.linalg.norm(b - a))
    t = np.linspace(0.0, 1.0, max(int(np.ceil(leg / grid.resolution * 8)), 1) + 1)
    cells = grid.frame.to_cells(a + (b - a) * t[:, None])
    d = field_[cells[:, 0], cells[:, 1]]
    k = int(np.argmax(d <= SUCCESS_DISTANCE))  # the first sample in the region (the last one is)
    if k > 0 and np.isfinite(d[k - 1]) and d[k - 1] > d[k]:
        edge = t[k - 1] + (t[k] - t[k - 1]) * (d[k - 1] - SUCCESS_DISTANCE) / (d[k - 1] - d[k])
        length -= (1.0 - edge) * leg
    # ``d`` is read per cell, so the cut can miss the edge by a fraction of a cell (seen: <= 7 mm on
    # a straight leg); the any-angle geodesic is never longer than the grid's, so that is the bound
    return float(min(length, episode.shortest_length))


def score_with_taut_spl(record: dict, taut_length: float) -> dict:
    """``record`` (of :func:`~lognav.eval.runner.score_episode`) with SPL on the taut shortest length.

    ``spl`` and ``shortest_length_m`` become the taut ones; the grid's are kept as ``spl_grid``
    and ``shortest_length_grid_m``.
    """
    out = dict(record)
    out["spl_grid"], out["shortest_length_grid_m"] = record["spl"], record["shortest_length_m"]
    out["shortest_length_m"] = round(float(taut_length), 4)
    out["spl"] = round(float(spl([record["success"]], [taut_length], [record["path_length_m"]])), 4)
    return out


def run_episode(method, env: Env, goal: Goal, start: Pose2D):
    """Run one episode of a made method (policy or runner); returns its :class:`~lognav.baselines.EpisodeReport`."""
    if isinstance(method, EpisodeRunner):
        return method.run_episode(env, goal, start)
    if isinstance(method, NavigationPolicy):
        method.set_goal(goal)
        return method.report(run_policy(env, method, start))
    raise TypeError(f"{type(method).__name__} is neither a NavigationPolicy (set_goal, reset, act, report) nor an "
                    "EpisodeRunner (run_episode)")


def run_method(name: str, scene, records_path, config: HarnessConfig | None = None, encoder=None,
               method_config=None, cache_dir=None, progress: bool = True) -> list[dict]:
    """Run (or resume) every episode of one house with the registered method ``name``.

    Parameters
    ----------
    name : str
        A registered method (:func:`lognav.baselines.available_methods`).
    scene : Scene
        The house; ground truth for the environment and the scoring only.
    records_path : path
        JSON-lines file; records already there (same method, same episode) are kept and skipped.
    config : HarnessConfig, optional
    encoder : Encoder or name, optional
        The towers every method shares (default :func:`lognav.encoders.load_encoder`).
    method_config : object, optional
        The method's own config dataclass (``HouseContext.config``).
    cache_dir : path, optional
        Map cache root, for methods that navigate on a prior exploration's map.
    progress : bool

    Returns
    -------
    list of dict
        This method's records of this house, the earlier ones included.

    Raises
    ------
    UsageError
        An unregistered method name, or a task it does not take.
    """
    cfg = config or HarnessConfig()
    spec = get_method(name)
    tasks = method_tasks(name, cfg.tasks)
    records_path = Path(records_path)

    def mine(r):
        return r.get("method") == name and r.get("scene") == scene.name

    existing = read_records(records_path)
    done = {r["episode_id"] for r in existing if mine(r)}
    # records written before SPL went taut (no ``spl_grid``): rescored in place, not rerun
    stale = {r["episode_id"]: i for i, r in enumerate(existing) if mine(r) and "spl_grid" not in r}
    encoder = load_encoder(encoder)
    grid = NavGrid(scene)
    geometry, ring = GoalGeometry(grid), GoalGeometry(grid, rule="ring")
    goal_camera = Camera(scene, CameraConfig(width=320, height=240))
    camera = CameraConfig(width=cfg.nav_width, height=cfg.nav_height)
    env = FrameLimitEnv(scene, camera, grid=grid, max_frames=cfg.max_steps)
    prior_map = None
    if spec.prior_map:
        def prior_map():
            from dataclasses import replace

            from ..explore.config import ExplorationConfig
            from ..memory.mapping import MappingConfig
            from ..pipeline import map_scene

            mapping = MappingConfig()
            if cfg.field_steps is not None:
                mapping = replace(mapping, field=replace(mapping.field, steps=int(cfg.field_steps)))
            return map_scene(scene, ExplorationConfig(width=cfg.map_width, height=cfg.map_height), mapping,
                             encoder=encoder, seed=0, cache_dir=cache_dir, progress=False)
    method = None  # made on the first episode to run: a finished house loads nothing
    rescored = False
    with torch_threads(1):  # the same records on any core count (lognav.determinism)
        for task in tasks:
            episodes = make_episodes(scene, task, cfg.episodes_per_task, cfg.episode_seed, grid=grid)
            for ep in tqdm(episodes.episodes, desc=f"{name} {scene.name} {task}", leave=False, disable=not progress):
                if ep.episode_id in stale:
                    i = stale.pop(ep.episode_id)
                    existing[i] = score_with_taut_spl(existing[i], taut_shortest_length(ep, grid, geometry))
                    rescored = True
                if ep.episode_id in done:
                    continue
                if method is None:
                    method = spec.factory(HouseContext(scene.name, camera, encoder, prior_map, method_config))
                goal = _goal(ep, scene, grid, geometry, goal_camera, oracle=spec.oracle)
                report = run_episode(method, env, goal, Pose2D(*ep.start))
                scored = score_with_taut_spl(score_episode(ep, report, env, scene, geometry, ring),
                                             taut_shortest_length(ep, grid, geometry))
                record = {"method": name, **scored, "frames": env.frames}
                _append(records_path, record)
    if rescored:  # the old records upgraded, in their places; the new ones after them, as appended
        appended = read_records(records_path)[len(existing):]
        atomic_write_text(records_path, "".join(json.dumps(r) + "\n" for r in existing + appended))
    return [r for r in read_records(records_path) if mine(r)]


__all__ = ["MAX_STEPS", "FrameLimitEnv", "HarnessConfig", "method_tasks", "run_episode", "run_method",
           "score_with_taut_spl", "taut_shortest_length"]
