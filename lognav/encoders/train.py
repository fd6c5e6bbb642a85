"""Training the image tower (LiT-style) against the frozen Sentence-BERT text tower.

Command: ``python -m lognav.encoders.train`` (also ``lognav train image-tower``) writes
``data/image_tower.pt`` and ``data/image_tower_log.json``.

Data: instance crops (:mod:`lognav.encoders.crops`) of procedural houses of both generators
(``rows``, the old one, and ``homes``, which alone has the rest of MP3D's categories) drawn from
:data:`~lognav.seeds.TRAIN_HOUSE_SEEDS` only. The epoch kept is chosen on
:data:`~lognav.seeds.TUNE_HOUSE_SEEDS` houses; final scores are reported on
:data:`~lognav.seeds.EVAL_HOUSE_SEEDS` houses, which training never sees.

Loss (per batch of ``P`` instances x 2 crops of each):

* caption term -- LiT with a frozen text tower over a closed caption vocabulary: cross-entropy of
  ``scale * <image embedding, text embedding>`` over the ``"a {category}"`` captions
  (class-balanced), plus ``room_caption_weight`` x the same over the
  ``"a {category} in the {room}"`` captions (category x :data:`~lognav.categories.REGION_TYPES`); ``scale`` is CLIP's learnable temperature
  (initialised at 1/0.07, clamped at 100). Classifying against the fixed caption set is
  Topo-Field's same-label masking taken to the limit: two crops with one caption are never
  negatives of each other.
* instance term -- ``instance_weight`` x InfoNCE (NT-Xent, temperature ``instance_temperature``)
  between the two crops of each instance, on the separate instance head; batches are filled
  house by house so that objects of one category in one house are each other's negatives.

Augmentations: random zoom/shift and horizontal flip per crop; colour (channel permutation,
grey, brightness, contrast) drawn per *instance*, the same for both of its crops, so the caption
head learns shape (colour is no cue by design) while the instance head may still use colour.

Evaluation (:func:`zero_shot_scores`, :func:`instance_scores`): zero-shot accuracy of crops over
the ``"a {category}"`` captions; image-goal retrieval top-1 -- the crop of an image-goal view
of an instance (:func:`lognav.encoders.crops.house_goal_crops`) against the crops of every
instance of its category in its house, the instance scoring the best cosine of its crops winning.
"""

from __future__ import annotations

import copy
import hashlib
import json
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from ..categories import OBJECT_CATEGORIES, REGION_TYPES
from ..provenance import provenance, write_json
from ..seeds import EVAL_HOUSE_SEEDS, TRAIN_HOUSE_SEEDS, TUNE_HOUSE_SEEDS, split_of
from .crops import CropConfig, CropSet, caption, category_captions, load_crops, room_captions
from .image_tower import (
    DEFAULT_WEIGHTS,
    LitSbertEncoder,
    TowerConfig,
    build_tower,
    save_tower,
)
from .text import encode_text

DEFAULT_LOG = DEFAULT_WEIGHTS.with_name("image_tower_log.json")
ZERO_SHOT_WITHHELD: tuple[str, ...] = ("stool", "bathtub", "fireplace", "clothes")
"""Categories the zero-shot ablation's tower never sees (``TrainConfig.withheld``, scored by
``lognav bench encoders``): none is an ObjectNav goal, each has a distinct shape and a plain
English name the text tower knows."""
MAX_WEIGHTS_BYTES = 20 * 1024 * 1024
"""The shipped weights must stay under 20 MB."""


@dataclass(frozen=True)
class TrainConfig:
    """Everything that determines the trained tower (the paper-default run)."""

    generators: tuple = ("rows", "homes")
    """House generators the crops come from (:data:`lognav.scenes.generators.GENERATORS`); each
    gives the house counts below. Only ``homes`` places the rest of MP3D's categories."""
    train_houses: int = 160
    """Houses per generator used for training: the first ones of ``TRAIN_HOUSE_SEEDS``."""
    tune_houses: int = 16
    """Houses per generator for choosing the epoch kept: the first ones of ``TUNE_HOUSE_SEEDS``."""
    eval_houses: int = 20
    """Houses per generator for the final scores in the log: the first ones of
    ``EVAL_HOUSE_SEEDS`` (these include ``DEFAULT_EVAL_HOUSES``)."""
    withheld: tuple = ()
    """Categories kept out of training and epoch selection altogether (their crops dropped, their
    captions out of the softmax): the zero-shot ablation's tower, scored on them by
    ``lognav bench encoders``. Empty for the shipped tower."""
    crops: CropConfig = field(default_factory=CropConfig)
    """How crops are rendered."""
    tower: TowerConfig = field(default_factory=TowerConfig)
    """Architecture."""
    epochs: int = 12
    """Passes over the training instances (two crops of each instance per pass)."""
    instances_per_batch: int = 64
    """Instances per batch; the batch holds two crops of each [crops = 2 x this]."""
    lr: float = 2e-3
    """Peak AdamW learning rate (linear warm-up over the first epoch, cosine decay to 0)."""
    weight_decay: float = 0.02
    """AdamW weight decay (conv and linear weights only)."""
    scale_lr_factor: float = 25.0
    """The logit scale learns this many times faster than the weights: the caption embeddings
    are close to each other (cosine 0.2-0.6), so the scale must rise well above its 1/0.07 start
    for the softmax to separate them."""
    room_caption_weight: float = 0.5
    """Weight of the "a {category} in the {room}" caption term."""
    instance_weight: float = 0.5
    """Weight of the instance-discrimination term."""
    instance_temperature: float = 0.1
    """Temperature of the instance InfoNCE."""
    class_balance: float = 0.5
    """Category weights of the caption term are (mean count / count) ** this (0: none)."""
    zoom: tuple = (0.8, 1.15)
    """Range of the random zoom factor (<1 crops in, >1 shows more border) of the crop."""
    shift: float = 0.1
    """Largest random shift of the crop, as a fraction of its side."""
    p_permute: float = 0.5
    """Probability of a random colour-channel permutation (per instance)."""
    p_gray: float = 0.15
    """Probability of turning an instance's crops grey."""
    brightness: float = 0.25
    """Brightness factor drawn from 1 +- this (per instance)."""
    contrast: float = 0.2
    """Contrast factor drawn from 1 +- this (per instance)."""
    seed: int = 0
    """Seed of initialisation, batch order and augmentations."""
    threads: int = 2
    """Torch threads (results are reproducible for a given value)."""
    workers: int = 2
    """Processes rendering crops (results do not depend on it)."""

    def seeds(self) -> dict:
        """House seeds of the three splits (per generator)."""
        return {"train": list(TRAIN_HOUSE_SEEDS[:self.train_houses]),
                "tune": list(TUNE_HOUSE_SEEDS[:self.tune_houses]),
                "eval": list(EVAL_HOUSE_SEEDS[:self.eval_houses])}


def check_split(seeds, split: str) -> None:
    """Raise ValueError unless every seed belongs to ``split`` (see :mod:`lognav.seeds`)."""
    bad = [int(s) for s in seeds if split_of(int(s)) != split]
    if bad:
        raise ValueError(f"house seeds {bad[:5]} are not {split} seeds (lognav.seeds); refusing to mix splits")


# -- evaluation --------------------------------------------------------------------------------------
def zero_shot_scores(encoder, crops: CropSet, categories=None) -> dict:
    """Zero-shot category accuracy of crops over the ``"a {category}"`` captions.

    Parameters
    ----------
    encoder : Encoder
    crops : CropSet
    categories : sequence of str, optional
        The captions competing (default: all of :data:`OBJECT_CATEGORIES`); crops of other
        categories are left out. ``chance`` is ``1 / len(categories)``.

    Returns
    -------
    dict
        ``accuracy`` (over crops), ``balanced_accuracy`` (mean over categories present),
        ``per_category`` (category -> accuracy), ``confusion`` (k x k counts over ``categories``,
        rows = truth), ``categories``, ``chance``, ``n``.
    """
    names = list(OBJECT_CATEGORIES if categories is None else categories)
    cat_ids = np.array([OBJECT_CATEGORIES.index(c) for c in names])
    keep = np.isin(crops.category, cat_ids)
    position = {int(c): i for i, c in enumerate(cat_ids)}
    truth = np.array([position[int(c)] for c in crops.category[keep]], dtype=int)
    k = len(names)
    confusion = np.zeros((k, k), int)
    if keep.any():
        text = encoder.encode_text([caption(c) for c in names])
        emb = encoder.encode_image([im for im, kp in zip(crops.images, keep) if kp])
        pred = np.argmax(emb @ text.T, axis=1)
        np.add.at(confusion, (truth, pred), 1)
    per = {names[c]: float(confusion[c, c] / confusion[c].sum()) for c in range(k) if confusion[c].sum()}
    n = int(keep.sum())
    return {"accuracy": float(np.trace(confusion) / n) if n else float("nan"),
            "balanced_accuracy": float(np.mean(list(per.values()))) if per else float("nan"),
            "per_category": per, "confusion": confusion.tolist(), "categories": names,
            "chance": 1.0 / k, "n": n}


def instance_scores(encoder, gallery: CropSet, queries: CropSet) -> dict:
    """Image-goal retrieval: does a goal-view crop find its own instance among its category?

    For each query, the candidates are the instances of its category in its house that have
    gallery crops (queries with fewer than two candidates are skipped); a candidate's score is
    the best cosine between the query and its crops. Uses ``encode_image_instance`` when the
    encoder has it, else ``encode_image``.

    Parameters
    ----------
    encoder : Encoder
    gallery : CropSet
        Crops from views aimed at the objects (:func:`~lognav.encoders.crops.house_crops`).
    queries : CropSet
        Image-goal crops (:func:`~lognav.encoders.crops.house_goal_crops`).

    Returns
    -------
    dict
        ``top1``, ``n_queries``, ``mean_candidates``, ``chance`` (mean 1 / candidates),
        ``per_category`` top-1.
    """
    fn = getattr(encoder, "encode_image_instance", None) or encoder.encode_image
    g_emb = fn(list(gallery.images))
    q_emb = fn(list(queries.images))
    g_key = gallery.instance_key
    hits, cands, per = [], [], {}
    for i in range(len(queries)):
        same = (gallery.house == queries.house[i]) & (gallery.category == queries.category[i])
        keys = np.unique(g_key[same])
        own = queries.instance_key[i]
        if len(keys) < 2 or own not in keys:
            continue
        sims = g_emb[same] @ q_emb[i]
        best = {k: sims[g_key[same] == k].max() for k in keys}
        hit = max(best, key=best.get) == own
        hits.append(hit)
        cands.append(len(keys))
        per.setdefault(OBJECT_CATEGORIES[queries.category[i]], []).append(hit)
    return {"top1": float(np.mean(hits)) if hits else float("nan"), "n_queries": len(hits),
            "mean_candidates": float(np.mean(cands)) if cands else float("nan"),
            "chance": float(np.mean(1.0 / np.array(cands))) if cands else float("nan"),
            "per_category": {c: float(np.mean(v)) for c, v in sorted(per.items())}}


def evaluate(encoder, crops: CropSet, goals: CropSet, categories=None) -> dict:
    """Both scores on one split: ``{"zero_shot": ..., "instance": ...}`` (``categories``: see
    :func:`zero_shot_scores`)."""
    return {"zero_shot": zero_shot_scores(encoder, crops, categories),
            "instance": instance_scores(encoder, crops, goals)}


def selection_score(scores: dict) -> float:
    """What the kept epoch maximises on TUNE houses: mean of balanced zero-shot accuracy and
    instance top-1."""
    return 0.5 * (scores["zero_shot"]["balanced_accuracy"] + scores["instance"]["top1"])


# -- training ---------------------------------------------------------------------------------------
def _caption_targets(crops: CropSet) -> np.ndarray:
    """Index into :func:`room_captions` of each crop (-1 where the room is unknown)."""
    return np.where(crops.room >= 0, crops.category * len(REGION_TYPES) + crops.room, -1)


def seen_categories(config: "TrainConfig") -> list[str]:
    """The categories a tower trained with ``config`` learns (all but ``config.withheld``)."""
    unknown = [c for c in config.withheld if c not in OBJECT_CATEGORIES]
    if unknown:
        raise ValueError(f"withheld categories {unknown} are not object categories")
    return [c for c in OBJECT_CATEGORIES if c not in config.withheld]


def without_withheld(crops: CropSet, config: "TrainConfig") -> CropSet:
    """``crops`` less those of ``config.withheld`` categories."""
    banned = [OBJECT_CATEGORIES.index(c) for c in config.withheld]
    return crops.subset(~np.isin(crops.category, banned)) if banned else crops


def _batches(crops: CropSet, per_batch: int, rng: np.random.Generator) -> list[np.ndarray]:
    """One epoch: (2P,) crop indices per batch, crops 2i and 2i+1 of one instance, house by house."""
    keys = crops.instance_key
    order = np.argsort(keys, kind="stable")
    uniq, start = np.unique(keys[order], return_index=True)
    groups = np.split(order, start[1:])
    house_of = uniq // 100_000
    pairs = []
    for h in rng.permutation(np.unique(house_of)):
        for g in rng.permutation(np.flatnonzero(house_of == h)):
            idx = groups[g]
            pairs.append(rng.choice(idx, 2, replace=len(idx) < 2))
    batches = [np.concatenate(pairs[i:i + per_batch]) for i in range(0, len(pairs), per_batch)]
    if len(batches) > 1 and len(batches[-1]) < per_batch:  # a short last batch has too few negatives
        batches = batches[:-1]
    return batches


def _resized(images: np.ndarray, size: int) -> np.ndarray:
    """(n, size, size, 3) uint8: crops resized as the encoder resizes them at run time."""
    if images.shape[1:3] == (size, size):
        return images
    from PIL import Image

    # the same PIL resize as lognav.encoders.image_tower.to_tensor
    return np.stack([np.asarray(Image.fromarray(im).resize((size, size), Image.BILINEAR)) for im in images])


def _augment(x, cfg: TrainConfig, gen):
    """Augment a batch ``x``: (2P, 3, s, s) float in [0, 1], pairs adjacent. Colour per pair."""
    import torch
    import torch.nn.functional as F

    n = x.shape[0]
    p = n // 2
    # geometry, per crop
    zoom = torch.empty(n).uniform_(cfg.zoom[0], cfg.zoom[1], generator=gen)
    shift = (torch.rand(n, 2, generator=gen) * 2 - 1) * cfg.shift * 2  # [-1, 1] grid units = half a side
    flip = torch.where(torch.rand(n, generator=gen) < 0.5, -1.0, 1.0)
    theta = torch.zeros(n, 2, 3)
    theta[:, 0, 0] = zoom * flip
    theta[:, 1, 1] = zoom
    theta[:, :, 2] = shift
    grid = F.affine_grid(theta, list(x.shape), align_corners=False)
    x = F.grid_sample(x, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
    # colour, per instance (both crops alike)
    perms = torch.tensor([[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]])
    pick = torch.randint(1, 6, (p,), generator=gen)
    pick = torch.where(torch.rand(p, generator=gen) < cfg.p_permute, pick, torch.zeros_like(pick))
    mix = torch.eye(3)[perms[pick]]  # (p, 3, 3) permutation matrices
    gray = torch.rand(p, generator=gen) < cfg.p_gray
    mix[gray] = torch.tensor([[0.299, 0.587, 0.114]] * 3)
    bright = 1 + (torch.rand(p, generator=gen) * 2 - 1) * cfg.brightness
    contrast = 1 + (torch.rand(p, generator=gen) * 2 - 1) * cfg.contrast
    mix, bright, contrast = (t.repeat_interleave(2, 0) for t in (mix, bright, contrast))
    x = torch.einsum("bij,bjhw->bihw", mix, x)
    mean = x.mean((1, 2, 3), keepdim=True)
    x = ((x - mean) * contrast[:, None, None, None] + mean) * bright[:, None, None, None]
    return x.clamp(0.0, 1.0)


def fit(train: CropSet, config: TrainConfig, tune: tuple[CropSet, CropSet] | None = None,
        progress: bool = True) -> tuple:
    """Train a tower on crops.

    Parameters
    ----------
    train : CropSet
    config : TrainConfig
    tune : (crops, goal crops), optional
        Scored after every epoch; the best epoch (:func:`selection_score`) is kept. Without it,
        the last epoch is kept.
    progress : bool

    Returns
    -------
    model : torch.nn.Module
        Eval mode.
    history : list of dict
        Per-epoch losses, logit scale, tune scores, duration [s].
    """
    import torch
    import torch.nn.functional as F
    from tqdm import tqdm


    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    gen = torch.Generator().manual_seed(config.seed)
    model = build_tower(config.tower)
    # withheld categories' captions never compete: to the tower they do not exist
    seen = np.array([OBJECT_CATEGORIES.index(c) for c in seen_categories(config)])
    train = without_withheld(train, config)
    remap = np.full(len(OBJECT_CATEGORIES), -1)
    remap[seen] = np.arange(len(seen))
    text_cat = torch.from_numpy(encode_text([category_captions()[k] for k in seen]))
    room_ids = np.array([k * len(REGION_TYPES) + r for k in seen for r in range(len(REGION_TYPES))])
    text_room = torch.from_numpy(encode_text([room_captions()[i] for i in room_ids]))
    counts = np.bincount(remap[train.category], minlength=len(seen)).astype(float)
    weights = np.where(counts > 0, (counts[counts > 0].mean() / np.maximum(counts, 1)) ** config.class_balance, 0.0)
    weights = torch.tensor(weights, dtype=torch.float32)
    decay = [p for n, p in model.named_parameters() if p.ndim > 1]
    other = [p for n, p in model.named_parameters() if p.ndim <= 1 and n != "logit_scale"]
    opt = torch.optim.AdamW([{"params": decay, "weight_decay": config.weight_decay, "lr_factor": 1.0},
                             {"params": other, "weight_decay": 0.0, "lr_factor": 1.0},
                             {"params": [model.logit_scale], "weight_decay": 0.0, "lr_factor": config.scale_lr_factor}],
                            lr=config.lr)
    model = model.to(memory_format=torch.channels_last)  # faster convolutions on the CPU
    images = torch.from_numpy(_resized(train.images, config.tower.input_size))  # uint8, converted per batch
    category = torch.from_numpy(remap[train.category].astype(np.int64))
    room_remap = np.full(len(room_captions()), -1)
    room_remap[room_ids] = np.arange(len(room_ids))
    targets = _caption_targets(train)
    room_target = torch.from_numpy(np.where(targets >= 0, room_remap[targets], -1).astype(np.int64))
    steps_per_epoch = len(_batches(train, config.instances_per_batch, np.random.default_rng(0)))
    total = max(1, steps_per_epoch * config.epochs)
    warm = max(1, steps_per_epoch)

    def lr_at(step):
        if step < warm:
            return config.lr * (step + 1) / warm
        return config.lr * 0.5 * (1 + np.cos(np.pi * (step - warm) / max(1, total - warm)))

    history, best, best_score, step = [], None, -np.inf, 0
    for epoch in range(config.epochs):
        t0 = time.perf_counter()
        model.train()
        sums = {"loss": 0.0, "caption": 0.0, "room": 0.0, "instance": 0.0, "batch_accuracy": 0.0}
        batches = _batches(train, config.instances_per_batch, rng)
        for idx in tqdm(batches, desc=f"epoch {epoch + 1}/{config.epochs}", leave=False, disable=not progress):
            for g in opt.param_groups:
                g["lr"] = lr_at(step) * g["lr_factor"]
            idx_t = torch.from_numpy(idx)
            x = images[idx_t].permute(0, 3, 1, 2).float().div_(255.0)
            x = _augment(x, config, gen).contiguous(memory_format=torch.channels_last)
            emb, inst = model(x)
            scale = model.scale()
            y = category[idx_t]
            logits = scale * emb @ text_cat.T
            l_cap = F.cross_entropy(logits, y, weight=weights)
            ry = room_target[idx_t]
            known = ry >= 0
            l_room = F.cross_entropy(scale * emb[known] @ text_room.T, ry[known]) if known.any() else logits.sum() * 0
            # NT-Xent between the two crops of each instance
            sim = inst @ inst.T / config.instance_temperature
            sim = sim - torch.eye(len(idx)) * 1e9
            partner = torch.arange(len(idx)) ^ 1
            l_inst = F.cross_entropy(sim, partner)
            loss = l_cap + config.room_caption_weight * l_room + config.instance_weight * l_inst
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            step += 1
            sums["loss"] += loss.item()
            sums["caption"] += l_cap.item()
            sums["room"] += l_room.item()
            sums["instance"] += l_inst.item()
            sums["batch_accuracy"] += float((logits.argmax(1) == y).float().mean())
        record = {"epoch": epoch + 1, **{k: round(v / max(1, len(batches)), 6) for k, v in sums.items()},
                  "logit_scale": round(model.scale().item(), 4), "lr_end": float(lr_at(step - 1)),
                  "steps": len(batches)}
        model.eval()
        if tune is not None:
            scores = evaluate(LitSbertEncoder(model=model), *(without_withheld(t, config) for t in tune),
                              categories=seen_categories(config))
            record["tune_zero_shot_balanced"] = round(scores["zero_shot"]["balanced_accuracy"], 6)
            record["tune_zero_shot"] = round(scores["zero_shot"]["accuracy"], 6)
            record["tune_instance_top1"] = round(scores["instance"]["top1"], 6)
            record["tune_selection_score"] = round(selection_score(scores), 6)
            if record["tune_selection_score"] > best_score:
                best_score, best = record["tune_selection_score"], (epoch + 1, copy.deepcopy(model.state_dict()))
        record["seconds"] = round(time.perf_counter() - t0, 2)
        history.append(record)
        if progress:
            tqdm.write(json.dumps(record))
    if best is not None:
        model.load_state_dict(best[1])
        history.append({"kept_epoch": best[0], "tune_selection_score": best_score})
    model.eval()
    return model, history


def weights_digest(model) -> str:
    """SHA-256 of the tower's weights (to check a rerun reproduced them)."""
    h = hashlib.sha256()
    for k, v in sorted(model.state_dict().items()):
        h.update(k.encode())
        h.update(v.detach().contiguous().numpy().tobytes())
    return h.hexdigest()


def train(config: TrainConfig | None = None, out=DEFAULT_WEIGHTS, log=DEFAULT_LOG, cache_dir="default",
          progress: bool = True) -> dict:
    """Render the crops, train, select on TUNE houses, score on EVAL houses, write weights and log.

    Parameters
    ----------
    config : TrainConfig
    out : path
        Weights file (``data/image_tower.pt``).
    log : path
        JSON log (``data/image_tower_log.json``): config, seeds, data sizes, per-epoch losses,
        final TUNE and EVAL scores, durations, provenance.
    cache_dir : path, "default" or None
        Crop cache (see :func:`lognav.encoders.crops.load_crops`).
    progress : bool

    Returns
    -------
    dict
        The log.
    """
    import torch


    cfg = config or TrainConfig()
    seeds = cfg.seeds()
    for split, s in seeds.items():
        check_split(s, split)  # training crops never come from tune or eval houses
    old_threads = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    try:
        durations = {}
        t0 = time.perf_counter()
        def load(split, kind="house"):
            return CropSet.concat([
                load_crops(seeds[split], config=replace(cfg.crops, generator=g), cache_dir=cache_dir,
                           workers=cfg.workers, progress=progress, kind=kind,
                           desc=f"{split} {'goal ' if kind == 'goal' else ''}crops ({g})")
                for g in cfg.generators])

        train_crops = load("train")
        tune_crops, tune_goals = load("tune"), load("tune", "goal")
        eval_crops, eval_goals = load("eval"), load("eval", "goal")
        durations["render_crops"] = round(time.perf_counter() - t0, 2)
        t1 = time.perf_counter()
        model, history = fit(train_crops, cfg, tune=(tune_crops, tune_goals), progress=progress)
        durations["train"] = round(time.perf_counter() - t1, 2)
        t2 = time.perf_counter()
        encoder = LitSbertEncoder(model=model)
        scores = {"tune": evaluate(encoder, tune_crops, tune_goals), "eval": evaluate(encoder, eval_crops, eval_goals)}
        durations["evaluate"] = round(time.perf_counter() - t2, 2)
        durations["total"] = round(time.perf_counter() - t0, 2)
    finally:
        torch.set_num_threads(old_threads)
    data = {name: {"crops": len(c), "instances": int(len(np.unique(c.instance_key))),
                   "per_category": {OBJECT_CATEGORIES[k]: int(v) for k, v in
                                    enumerate(np.bincount(c.category, minlength=len(OBJECT_CATEGORIES)))},
                   "megabytes": round(c.images.nbytes / 2**20, 1)}
            for name, c in (("train", train_crops), ("tune", tune_crops), ("tune_goals", tune_goals),
                            ("eval", eval_crops), ("eval_goals", eval_goals))}
    n_params = int(sum(p.numel() for p in model.parameters()))
    payload = {
        "command": "python -m lognav.encoders.train",
        "config": asdict(cfg),
        "seeds": seeds,
        "data": data,
        "model": {"parameters": n_params, "weights_sha256": weights_digest(model)},
        "history": history,
        "scores": scores,
        "durations_s": durations,
        "provenance": provenance(config=asdict(cfg), seeds={k: [v[0], v[-1]] for k, v in seeds.items()},
                                 durations=durations),
    }
    save_tower(model, out, meta={"config": asdict(cfg), "seeds": {k: [v[0], v[-1], len(v)] for k, v in seeds.items()},
                                 "scores": {s: {"zero_shot": v["zero_shot"]["accuracy"],
                                                "zero_shot_balanced": v["zero_shot"]["balanced_accuracy"],
                                                "instance_top1": v["instance"]["top1"]} for s, v in scores.items()},
                                 "git_commit": payload["provenance"]["git_commit"]})
    payload["model"]["weights_bytes"] = Path(out).stat().st_size
    if payload["model"]["weights_bytes"] > MAX_WEIGHTS_BYTES:
        raise ValueError(f"weights are {payload['model']['weights_bytes']} bytes, over the 20 MB limit")
    if log is not None:
        write_json(log, payload)
    return payload


def main(argv=None) -> int:
    """``python -m lognav.encoders.train [--epochs N] [--train-houses N] [--out PATH] [--log PATH]``."""
    import argparse

    defaults = TrainConfig()
    p = argparse.ArgumentParser(prog="python -m lognav.encoders.train", description=__doc__.split("\n")[0])
    p.add_argument("--train-houses", type=int, default=defaults.train_houses)
    p.add_argument("--tune-houses", type=int, default=defaults.tune_houses)
    p.add_argument("--eval-houses", type=int, default=defaults.eval_houses)
    p.add_argument("--epochs", type=int, default=defaults.epochs)
    p.add_argument("--threads", type=int, default=defaults.threads)
    p.add_argument("--workers", type=int, default=defaults.workers)
    p.add_argument("--seed", type=int, default=defaults.seed)
    p.add_argument("--withheld", default="", help="comma-separated categories kept out of training "
                   "(the zero-shot ablation; the shipped tower withholds none)")
    p.add_argument("--out", default=str(DEFAULT_WEIGHTS))
    p.add_argument("--log", default=str(DEFAULT_LOG))
    p.add_argument("--no-cache", action="store_true", help="render crops without the .cache/ crop cache")
    args = p.parse_args(argv)
    cfg = replace(defaults, train_houses=args.train_houses, tune_houses=args.tune_houses,
                  eval_houses=args.eval_houses, epochs=args.epochs, threads=args.threads,
                  workers=args.workers, seed=args.seed,
                  withheld=tuple(c.strip() for c in args.withheld.split(",") if c.strip()))
    result = train(cfg, out=args.out, log=args.log, cache_dir=None if args.no_cache else "default")
    ev = result["scores"]["eval"]
    print(json.dumps({"weights": args.out, "log": args.log,
                      "eval_zero_shot": ev["zero_shot"]["accuracy"],
                      "eval_zero_shot_balanced": ev["zero_shot"]["balanced_accuracy"],
                      "eval_instance_top1": ev["instance"]["top1"],
                      "durations_s": result["durations_s"]}, indent=1))
    return 0


if __name__ == "__main__":
    import os
    import sys

    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    sys.exit(main())
