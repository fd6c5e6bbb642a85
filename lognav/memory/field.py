"""The neural implicit field F: R^3 -> R^n of the paper (Topo-Field style), pure PyTorch on CPU.

A multi-resolution hash grid encodes a point of the (normalised) scene box; one hidden layer feeds
three heads, each a unit vector in the 384-d Sentence-BERT space the encoders share:

* ``vision``   -- the image tower's embedding of what the point looked like (its object crop);
* ``semantic`` -- the text embedding of "{label} in the {room}" (label from the image tower,
  room type from the topometric graph G);
* ``region``   -- the text embedding of the point's room type (from G);

plus an optional ``instance`` head regressing the image tower's instance-discrimination embedding,
which lets image goals tell two chairs apart.

Training follows Topo-Field's contrastive recipe: scaled cosine logits with a learnable temperature
(initialised at 1/0.07, clamped at 100) and cross-entropy. Instead of contrasting every pair in a
batch we contrast each point against the *distinct* targets of the scene, which is the in-batch
loss with same-label pairs masked out, at a fraction of the cost on a CPU. The image term of each
point is weighted by ``exp(-0.5 * depth)`` (nearer observations are sharper).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F
from tqdm import tqdm

from .hashgrid import HashGridEncoding


@dataclass(frozen=True)
class FieldConfig:
    """Neural field model and training parameters.

    Defaults are the Topo-Field values where they run on a CPU; the table, levels and feature
    sizes of the paper (18 levels x 8 features, 2^20 entries, hidden 600) are kept as the
    ``paper_size`` entry of :data:`lognav.configs.FIELD_CONFIGS`.
    """

    levels: int = 16
    """Hash-grid levels."""
    features_per_level: int = 2
    """Features per level."""
    log2_table_size: int = 15
    """log2 of each level's hash table size."""
    base_resolution: int = 16
    """Coarsest grid resolution over the scene box."""
    scale: float = 1.5
    """Resolution growth per level."""
    hidden: int = 256
    """Width of the one hidden layer (Topo-Field: 600)."""
    embedding_dim: int = 384
    """Head output size: the shared text space of Sentence-BERT all-MiniLM-L6-v2."""
    instance_dim: int = 0
    """Size of the instance head; 0 = no instance head."""
    lr: float = 1e-3
    """Adam learning rate of the MLP and heads (Topo-Field: 1e-4 on a GPU for many more steps)."""
    grid_lr: float = 1e-2
    """Adam learning rate of the hash tables (Instant-NGP's value)."""
    balance: float = 0.5
    """Batches draw points with probability ``count(target) ** -balance`` of their vision target
    (0 = uniform); > 0 favours small objects seen in few pixels over walls and floor.

    ``grid_lr`` and ``balance`` were chosen on tuning houses 9000-9001
    (``lognav bench field_tuning``, ``paper_results/bench/field_tuning.json``): uniform sampling
    with a 1e-3 table rate (the earlier setting) localises ObjectNav / InstanceNav-text goals at
    0.83 / 0.42; either change alone gives 1.0 / 0.92, both together too (image goals 0.87 with
    both, 0.90 with the rate alone). Both are on by default, the setting first picked on house 9000;
    the comparison shows it is no better than either change alone."""
    weight_decay: float = 0.003
    """Adam weight decay (Topo-Field's value), on the MLP only."""
    batch_size: int = 4096
    """Points per step."""
    steps: int = 400
    """Training steps. A fixed count (not a wall-time budget) makes the map, and every table built
    on it, the same on any machine; 400 steps take 60-80 s on 2 idle cores (``lognav bench mapping``)."""
    max_seconds: float | None = None
    """Optional wall-time cap [s]; ``None`` runs all ``steps`` (deterministic). When the cap stops
    training, the log says so (``stopped_by: "time"``)."""
    temperature_init: float = 1 / 0.07
    """Initial logit scale (CLIP)."""
    temperature_max: float = 100.0
    """Logit scale clamp (CLIP)."""
    image_weight_decay: float = 0.5
    """Image term weight ``exp(-image_weight_decay * depth)``."""
    seed: int = 0
    """Seed of initialisation and batch sampling."""


HEADS = ("vision", "semantic", "region")


class NeuralField(nn.Module):
    """F: world point -> unit embeddings per head.

    Parameters
    ----------
    config : FieldConfig
    bounds : (2, 3) float, world frame [m]
        Box the field covers (points outside are clamped to it).
    """

    def __init__(self, config: FieldConfig, bounds):
        super().__init__()
        self.config = config
        self.register_buffer("lo", torch.as_tensor(np.asarray(bounds)[0], dtype=torch.float32))
        self.register_buffer("hi", torch.as_tensor(np.asarray(bounds)[1], dtype=torch.float32))
        self.encoding = HashGridEncoding(config.levels, config.features_per_level, config.log2_table_size,
                                         config.base_resolution, config.scale)
        self.trunk = nn.Sequential(nn.Linear(self.encoding.output_dim, config.hidden), nn.ReLU())
        self.heads = nn.ModuleDict({h: nn.Linear(config.hidden, config.embedding_dim) for h in HEADS})
        if config.instance_dim:
            self.heads["instance"] = nn.Linear(config.hidden, config.instance_dim)
        self.log_scale = nn.Parameter(torch.tensor(float(np.log(config.temperature_init))))

    def normalise(self, p_world: torch.Tensor) -> torch.Tensor:
        return (p_world - self.lo) / (self.hi - self.lo).clamp_min(1e-6)

    def forward(self, p_world: torch.Tensor) -> dict:
        """``p_world`` : (n, 3) [m] -> {head: (n, d) unit vectors}."""
        h = self.trunk(self.encoding(self.normalise(p_world)))
        return {name: F.normalize(head(h), dim=-1) for name, head in self.heads.items()}

    @torch.no_grad()
    def embed(self, p_world: np.ndarray, batch: int = 65536) -> dict:
        """Numpy convenience: (n, 3) world points -> {head: (n, d) float32}."""
        self.eval()
        out: dict = {}
        for i in range(0, len(p_world), batch):
            part = self(torch.as_tensor(p_world[i:i + batch], dtype=torch.float32))
            for k, v in part.items():
                out.setdefault(k, []).append(v.numpy())
        return {k: np.concatenate(v) for k, v in out.items()}


@dataclass
class FieldTrainingData:
    """Supervision of the field: points with indices into tables of distinct targets.

    Attributes
    ----------
    points : (n, 3) float32, world frame [m]
    depth : (n,) float32 [m], distance from the camera that saw the point
    targets : dict head -> (k_head, d) float32 unit rows (distinct targets of the scene)
    target_ids : dict head -> (n,) int64 index into ``targets[head]``; -1 = no target for that head
    """

    points: np.ndarray
    depth: np.ndarray
    targets: dict
    target_ids: dict


def _head_loss(pred: torch.Tensor, table: torch.Tensor, ids: torch.Tensor, scale: torch.Tensor, weight=None):
    keep = ids >= 0
    if not keep.any():
        return pred.new_zeros(())
    logits = scale * pred[keep] @ table.T
    loss = F.cross_entropy(logits, ids[keep], reduction="none")
    if weight is not None:
        w = weight[keep]
        return (loss * w).sum() / w.sum().clamp_min(1e-6)
    return loss.mean()


def train_field(data: FieldTrainingData, config: FieldConfig | None = None, bounds=None, progress: bool = True) -> tuple:
    """Fit a :class:`NeuralField` to the training data.

    Returns
    -------
    field : NeuralField
    log : dict
        Steps run, wall time [s], final losses per head, the stopping reason.
    """
    cfg = config or FieldConfig()
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    if bounds is None:
        bounds = np.stack([data.points.min(0) - 0.2, data.points.max(0) + 0.2])
    instance_table = data.targets.get("instance")
    if instance_table is not None and cfg.instance_dim != instance_table.shape[1]:
        from dataclasses import replace

        cfg = replace(cfg, instance_dim=int(instance_table.shape[1]))
    field = NeuralField(cfg, bounds)
    grid_params = list(field.encoding.parameters())
    other = [p for n, p in field.named_parameters() if not n.startswith("encoding.")]
    optimiser = torch.optim.Adam([{"params": grid_params, "weight_decay": 0.0, "lr": cfg.grid_lr},
                                  {"params": other, "weight_decay": cfg.weight_decay, "lr": cfg.lr}], eps=1e-15)
    # sampling weights: rare targets (small objects) are drawn as often as common ones (walls)
    vision_ids = data.target_ids.get("vision")
    if vision_ids is not None and cfg.balance > 0:
        counts = np.bincount(np.maximum(vision_ids, 0))
        weight = counts[np.maximum(vision_ids, 0)].astype(float) ** -cfg.balance
        cumulative = np.cumsum(weight / weight.sum())
    else:
        cumulative = None
    points = torch.as_tensor(data.points, dtype=torch.float32)
    img_weight = torch.as_tensor(np.exp(-cfg.image_weight_decay * data.depth), dtype=torch.float32)
    tables = {h: torch.as_tensor(t, dtype=torch.float32) for h, t in data.targets.items()}
    ids = {h: torch.as_tensor(i, dtype=torch.int64) for h, i in data.target_ids.items()}
    t0 = time.perf_counter()
    history, reason = [], "steps"
    bar = tqdm(range(cfg.steps), desc="field", disable=not progress, leave=False)
    for step in bar:
        if cumulative is None:
            batch = torch.as_tensor(rng.integers(0, len(points), cfg.batch_size))
        else:
            batch = torch.as_tensor(np.minimum(np.searchsorted(cumulative, rng.random(cfg.batch_size)), len(points) - 1))
        pred = field(points[batch])
        scale = field.log_scale.exp().clamp(max=cfg.temperature_max)
        losses = {}
        for head, table in tables.items():
            if head == "instance":
                keep = ids[head][batch] >= 0
                losses[head] = (1 - (pred[head][keep] * F.normalize(table[ids[head][batch][keep]], dim=-1)).sum(-1)).mean() if keep.any() else pred[head].new_zeros(())
                continue
            weight = img_weight[batch] if head == "vision" else None
            losses[head] = _head_loss(pred[head], table, ids[head][batch], scale, weight)
        total = sum(losses.values())
        optimiser.zero_grad(set_to_none=True)
        total.backward()
        optimiser.step()
        if step % 50 == 0 or step == cfg.steps - 1:
            history.append({"step": step, **{k: round(float(v.detach()), 4) for k, v in losses.items()}})
            bar.set_postfix(loss=f"{float(total.detach()):.3f}")
        if cfg.max_seconds is not None and time.perf_counter() - t0 > cfg.max_seconds:
            reason = "time"
            break
    field.eval()
    log = {"steps": step + 1, "seconds": round(time.perf_counter() - t0, 2), "stopped_by": reason,
           "final": history[-1] if history else {}, "history": history, "config": asdict(cfg),
           "n_points": int(len(points))}
    return field, log
