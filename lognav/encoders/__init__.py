"""Encoders: the frozen Sentence-BERT text tower, the image tower trained here, the Encoder protocol.

Usage::

    from lognav.encoders import load_encoder
    from lognav.encoders.crops import crop_instance

    enc = load_encoder()                          # "lit-sbert": shipped image tower + Sentence-BERT
    text = enc.encode_text(["a chair"])           # (1, 384) float32, unit rows
    crop = crop_instance(obs.rgb, obs.instance == instance_id)   # (64, 64, 3) uint8
    image = enc.encode_image([crop])              # (1, 384), comparable with ``text`` by cosine
    inst = enc.encode_image_instance([crop])      # (1, 128), tells two chairs apart

A CLIP-like model plugs in through :func:`register_encoder` (see :mod:`lognav.encoders.protocol`);
training the tower: :mod:`lognav.encoders.train`.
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
    # torch and the weights load only when the default encoder is first asked for
    from .image_tower import LitSbertEncoder

    return LitSbertEncoder()


register_encoder(DEFAULT_ENCODER, _lit_sbert)

__all__ = [
    "DEFAULT_ENCODER", "Encoder", "InstanceEncoder", "available_encoders", "check_encoder",
    "load_encoder", "register_encoder",
]
