"""``lognav bench encoders``: zero-shot crop accuracy, image-goal retrieval and latency of an encoder.

Scores come from procedural houses of :data:`~lognav.seeds.EVAL_HOUSE_SEEDS` (the
``DEFAULT_EVAL_HOUSES`` and more), which the image tower never saw in training or tuning:

* zero-shot accuracy: each instance crop is labelled with the nearest of the ten
  ``"a {category}"`` caption embeddings (cosine); accuracy over crops, and per category;
* instance top-1: an image-goal crop (a view 1-2 m from the instance, as InstanceNav image goals
  are made) retrieves, among the crops of all instances of its category in its house, a crop of
  the same instance (see :func:`lognav.encoders.train.instance_scores`);
* latency: wall time of ``encode_image`` per crop (one at a time and batched) and of
  ``encode_text`` per (uncached) text, on this machine.

Figures go to ``paper_results/bench/encoders.json`` as a flat ``figure -> number`` mapping plus
provenance.
"""

from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..categories import OBJECT_CATEGORIES
from ..encoders import load_encoder
from ..encoders.crops import CropConfig, load_crops
from ..encoders.train import instance_scores, zero_shot_scores
from ..provenance import provenance, write_json
from ..seeds import DEFAULT_EVAL_HOUSES, EVAL_HOUSE_SEEDS, split_of


def _latency_ms(fn, items, repeats: int) -> float:
    fn(items)  # warm-up
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn(items)
    return (time.perf_counter() - t0) / repeats / len(items) * 1000.0


def run(out_dir="paper_results/bench", encoder=None, n_houses: int = 30, workers: int = 1,
        cache_dir="default", latency_repeats: int = 20) -> dict:
    """Measure and write the encoder benchmark.

    Parameters
    ----------
    out_dir : path
        Folder of ``encoders.json``.
    encoder : str or Encoder, optional
        What to measure; the shipped ``"lit-sbert"`` by default.
    n_houses : int
        Evaluation houses: the first ``n_houses`` of ``EVAL_HOUSE_SEEDS`` (at least the ten
        ``DEFAULT_EVAL_HOUSES``).
    workers : int
        Processes rendering crops.
    cache_dir : path, None or "default"
        Crop cache (``.cache/encoders/crops`` or ``$LOGNAV_CROP_CACHE`` by default; None: no cache).
    latency_repeats : int
        Repetitions of each latency measurement.

    Returns
    -------
    dict
        The figures written.
    """
    t_start = time.perf_counter()
    enc = load_encoder(encoder)
    seeds = list(EVAL_HOUSE_SEEDS[:max(n_houses, len(DEFAULT_EVAL_HOUSES))])
    assert all(split_of(s) == "eval" for s in seeds)
    cfg = CropConfig()
    crops = load_crops(seeds, cfg, cache_dir=cache_dir, workers=workers, desc="eval crops")
    goals = load_crops(seeds, cfg, cache_dir=cache_dir, workers=workers, desc="eval goal crops", kind="goal")
    t_render = time.perf_counter() - t_start
    zs = zero_shot_scores(enc, crops)
    inst = instance_scores(enc, crops, goals)
    default = np.isin(crops.house, DEFAULT_EVAL_HOUSES)
    zs_default = zero_shot_scores(enc, crops.subset(default))
    inst_default = instance_scores(enc, crops.subset(default), goals.subset(np.isin(goals.house, DEFAULT_EVAL_HOUSES)))
    figures = {
        "zero_shot_accuracy": zs["accuracy"],
        "zero_shot_balanced_accuracy": zs["balanced_accuracy"],
        "instance_top1": inst["top1"],
        "instance_chance_top1": inst["chance"],
        "instance_mean_candidates": inst["mean_candidates"],
        "zero_shot_accuracy_default_houses": zs_default["accuracy"],
        "instance_top1_default_houses": inst_default["top1"],
        "n_crops": zs["n"],
        "n_instance_queries": inst["n_queries"],
        "n_houses": len(seeds),
    }
    for c in OBJECT_CATEGORIES:
        if c in zs["per_category"]:
            figures[f"zero_shot_accuracy_{c.replace(' ', '_')}"] = zs["per_category"][c]
    for c, v in inst["per_category"].items():
        figures[f"instance_top1_{c.replace(' ', '_')}"] = v
    # latency on this machine: image crops one by one and in batches, uncached texts
    sample = list(crops.images[:64])
    figures["encode_image_ms_per_crop_batch1"] = _latency_ms(lambda ims: [enc.encode_image([im]) for im in ims],
                                                             sample[:16], max(1, latency_repeats // 4))
    figures["encode_image_ms_per_crop_batch64"] = _latency_ms(enc.encode_image, sample, latency_repeats)
    fresh = iter(range(10**9))
    figures["encode_text_ms_per_text_batch1"] = _latency_ms(
        lambda ts: [enc.encode_text([f"{t} {next(fresh)}"]) for t in ts], ["a chair in the kitchen"] * 16,
        max(1, latency_repeats // 4))
    if hasattr(enc, "weights_size_bytes"):
        figures["image_tower_megabytes"] = enc.weights_size_bytes() / 2**20
    figures = {k: round(float(v), 4) for k, v in figures.items()}
    payload = dict(figures)
    import torch

    payload["provenance"] = provenance(
        config={"encoder": enc.name, "crops": asdict(cfg), "torch_threads": torch.get_num_threads(),
                "weights_meta": getattr(enc, "meta", {}).get("seeds", {}),
                "confusion_rows_truth": {"categories": list(OBJECT_CATEGORIES), "counts": zs["confusion"]}},
        seeds={"eval_houses": [seeds[0], seeds[-1]], "default_eval_houses": list(DEFAULT_EVAL_HOUSES)},
        durations={"render": round(t_render, 2), "total": round(time.perf_counter() - t_start, 2)},
    )
    write_json(Path(out_dir) / "encoders.json", payload)
    return figures
