"""Encoders: the frozen Sentence-BERT text tower, the image tower trained here, the Encoder protocol.

>>> from lognav.encoders import load_encoder
>>> enc = load_encoder()                      # "lit-sbert": shipped image tower + Sentence-BERT
>>> enc.encode_text(["a chair"]).shape        # (1, 384), unit rows
>>> enc.encode_image([crop]).shape            # crop: (h, w, 3) uint8 object crop -> (1, 384)

A CLIP-like model plugs in through :func:`register_encoder` (see :mod:`lognav.encoders.protocol`).
"""

from .protocol import (
    DEFAULT_ENCODER,
    Encoder,
    InstanceEncoder,
    available_encoders,
    check_encoder,
    load_encoder,
    register_encoder,
)


def _lit_sbert():
    from .image_tower import LitSbertEncoder

    return LitSbertEncoder()


register_encoder(DEFAULT_ENCODER, _lit_sbert)

__all__ = [
    "DEFAULT_ENCODER", "Encoder", "InstanceEncoder", "available_encoders", "check_encoder",
    "load_encoder", "register_encoder",
]
