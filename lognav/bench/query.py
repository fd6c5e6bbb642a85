"""``lognav bench query``: goal localization on held-out houses, and query latency.

For each default evaluation house (never used for training or tuning, :mod:`lognav.seeds`) the
house is explored and mapped (cached by content), then every ObjectNav category, every unique
"{category} in the {room}" and an image of every goal-category instance is queried; ``p_end`` is
correct within 1.0 m of a correct instance (:mod:`lognav.eval.localization`). Absent concepts
must come back "not found". Latency is per query over P* resampled to 100k points.
Figures go to ``paper_results/bench/query.json``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..provenance import provenance, write_json
from ..seeds import DEFAULT_EVAL_HOUSES


def run(out_dir="paper_results/bench", houses=DEFAULT_EVAL_HOUSES, width: int = 320, height: int = 240,
        n_latency_points: int = 100_000, progress: bool = True, cache_dir=None) -> dict:
    """Measure and write the query benchmark; returns the figures."""
    from copy import copy

    from ..encoders import load_encoder
    from ..eval.localization import evaluate_localization
    from ..explore.frontier import ExplorationConfig
    from ..memory.mapping import map_scene
    from ..memory.query import GoalQuery
    from ..scenes.procedural import generate_house
    from ..sim.navigability import NavGrid

    t_start = time.perf_counter()
    encoder = load_encoder()
    per_task: dict = {}
    details = {}
    latencies = {"text": [], "image": [], "point": []}
    for seed in houses:
        scene = generate_house(seed)
        mapped = map_scene(scene, ExplorationConfig(width=width, height=height), encoder=encoder, seed=0,
                           cache_dir=cache_dir, progress=progress)
        query = GoalQuery(mapped["bundle"], encoder)
        grid = NavGrid(scene)
        result = evaluate_localization(scene, query, grid, seed=seed)
        details[scene.name] = {k: {"rate": v["rate"], "n": v["n"]} for k, v in result.items()}
        details[scene.name]["records"] = {k: v["records"] for k, v in result.items()}
        for task, v in result.items():
            per_task.setdefault(task, []).extend([r["correct"] if task != "absent" else not r["found"] for r in v["records"]])
        # latency over 100k points
        big = copy(mapped["bundle"])
        rng = np.random.default_rng(0)
        big.points = big.points[rng.choice(len(big.points), n_latency_points, replace=len(big.points) < n_latency_points)]
        q100k = GoalQuery(big, encoder)
        image = np.zeros((64, 64, 3), np.uint8)
        for kind, call in (("text", lambda: q100k.text("chair")), ("image", lambda: q100k.image(image)),
                           ("point", lambda: q100k.point(big.points[0]))):
            t0 = time.perf_counter()
            try:
                call()
            except Exception:  # a point goal may be rejected; its latency still counts
                pass
            latencies[kind].append(time.perf_counter() - t0)
    figures = {f"{task}_localization_rate": float(np.mean(v)) for task, v in per_task.items() if task != "absent"}
    figures.update({f"{task}_goals": len(v) for task, v in per_task.items()})
    figures["absent_not_found_rate"] = float(np.mean(per_task["absent"]))
    figures.update({f"query_{k}_latency_100k_ms": 1000 * float(np.median(v)) for k, v in latencies.items()})
    figures = {k: round(float(v), 4) for k, v in figures.items()}
    payload = dict(figures)
    payload["per_house"] = details
    payload["provenance"] = provenance(config={"width": width, "height": height, "houses": list(houses)},
                                       seeds={"houses": list(houses)},
                                       durations={"total": round(time.perf_counter() - t_start, 1)})
    write_json(Path(out_dir) / "query.json", payload)
    return figures
