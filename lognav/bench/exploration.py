"""``lognav bench exploration``: coverage, path length, frames and time of autonomous exploration.

Both policies (:data:`lognav.explore.frontier.POLICIES`) explore every default evaluation house
(:data:`lognav.seeds.DEFAULT_EVAL_HOUSES`) and a few shipped ProcTHOR houses from the same seeded
start; one row per (house, policy) goes to ``paper_results/bench/exploration.json`` with the
config and provenance. Nothing here tunes anything: the exploration defaults were chosen on
:data:`lognav.seeds.TUNE_HOUSE_SEEDS`.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..explore.frontier import POLICIES, ExplorationConfig, explore
from ..provenance import provenance, write_json
from ..scenes.navigability import NavGrid
from ..scenes.procedural import generate_house
from ..scenes.procthor import load_procthor, procthor_houses
from ..seeds import DEFAULT_EVAL_HOUSES, EPISODE_SEED


def houses(seeds=DEFAULT_EVAL_HOUSES, n_procthor: int = 3) -> list:
    """``(name, scene)`` pairs: the procedural houses of ``seeds``, then the first ProcTHOR houses."""
    out = [(f"procedural_{s}", lambda s=s: generate_house(s)) for s in seeds]
    if n_procthor:

        try:
            paths = procthor_houses()[:n_procthor]
        except FileNotFoundError:
            paths = []
        out += [(f"procthor_{p.stem}", lambda p=p: load_procthor(p)) for p in paths]
    return out


def run(out_dir="paper_results/bench", seeds=DEFAULT_EVAL_HOUSES, policies=POLICIES, width: int = 160,
        height: int = 120, n_procthor: int = 3, n_frames: int | None = None, progress: bool = True,
        config: ExplorationConfig | None = None) -> dict:
    """Explore the houses with each policy and write ``exploration.json``.

    Parameters
    ----------
    out_dir : path
        Folder of ``exploration.json``.
    seeds : sequence of int
        Procedural house seeds.
    policies : sequence of str
    width, height : int
        Camera resolution [px] (the map is built at 160 depth columns per frame either way).
    n_procthor : int
        How many shipped ProcTHOR houses to add (0: none; skipped when they are not installed).
    n_frames : int, optional
        Keyframe budget per run (the CLI's ``--frames``).
    config : ExplorationConfig, optional
        Base config; ``policy``, ``width``, ``height`` are set per run.

    Returns
    -------
    dict
        Flat ``figure -> number``: per policy the mean and minimum coverage, mean path length,
        frames and seconds over the procedural houses.
    """
    from tqdm import tqdm

    t_start = time.perf_counter()
    base = replace(config or ExplorationConfig(), width=width, height=height)
    if n_frames:
        base = replace(base, max_frames=int(n_frames))
    rows = []
    for name, make in tqdm(houses(seeds, n_procthor), desc="houses", disable=not progress):
        scene = make()
        grid = NavGrid(scene)
        for policy in policies:
            cfg = replace(base, policy=policy)
            result = explore(scene, cfg, seed=EPISODE_SEED, progress=False, grid=grid)
            row = result.summary()
            row.update(house=name, floor_area_m2=round(scene.floor_area, 1),
                       navigable_area_m2=round(grid.navigable_area, 1))
            rows.append(row)
    figures = {}
    for policy in policies:
        mine = [r for r in rows if r["policy"] == policy and r["house"].startswith("procedural_")]
        if not mine:
            continue
        cov = np.array([r["coverage"] for r in mine])
        figures[f"{policy}_coverage_mean"] = float(cov.mean())
        figures[f"{policy}_coverage_min"] = float(cov.min())
        figures[f"{policy}_houses_at_0.95"] = int((cov >= 0.95).sum())
        for key in ("path_length_m", "n_frames", "duration_s"):
            figures[f"{policy}_{key}_mean"] = float(np.mean([r[key] for r in mine]))
    figures = {k: round(v, 4) if isinstance(v, float) else v for k, v in figures.items()}
    payload = {"figures": figures, "runs": rows,
               "provenance": provenance(config=base.to_dict(), seeds={"houses": list(seeds), "start": EPISODE_SEED},
                                        durations={"total": round(time.perf_counter() - t_start, 1)})}
    write_json(Path(out_dir) / "exploration.json", payload)
    return figures
