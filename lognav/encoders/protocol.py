"""The Encoder protocol: what the mapper and the goal queries need from a vision-language model.

An encoder maps texts and RGB crops into one space of unit vectors, where a crop's embedding is
close to the embedding of a caption that names what it shows ("a chair", "a chair in the
kitchen"). The default, ``"lit-sbert"``, is this package's LiT-style image tower trained against
the frozen Sentence-BERT text tower (:mod:`lognav.encoders.image_tower`); CLIP or any other model
with a text and an image tower plugs in through :func:`register_encoder`.

Plugging in CLIP (or any CLIP-like model)
-----------------------------------------
Write a class with ``name``, ``dim``, ``encode_text`` and ``encode_image`` (unit-norm float32
rows), register a factory under a name, and pass the name wherever an encoder is asked for::

    import numpy as np
    import open_clip, torch
    from PIL import Image
    from lognav.encoders import register_encoder, load_encoder

    class OpenClipEncoder:
        name = "openclip-vit-b-32"
        dim = 512

        def __init__(self):
            self.model, _, self.preprocess = open_clip.create_model_and_transforms(
                "ViT-B-32", pretrained="/path/to/weights.bin")
            self.tokenizer = open_clip.get_tokenizer("ViT-B-32")

        @torch.no_grad()
        def encode_text(self, texts):
            e = self.model.encode_text(self.tokenizer(list(texts))).float()
            return torch.nn.functional.normalize(e, dim=-1).numpy()

        @torch.no_grad()
        def encode_image(self, images):
            x = torch.stack([self.preprocess(Image.fromarray(im)) for im in images])
            e = self.model.encode_image(x).float()
            return torch.nn.functional.normalize(e, dim=-1).numpy()

    register_encoder("openclip-vit-b-32", OpenClipEncoder)
    encoder = load_encoder("openclip-vit-b-32")

Images passed to ``encode_image`` are object crops cut by
:func:`lognav.encoders.crops.crop_instance` (square, ``64 x 64`` by default); a model with its own
input size resizes them in ``encode_image``. ``encode_image_instance`` is optional: without it,
image goals are matched with ``encode_image``. A neural field trained with one encoder must be
queried with the same one (map bundles record the encoder's ``name``).
"""

from __future__ import annotations

from typing import Callable, Protocol, Sequence, runtime_checkable

import numpy as np


@runtime_checkable
class Encoder(Protocol):
    """A text tower and an image tower sharing one embedding space.

    Attributes
    ----------
    name : str
        Identifier recorded in map bundles and result files.
    dim : int
        Embedding size ``d``.
    """

    name: str
    dim: int

    def encode_text(self, texts: Sequence[str]) -> np.ndarray:
        """Embed texts.

        Parameters
        ----------
        texts : sequence of str, length n

        Returns
        -------
        (n, d) float32, unit-norm rows
        """
        ...

    def encode_image(self, images: Sequence[np.ndarray]) -> np.ndarray:
        """Embed RGB object crops in the text space.

        Parameters
        ----------
        images : sequence of (h, w, 3) uint8, length n

        Returns
        -------
        (n, d) float32, unit-norm rows
        """
        ...


@runtime_checkable
class InstanceEncoder(Encoder, Protocol):
    """An encoder that also tells instances of one category apart (for image goals)."""

    def encode_image_instance(self, images: Sequence[np.ndarray]) -> np.ndarray:
        """Instance-discrimination embeddings: two crops of one object are closer than crops of two
        objects of the same category.

        Parameters
        ----------
        images : sequence of (h, w, 3) uint8, length n

        Returns
        -------
        (n, d_i) float32, unit-norm rows (``d_i`` may differ from ``dim``)
        """
        ...


_REGISTRY: dict[str, Callable[[], Encoder]] = {}
_LOADED: dict[str, Encoder] = {}
DEFAULT_ENCODER = "lit-sbert"
"""The encoder used when none is named: the image tower trained here plus frozen Sentence-BERT."""


def register_encoder(name: str, factory: Callable[[], Encoder], overwrite: bool = False) -> None:
    """Make an encoder loadable by name.

    Parameters
    ----------
    name : str
    factory : callable
        Called without arguments (a class or a function) the first time ``load_encoder(name)``
        is asked for it; the result must satisfy :class:`Encoder`.
    overwrite : bool
        Replace an existing registration (and forget its loaded instance).

    Raises
    ------
    ValueError
        If ``name`` is taken and ``overwrite`` is false.
    """
    if name in _REGISTRY and not overwrite:
        raise ValueError(f"an encoder named {name!r} is already registered; pass overwrite=True to replace it")
    _REGISTRY[name] = factory
    _LOADED.pop(name, None)


def available_encoders() -> list[str]:
    """Names :func:`load_encoder` accepts."""
    return sorted(_REGISTRY)


def check_encoder(encoder) -> Encoder:
    """Return ``encoder`` if it satisfies :class:`Encoder`, else raise TypeError naming what is missing."""
    missing = [a for a in ("name", "dim", "encode_text", "encode_image") if not hasattr(encoder, a)]
    if missing:
        raise TypeError(f"{type(encoder).__name__} is not an Encoder: it lacks {', '.join(missing)} "
                        "(see lognav.encoders.protocol)")
    return encoder


def load_encoder(name: str | Encoder | None = None) -> Encoder:
    """The encoder registered under ``name`` (built once per process), or ``name`` itself if it
    already is an encoder.

    Parameters
    ----------
    name : str, Encoder or None
        None means :data:`DEFAULT_ENCODER`.

    Raises
    ------
    KeyError
        If no encoder of that name is registered.
    """
    if name is None:
        name = DEFAULT_ENCODER
    if not isinstance(name, str):
        return check_encoder(name)
    if name not in _REGISTRY:
        raise KeyError(f"no encoder named {name!r}; available: {', '.join(available_encoders())} "
                       "(register your own with lognav.encoders.register_encoder)")
    if name not in _LOADED:
        _LOADED[name] = check_encoder(_REGISTRY[name]())
    return _LOADED[name]


def normalize_rows(x: np.ndarray) -> np.ndarray:
    """(n, d) float32 with unit rows (zero rows stay zero)."""
    x = np.asarray(x, dtype=np.float32)
    return x / np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-12)
