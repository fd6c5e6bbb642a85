"""Scoring helpers: IoU of masks, one-to-one matching by IoU and by distance, precision / recall."""

import numpy as np
import pytest

from lognav.eval.matching import (
    iou_matrix,
    match_by_distance,
    match_by_iou,
    precision_recall,
)


def test_iou_matching_golden():
    shape = (20, 20)
    pred = [np.zeros(shape, bool), np.zeros(shape, bool)]
    gt = [np.zeros(shape, bool), np.zeros(shape, bool)]
    pred[0][0:10, 0:10] = True   # 100 cells
    gt[0][0:10, 5:15] = True     # 100 cells, 50 shared -> IoU 1/3
    pred[1][10:20, 0:20] = True  # 200 cells
    gt[1][10:20, 0:10] = True    # 100 cells inside it -> IoU 1/2
    iou = iou_matrix(pred, gt)
    np.testing.assert_allclose(iou, [[1 / 3, 0.0], [0.0, 0.5]])
    pairs = match_by_iou(iou)
    assert pairs == [(1, 1)]  # 0.5 counts, 1/3 does not
    assert precision_recall(len(pairs), 2, 2) == (0.5, 0.5)
    assert match_by_iou(iou, threshold=0.3) == [(0, 0), (1, 1)]
    assert precision_recall(0, 0, 3) == (1.0, 0.0)
    assert match_by_iou(np.zeros((0, 3))) == []


def test_door_matching_golden():
    pred = [(0.0, 0.0), (1.0, 0.0), (5.0, 5.0)]
    gt = [(0.1, 0.0), (0.9, 0.2), (3.0, 3.0)]
    pairs = match_by_distance(pred, gt, 0.5)
    assert sorted(pairs) == [(0, 0), (1, 1)]
    assert precision_recall(len(pairs), 3, 3) == pytest.approx((2 / 3, 2 / 3))
    # one-to-one: two predictions near one door give one match
    assert len(match_by_distance([(0, 0), (0.1, 0)], [(0.05, 0)], 0.5)) == 1
    assert match_by_distance([], gt) == []
