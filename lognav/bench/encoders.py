"""``lognav bench encoders``: zero-shot crop accuracy, image-goal retrieval and latency of an encoder.

Scores come from procedural houses of :data:`~lognav.seeds.EVAL_HOUSE_SEEDS` of both generators
(``rows``: the ``DEFAULT_EVAL_HOUSES`` and more; ``homes``: realistic homes with all of MP3D's
categories), which the image tower never saw in training or tuning:

* zero-shot accuracy: each instance crop is labelled with the nearest of the ``"a {category}"``
  caption embeddings (cosine) of every object category; accuracy over crops, and per category;
* instance top-1: an image-goal crop (a view 1-2 m from the instance, as InstanceNav image goals
  are made) retrieves, among the crops of all instances of its category in its house, a crop of
  the same instance (see :func:`lognav.encoders.train.instance_scores`);
* beyond the paper, zero-shot on unseen categories: a second tower trained exactly as the
  shipped one but with :data:`WITHHELD` categories kept out of training (their crops and captions,
  ``TrainConfig.withheld``; the frozen text tower still knows their names) labels the homes'
  crops of those categories, among all captions and among the withheld ones only, each beside its
  chance level. It is trained once and cached (``<cache>/encoders/towers/``);
* latency: wall time of ``encode_image`` per crop (one at a time and batched) and of
  ``encode_text`` per (uncached) text, on this machine.

Figures go to ``paper_results/bench/encoders.json`` as a flat ``figure -> number`` mapping plus
provenance: the ``rows`` houses' under the names they always had, the homes' prefixed ``homes_``,
the withheld tower's ``unseen_``.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from ..categories import OBJECT_CATEGORIES
from ..encoders import load_encoder
from ..encoders.crops import CropConfig, CropSet, load_crops
from ..encoders.train import ZERO_SHOT_WITHHELD, TrainConfig, instance_scores, zero_shot_scores
from ..io.cache import cache_dir as cache_folder
from ..provenance import code_digest, provenance, write_json
from ..seeds import DEFAULT_EVAL_HOUSES, EVAL_HOUSE_SEEDS, split_of

WITHHELD = ZERO_SHOT_WITHHELD


def _latency_ms(fn, items, repeats: int) -> float:
    fn(items)  # warm-up
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn(items)
    return (time.perf_counter() - t0) / repeats / len(items) * 1000.0


def withheld_tower(config: TrainConfig, cache_dir="default", progress: bool = True) -> tuple[Path, dict]:
    """Weights of a tower trained with ``config`` (``config.withheld`` non-empty), trained once
    and cached under ``<cache>/encoders/towers/<key>.pt`` beside its log.

    Returns
    -------
    weights : Path
    log : dict
        The training log (:func:`lognav.encoders.train.train`).
    """
    from ..encoders.train import train

    key = hashlib.sha1(json.dumps({"config": asdict(config), "code": code_digest()}, sort_keys=True,
                                  default=str).encode()).hexdigest()[:12]
    folder = cache_folder("encoders/towers")
    weights, log = folder / f"{key}.pt", folder / f"{key}.json"
    if weights.exists() and log.exists():
        return weights, json.loads(log.read_text())
    return weights, train(config, out=weights, log=log, cache_dir=cache_dir, progress=progress)


def _suite_figures(enc, crops: CropSet, goals: CropSet, prefix: str) -> dict:
    zs = zero_shot_scores(enc, crops)
    inst = instance_scores(enc, crops, goals)
    figures = {
        f"{prefix}zero_shot_accuracy": zs["accuracy"],
        f"{prefix}zero_shot_balanced_accuracy": zs["balanced_accuracy"],
        f"{prefix}zero_shot_chance": zs["chance"],
        f"{prefix}instance_top1": inst["top1"],
        f"{prefix}instance_chance_top1": inst["chance"],
        f"{prefix}instance_mean_candidates": inst["mean_candidates"],
        f"{prefix}n_crops": zs["n"],
        f"{prefix}n_instance_queries": inst["n_queries"],
    }
    for c in OBJECT_CATEGORIES:
        if c in zs["per_category"]:
            figures[f"{prefix}zero_shot_accuracy_{c.replace(' ', '_')}"] = zs["per_category"][c]
    for c, v in inst["per_category"].items():
        figures[f"{prefix}instance_top1_{c.replace(' ', '_')}"] = v
    return figures, zs["confusion"]


def run(out_dir="paper_results/bench", encoder=None, n_houses: int = 30, n_homes: int = 20, workers: int = 1,
        cache_dir="default", latency_repeats: int = 20, withheld=WITHHELD, withheld_overrides=None) -> dict:
    """Measure and write the encoder benchmark.

    Parameters
    ----------
    out_dir : path
        Folder of ``encoders.json``.
    encoder : str or Encoder, optional
        What to measure; the shipped ``"lit-sbert"`` by default.
    n_houses : int
        Evaluation houses: the first ``n_houses`` of ``EVAL_HOUSE_SEEDS`` (at least the ten
        ``DEFAULT_EVAL_HOUSES``), of the ``rows`` generator.
    n_homes : int
        Evaluation homes: the first ``n_homes`` of ``EVAL_HOUSE_SEEDS`` of the ``homes`` generator.
    workers : int
        Processes rendering crops.
    cache_dir : path, None or "default"
        Crop cache (``.cache/encoders/crops`` or ``$LOGNAV_CROP_CACHE`` by default; None: no cache).
    latency_repeats : int
        Repetitions of each latency measurement.
    withheld : sequence of str
        Categories of the zero-shot ablation's tower (empty: no ablation, nothing trained).
    withheld_overrides : dict, optional
        :class:`~lognav.encoders.train.TrainConfig` fields changed for that tower (the quick run
        trains a tiny one); by default it is trained exactly as the shipped tower.

    Returns
    -------
    dict
        The figures written.
    """
    t_start = time.perf_counter()
    enc = load_encoder(encoder)
    seeds = list(EVAL_HOUSE_SEEDS[:max(n_houses, len(DEFAULT_EVAL_HOUSES))])
    home_seeds = list(EVAL_HOUSE_SEEDS[:n_homes])
    assert all(split_of(s) == "eval" for s in seeds + home_seeds)
    cfg = CropConfig()
    home_cfg = CropConfig(generator="homes")
    crops = load_crops(seeds, cfg, cache_dir=cache_dir, workers=workers, desc="eval crops (rows)")
    goals = load_crops(seeds, cfg, cache_dir=cache_dir, workers=workers, desc="eval goal crops (rows)", kind="goal")
    home_crops = load_crops(home_seeds, home_cfg, cache_dir=cache_dir, workers=workers, desc="eval crops (homes)")
    home_goals = load_crops(home_seeds, home_cfg, cache_dir=cache_dir, workers=workers,
                            desc="eval goal crops (homes)", kind="goal")
    t_render = time.perf_counter() - t_start
    figures, confusion = _suite_figures(enc, crops, goals, "")
    default = np.isin(crops.house, DEFAULT_EVAL_HOUSES)
    zs_default = zero_shot_scores(enc, crops.subset(default))
    inst_default = instance_scores(enc, crops.subset(default), goals.subset(np.isin(goals.house, DEFAULT_EVAL_HOUSES)))
    figures["zero_shot_accuracy_default_houses"] = zs_default["accuracy"]
    figures["instance_top1_default_houses"] = inst_default["top1"]
    figures["n_houses"] = len(seeds)
    home_figures, home_confusion = _suite_figures(enc, home_crops, home_goals, "homes_")
    figures.update(home_figures)
    figures["homes_n_houses"] = len(home_seeds)
    t_unseen = time.perf_counter()
    unseen_log = None
    if withheld:
        from ..encoders.image_tower import LitSbertEncoder

        tower_cfg = replace(TrainConfig(), withheld=tuple(withheld), **(withheld_overrides or {}))
        weights, unseen_log = withheld_tower(tower_cfg, cache_dir=cache_dir)
        unseen_enc = LitSbertEncoder(weights=weights)
        everything = zero_shot_scores(unseen_enc, home_crops)
        among = zero_shot_scores(unseen_enc, home_crops, categories=list(withheld))
        seen = [c for c in OBJECT_CATEGORIES if c not in withheld]
        seen_only = zero_shot_scores(unseen_enc, home_crops, categories=seen)
        unseen_ids = [OBJECT_CATEGORIES.index(c) for c in withheld]
        conf = np.asarray(everything["confusion"])[unseen_ids]
        n_unseen = int(conf.sum())
        figures.update({
            "unseen_zero_shot_accuracy_all_captions": float(conf[:, unseen_ids].trace() / n_unseen) if n_unseen else float("nan"),
            "unseen_zero_shot_chance_all_captions": 1.0 / len(OBJECT_CATEGORIES),
            "unseen_zero_shot_accuracy_among_withheld": among["accuracy"],
            "unseen_zero_shot_balanced_accuracy_among_withheld": among["balanced_accuracy"],
            "unseen_zero_shot_chance_among_withheld": among["chance"],
            "unseen_seen_categories_accuracy": seen_only["accuracy"],
            "unseen_n_crops": n_unseen,
        })
        for c, v in among["per_category"].items():
            figures[f"unseen_zero_shot_accuracy_among_withheld_{c.replace(' ', '_')}"] = v
        for c, k, r in zip(withheld, unseen_ids, conf):
            if r.sum():
                figures[f"unseen_zero_shot_accuracy_all_captions_{c.replace(' ', '_')}"] = float(r[k] / r.sum())
    t_unseen = time.perf_counter() - t_unseen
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
                "confusion_rows_truth": {"categories": list(OBJECT_CATEGORIES), "counts": confusion},
                "homes_confusion_rows_truth": {"categories": list(OBJECT_CATEGORIES), "counts": home_confusion},
                "withheld": list(withheld),
                "withheld_tower": None if unseen_log is None else {
                    "config": unseen_log["config"], "weights_sha256": unseen_log["model"]["weights_sha256"],
                    "durations_s": unseen_log["durations_s"], "git_commit": unseen_log["provenance"]["git_commit"]}},
        seeds={"eval_houses": [seeds[0], seeds[-1]], "default_eval_houses": list(DEFAULT_EVAL_HOUSES),
               "eval_homes": [home_seeds[0], home_seeds[-1]] if home_seeds else []},
        durations={"render": round(t_render, 2), "withheld_tower": round(t_unseen, 2),
                   "total": round(time.perf_counter() - t_start, 2)},
    )
    write_json(Path(out_dir) / "encoders.json", payload)
    return figures
