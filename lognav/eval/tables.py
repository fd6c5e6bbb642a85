"""The paper's Table ``exp_sim``: every registered method on the same episodes, ours beside the paper's.

:func:`run_sim_table` runs each method of a :class:`SimTableConfig` on every house of its suites
through the one harness (:func:`lognav.eval.harness.run_method`: the same episodes, goals, camera,
500-frame limit, success rule and taut-geodesic SPL for every method), pools the per-episode
records into SR and SPL per task, per suite and over all suites, each with its 95% interval
(:func:`~lognav.eval.metrics.wilson_interval` for SR, :func:`~lognav.eval.metrics.mean_interval`
for SPL), and writes ``tab_sim.csv`` (one row per method, suite and task, the paper's rows marked
``cited``), ``tab_sim.md`` (the table as the paper prints it, ours beside the paper's, and its
caption of stand-ins), ``tab_sim_episodes.csv`` (every episode, to look at) and ``tab_sim.json``
(flat figures and provenance).

Records are cached per method and house under the cache root, keyed by the code the method's
episodes import, the shipped weights and tables, the harness config and the house's content: an
interrupted run resumes where it stopped, a rerun of the same code reruns nothing, and a change to
a method reruns that method only. Houses run in parallel processes
(:func:`lognav.pipeline.in_processes`); a house's records do not depend on where it ran.

Usage::

    from lognav.eval.tables import run_sim_table, sim_table_config
    table = run_sim_table(sim_table_config("smoke"), out_dir="paper_results")
    table["markdown"]                  # the table, ours beside the paper's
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

from ..baselines import get_method
from ..errors import UsageError
from ..io.atomic import atomic_write_text
from ..io.cache import cache_root
from ..provenance import REPO_ROOT, imported_files, provenance, write_json
from ..seeds import DEFAULT_EVAL_HOUSES
from .episodes import TASKS
from .harness import HarnessConfig, method_tasks, run_method
from .metrics import mean_interval, wilson_interval
from .reference import exp_sim_rows
from .runner import read_records
from .suites import house_suites

TASK_TITLES = {"objectnav": "ObjectNav", "instancenav_text": "InstanceNav (text)", "instancenav_image": "InstanceNav (image)"}

PEERS = ("cow", "l3mvn", "esc", "vlfm", "pixnav", "hovsg")
"""The paper's peers that run here (ZSON and PSL are not trained yet: see the caption)."""

STAND_INS = (
    "Houses: procedural `rows` houses, ProcTHOR houses and procedural homes rendered by our ray caster, "
    "not MP3D scenes in Habitat; success within 1.0 m (geodesic) of the object, not 0.1 m of view points.",
    "Vision-language models: our towers (an image tower trained here, frozen Sentence-BERT all-MiniLM-L6-v2) "
    "stand in for CLIP, BLIP-2, GLIP and the detectors of every method; the renderer's instance masks stand in "
    "for a class-agnostic segmenter (their category is never read).",
    "Language models: Sentence-BERT relatedness for L3MVN's LM, co-occurrence counted on TRAIN houses for "
    "ESC's LLM, a visited-distance score for PixNav's LLM planner, text similarity for HOV-SG's LLM split; "
    "LOG-Nav's agent runs its rules backend.",
    "Learned skills: grid paths on each method's own map for fast marching, VLFM's PointNav policy and "
    "PixNav's pixel-goal transformer; LOG-Nav's local planner is the one trained here.",
    "Not run yet: ZSON and PSL (their policies are to be trained here by imitation); their rows show the "
    "paper's numbers only.",
)
"""Every stand-in the table's numbers depend on (its caption)."""


@dataclass(frozen=True)
class SimTableConfig:
    """What :func:`run_sim_table` runs."""

    methods: tuple = PEERS + ("lognav",)
    """Registered method names (:func:`lognav.baselines.available_methods`), in table order."""
    procedural_seeds: tuple = DEFAULT_EVAL_HOUSES
    """EVAL seeds of the procedural ``rows`` houses."""
    n_procthor: int = 10
    """The first shipped ProcTHOR houses (``data/procthor``)."""
    home_seeds: tuple = DEFAULT_EVAL_HOUSES
    """EVAL seeds of the procedural homes."""
    episodes_per_task: int = 4
    """Episodes per task per house (sampled once with the runner's fixed seed)."""
    tasks: tuple = TASKS
    """Tasks; each method runs those of them it takes."""
    map_width: int = 320
    """Exploration image width [px] of the prior map (LOG-Nav, HOV-SG)."""
    map_height: int = 240
    """Exploration image height [px] of the prior map."""
    field_steps: int | None = None
    """Training steps of the prior map's field; None: the paper's (smoke runs only: fewer)."""
    workers: int | None = None
    """Processes running houses at once (None: one per core)."""

    def __post_init__(self):
        for f, kind in (("methods", str), ("tasks", str), ("procedural_seeds", int), ("home_seeds", int)):
            value = getattr(self, f)
            if isinstance(value, (str, int)) or not all(isinstance(v, kind) for v in value):
                raise UsageError(f"SimTableConfig.{f} must be a list of {kind.__name__}, got {value!r}")
            object.__setattr__(self, f, tuple(value))
        for f in ("n_procthor", "episodes_per_task"):
            value = getattr(self, f)
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                raise UsageError(f"SimTableConfig.{f} must be a non-negative integer, got {value!r}")
        if self.episodes_per_task == 0:
            raise UsageError("SimTableConfig.episodes_per_task must be at least 1")
        unknown = [t for t in self.tasks if t not in TASKS]
        if unknown:
            raise UsageError(f"unknown tasks {unknown}; expected some of {TASKS}")
        for name in self.methods:
            get_method(name)  # an unregistered name fails here, naming the registered ones
        if not self.procedural_seeds and not self.n_procthor and not self.home_seeds:
            raise UsageError("the table has no houses: give procedural_seeds, n_procthor or home_seeds")


PROFILES = {
    "smoke": SimTableConfig(methods=("cow", "lognav"), procedural_seeds=(10000,), n_procthor=0, home_seeds=(),
                            episodes_per_task=1, tasks=("objectnav",), map_width=160, map_height=120, field_steps=40),
    "default": SimTableConfig(),
    "full": SimTableConfig(episodes_per_task=20),
}
"""Named configs: ``smoke`` for the tests, ``default`` for ``make paper``, ``full`` the paper's 20
episodes per task per house (for those with more machines)."""


def sim_table_config(profile: str = "default", profiles=None, **changes) -> SimTableConfig:
    """The config of ``profile`` (of ``profiles``, default :data:`PROFILES`) with ``changes`` (fields
    of :class:`SimTableConfig`; None values are ignored, so a notebook can pass its parameters as
    they are).

    Raises
    ------
    UsageError
        An unknown profile or field, or a value of the wrong type.
    """
    profiles = PROFILES if profiles is None else profiles
    if not isinstance(profile, str) or profile not in profiles:
        raise UsageError(f"unknown table profile {profile!r}; choose one of {', '.join(profiles)}")
    names = {f.name for f in fields(SimTableConfig)}
    bad = [k for k in changes if k not in names]
    if bad:
        raise UsageError(f"unknown table settings {bad}; the settings are {sorted(names)}")
    return replace(profiles[profile], **{k: v for k, v in changes.items() if v is not None})


def _file_digest(paths) -> str:
    h = hashlib.sha256()
    for p in sorted(paths):
        h.update(p.relative_to(REPO_ROOT).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def records_key(method: str, harness: HarnessConfig) -> str:
    """What a method's records depend on: the code its episodes import (the harness and the method's
    module, followed through their imports), the shipped weights and tables (``data/*.pt``,
    ``data/*.json``) and the harness config."""
    module = get_method(method).factory.__module__.split(".")
    roots = ("eval/harness.py", "/".join(module[1:]) + ".py")
    data = [p for p in (REPO_ROOT / "data").glob("*") if p.suffix in (".pt", ".json") and p.is_file()]
    blob = json.dumps({"code": _file_digest(imported_files(roots)), "data": _file_digest(data),
                       "harness": asdict(harness)}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _scene_digest(scene) -> str:
    from ..pipeline import scene_content

    return hashlib.sha256(json.dumps(scene_content(scene), sort_keys=True, default=str).encode()).hexdigest()[:12]


def _house_job(method: str, scene, records_path: str, harness: HarnessConfig, cache_dir) -> list[dict]:
    return run_method(method, scene, records_path, harness, cache_dir=cache_dir, progress=False)


def run_records(config: SimTableConfig, cache_dir=None, progress: bool = True, houses=None) -> list[dict]:
    """Every episode record of ``config`` (run or resumed), each with ``suite`` added.

    ``houses``: ``(suite, Scene)`` pairs to run instead of the config's suites (your own scenes).
    """
    from ..pipeline import in_processes

    if houses is None:
        found = house_suites(config.procedural_seeds, config.n_procthor, config.home_seeds)
        if not found:
            raise UsageError("no houses found for the table (is data/procthor missing?)")
        scenes = [(h.suite, h.load()) for h in found]
    else:
        scenes = list(houses)
        if not scenes:
            raise UsageError("no houses given for the table")
    root = cache_root(cache_dir).resolve()
    jobs, suites = [], []
    for method in config.methods:
        tasks = tuple(t for t in method_tasks(method) if t in config.tasks)
        if not tasks:
            continue
        harness = HarnessConfig(tasks=tasks, episodes_per_task=config.episodes_per_task, map_width=config.map_width,
                                map_height=config.map_height, field_steps=config.field_steps)
        folder = root / "tables" / "tab_sim" / f"{method}-{records_key(method, harness)}"
        for suite, scene in scenes:
            jobs.append((method, scene, str(folder / f"{scene.name}-{_scene_digest(scene)}.jsonl"), harness, str(root)))
            suites.append(suite)
    if not jobs:
        raise UsageError(f"none of the methods {list(config.methods)} takes any of the tasks {list(config.tasks)}; "
                         "give a task they take (lognav.baselines.get_method(name).tasks)")
    results = in_processes(_house_job, jobs, workers=config.workers, desc="tab_sim houses", progress=progress)
    records = []
    for suite, house_records in zip(suites, results):
        records += [{**r, "suite": suite} for r in house_records]
    return records


def summary_rows(records: list[dict], methods, tasks) -> list[dict]:
    """SR and SPL with 95% intervals per method, task and suite (and ``all`` suites pooled).

    Returns
    -------
    list of dict
        ``method``, ``suite``, ``task``, ``n``, ``sr``, ``sr_lo``, ``sr_hi``, ``spl``, ``spl_lo``,
        ``spl_hi``, ``cited`` False; no row where a method has no episode of that task and suite.
    """
    rows = []
    suites = sorted({r["suite"] for r in records})
    for method in methods:
        for task in tasks:
            mine = [r for r in records if r["method"] == method and r["task"] == task]
            for suite in suites + ["all"]:
                rs = mine if suite == "all" else [r for r in mine if r["suite"] == suite]
                if not rs:
                    continue
                succ = np.array([bool(r["success"]) for r in rs])
                spls = np.array([float(r["spl"]) for r in rs])
                lo, hi = wilson_interval(int(succ.sum()), len(rs))
                slo, shi = mean_interval(spls)
                rows.append({"method": method, "suite": suite, "task": task, "n": len(rs),
                             "sr": round(float(succ.mean()), 4), "sr_lo": round(lo, 4), "sr_hi": round(hi, 4),
                             "spl": round(float(spls.mean()), 4), "spl_lo": round(slo, 4), "spl_hi": round(shi, 4),
                             "cited": False})
    return rows


def cited_rows() -> list[dict]:
    """The paper's Table ``exp_sim`` in :func:`summary_rows`' shape (``suite`` ``"MP3D (paper)"``,
    ``cited`` True, no intervals)."""
    out = []
    for row in exp_sim_rows():
        for task in TASKS:
            if row[f"{task}_sr"] is None:
                continue
            out.append({"method": row["registry_name"], "suite": "MP3D (paper)", "task": task, "n": None,
                        "sr": row[f"{task}_sr"], "sr_lo": None, "sr_hi": None, "spl": row[f"{task}_spl"],
                        "spl_lo": None, "spl_hi": None, "cited": True})
    return out


def _cell(row: dict | None) -> str:
    if row is None:
        return "-"
    if row["cited"]:
        return f"{row['sr']:.3f} / {row['spl']:.3f}"
    return (f"{row['sr']:.3f} [{row['sr_lo']:.2f}, {row['sr_hi']:.2f}] / "
            f"{row['spl']:.3f} [{row['spl_lo']:.2f}, {row['spl_hi']:.2f}] (n={row['n']})")


def table_markdown(rows: list[dict], methods, tasks, suite: str = "all") -> str:
    """The table as the paper prints it: a row per method with ours (``suite``) and the paper's
    SR / SPL per task; ours with 95% intervals and episode counts."""
    names = {r["registry_name"]: r["method"] for r in exp_sim_rows()}
    ours = {(r["method"], r["task"]): r for r in rows if not r["cited"] and r["suite"] == suite}
    paper = {(r["method"], r["task"]): r for r in rows if r["cited"]}
    everyone = list(methods) + [m for m in names if m not in methods]
    head = "| method | " + " | ".join(f"{TASK_TITLES[t]} SR / SPL, ours | paper" for t in tasks) + " |"
    lines = [head, "|" + " --- |" * (1 + 2 * len(tasks))]
    for m in everyone:
        cells = []
        for t in tasks:
            cells += [_cell(ours.get((m, t))), _cell(paper.get((m, t)))]
        lines.append(f"| {names.get(m, m)} (`{m}`) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def caption(config: SimTableConfig, rows: list[dict], house_counts: dict) -> str:
    """What the table shows (``house_counts``: suite -> houses run) and every stand-in its numbers depend on."""
    n = {r["method"]: r["n"] for r in rows if not r["cited"] and r["suite"] == "all" and r["task"] == "objectnav"}
    suites = ", ".join(f"{v} {k}" for k, v in sorted(house_counts.items()))
    lines = [f"Table exp_sim, reproduced: SR / SPL on {sum(house_counts.values())} unseen houses ({suites}), "
             f"{config.episodes_per_task} episodes per task per house, the same episodes for every method (ObjectNav "
             f"episodes per method: {', '.join(f'{k} {v}' for k, v in n.items())}); 95% intervals in brackets (Wilson "
             "for SR, normal for SPL); SPL on the taut (any-angle) geodesic. The paper's numbers (MP3D, cited from its "
             "Table exp_sim) beside ours. Stand-ins:"]
    lines += [f"- {s}" for s in STAND_INS]
    return "\n".join(lines)


def _csv(rows: list[dict], columns) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


EPISODE_COLUMNS = ("method", "suite", "scene", "task", "episode_id", "goal", "success", "failure_cause", "p_end_correct",
                   "spl", "spl_grid", "path_length_m", "shortest_length_m", "frames", "outcome", "failure", "reason")


def run_sim_table(config: SimTableConfig | None = None, out_dir="paper_results", cache_dir=None,
                  progress: bool = True, name: str = "tab_sim", houses=None) -> dict:
    """Run (or resume) Table ``exp_sim`` and write ``NAME.csv``, ``NAME.md``, ``NAME_episodes.csv``, ``NAME.json``.

    Parameters
    ----------
    config : SimTableConfig, optional
        Default: the ``default`` profile.
    out_dir : path
    cache_dir : path, optional
        Cache root (maps, records).
    progress : bool
    name : str
        The files' stem.
    houses : list of (str, Scene), optional
        ``(suite, scene)`` pairs in place of the config's suites (your own houses).

    Returns
    -------
    dict
        ``rows`` (ours and the paper's), ``markdown``, ``per_suite`` (a table per suite), ``caption``, ``figures`` (flat
        ``{method}_{task}_sr`` / ``_spl`` / ``_n`` pooled), ``files``.
    """
    config = config or PROFILES["default"]
    t0 = time.perf_counter()
    records = run_records(config, cache_dir=cache_dir, progress=progress, houses=houses)
    rows = summary_rows(records, config.methods, config.tasks) + cited_rows()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    markdown = table_markdown(rows, config.methods, config.tasks)
    house_counts = {}
    for suite, scene in {(r["suite"], r["scene"]) for r in records}:
        house_counts[suite] = house_counts.get(suite, 0) + 1
    cap = caption(config, rows, house_counts)
    suites = sorted({r["suite"] for r in rows if not r["cited"] and r["suite"] != "all"})
    per_suite = "\n\n".join(f"### Suite: {s}\n\n" + table_markdown(rows, config.methods, config.tasks, s) for s in suites)
    files = {"csv": out / f"{name}.csv", "md": out / f"{name}.md", "episodes": out / f"{name}_episodes.csv",
             "json": out / f"{name}.json"}
    atomic_write_text(files["csv"], _csv(rows, list(rows[0])))
    atomic_write_text(files["md"], f"# Table exp_sim (reproduced)\n\n{cap}\n\n{markdown}\n\n{per_suite}\n")
    episodes = sorted(({**r, "goal": r.get("goal") or r.get("instruction")} for r in records),
                      key=lambda r: (config.methods.index(r["method"]), r["suite"], r["scene"], r["episode_id"]))
    atomic_write_text(files["episodes"], _csv(episodes, EPISODE_COLUMNS))
    figures = {}
    for r in rows:
        if not r["cited"] and r["suite"] == "all":
            for k in ("sr", "spl", "n"):
                figures[f"{r['method']}_{r['task']}_{k}"] = r[k]
    paper = {f"{r['method']}_{r['task']}_{k}": r[k] for r in rows if r["cited"] for k in ("sr", "spl")}
    seconds = round(time.perf_counter() - t0, 1)
    write_json(files["json"], {"artifact": "exp_sim", "figures": figures, "paper": paper, "rows": rows,
                               "provenance": provenance(asdict(config),
                                                        seeds={"procedural": list(config.procedural_seeds),
                                                               "homes": list(config.home_seeds)},
                                                        durations={"total": seconds})})
    return {"rows": rows, "markdown": markdown, "per_suite": per_suite, "caption": cap, "figures": figures,
            "files": {k: str(v) for k, v in files.items()}, "records": len(records), "seconds": seconds}


DISTANCE_BINS = (0.0, 3.0, 6.0, 9.0, 12.0, float("inf"))
"""Edges of the start-goal distance bins of Fig. ``ablation2`` [m] (the taut geodesic, SPL's ``l``)."""

GLOBAL_ABLATION_PROFILES = {
    "smoke": replace(PROFILES["smoke"], methods=("lognav", "lognav_no_global"), episodes_per_task=2),
    "default": replace(PROFILES["default"], methods=("lognav", "lognav_no_global")),
    "full": replace(PROFILES["full"], methods=("lognav", "lognav_no_global")),
}
"""Fig. ``ablation2``'s configs: LOG-Nav with and without global planning on tab_sim's episodes (the
``lognav`` records are shared with Table exp_sim: the same method, harness and houses)."""


def distance_rows(records: list[dict], methods, bins=DISTANCE_BINS) -> list[dict]:
    """SR and SPL with 95% intervals per method and start-goal distance bin (all tasks pooled).

    Returns
    -------
    list of dict
        ``method``, ``bin`` (``"3-6 m"``), ``lo_m``, ``hi_m``, ``n``, ``sr`` (+ ``_lo``/``_hi``),
        ``spl`` (+ ``_lo``/``_hi``); bins without episodes left out.
    """
    rows = []
    for method in methods:
        mine = [r for r in records if r["method"] == method]
        for lo, hi in zip(bins[:-1], bins[1:]):
            rs = [r for r in mine if lo <= float(r["shortest_length_m"]) < hi]
            if not rs:
                continue
            succ = np.array([bool(r["success"]) for r in rs])
            spls = np.array([float(r["spl"]) for r in rs])
            sr_lo, sr_hi = wilson_interval(int(succ.sum()), len(rs))
            spl_lo, spl_hi = mean_interval(spls)
            label = f"{lo:g}-{hi:g} m" if np.isfinite(hi) else f">= {lo:g} m"
            rows.append({"method": method, "bin": label, "lo_m": lo, "hi_m": hi if np.isfinite(hi) else None,
                         "n": len(rs), "sr": round(float(succ.mean()), 4), "sr_lo": round(sr_lo, 4),
                         "sr_hi": round(sr_hi, 4), "spl": round(float(spls.mean()), 4), "spl_lo": round(spl_lo, 4),
                         "spl_hi": round(spl_hi, 4)})
    return rows


def global_ablation_config(profile: str = "default", **changes) -> SimTableConfig:
    """:func:`sim_table_config` over :data:`GLOBAL_ABLATION_PROFILES`."""
    return sim_table_config(profile, GLOBAL_ABLATION_PROFILES, **changes)


def run_global_ablation(config: SimTableConfig | None = None, out_dir="paper_results", cache_dir=None,
                        progress: bool = True, name: str = "fig_ablation_global", houses=None,
                        bins=DISTANCE_BINS) -> dict:
    """Fig. ``ablation2``: SPL against start-goal distance with and without global planning.

    Runs (or resumes) ``config``'s methods (default :data:`GLOBAL_ABLATION_PROFILES` ``default``)
    on tab_sim's episodes and writes ``NAME.csv`` (a row per method and distance bin), ``NAME.md``
    and ``NAME.json``; the figure is drawn by :func:`lognav.viz.plot_distance_ablation`.

    Returns
    -------
    dict
        ``rows``, ``markdown``, ``caption``, ``figures`` (``{method}_{bin}_spl``...), ``files``.
    """
    config = config or GLOBAL_ABLATION_PROFILES["default"]
    t0 = time.perf_counter()
    records = run_records(config, cache_dir=cache_dir, progress=progress, houses=houses)
    rows = distance_rows(records, config.methods, bins)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    bins_seen = list(dict.fromkeys(r["bin"] for r in sorted(rows, key=lambda r: r["lo_m"])))
    cells = {(r["method"], r["bin"]): r for r in rows}
    lines = ["| distance | " + " | ".join(f"`{m}` SR / SPL (n)" for m in config.methods) + " |",
             "|" + " --- |" * (1 + len(config.methods))]
    for b in bins_seen:
        row = []
        for m in config.methods:
            r = cells.get((m, b))
            row.append("-" if r is None else f"{r['sr']:.3f} / {r['spl']:.3f} [{r['spl_lo']:.2f}, {r['spl_hi']:.2f}] "
                                             f"(n={r['n']})")
        lines.append(f"| {b} | " + " | ".join(row) + " |")
    markdown = "\n".join(lines)
    cap = ("Fig. ablation2, reproduced: SR / SPL (95% interval) of LOG-Nav with global planning (`lognav`) and "
           "without (`lognav_no_global`: p_end's approach point handed straight to the learned local planner, no "
           "route over G), binned by the start-goal taut geodesic, every task pooled, on Table exp_sim's episodes. "
           "The paper's figure prints no numbers (reference data: values None). Stand-ins as in Table exp_sim.")
    files = {"csv": out / f"{name}.csv", "md": out / f"{name}.md", "json": out / f"{name}.json"}
    atomic_write_text(files["csv"], _csv(rows, list(rows[0])) if rows else "")
    atomic_write_text(files["md"], f"# Fig. ablation2 (reproduced)\n\n{cap}\n\n{markdown}\n")
    figures = {f"{r['method']}_{r['bin'].replace(' ', '').replace('>=', 'ge')}_{k}": r[k]
               for r in rows for k in ("sr", "spl", "n")}
    seconds = round(time.perf_counter() - t0, 1)
    write_json(files["json"], {"artifact": "ablation2", "figures": figures, "rows": rows,
                               "provenance": provenance({**asdict(config), "bins": [b if np.isfinite(b) else None for b in bins]},
                                                        durations={"total": seconds})})
    return {"rows": rows, "markdown": markdown, "caption": cap, "figures": figures,
            "files": {k: str(v) for k, v in files.items()}, "records": len(records), "seconds": seconds}


__all__ = ["DISTANCE_BINS", "GLOBAL_ABLATION_PROFILES", "PEERS", "PROFILES", "distance_rows", "global_ablation_config", "run_global_ablation", "STAND_INS", "SimTableConfig", "caption", "cited_rows", "records_key", "run_records",
           "run_sim_table", "sim_table_config", "summary_rows", "table_markdown"]
