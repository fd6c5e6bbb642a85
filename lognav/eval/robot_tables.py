"""The paper's robot tables in simulation: Table ``exp_real`` and Table ``ablation3``.

Both run LOG-Nav (:class:`lognav.agent.loop.NavigationAgent`) on the Husky in pybullet
(:class:`lognav.sim.physics.PhysicsEnv`), in procedural EVAL houses mapped as they were, with
obstacles (0.6 x 0.6 x 0.8 m boxes) placed on the true shortest route after mapping, the stand-in
for the paper's real-robot runs in an office with chairs and boxes moved into the way.

* ``exp_real`` (:func:`run_real_table`): the paper's six rows, chair, sink and sofa goals by
  text and by image with 0-3 obstacles; per row 10 trials: how many needed a local retry and a
  global retry, the mean path length and simulated time, and the SR.
* ``ablation3`` (:func:`run_local_ablation`): 0-3 obstacles, 10 trials each, with the learned local
  planner and without it (point navigation to each global waypoint, turning aside from what the
  live map shows: the paper's "point navigation API of the mobile robot base"); the simulated time
  of the successful trials and the SR. The goal is the true 3D point of the target (the paper's
  ablation isolates local planning; goal finding plays no part).

A trial is one start, one target and its obstacles, drawn from a seed of its own (the table's
seed, the row and the trial index), so a rerun gives the same trials; trials go round the houses.
Success: stop within 1.0 m (geodesic, in the changed house) of any instance of the category
(text) or of the shown instance (image), the harness's rule. Records are appended to a JSON-lines
file as trials finish, so an interrupted table resumes where it stopped.

Usage::

    from lognav.eval.robot_tables import run_real_table, run_local_ablation
    real = run_real_table(out_dir="paper_results")
    local = run_local_ablation(out_dir="paper_results")
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import time
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..agent.loop import Instruction, NavigationAgent
from ..encoders import load_encoder
from ..encoders.crops import crop_instance
from ..errors import UsageError
from ..explore.config import ExplorationConfig
from ..io.atomic import atomic_write_text
from ..io.cache import cache_root
from ..memory.mapping import MappingConfig
from ..memory.query import GoalQuery
from ..planning.executor import ExecutorConfig
from ..planning.local_planner import LocalPlanner
from ..provenance import imported_files, provenance, write_json
from ..scenes.changes import block_route
from ..scenes.navigability import NavGrid
from ..seeds import DEFAULT_EVAL_HOUSES
from ..sim.camera import Camera, CameraConfig
from ..sim.physics import PhysicsEnv
from ..sim.robot import Pose2D
from ..sim.views import goal_view_pose
from .changed_houses import mapped_house
from .episodes import GoalGeometry, _sample_start
from .metrics import SUCCESS_DISTANCE, wilson_interval
from .reference import artifact
from .runner import _append, read_records

REAL_ROWS = (("chair", "text", 0), ("chair", "image", 0), ("sink", "text", 1), ("sink", "image", 1),
             ("couch", "text", 2), ("couch", "image", 3))
"""Table ``exp_real``'s rows: (target, goal kind, obstacles); the paper's sofa is our ``couch``."""

OBSTACLE_KINDS = ("room", "corridor")
"""Where the k-th obstacle goes on the route (alternating; the other kind where one has no place)."""


@dataclass(frozen=True)
class RobotTableConfig:
    """What a robot table runs."""

    houses: tuple = DEFAULT_EVAL_HOUSES[:3]
    """Procedural EVAL houses (``rows``), each mapped once at 320 x 240 (the deployment bench's maps)."""
    trials: int = 10
    """Trials per row (the paper's 10)."""
    seed: int = 0
    """Seed of the trials (start, target, obstacles)."""
    min_start_distance: float = 5.0
    """The start lies at least this far (geodesic) from the target's success region [m]."""
    map_width: int = 320
    """Exploration image width [px] of the map."""
    map_height: int = 240
    """Exploration image height [px] of the map."""
    field_steps: int | None = None
    """Training steps of the map's field; None: the paper's (smoke runs only: fewer)."""

    def __post_init__(self):
        if isinstance(self.houses, (str, int)) or not all(isinstance(h, int) for h in self.houses) or not self.houses:
            raise UsageError(f"RobotTableConfig.houses must be a non-empty list of house seeds, got {self.houses!r}")
        object.__setattr__(self, "houses", tuple(self.houses))
        if not isinstance(self.trials, int) or isinstance(self.trials, bool) or self.trials < 1:
            raise UsageError(f"RobotTableConfig.trials must be a positive integer, got {self.trials!r}")


PROFILES = {"smoke": RobotTableConfig(houses=(10000,), trials=1, map_width=160, map_height=120, field_steps=40),
            "default": RobotTableConfig(),
            "full": RobotTableConfig(houses=DEFAULT_EVAL_HOUSES[:5], trials=20)}
"""Named configs: ``smoke`` for the tests, ``default`` (the paper's 10 trials a row) for ``make paper``."""


def robot_table_config(profile: str = "default", **changes) -> RobotTableConfig:
    """The config of ``profile`` with ``changes`` (None values ignored).

    Raises
    ------
    UsageError
        An unknown profile or setting, or a value of the wrong type.
    """
    if not isinstance(profile, str) or profile not in PROFILES:
        raise UsageError(f"unknown robot table profile {profile!r}; choose one of {', '.join(PROFILES)}")
    names = {f.name for f in fields(RobotTableConfig)}
    bad = [k for k in changes if k not in names]
    if bad:
        raise UsageError(f"unknown robot table settings {bad}; the settings are {sorted(names)}")
    return replace(PROFILES[profile], **{k: v for k, v in changes.items() if v is not None})


@dataclass
class Trial:
    """One drawn trial: where the robot starts, what it is sent to, and the house with its obstacles."""

    house: int
    start: Pose2D
    instance_ids: list
    goal_xy: np.ndarray
    changed: object
    changed_grid: NavGrid
    obstacles: list
    """What was placed, in words."""


def draw_trial(scene, grid: NavGrid, category: str, n_obstacles: int, rng, one_instance: bool,
               min_start_distance: float = 5.0, tries: int = 30) -> Trial | None:
    """A start ``min_start_distance`` from the target, and ``n_obstacles`` boxes placed one after the
    other on the true shortest route (each on the route left by the ones before, a way round
    always left); None when the house offers no such trial in ``tries`` draws."""
    objects = scene.objects_of(category)
    geometry = GoalGeometry(grid)
    for _ in range(tries):
        if not objects:
            return None
        ids = [int(objects[rng.integers(len(objects))].instance_id)] if one_instance else [o.instance_id for o in objects]
        field_ = geometry.goal_field(ids)
        sampled = _sample_start(grid, field_, rng, min_start_distance)
        if sampled is None:
            continue
        start, _ = sampled
        a = np.asarray(start[:2], float)
        _, path = grid.taut_distance_to(a, field_ <= SUCCESS_DISTANCE)
        if len(path) < 2:
            continue
        b = np.asarray(path[-1], float)
        changed, cgrid, placed = scene, grid, []
        for k in range(n_obstacles):
            route = cgrid.shortest_path(a, b)
            change = None
            for kind in (OBSTACLE_KINDS[k % 2], OBSTACLE_KINDS[(k + 1) % 2]):
                change = block_route(changed, cgrid, route, kind, rng)
                if change is not None:
                    break
            if change is None:
                break
            candidate, what = change
            cg = NavGrid(candidate)
            if not (cg.is_traversable(a) and cg.is_traversable(b) and np.isfinite(cg.geodesic_distance(a, b))):
                break
            changed, cgrid = candidate, cg
            placed.append(what)
        if len(placed) == n_obstacles:
            return Trial(0, Pose2D(float(a[0]), float(a[1]), float(start[2])), ids, b, changed, cgrid, placed)
    return None


def _success(trial: Trial, stop) -> tuple[bool, float]:
    geometry = GoalGeometry(trial.changed_grid)
    distance = float(geometry.distance(np.asarray(stop)[:2], trial.instance_ids))
    return bool(distance <= SUCCESS_DISTANCE), distance


def run_trial(trial: Trial, instruction: Instruction, mapped, graph, planner_name: str, planner, query) -> dict:
    """Drive one trial on the Husky; returns its record (success, retries, path, simulated time)."""
    env = PhysicsEnv(trial.changed, CameraConfig(width=160, height=120), grid=trial.changed_grid)
    try:
        agent = NavigationAgent(env, graph, mapped.bundle.occupancy, query=query,
                                planner=planner if planner_name == "learned" else None,
                                executor=ExecutorConfig(planner=planner_name))
        t0 = time.perf_counter()
        result = agent.run(instruction, trial.start)
        success, distance = _success(trial, env.true_path[-1])
        return {"success": success, "distance_to_goal_m": round(distance, 3), "outcome": result.outcome,
                "reason": result.reason, "local_replans": int(result.execution["local_replans"]),
                "global_replans": int(result.execution["global_replans"]),
                "path_length_m": round(float(np.linalg.norm(np.diff(env.true_path, axis=0), axis=1).sum()), 2),
                "sim_time_s": round(float(env.sim_time), 1), "stalled_moves": int(env.collisions),
                "wall_s": round(time.perf_counter() - t0, 1)}
    finally:
        env.close()


def _records_path(kind: str, config: RobotTableConfig, cache_dir) -> Path:
    code = hashlib.sha256()
    for p in imported_files(("eval/robot_tables.py",)):
        code.update(p.read_bytes())
    key = hashlib.sha256(json.dumps({"config": asdict(config), "code": code.hexdigest()}, sort_keys=True,
                                    default=str).encode()).hexdigest()[:16]
    return cache_root(cache_dir).resolve() / "tables" / f"{kind}-{key}.jsonl"


class _Houses:
    """Each house mapped once (cached on disk by :func:`lognav.pipeline.map_scene`), with its query."""

    def __init__(self, encoder, config: RobotTableConfig):
        self.encoder, self.config, self._mapped = encoder, config, {}

    def __call__(self, house: int):
        if house not in self._mapped:
            cfg = self.config
            mapping = MappingConfig()
            if cfg.field_steps is not None:
                mapping = replace(mapping, field=replace(mapping.field, steps=int(cfg.field_steps)))
            scene, mapped, graph, grid = mapped_house(house, self.encoder, ExplorationConfig(width=cfg.map_width,
                                                                                           height=cfg.map_height), mapping)
            self._mapped[house] = (scene, mapped, graph, grid, GoalQuery(mapped.bundle, self.encoder))
        return self._mapped[house]


def _trials(config: RobotTableConfig, row: int, category: str, n_obstacles: int, one_instance: bool, houses: _Houses):
    """The row's trials, round the houses; a house with no such trial passes its turn to the next."""
    for i in range(config.trials):
        for k in range(len(config.houses)):
            house = config.houses[(i + k) % len(config.houses)]
            scene, mapped, graph, grid, query = houses(house)
            rng = np.random.default_rng([config.seed, row, i, k])
            trial = draw_trial(scene, grid, category, n_obstacles, rng, one_instance, config.min_start_distance)
            if trial is not None:
                trial.house = house
                yield i, trial, rng, (scene, mapped, graph, grid, query)
                break
        else:
            raise UsageError(f"no house of {config.houses} offers a {category} with {n_obstacles} obstacles on its "
                             "route; give other houses")


def _run_rows(kind: str, config: RobotTableConfig, rows, cache_dir, progress: bool) -> list[dict]:
    """Run (or resume) every (row, trial, planner) of ``rows``: (row index, category, goal kind,
    obstacles, planners)."""
    path = _records_path(kind, config, cache_dir)
    done = {(r["row"], r["trial"], r["planner"]) for r in read_records(path)}
    encoder = load_encoder()
    learned = LocalPlanner.load()
    houses = _Houses(encoder, config)
    total = sum(config.trials * len(planners) for *_, planners in rows)
    with tqdm(total=total, desc=kind, disable=not progress) as bar:
        for row, category, goal_kind, n_obstacles, planners in rows:
            if all((row, i, p) in done for i in range(config.trials) for p in planners):
                bar.update(config.trials * len(planners))
                continue
            for i, trial, rng, (scene, mapped, graph, grid, query) in _trials(config, row, category, n_obstacles,
                                                                               goal_kind == "image", houses):
                if goal_kind == "text":
                    instruction = Instruction(text=category, any_instance=True)
                elif goal_kind == "image":
                    pose = goal_view_pose(scene, grid, trial.instance_ids[0], rng)
                    obs = Camera(scene, CameraConfig(width=320, height=240)).render(pose)
                    instruction = Instruction(image=crop_instance(obs.rgb, obs.instance == trial.instance_ids[0]))
                else:  # the target's true point: local planning alone
                    obj = scene.object(min(trial.instance_ids, key=lambda j: GoalGeometry(grid).distance(
                        trial.start.xy, [j])))
                    instruction = Instruction(p_end=tuple(float(v) for v in obj.position))
                for planner_name in planners:
                    if (row, i, planner_name) in done:
                        bar.update()
                        continue
                    rec = run_trial(trial, instruction, mapped, graph, planner_name, learned, query)
                    _append(path, {"row": row, "trial": i, "planner": planner_name, "category": category,
                                   "goal": goal_kind, "obstacles": n_obstacles, "house": trial.house,
                                   "start": [round(trial.start.x, 2), round(trial.start.y, 2), round(trial.start.yaw, 3)],
                                   "placed": trial.obstacles, **rec})
                    bar.update()
    return read_records(path)


def _csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def _count(rs, key) -> str:
    return f"{sum(bool(r[key]) for r in rs)}/{len(rs)}"


STAND_INS = ("Simulation for the real robot: the Husky (pybullet_data) in pybullet, scaled to the 0.18 m "
             "embodiment, in procedural EVAL houses mapped before the obstacles (0.6 x 0.6 x 0.8 m boxes on the "
             "true route) were placed; the paper drove a real robot in an office. Perception and the map as in "
             "Table exp_sim (our towers, the renderer's instance masks).")


def real_rows(records: list[dict]) -> list[dict]:
    """Table ``exp_real``'s rows from trial records (``learned`` planner)."""
    out = []
    for row, (category, goal, n_obstacles) in enumerate(REAL_ROWS):
        rs = [r for r in records if r["row"] == row and r["planner"] == "learned"]
        if not rs:
            continue
        lo, hi = wilson_interval(sum(r["success"] for r in rs), len(rs))
        out.append({"target": category, "goal": goal, "obstacles": n_obstacles,
                    "local_retries": _count(rs, "local_replans"), "global_retries": _count(rs, "global_replans"),
                    "path_length_m": round(float(np.mean([r["path_length_m"] for r in rs])), 1),
                    "sim_time_s": round(float(np.mean([r["sim_time_s"] for r in rs])), 1),
                    "sr": _count(rs, "success"), "sr_lo": round(lo, 3), "sr_hi": round(hi, 3), "trials": len(rs)})
    return out


def run_real_table(config: RobotTableConfig | None = None, out_dir="paper_results", cache_dir=None,
                   progress: bool = True, name: str = "tab_real") -> dict:
    """Table ``exp_real`` in simulation: writes ``NAME.csv``, ``NAME.md``, ``NAME.json``.

    Returns
    -------
    dict
        ``rows`` (ours), ``paper`` (the cited rows), ``markdown``, ``caption``, ``figures``, ``files``.
    """
    config = config or PROFILES["default"]
    t0 = time.perf_counter()
    rows_spec = [(i, c, g, n, ("learned",)) for i, (c, g, n) in enumerate(REAL_ROWS)]
    records = _run_rows("tab_real", config, rows_spec, cache_dir, progress)
    rows = real_rows(records)
    paper = artifact("exp_real")["rows"]
    lines = ["| target | goal | obstacles | local retries, ours / paper | global retries, ours / paper | "
             "path [m], ours / paper | time [s], ours (simulated) / paper | SR, ours [95%] / paper |",
             "|" + " --- |" * 8]
    for r, p in zip(rows, paper):
        lines.append(f"| {r['target']} | {r['goal']} | {r['obstacles']} | {r['local_retries']} / "
                     f"{p['local_plan_retries'][0]}/{p['local_plan_retries'][1]} | {r['global_retries']} / "
                     f"{p['global_plan_retries'][0]}/{p['global_plan_retries'][1]} | {r['path_length_m']} / "
                     f"{p['path_length_m']} | {r['sim_time_s']} / {p['time_cost_s']} | {r['sr']} "
                     f"[{r['sr_lo']:.2f}, {r['sr_hi']:.2f}] / {p['sr'][0]}/{p['sr'][1]} |")
    markdown = "\n".join(lines)
    caption = (f"Table exp_real, in simulation: LOG-Nav on the Husky, {config.trials} trials a row over houses "
               f"{list(config.houses)}, obstacles placed on the route after mapping; retries count the trials with at "
               "least one local (global) replan; path and time are means over all trials (simulated time). The "
               "paper's numbers (a real robot; cited from its Table exp_real) beside ours. Stand-ins: " + STAND_INS)
    return _write(name, out_dir, "exp_real", rows, markdown, caption, config, records, t0, paper,
                  {f"{r['target']}_{r['goal']}_sr": sum(x["success"] for x in records
                                                        if x["row"] == i and x["planner"] == "learned") / r["trials"]
                   for i, r in enumerate(rows)})


def local_rows(records: list[dict], max_obstacles: int = 3) -> list[dict]:
    """Table ``ablation3``'s rows: per obstacle count, per planner, the mean simulated time of the
    successful trials and the SR."""
    out = []
    for n in range(max_obstacles + 1):
        row = {"obstacles": n}
        for planner, label in (("point", "without_local_planning"), ("learned", "lognav")):
            rs = [r for r in records if r["obstacles"] == n and r["planner"] == planner]
            ok = [r for r in rs if r["success"]]
            row[f"{label}_time_s"] = round(float(np.mean([r["sim_time_s"] for r in ok])), 1) if ok else None
            row[f"{label}_sr"] = _count(rs, "success") if rs else None
            row[f"{label}_success"] = len(ok)
            row[f"{label}_trials"] = len(rs)
        out.append(row)
    return out


def run_local_ablation(config: RobotTableConfig | None = None, out_dir="paper_results", cache_dir=None,
                       progress: bool = True, name: str = "tab_ablation_local") -> dict:
    """Table ``ablation3`` in simulation: writes ``NAME.csv``, ``NAME.md``, ``NAME.json``."""
    config = config or PROFILES["default"]
    t0 = time.perf_counter()
    # the same trials (start, target, obstacles) for both planners; chairs: every house has them
    rows_spec = [(n, "chair", "point", n, ("point", "learned")) for n in range(4)]
    records = _run_rows("tab_ablation_local", config, rows_spec, cache_dir, progress)
    rows = local_rows(records)
    paper = {r["obstacles"]: r for r in artifact("ablation3")["rows"]}
    lines = ["| obstacles | w/o local planning: time [s] / SR, ours | paper | LOG-Nav: time [s] / SR, ours | paper |",
             "|" + " --- |" * 5]
    for r in rows:
        p = paper[r["obstacles"]]
        lines.append(f"| {r['obstacles']} | {r['without_local_planning_time_s']} / {r['without_local_planning_sr']} | "
                     f"{p['without_local_planning']['time_cost_s']} / {p['without_local_planning']['sr'][0]}/"
                     f"{p['without_local_planning']['sr'][1]} | {r['lognav_time_s']} / {r['lognav_sr']} | "
                     f"{p['lognav']['time_cost_s']} / {p['lognav']['sr'][0]}/{p['lognav']['sr'][1]} |")
    markdown = "\n".join(lines)
    caption = (f"Table ablation3, in simulation: {config.trials} trials per obstacle count over houses "
               f"{list(config.houses)}, the same trials (start, chair, obstacles) for both; the goal is the chair's "
               "true point, so only local planning differs. Time: simulated, mean over the successful trials. "
               "Without local planning: point navigation to each global waypoint. The paper's numbers (a real robot; "
               "cited from its Table ablation3) beside ours. Stand-ins: " + STAND_INS)
    figures = {}
    for r in rows:
        for label in ("without_local_planning", "lognav"):
            figures[f"{label}_{r['obstacles']}_success"] = r[f"{label}_success"]
            figures[f"{label}_{r['obstacles']}_time_s"] = r[f"{label}_time_s"]
    return _write(name, out_dir, "ablation3", rows, markdown, caption, config, records, t0,
                  [paper[n] for n in sorted(paper)], figures)


def _write(name, out_dir, artifact_label, rows, markdown, caption, config, records, t0, paper, figures) -> dict:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {"csv": out / f"{name}.csv", "md": out / f"{name}.md", "json": out / f"{name}.json"}
    atomic_write_text(files["csv"], _csv(rows))
    atomic_write_text(files["md"], f"# Table {artifact_label} (in simulation)\n\n{caption}\n\n{markdown}\n")
    seconds = round(time.perf_counter() - t0, 1)
    write_json(files["json"], {"artifact": artifact_label, "figures": figures, "rows": rows, "paper": paper,
                               "trials": records,
                               "provenance": provenance(asdict(config), seeds={"trials": config.seed},
                                                        durations={"total": seconds})})
    return {"rows": rows, "paper": paper, "markdown": markdown, "caption": caption, "figures": figures,
            "files": {k: str(v) for k, v in files.items()}, "seconds": seconds}


__all__ = ["PROFILES", "REAL_ROWS", "RobotTableConfig", "Trial", "draw_trial", "local_rows", "real_rows",
           "robot_table_config", "run_local_ablation", "run_real_table", "run_trial"]
