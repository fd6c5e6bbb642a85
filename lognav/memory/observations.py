"""Labelled object observations from posed RGB-D frames with class-agnostic instance masks.

For every mask of every frame the RGB crop around it goes through the image tower; the crops of
one mask track (the segmenter's id, stable across frames) are averaged into one embedding whose
zero-shot label (nearest caption "a {category}") is the track's category. Categories therefore
come from the image tower, never from the renderer (whose instance ids only stand in for a
class-agnostic segmenter).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..categories import OBJECT_CATEGORIES


@dataclass
class Track:
    """One observed object (a mask track).

    Attributes
    ----------
    track_id : int
    embedding : (d,) float32, unit, mean image-tower embedding of its crops
    instance_embedding : (d_i,) float32 or None
    label : str
        Zero-shot category.
    confidence : float
        Softmax probability of the label over the categories.
    points : (n, 3) float32, world frame [m], back-projected pixels of its masks
    n_views : int
    """

    track_id: int
    embedding: np.ndarray
    instance_embedding: np.ndarray | None
    label: str
    confidence: float
    points: np.ndarray
    n_views: int
    scores: dict = field(default_factory=dict)

    @property
    def centroid(self) -> np.ndarray:
        return np.median(self.points, axis=0)


def label_tracks(crops_by_track: dict, points_by_track: dict, encoder, categories=OBJECT_CATEGORIES,
                 batch: int = 256) -> list[Track]:
    """Encode crops, average per track and name each track zero-shot.

    Parameters
    ----------
    crops_by_track : dict track_id -> list of (s, s, 3) uint8
    points_by_track : dict track_id -> (n, 3) float world points [m]
    encoder : an :class:`lognav.encoders.protocol.Encoder`
    categories : sequence of str

    Returns
    -------
    list of Track
    """
    ids = [t for t in crops_by_track if crops_by_track[t]]
    flat = [(t, c) for t in ids for c in crops_by_track[t]]
    if not flat:
        return []
    images = [c for _, c in flat]
    emb = np.concatenate([encoder.encode_image(images[i:i + batch]) for i in range(0, len(images), batch)])
    inst_fn = getattr(encoder, "encode_image_instance", None)
    inst = np.concatenate([inst_fn(images[i:i + batch]) for i in range(0, len(images), batch)]) if inst_fn else None
    text = encoder.encode_text([f"a {c}" for c in categories])
    owner = np.array([t for t, _ in flat])
    tracks = []
    for t in ids:
        sel = owner == t
        mean = emb[sel].mean(0)
        mean /= max(np.linalg.norm(mean), 1e-9)
        logits = 100.0 * text @ mean
        prob = np.exp(logits - logits.max())
        prob /= prob.sum()
        k = int(np.argmax(prob))
        inst_mean = None
        if inst is not None:
            inst_mean = inst[sel].mean(0)
            inst_mean /= max(np.linalg.norm(inst_mean), 1e-9)
        tracks.append(Track(int(t), mean.astype(np.float32), None if inst_mean is None else inst_mean.astype(np.float32),
                            categories[k], float(prob[k]), np.asarray(points_by_track.get(t, np.zeros((0, 3))), np.float32),
                            int(sel.sum()), {c: float(p) for c, p in zip(categories, prob)}))
    return tracks
