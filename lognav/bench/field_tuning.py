"""``lognav bench field_tuning``: the field's training choices compared on tuning houses.

Each tuning house (:data:`lognav.seeds.TUNE_HOUSE_SEEDS`; never an evaluation house) is explored
and observed once (:func:`lognav.memory.mapping.observe`); then the field is trained with each
variant of :data:`lognav.configs.FIELD_CONFIGS` named in :data:`VARIANTS` and its goals are scored
as in ``lognav bench query`` (:func:`lognav.eval.localization.evaluate_localization`). The
defaults of :class:`lognav.memory.field.FieldConfig` (balanced sampling, hash-table learning rate
1e-2) were chosen from these figures. Output: ``paper_results/bench/field_tuning.json``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..configs import FIELD_CONFIGS, get
from ..determinism import torch_threads
from ..encoders import load_encoder
from ..eval.localization import evaluate_localization
from ..explore.frontier import ExplorationConfig
from ..io.cache import cache_root
from ..io.recording import Recording
from ..memory.mapping import MappingConfig, bundle_from, observe, train_observations
from ..memory.query import GoalQuery
from ..pipeline import in_processes, record_scene, record_scenes
from ..provenance import provenance, write_json
from ..scenes.navigability import NavGrid
from ..scenes.procedural import generate_house
from ..seeds import TUNE_HOUSE_SEEDS

HOUSES = (9000, 9001)
"""Tuning houses compared."""
VARIANTS = ("default", "uniform_sampling", "grid_lr_1e-3", "uniform_grid_lr_1e-3")
"""Entries of :data:`lognav.configs.FIELD_CONFIGS` compared."""
TASKS = ("objectnav", "instancenav_text", "instancenav_image")


def _tune_house(seed: int, configs: dict, width: int, height: int, cache_dir) -> list[dict]:
    """Train every field config on one TUNE house's observations and score its goals; one row per config."""
    encoder = load_encoder()
    mapping = MappingConfig()
    scene = generate_house(seed)
    folder, _ = record_scene(scene, ExplorationConfig(width=width, height=height), seed=0, cache_dir=cache_dir,
                             progress=False)
    rows = []
    with torch_threads(1):  # as build_map trains (lognav.determinism)
        obs = observe(folder, encoder, mapping, progress=False)
        grid = NavGrid(scene)
        for name, cfg in configs.items():
            t0 = time.perf_counter()
            field, log = train_observations(obs, cfg, progress=False)
            seconds = time.perf_counter() - t0
            query = GoalQuery(bundle_from(obs, field, Recording(folder), encoder, mapping, {}, log), encoder)
            result = evaluate_localization(scene, query, grid, seed=seed)
            rows.append({"house": scene.name, "variant": name, "train_s": round(seconds, 1), "steps": log["steps"],
                         **{f"{t}_correct": sum(r["correct"] for r in result[t]["records"]) for t in TASKS},
                         **{f"{t}_goals": result[t]["n"] for t in TASKS}})
    return rows


def run(out_dir="paper_results/bench", houses=HOUSES, variants=VARIANTS, width: int = 320, height: int = 240,
        progress: bool = True, cache_dir=None) -> dict:
    """Train every variant on every house, score the goals, write ``field_tuning.json``.

    Returns
    -------
    dict
        ``<variant>_<task>_localization_rate`` pooled over the houses, and ``<variant>_train_s_mean``.
    """
    from dataclasses import asdict

    if not all(h in TUNE_HOUSE_SEEDS for h in houses):
        raise ValueError(f"field tuning takes tuning houses only ({TUNE_HOUSE_SEEDS}), got {list(houses)}")
    configs = {name: get(FIELD_CONFIGS, name) for name in variants}
    t_start = time.perf_counter()
    record_scenes([(generate_house(seed), ExplorationConfig(width=width, height=height), 0) for seed in houses],
                  cache_dir=cache_dir, progress=progress)  # the missing ones in parallel processes
    jobs = [(seed, configs, width, height, cache_root(cache_dir).resolve()) for seed in houses]
    # houses in parallel processes (every run on one torch thread: the same rows)
    per_house = in_processes(_tune_house, jobs, desc="field tuning", progress=progress)
    rows = [row for house_rows in per_house for row in house_rows]
    figures = {}
    for name in configs:
        sel = [r for r in rows if r["variant"] == name]
        for t in TASKS:
            n = sum(r[f"{t}_goals"] for r in sel)
            figures[f"{name}_{t}_localization_rate"] = sum(r[f"{t}_correct"] for r in sel) / n if n else float("nan")
        figures[f"{name}_train_s_mean"] = float(np.mean([r["train_s"] for r in sel]))
    figures = {k: round(float(v), 4) for k, v in figures.items()}
    payload = dict(figures)
    payload["runs"] = rows
    payload["provenance"] = provenance(
        config={"variants": {n: asdict(c) for n, c in configs.items()}, "width": width, "height": height},
        seeds={"houses": list(houses), "exploration_start": 0},
        durations={"total": round(time.perf_counter() - t_start, 1)})
    write_json(Path(out_dir) / "field_tuning.json", payload)
    return figures
