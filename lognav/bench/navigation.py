"""``lognav bench navigation``: SR and SPL of the whole system, task by task, beside its variants.

Variants, all in the same harness on the same episodes (:mod:`lognav.eval.runner`):

* ``lognav``: query -> global plan over G -> learned local planner -> executor, rules agent;
* ``oracle_goal``: the same with the true goal point and footprint (separates query errors from navigation);
* ``grid_local``: the query and plan of ``lognav``, the live-map grid planner in place of the
  learned one (the local-planning ablation's classical side).

Houses: the default EVAL procedural houses and the shipped ProcTHOR houses; ``lognav bench
navigation_homes`` runs the same on the realistic homes of the evaluation seeds
(:mod:`lognav.scenes.homes`) and writes ``navigation_homes.json``. Per-episode records
are appended under the cache (``navigation/<variant>-<key>/<house>-<scene digest>.jsonl``; the key
holds the runner config, the planner's and the image tower's weights and the source of navigation
and mapping) as they finish, so an
interrupted run resumes; the figures, per-house summaries and the records go to
``paper_results/bench/navigation.json``. The paper's MP3D numbers are shown beside ours as
reference data (a different dataset, simulator and perception: not comparable one to one).
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, replace
from pathlib import Path

from ..encoders import load_encoder
from ..eval.runner import RunnerConfig, read_records, run_house, summarize
from ..explore.frontier import ExplorationConfig
from ..io.cache import cache_root
from ..pipeline import in_processes, record_scenes, scene_content
from ..planning.local_planner import LocalPlanner
from ..provenance import code_digest, imported_files, provenance, write_json
from ..seeds import DEFAULT_EVAL_HOUSES
from ..eval.suites import house_suites

PAPER_MP3D = {"objectnav": {"sr": 0.856, "spl": 0.797}, "instancenav_text": {"sr": 0.786, "spl": 0.701},
              "instancenav_image": {"sr": 0.673, "spl": 0.582}}
"""LOG-Nav's reported MP3D results (the paper's Table 1), reference data only."""

VARIANTS = {
    "lognav": RunnerConfig(),
    "oracle_goal": RunnerConfig(oracle=True),
    "grid_local": RunnerConfig(planner="grid"),
}
"""Named runner configs (``dataclasses.replace`` of the default)."""

TARGETS = {"lognav_objectnav_sr": 0.90, "lognav_objectnav_spl": 0.80, "lognav_instancenav_text_sr": 0.85,
           "lognav_instancenav_image_sr": 0.80, "oracle_goal_all_sr": 0.97}
"""The issue's targets, reported beside the figures (met or missed, never hidden)."""


SUITES = (("procedural_", "procedural_"), ("procthor_", "procthor_"), ("homes_", "home_"))
"""(figure prefix, scene name prefix) of each house suite."""


def _houses(seeds, n_procthor: int, home_seeds=()) -> list:
    """``(name, loader)`` of each house (:func:`lognav.eval.suites.house_suites`)."""
    return [(h.name, h.load) for h in house_suites(seeds, n_procthor, home_seeds)]


def run(out_dir="paper_results/bench", seeds=DEFAULT_EVAL_HOUSES, n_procthor: int = 10, episodes_per_task: int = 20,
        variants=tuple(VARIANTS), cache_dir=None, progress: bool = True, home_seeds=(),
        output: str = "navigation.json") -> dict:
    """Run every variant on every house (resuming from the cached records) and write ``output``.

    ``seeds`` are procedural (``rows``) houses, ``n_procthor`` the first shipped ProcTHOR houses,
    ``home_seeds`` realistic homes; figures are pooled and per suite (``<variant>_<suite>_<task>_sr``)."""
    t_start = time.perf_counter()
    encoder = load_encoder()
    planner = LocalPlanner.load()
    houses = _houses(seeds, n_procthor, home_seeds)
    figures, per_house, all_records, durations = {}, {}, {}, {}
    # the houses not recorded yet, in parallel processes (then each house maps and drives in a process of its own)
    sizes = sorted({(VARIANTS[v].map_width, VARIANTS[v].map_height) for v in variants})
    scenes = [(name, load()) for name, load in houses]
    record_scenes([(scene, ExplorationConfig(width=w, height=h), 0) for w, h in sizes for _, scene in scenes],
                  cache_dir=cache_dir, progress=progress)
    root = cache_root(cache_dir).resolve()
    for variant in variants:
        cfg = replace(VARIANTS[variant], episodes_per_task=episodes_per_task)
        key = hashlib.sha256(json.dumps({"config": asdict(cfg), "weights": planner.metadata.get("weights_sha256"),
                                         "code": _navigation_digest(), "mapping_code": code_digest(),
                                         "encoder": _encoder_identity(encoder)},
                                        sort_keys=True, default=str).encode()).hexdigest()[:16]
        folder = root / "navigation" / f"{variant}-{key}"
        # keyed by the scene's content too: a generator change re-draws a house under its old name
        jobs = [(scene, folder / f"{name}-{scene_digest(scene)}.jsonl", cfg, root) for name, scene in scenes]
        t0 = time.perf_counter()
        # houses in parallel processes: a house's records do not depend on where it ran
        per_scene = in_processes(_run_house_job, jobs, desc=f"navigation ({variant})", progress=progress)
        records = []
        for (name, _), recs in zip(scenes, per_scene):
            for r in recs:
                r["house"] = name  # the suite's name (a ProcTHOR scene is named by its file: house_3)
            per_house.setdefault(variant, {})[name] = summarize(recs)
            records += recs
        durations[variant] = round(time.perf_counter() - t0, 1)
        all_records[variant] = records
        figures.update(suite_figures(variant, records))
    targets = {k: {"target": v, "ours": figures.get(k), "met": bool(figures.get(k, -1) >= v)} for k, v in TARGETS.items()
               if k in figures}
    causes = {v: summarize(rs).get("all", {}).get("failure_causes", {}) for v, rs in all_records.items()}
    payload = {"figures": figures, "targets": targets, "failure_causes": causes, "paper_mp3d": PAPER_MP3D,
               "per_house": per_house, "records": all_records,
               "provenance": provenance(config={"variants": {v: asdict(replace(VARIANTS[v], episodes_per_task=episodes_per_task))
                                                             for v in variants}, "planner": planner.metadata},
                                        seeds={"houses": [h for h, _ in houses]},
                                        durations={**durations, "total": round(time.perf_counter() - t_start, 1)})}
    write_json(Path(out_dir) / output, payload)
    return figures


def _run_house_job(scene, records_path, cfg: RunnerConfig, cache_dir) -> list[dict]:
    """:func:`lognav.eval.runner.run_house` in a worker process, with the package's encoder and planner."""
    planner = LocalPlanner.load() if cfg.planner == "learned" else None
    return run_house(scene, records_path, cfg, encoder=load_encoder(), planner=planner, cache_dir=cache_dir,
                     progress=False)


def suite_figures(variant: str, records: list[dict]) -> dict:
    """``<variant>_[<suite>_]<task>_{sr,spl,n}`` of episode records, pooled and per house suite
    (:data:`SUITES`, by the benchmark's house name, else the scene's; a suite without records is left out)."""
    figures = {}
    suites = [("", records)] + [(prefix, [r for r in records if r.get("house", r["scene"]).startswith(name)])
                                for prefix, name in SUITES]
    for suite, rs in suites:
        if suite and not rs:
            continue
        for task, s in summarize(rs).items():
            figures[f"{variant}_{suite}{task}_sr"] = s["sr"]
            figures[f"{variant}_{suite}{task}_spl"] = s["spl"]
            for key in ("sr_ring", "spl_ring"):  # the same stops under the success rule before view points
                if key in s:
                    figures[f"{variant}_{suite}{task}_{key}"] = s[key]
            figures[f"{variant}_{suite}{task}_n"] = s["n"]
    return figures


def scene_digest(scene) -> str:
    """Short sha256 of a scene's content (its JSON form, not where its file lies)."""
    return hashlib.sha256(json.dumps(scene_content(scene), sort_keys=True, default=str).encode()).hexdigest()[:12]


def _encoder_identity(encoder) -> dict:
    """The encoder's name and the sha256 of its weights file (records made with another tower are
    not reused)."""
    weights = getattr(encoder, "weights_path", None)
    digest = hashlib.sha256(Path(weights).read_bytes()).hexdigest() if weights and Path(weights).exists() else None
    return {"name": encoder.name, "weights_sha256": digest}


def _navigation_digest() -> str:
    """sha256 of the code an episode record depends on: every file the episode runner reaches
    through its imports (the agent, planning, evaluation, the query and its alternatives, and the
    mapping code too, which is keyed again on its own), so records made by older code are not reused."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in imported_files(("eval/runner.py",)):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


__all__ = ["run", "suite_figures", "SUITES", "VARIANTS", "TARGETS", "PAPER_MP3D", "read_records"]
