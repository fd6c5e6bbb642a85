"""The image tower: a small CNN trained here (LiT-style) into the frozen Sentence-BERT space.

It stands in for CLIP's image tower (no CLIP weights can be had here, see DESIGN.md). A crop goes
through seven 3x3 conv layers (four stride-2 stages) and global average pooling; two heads follow:

* ``embed``    -- (384,) unit vector in the Sentence-BERT space: close to the text embedding of
  "a {category}" / "a {category} in the {room}" of what the crop shows (zero-shot labels,
  text-goal queries of the neural field);
* ``instance`` -- (128,) unit vector that tells two objects of one category apart (image goals).

Weights are produced by :mod:`lognav.encoders.train` and shipped in ``data/image_tower.pt``.
:class:`LitSbertEncoder` wraps tower and text model as the default :class:`~.protocol.Encoder`.
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..io.atomic import atomic_write_bytes
from .protocol import normalize_rows
from .text import TEXT_DIM, text_tower

DATA_DIR = Path(__file__).resolve().parents[2] / "data"
DEFAULT_WEIGHTS = DATA_DIR / "image_tower.pt"
"""The shipped weights (written by ``lognav train image-tower``)."""


@dataclass(frozen=True)
class TowerConfig:
    """Architecture of the image tower."""

    input_size: int = 64
    """Side of the (square) input crop [px]; other sizes are resized to it."""
    channels: tuple = (32, 64, 128, 192)
    """Channels of the four stride-2 stages."""
    depth: tuple = (1, 2, 2, 2)
    """3x3 convs per stage (the first of each has stride 2)."""
    hidden: int = 512
    """Hidden width of the embedding head's MLP."""
    embed_dim: int = TEXT_DIM
    """Size of the text-aligned embedding (the text tower's 384)."""
    instance_dim: int = 128
    """Size of the instance-discrimination embedding."""


def _torch():
    import torch

    return torch


def build_tower(config: TowerConfig | None = None):
    """An untrained image tower: a torch module mapping (n, 3, s, s) floats in [0, 1] to
    ``(embed, instance)``, (n, 384) and (n, 128) unit rows."""
    return _tower_class()(config or TowerConfig())


def _conv(cin: int, cout: int, stride: int):
    import torch.nn as nn

    return [nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)]


def _make_tower_class():
    # built on first use so that importing lognav.encoders does not import torch
    import torch
    import torch.nn as nn
    import torch.nn.functional as F

    class ImageTowerModule(nn.Module):
        """The CNN; input (n, 3, s, s) float in [0, 1], outputs two unit embeddings."""

        def __init__(self, config: TowerConfig):
            super().__init__()
            self.config = config
            layers, cin = [], 3
            for cout, depth in zip(config.channels, config.depth):
                layers += _conv(cin, cout, 2)
                for _ in range(depth - 1):
                    layers += _conv(cout, cout, 1)
                cin = cout
            self.backbone = nn.Sequential(*layers)
            self.embed = nn.Sequential(nn.Linear(cin, config.hidden), nn.ReLU(inplace=True),
                                       nn.Linear(config.hidden, config.embed_dim))
            self.instance = nn.Sequential(nn.Linear(cin, config.hidden // 2), nn.ReLU(inplace=True),
                                          nn.Linear(config.hidden // 2, config.instance_dim))
            # CLIP's learnable temperature: logit scale exp(s), initialised at 1/0.07, clamped at 100
            self.logit_scale = nn.Parameter(torch.tensor(float(np.log(1 / 0.07))))

        def features(self, x):
            """(n, c) float: pooled backbone features of (n, 3, s, s) inputs in [0, 1]."""
            return self.backbone(x - 0.5).mean((2, 3))

        def forward(self, x):
            """Returns ``(embed, instance)``: (n, 384) and (n, 128) unit rows."""
            f = self.features(x)
            return F.normalize(self.embed(f), dim=-1), F.normalize(self.instance(f), dim=-1)

        def scale(self):
            """The logit scale exp(s), clamped at 100."""
            return self.logit_scale.exp().clamp(max=100.0)

    return ImageTowerModule


@functools.lru_cache(maxsize=1)
def _tower_class():
    return _make_tower_class()


def to_tensor(images: Sequence[np.ndarray], size: int):
    """Stack crops as a float tensor.

    Parameters
    ----------
    images : sequence of (h, w, 3) uint8
        Crops of any size; resized (bilinear) to ``size`` if needed.
    size : int [px]

    Returns
    -------
    torch.Tensor, (n, 3, size, size) float32 in [0, 1]
    """
    torch = _torch()
    from PIL import Image

    arrs = []
    for im in images:
        im = np.asarray(im)
        if im.ndim != 3 or im.shape[2] != 3 or im.dtype != np.uint8:
            raise ValueError(f"an image must be an (h, w, 3) uint8 array, got {im.shape} {im.dtype}")
        if im.shape[:2] != (size, size):
            im = np.asarray(Image.fromarray(im).resize((size, size), Image.BILINEAR))
        arrs.append(im)
    if not arrs:
        return torch.zeros((0, 3, size, size))
    x = torch.from_numpy(np.stack(arrs)).permute(0, 3, 1, 2).float() / 255.0
    return x.contiguous()


def save_tower(model, path, meta: dict | None = None) -> Path:
    """Write weights (float32) with their config and ``meta`` to ``path`` atomically."""
    import io


    torch = _torch()
    state = {k: v.detach().clone().contiguous() for k, v in model.state_dict().items()}
    buf = io.BytesIO()
    torch.save({"format": "lognav-image-tower", "version": 1, "config": asdict(model.config),
                "state_dict": state, "meta": meta or {}}, buf)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, buf.getvalue())
    return path


def load_tower(path=DEFAULT_WEIGHTS):
    """Load a trained tower (eval mode).

    Returns
    -------
    model : torch.nn.Module
    meta : dict
        What training stored (config, scores, seeds).

    Raises
    ------
    FileNotFoundError
        If there are no weights at ``path`` (train them with ``lognav train image-tower``).
    """
    torch = _torch()
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(
            f"no image-tower weights at {path}; train them with `lognav train image-tower` "
            "(or `python -m lognav.encoders.train`)"
        )
    blob = torch.load(path, map_location="cpu", weights_only=False)
    if blob.get("format") != "lognav-image-tower":
        raise ValueError(f"{path} is not an image-tower checkpoint (format {blob.get('format')!r})")
    cfg = dict(blob["config"])
    cfg["channels"] = tuple(cfg["channels"])
    cfg["depth"] = tuple(cfg.get("depth", (2,) * len(cfg["channels"])))
    model = build_tower(TowerConfig(**cfg))
    model.load_state_dict(blob["state_dict"])
    # the memory format training used: the same convolution kernels, the same numbers
    model = model.to(memory_format=torch.channels_last)
    model.eval()
    return model, blob.get("meta", {})


class LitSbertEncoder:
    """The default encoder: the image tower trained here plus the frozen Sentence-BERT text tower.

    Parameters
    ----------
    weights : path
        Image-tower checkpoint; the shipped one by default.
    model : torch.nn.Module, optional
        An in-memory tower (e.g. during training) instead of a checkpoint.
    batch : int
        Crops per forward pass.

    Attributes
    ----------
    name : str
        ``"lit-sbert"``.
    dim : int
        384.
    instance_dim : int
        128.
    weights_path : Path or None
        The checkpoint loaded (None for an in-memory tower); the map cache hashes it.
    """
    name = "lit-sbert"
    dim = TEXT_DIM

    def __init__(self, weights=DEFAULT_WEIGHTS, model=None, batch: int = 256):
        if model is None:
            model, self.meta = load_tower(weights)
            self.weights_path = Path(weights)  # map and episode caches hash this file
        else:
            self.meta = {}
            self.weights_path = None
        self.model = model
        self.batch = int(batch)
        self.instance_dim = model.config.instance_dim
        self.input_size = model.config.input_size
        self._text = text_tower()

    def encode_text(self, texts: Sequence[str]) -> np.ndarray:
        """(n, 384) float32 unit rows: Sentence-BERT embeddings (cached)."""
        return self._text.encode_text(texts)

    def _run(self, images, which: int) -> np.ndarray:
        torch = _torch()
        images = list(images)
        dims = (self.dim, self.instance_dim)
        if not images:
            return np.zeros((0, dims[which]), np.float32)
        was_training = self.model.training
        self.model.eval()
        out = []
        with torch.no_grad():
            for i in range(0, len(images), self.batch):
                x = to_tensor(images[i:i + self.batch], self.input_size)
                out.append(self.model(x)[which].numpy())
        self.model.train(was_training)
        return normalize_rows(np.concatenate(out))

    def encode_image(self, images: Sequence[np.ndarray]) -> np.ndarray:
        """Embed object crops in the Sentence-BERT space.

        Parameters
        ----------
        images : sequence of (h, w, 3) uint8
            Crops from :func:`lognav.encoders.crops.crop_instance` (resized to 64 x 64 if needed).

        Returns
        -------
        (n, 384) float32, unit rows
        """
        return self._run(images, 0)

    def encode_image_instance(self, images: Sequence[np.ndarray]) -> np.ndarray:
        """Instance-discrimination embeddings of object crops.

        Returns
        -------
        (n, 128) float32, unit rows
        """
        return self._run(images, 1)

    def weights_size_bytes(self) -> int:
        """Size of the float32 weights [bytes]."""
        return int(sum(p.numel() for p in self.model.state_dict().values()) * 4)
