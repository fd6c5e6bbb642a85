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


def crop_around_mask(rgb: np.ndarray, mask: np.ndarray, size: int = 64, context: float = 0.15) -> np.ndarray | None:
    """A square crop of ``rgb`` around the true pixels of ``mask``, resized to ``size``.

    Parameters
    ----------
    rgb : (h, w, 3) uint8
    mask : (h, w) bool
    size : int [px]
    context : float
        Extra border as a share of the box side.

    Returns
    -------
    (size, size, 3) uint8, or None if the mask is empty
    """
    from PIL import Image

    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        return None
    r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    side = max(r1 - r0, c1 - c0) * (1 + 2 * context)
    rc, cc = (r0 + r1) / 2, (c0 + c1) / 2
    top, left = int(round(rc - side / 2)), int(round(cc - side / 2))
    side = int(round(side))
    h, w = mask.shape
    padded = np.zeros((side, side, 3), np.uint8)
    sr0, sc0 = max(top, 0), max(left, 0)
    sr1, sc1 = min(top + side, h), min(left + side, w)
    padded[sr0 - top:sr1 - top, sc0 - left:sc1 - left] = rgb[sr0:sr1, sc0:sc1]
    return np.asarray(Image.fromarray(padded).resize((size, size), Image.BILINEAR))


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
