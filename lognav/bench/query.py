"""``lognav bench query``: goal localization on held-out houses, and query latency.

For each default evaluation house (never used for training or tuning, :mod:`lognav.seeds`) the
house is explored and mapped (cached by content), then every ObjectNav category, every unique
"{category} in the {room}" and an image of every goal-category instance is queried; ``p_end`` is
correct within 1.0 m of a correct instance (:mod:`lognav.eval.localization`). Absent concepts
must come back "not found". Latency is per query over P* resampled to 100k points.
Figures go to ``paper_results/bench/query.json``: the unprefixed rates are the procedural houses'
(as before the ProcTHOR houses were added); ``procthor_*`` are the same figures on the shipped
ProcTHOR houses (``n_procthor``), whose wall-mounted TVs and pictures are seen flat against a wall,
and ``homes_*`` on the realistic homes of the evaluation seeds (``home_seeds``, the suite of
``lognav bench navigation_homes``, whose maps it shares: same recording size, seed and mapping);
``*_by_category`` splits InstanceNav-text by the goal's category. ``*_correct_but_not_found_rate``
is the share of correctly localised goals that the not-found rule still flags.

``split="tune"`` runs the same on tuning houses (:data:`lognav.seeds.TUNE_HOUSE_SEEDS`) and writes
``query_tune.json`` with the threshold of the not-found rule (``QueryConfig.min_margin``) that
separates correctly localised text goals from absent concepts best
(:func:`lognav.eval.localization.choose_threshold`); the package default is that value.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..encoders import load_encoder
from ..eval.localization import choose_threshold, evaluate_localization
from ..explore.frontier import ExplorationConfig
from ..memory.mapping import MappingConfig, _config_dict
from ..memory.query import GoalQuery, QueryConfig
from ..pipeline import map_scene, map_scenes
from ..provenance import provenance, write_json
from ..scenes.navigability import NavGrid
from ..seeds import DEFAULT_EVAL_HOUSES, TUNE_HOUSE_SEEDS
from ..eval.suites import house_suites

TUNE_HOUSES = tuple(range(9000, 9006))
"""Tuning houses of ``split="tune"`` (from :data:`lognav.seeds.TUNE_HOUSE_SEEDS`)."""


DONOR_SEEDS = {"tune": (9100, 9101), "eval": (10100, 10101)}
"""Seeds of the houses whose objects stand for the categories a queried house lacks (absent image
goals), in the split's own range and apart from its queried houses."""


def absent_image_donors(split: str) -> list:
    """A realistic home and a rows house per donor seed of ``split``."""
    from ..scenes.generators import generate

    return [generate(seed, generator) for seed in DONOR_SEEDS[split] for generator in ("homes", "rows")]


def _share(flags) -> float:
    """Mean of booleans; NaN for none."""
    return float(np.mean(flags)) if len(flags) else float("nan")


def run(out_dir="paper_results/bench", houses=None, width: int = 320, height: int = 240,
        n_latency_points: int = 100_000, progress: bool = True, cache_dir=None, split: str = "eval",
        mapping=None, n_procthor: int = 10, home_seeds=()) -> dict:
    """Measure and write the query benchmark; returns the figures.

    Parameters
    ----------
    out_dir : path
    houses : sequence of int, optional
        Procedural house seeds (default: the split's houses).
    width, height : int [px]
        Recording size.
    n_latency_points : int
        Size of P* for the latency figures.
    split : {"eval", "tune"}
        ``tune`` also chooses the not-found threshold and writes ``query_tune.json``.
    mapping : MappingConfig, optional
    n_procthor : int
        Shipped ProcTHOR houses also queried (``split="eval"`` only; there is no ProcTHOR tuning set).
    home_seeds : sequence of int
        Realistic homes (:mod:`lognav.scenes.homes`) also queried (``split="eval"`` only: the
        tuning homes are the topology's and the encoders').
    """
    from copy import copy

    from tqdm import tqdm


    if split not in ("eval", "tune"):
        raise ValueError(f"split must be 'eval' or 'tune', got {split!r}")

    houses = list(houses if houses is not None else (DEFAULT_EVAL_HOUSES if split == "eval" else TUNE_HOUSES))
    if split == "tune" and not all(h in TUNE_HOUSE_SEEDS for h in houses):
        raise ValueError(f"split='tune' takes tuning houses only ({TUNE_HOUSE_SEEDS}), got {houses}")
    t_start = time.perf_counter()
    encoder = load_encoder()
    details = {}
    latencies = {"text": [], "image": [], "point": []}
    field_logs = {}
    if split == "tune" and len(home_seeds):
        raise ValueError("home_seeds are queried with split='eval' only")
    scenes = house_suites(houses, n_procthor if split == "eval" else 0, home_seeds)
    donors = absent_image_donors(split)
    set_of = {}
    loaded = [load() for *_, load in scenes]
    # the houses not recorded or mapped yet, in parallel processes; then each is loaded and queried here
    map_scenes([(scene, ExplorationConfig(width=width, height=height), mapping, 0) for scene in loaded],
               encoder=encoder, cache_dir=cache_dir, progress=progress)
    for (set_name, _, seed, _), scene in tqdm(list(zip(scenes, loaded)), desc=f"query bench ({split})",
                                              disable=not progress):
        set_of[scene.name] = set_name
        mapped = map_scene(scene, ExplorationConfig(width=width, height=height), mapping, encoder=encoder, seed=0,
                           cache_dir=cache_dir, progress=progress)
        log = mapped.bundle.metadata.get("field_log", {})
        field_logs[scene.name] = {"steps": log.get("steps"), "seconds": log.get("seconds"),
                                  "stopped_by": log.get("stopped_by"), "area_m2": round(float(scene.floor_area), 1)}
        query = GoalQuery(mapped.bundle, encoder)
        grid = NavGrid(scene)
        result = evaluate_localization(scene, query, grid, seed=seed, donors=donors)
        details[scene.name] = {k: {"rate": v["rate"], "n": v["n"]} for k, v in result.items()}
        details[scene.name]["records"] = {k: v["records"] for k, v in result.items()}
        # latency over 100k points
        big = copy(mapped.bundle)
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
    figures = {}
    by_category = {}
    for set_name in sorted(set(set_of.values())):
        sel = [d for name, d in details.items() if set_of[name] == set_name]
        prefix = "" if set_name == "procedural" else f"{set_name}_"
        for task in sel[0]["records"]:
            recs = [r for d in sel for r in d["records"][task]]
            if task in ("absent", "absent_image"):
                figures[f"{prefix}{task}_not_found_rate"] = _share([not r["found"] for r in recs])
            else:
                figures[f"{prefix}{task}_localization_rate"] = _share([r["correct"] for r in recs])
            figures[f"{prefix}{task}_goals"] = len(recs)
        text_records = [r for d in sel for task in ("objectnav", "instancenav_text") for r in d["records"][task]]
        image_records = [r for d in sel for r in d["records"]["instancenav_image"]]
        figures[f"{prefix}text_correct_but_not_found_rate"] = _share([not r["found"] for r in text_records if r["correct"]])
        figures[f"{prefix}image_correct_but_not_found_rate"] = _share([not r["found"] for r in image_records if r["correct"]])
        cats: dict = {}
        for d in sel:
            for r in d["records"]["instancenav_text"]:
                cats.setdefault(r["goal"].split(" in the ")[0].removeprefix("the "), []).append(r["correct"])
        by_category[set_name] = {c: {"rate": round(float(np.mean(v)), 4), "n": len(v)} for c, v in sorted(cats.items())}
    figures.update({f"query_{k}_latency_100k_ms": 1000 * float(np.median(v)) for k, v in latencies.items()})
    text_records = [r for name, d in details.items() if set_of[name] == "procedural"
                    for task in ("objectnav", "instancenav_text") for r in d["records"][task]]
    absent_records = [r for name, d in details.items() if set_of[name] == "procedural" for r in d["records"]["absent"]]
    tuning = None
    if split == "tune":

        threshold, accuracy = choose_threshold([r["margin"] for r in text_records if r["correct"]],
                                               [r["margin"] for r in absent_records])
        tuning = {"min_margin": round(threshold, 3), "balanced_accuracy": round(accuracy, 4),
                  "rule": "found iff margin >= min_margin; positives: correctly localised text goals; "
                          "negatives: absent concepts (lognav.eval.localization.ABSENT_CONCEPTS)"}
        image_pos = [r["confidence"] for name, d in details.items() if set_of[name] == "procedural"
                     for r in d["records"]["instancenav_image"] if r["correct"]]
        image_neg = [r["confidence"] for name, d in details.items() if set_of[name] == "procedural"
                     for r in d["records"]["absent_image"]]
        image_threshold, image_accuracy = choose_threshold(image_pos, image_neg)
        tuning.update(min_confidence_image=round(image_threshold, 3), image_balanced_accuracy=round(image_accuracy, 4),
                      image_rule="found iff confidence >= min_confidence_image; positives: correctly localised image "
                                 "goals; negatives: images of goal categories the house lacks and of nothing "
                                 "known (lognav.eval.localization.absent_image_goals)")
    figures = {k: round(float(v), 4) for k, v in figures.items()}
    payload = dict(figures)
    if tuning:
        payload["chosen"] = tuning
    payload["instancenav_text_by_category"] = by_category
    payload["field_training"] = field_logs
    payload["per_house"] = details
    from dataclasses import asdict

    payload["provenance"] = provenance(config={"width": width, "height": height, "houses": list(houses), "split": split,
                                               "n_procthor": n_procthor if split == "eval" else 0,
                                               "home_seeds": [int(h) for h in home_seeds],
                                               "mapping": _config_dict(mapping or MappingConfig()),
                                               "query": asdict(QueryConfig())},
                                       seeds={"houses": list(houses), "exploration_start": 0},
                                       durations={"total": round(time.perf_counter() - t_start, 1)})
    write_json(Path(out_dir) / ("query.json" if split == "eval" else "query_tune.json"), payload)
    return dict(figures, **({"chosen_min_margin": tuning["min_margin"]} if tuning else {}))
