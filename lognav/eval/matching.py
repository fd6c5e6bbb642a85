"""Matching predictions to ground truth: IoU of masks, one-to-one assignment, precision and recall.

Used to score the topometric graph against the scene's rooms and doors (``lognav bench
topology``): a region matches a room at IoU >= :data:`ROOM_IOU`, an entrance a door within
:data:`DOOR_DISTANCE`; pairs are one-to-one (Hungarian assignment, scipy's ``linear_sum_assignment``).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

ROOM_IOU = 0.5
"""A predicted region matches a ground-truth room at this IoU or more."""
DOOR_DISTANCE = 0.5
"""A predicted entrance matches a ground-truth door within this distance [m]."""


def iou_matrix(pred_masks, gt_masks) -> np.ndarray:
    """(n_pred, n_gt) float: intersection over union of boolean masks of one shape."""
    out = np.zeros((len(pred_masks), len(gt_masks)))
    gt_area = [int(g.sum()) for g in gt_masks]
    for i, p in enumerate(pred_masks):
        pa = int(p.sum())
        for j, g in enumerate(gt_masks):
            inter = int(np.logical_and(p, g).sum())
            union = pa + gt_area[j] - inter
            out[i, j] = inter / union if union else 0.0
    return out


def match_by_iou(iou: np.ndarray, threshold: float = ROOM_IOU) -> list[tuple[int, int]]:
    """One-to-one pairs ``(pred, gt)`` maximising total IoU (Hungarian), kept where IoU >= threshold."""
    if iou.size == 0:
        return []
    rows, cols = linear_sum_assignment(-iou)
    return [(int(r), int(c)) for r, c in zip(rows, cols) if iou[r, c] >= threshold]


def match_by_distance(pred_xy, gt_xy, max_distance: float = DOOR_DISTANCE) -> list[tuple[int, int]]:
    """One-to-one pairs ``(pred, gt)`` minimising total distance, kept within ``max_distance`` [m]."""
    pred_xy = np.asarray(pred_xy, float).reshape(-1, 2)
    gt_xy = np.asarray(gt_xy, float).reshape(-1, 2)
    if len(pred_xy) == 0 or len(gt_xy) == 0:
        return []
    d = np.linalg.norm(pred_xy[:, None] - gt_xy[None], axis=-1)
    cost = np.where(d <= max_distance, d, 1e6)
    rows, cols = linear_sum_assignment(cost)
    return [(int(r), int(c)) for r, c in zip(rows, cols) if d[r, c] <= max_distance]


def precision_recall(n_matched: int, n_pred: int, n_gt: int) -> tuple[float, float]:
    """``(matched / predicted, matched / ground truth)``; 1.0 for an empty denominator."""
    p = n_matched / n_pred if n_pred else 1.0
    r = n_matched / n_gt if n_gt else 1.0
    return float(p), float(r)
