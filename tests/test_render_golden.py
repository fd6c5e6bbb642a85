"""The renderer reproduces golden frames on every machine's open3d (0.19.0 x86_64, 0.20.0 aarch64).

A difference here would silently change every table built on rendered frames, so the tolerances
are tight: depth to 0.1 mm, and a handful of edge pixels (a ray grazing a triangle edge may hit
either face) allowed to change their id.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "golden"))
import make_render_golden as golden  # noqa: E402

DEPTH_ATOL_M = 1e-4
"""Largest depth difference on pixels valid in both [m]."""
MAX_CHANGED_SHARE = 0.002
"""Largest share of pixels whose validity, semantic or instance id may differ (ray-edge ties)."""


@pytest.fixture(scope="module")
def frames():
    from lognav.scenes.model import Scene

    return golden.render_frames(Scene.load(golden.HOUSE))


@pytest.fixture(scope="module")
def reference():
    with np.load(golden.FRAMES) as data:
        return {k: data[k] for k in data.files}


def test_golden_poses_see_the_house(reference):
    depth = reference["depth"]
    assert depth.shape == (5, golden.HEIGHT, golden.WIDTH)
    # each pose sees walls and furniture at valid depths, so the comparison is not of empty images
    assert np.all((depth > 0).mean(axis=(1, 2)) > 0.5)
    assert all(len(np.unique(ids)) >= 2 for ids in reference["instance"])


def test_depth_matches_golden(frames, reference):
    both = (frames["depth"] > 0) & (reference["depth"] > 0)
    changed = (frames["depth"] > 0) != (reference["depth"] > 0)
    assert changed.mean() <= MAX_CHANGED_SHARE, f"{changed.sum()} pixels changed validity"
    err = np.abs(frames["depth"][both] - reference["depth"][both])
    assert err.max() <= DEPTH_ATOL_M, (
        f"depth differs by up to {err.max():.2e} m from the golden frames rendered with open3d "
        f"{reference['open3d_version']}")


@pytest.mark.parametrize("channel", ["semantic", "instance"])
def test_ids_match_golden(frames, reference, channel):
    changed = frames[channel] != reference[channel]
    assert changed.mean() <= MAX_CHANGED_SHARE, (
        f"{changed.sum()} of {changed.size} {channel} ids differ from the golden frames "
        f"(open3d {reference['open3d_version']})")


def test_golden_comparison_can_fail(frames, reference):
    # a one-pixel shift of the image is far outside the tolerance: the check has teeth
    shifted = np.roll(frames["instance"], 1, axis=2)
    assert (shifted != reference["instance"]).mean() > MAX_CHANGED_SHARE
