"""The paper's Table ``additional_exp``: SPL after 1, 10, 20, 30 and 60 tasks in one house.

A method is given a sequence of ObjectNav tasks in one house, each starting where the last one
ended (the first at a sampled start), so that what a method keeps pays off with use:

* LOG-Nav (``lognav``) explores and maps the house once; the exploration's path is charged to the
  first task (its SPL counts the exploration path as part of the path travelled), the later ones
  navigate on the map;
* the peers the paper marks as keeping their map (L3MVN, ESC) keep their occupancy and semantic
  maps across the sequence (``keep_map``): a target they have recognised before is driven to
  without exploring;
* the others (CoW, VLFM, PixNav) start every task afresh, as they do in Table ``exp_sim``.

``SPL@n`` is the mean SPL over tasks 1..n of a sequence, averaged over the houses (SR@n alike).
Goals are the harness's ObjectNav episodes of the house (the same seed for every method), with each
start replaced by where the robot stopped; the shortest length ``l`` is measured from that start
(the any-angle geodesic, :func:`lognav.eval.harness.taut_shortest_length`). A start from which no
goal instance can be reached (the robot stopped somewhere cut off) is replaced by the sampled one,
and the record says so (``teleported``).

A sequence carries state (the robot's pose, the kept maps), so it resumes per method and house: a
finished sequence is never rerun; an interrupted one runs again from its first task.

Usage::

    from lognav.eval.task_runs import run_task_runs, task_runs_config
    table = run_task_runs(task_runs_config("smoke"), out_dir="paper_results")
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

from ..baselines import HouseContext, get_method
from ..baselines.params import config_class, tuned_config, with_params
from ..determinism import torch_threads
from ..encoders import load_encoder
from ..errors import UsageError
from ..io.atomic import atomic_write_text
from ..io.cache import cache_root
from ..provenance import REPO_ROOT, imported_files, provenance, write_json
from ..scenes.generators import generate
from ..scenes.navigability import NavGrid
from ..seeds import DEFAULT_EVAL_HOUSES, EPISODE_SEED
from ..sim.camera import Camera, CameraConfig
from ..sim.robot import Pose2D
from .episodes import GoalGeometry, make_episodes
from .harness import FrameLimitEnv, _goal, run_episode, score_with_taut_spl, taut_shortest_length
from .metrics import SUCCESS_DISTANCE, spl
from .reference import artifact
from .runner import read_records, score_episode

KEEPS_MAP = ("l3mvn", "esc")
"""Peers that keep their maps across tasks (the paper's Table ``additional_exp`` marks them)."""


@dataclass(frozen=True)
class TaskRunsConfig:
    """What :func:`run_task_runs` runs."""

    methods: tuple = ("cow", "vlfm", "pixnav", "l3mvn", "esc", "lognav")
    """Registered methods (those taking ObjectNav), in table order."""
    procedural_seeds: tuple = DEFAULT_EVAL_HOUSES[:1]
    """EVAL houses (``rows``), one sequence each (the paper's table: one house)."""
    n_tasks: int = 60
    """Tasks per sequence."""
    checkpoints: tuple = (1, 10, 20, 30, 60)
    """Where SPL@n is reported (the paper's)."""
    seed: int = EPISODE_SEED
    """Seed of the goals and the first start."""
    map_width: int = 320
    """Exploration image width [px] of LOG-Nav's map."""
    map_height: int = 240
    """Exploration image height [px]."""
    field_steps: int | None = None
    """Training steps of the map's field; None: the paper's (smoke runs only: fewer)."""
    workers: int | None = None
    """Processes running sequences at once (None: one per core)."""

    def __post_init__(self):
        for f, kind in (("methods", str), ("procedural_seeds", int), ("checkpoints", int)):
            value = getattr(self, f)
            if isinstance(value, (str, int)) or not value or not all(isinstance(v, kind) for v in value):
                raise UsageError(f"TaskRunsConfig.{f} must be a non-empty list of {kind.__name__}, got {value!r}")
            object.__setattr__(self, f, tuple(value))
        if not isinstance(self.n_tasks, int) or isinstance(self.n_tasks, bool) or self.n_tasks < 1:
            raise UsageError(f"TaskRunsConfig.n_tasks must be a positive integer, got {self.n_tasks!r}")
        if max(self.checkpoints) > self.n_tasks or min(self.checkpoints) < 1:
            raise UsageError(f"checkpoints {list(self.checkpoints)} must lie in 1..n_tasks ({self.n_tasks})")
        for name in self.methods:
            if "objectnav" not in get_method(name).tasks:
                raise UsageError(f"method {name!r} does not take ObjectNav")


PROFILES = {
    "smoke": TaskRunsConfig(methods=("cow", "esc"), procedural_seeds=(10000,), n_tasks=3, checkpoints=(1, 3)),
    "default": TaskRunsConfig(),
    "full": TaskRunsConfig(procedural_seeds=DEFAULT_EVAL_HOUSES[:5]),
}
"""Named configs: ``smoke`` for the tests, ``default`` for ``make paper`` (one house, 60 tasks, as
the paper), ``full`` five houses."""


def task_runs_config(profile: str = "default", **changes) -> TaskRunsConfig:
    """The config of ``profile`` with ``changes`` (None values ignored).

    Raises
    ------
    UsageError
        An unknown profile or setting, or a value of the wrong type.
    """
    if not isinstance(profile, str) or profile not in PROFILES:
        raise UsageError(f"unknown task-runs profile {profile!r}; choose one of {', '.join(PROFILES)}")
    names = {f.name for f in fields(TaskRunsConfig)}
    bad = [k for k in changes if k not in names]
    if bad:
        raise UsageError(f"unknown task-runs settings {bad}; the settings are {sorted(names)}")
    return replace(PROFILES[profile], **{k: v for k, v in changes.items() if v is not None})


def _method_config(name: str):
    """The method's config for a sequence: its tuned one, with ``keep_map`` for :data:`KEEPS_MAP`."""
    if name not in KEEPS_MAP:
        return None
    return with_params(tuned_config(name, config_class(name)), {"keep_map": True})


def sequence_episodes(scene, grid: NavGrid, n: int, seed: int):
    """The sequence's goals: ``n`` ObjectNav episodes of the house (their starts are replaced as the
    sequence goes, except the first)."""
    return make_episodes(scene, "objectnav", n, seed, grid=grid).episodes


def chained(episode, start: Pose2D, geometry: GoalGeometry):
    """``episode`` started at ``start`` (its shortest length measured from there), or None when no
    goal instance can be reached from it."""
    d = geometry.distance(start.xy, episode.goal_instance_ids)
    if not np.isfinite(d):
        return None
    return replace(episode, start=[float(start.x), float(start.y), float(start.yaw)],
                   start_distance=round(float(d), 4), shortest_length=round(max(float(d) - SUCCESS_DISTANCE, 0.0), 4))


def _sequence(method: str, seed: int, records_path: str, config: TaskRunsConfig, cache_dir) -> list[dict]:
    """Run (or reuse) one method's sequence in house ``seed``."""
    path = Path(records_path)
    records = read_records(path)
    if len(records) == config.n_tasks:
        return records
    path.unlink(missing_ok=True)  # an unfinished sequence cannot resume mid-way: its state is gone
    scene = generate(seed, "rows")
    grid = NavGrid(scene)
    geometry = GoalGeometry(grid)
    encoder = load_encoder()
    spec = get_method(method)
    mapped = None
    if spec.prior_map:
        from ..explore.config import ExplorationConfig
        from ..memory.mapping import MappingConfig
        from ..pipeline import map_scene

        mapping = MappingConfig()
        if config.field_steps is not None:
            mapping = replace(mapping, field=replace(mapping.field, steps=int(config.field_steps)))
        mapped = map_scene(scene, ExplorationConfig(width=config.map_width, height=config.map_height), mapping,
                           encoder=encoder, seed=0, cache_dir=cache_dir, progress=False)
    camera = CameraConfig(width=160, height=120)
    env = FrameLimitEnv(scene, camera, grid=grid)
    goal_camera = Camera(scene, CameraConfig(width=320, height=240))
    made = spec.factory(HouseContext(scene.name, camera, encoder, (lambda: mapped) if mapped is not None else None,
                                     _method_config(method)))
    out = []
    start = None
    with torch_threads(1):
        for k, ep in enumerate(sequence_episodes(scene, grid, config.n_tasks, config.seed)):
            teleported = False
            if start is not None:
                moved = chained(ep, start, geometry)
                teleported = moved is None
                ep = moved or ep
            report = run_episode(made, env, _goal(ep, scene, grid, geometry, goal_camera), Pose2D(*ep.start))
            record = score_with_taut_spl(score_episode(ep, report, env, scene, geometry),
                                         taut_shortest_length(ep, grid, geometry))
            explored = 0.0
            if k == 0 and mapped is not None:  # the exploration that built the map is this task's cost
                explored = float(mapped.exploration.get("path_length_m", 0.0))
                record["spl"] = round(float(spl([record["success"]], [record["shortest_length_m"]],
                                                [record["path_length_m"] + explored])), 4)
            record = {"method": method, "house": int(seed), "task_index": k, "teleported": teleported,
                      "exploration_m": round(explored, 2), **record, "frames": env.frames}
            out.append(record)
            start = env._current_pose()
    atomic_write_text(path, "".join(json.dumps(r) + "\n" for r in out))  # the whole sequence, or nothing
    return out


def _records_key(method: str, config: TaskRunsConfig) -> str:
    module = get_method(method).factory.__module__.split(".")
    h = hashlib.sha256()
    for p in imported_files(("eval/task_runs.py", "/".join(module[1:]) + ".py")):
        h.update(p.read_bytes())
    for p in sorted((REPO_ROOT / "data").glob("*")):
        if p.suffix in (".pt", ".json") and p.is_file():
            h.update(p.read_bytes())
    keyed = {k: v for k, v in asdict(config).items() if k not in ("methods", "procedural_seeds", "checkpoints", "workers")}
    h.update(json.dumps(keyed, sort_keys=True).encode())
    return h.hexdigest()[:16]


def spl_at(records: list[dict], methods, checkpoints) -> list[dict]:
    """SPL@n and SR@n per method: the mean over tasks 1..n of each house's sequence, averaged over houses."""
    rows = []
    for m in methods:
        mine = [r for r in records if r["method"] == m]
        houses = sorted({r["house"] for r in mine})
        row = {"method": m, "keeps_map": m in KEEPS_MAP or get_method(m).prior_map, "houses": len(houses)}
        for n in checkpoints:
            per_house = [[r for r in mine if r["house"] == h and r["task_index"] < n] for h in houses]
            row[f"spl@{n}"] = round(float(np.mean([np.mean([r["spl"] for r in rs]) for rs in per_house])), 4)
            row[f"sr@{n}"] = round(float(np.mean([np.mean([r["success"] for r in rs]) for rs in per_house])), 4)
        rows.append(row)
    return rows


def run_task_runs(config: TaskRunsConfig | None = None, out_dir="paper_results", cache_dir=None,
                  progress: bool = True, name: str = "tab_runs") -> dict:
    """Table ``additional_exp``: writes ``NAME.csv``, ``NAME.md``, ``NAME.json``.

    Returns
    -------
    dict
        ``rows``, ``markdown``, ``caption``, ``figures`` (``{method}_spl@{n}``), ``files``.
    """
    from ..pipeline import in_processes

    config = config or PROFILES["default"]
    t0 = time.perf_counter()
    root = cache_root(cache_dir).resolve()
    jobs = [(m, s, str(root / "tables" / "tab_runs" / f"{m}-{_records_key(m, config)}" / f"procedural_{s}.jsonl"),
             config, str(root)) for m in config.methods for s in config.procedural_seeds]
    records = [r for rs in in_processes(_sequence, jobs, workers=config.workers, desc="tab_runs sequences",
                                        progress=progress) for r in rs]
    rows = spl_at(records, config.methods, config.checkpoints)
    paper = {r["registry_name"]: r for r in artifact("additional_exp")["rows"]}
    head = "| method | map kept | " + " | ".join(f"SPL@{n}, ours / paper" for n in config.checkpoints) + " |"
    lines = [head, "|" + " --- |" * (2 + len(config.checkpoints))]
    for r in rows:
        p = paper.get(r["method"], {}).get("spl", {})
        cells = [f"{r[f'spl@{n}']:.3f} / " + (f"{p[str(n)]:.3f}" if str(n) in p else "-") for n in config.checkpoints]
        lines.append(f"| `{r['method']}` | {'yes' if r['keeps_map'] else 'no'} | " + " | ".join(cells) + " |")
    for m, p in paper.items():
        if m not in config.methods:
            lines.append(f"| `{m}` (not run) | {'yes' if p['with_map'] else 'no'} | "
                         + " | ".join(f"- / {p['spl'][str(n)]:.3f}" if str(n) in p["spl"] else "- / -"
                                      for n in config.checkpoints) + " |")
    markdown = "\n".join(lines)
    teleported = sum(r["teleported"] for r in records)
    caption = (f"Table additional_exp, reproduced: SPL@n, the mean SPL over the first n of {config.n_tasks} ObjectNav "
               f"tasks in one house, each starting where the last ended, averaged over houses "
               f"{list(config.procedural_seeds)}; LOG-Nav's exploration path is charged to its first task; L3MVN and "
               f"ESC keep their maps across tasks, the other peers start every task afresh ({teleported} starts "
               "replaced where the robot stopped cut off). The paper's numbers (MP3D, one house; ZSON and PSL not run "
               "here) beside ours. Stand-ins as in Table exp_sim.")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {"csv": out / f"{name}.csv", "md": out / f"{name}.md", "json": out / f"{name}.json"}
    buf = io.StringIO()
    writer = csv.DictWriter(buf, list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(files["csv"], buf.getvalue())
    atomic_write_text(files["md"], f"# Table additional_exp (reproduced)\n\n{caption}\n\n{markdown}\n")
    figures = {f"{r['method']}_spl@{n}": r[f"spl@{n}"] for r in rows for n in config.checkpoints}
    seconds = round(time.perf_counter() - t0, 1)
    write_json(files["json"], {"artifact": "additional_exp", "figures": figures, "rows": rows,
                               "provenance": provenance(asdict(config), seeds={"houses": list(config.procedural_seeds),
                                                                               "goals": config.seed},
                                                        durations={"total": seconds})})
    return {"rows": rows, "markdown": markdown, "caption": caption, "figures": figures,
            "files": {k: str(v) for k, v in files.items()}, "records": len(records), "seconds": seconds}


__all__ = ["KEEPS_MAP", "PROFILES", "TaskRunsConfig", "chained", "run_task_runs", "sequence_episodes", "spl_at",
           "task_runs_config"]
