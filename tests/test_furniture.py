import hashlib

import numpy as np
import pytest
import trimesh

from lognav.categories import MP3D_EXTRA_CATEGORIES, OBJECT_CATEGORIES
from lognav.scenes.furniture import BUILDERS, object_parts
from lognav.scenes.procedural import SIZE_RANGES


@pytest.mark.parametrize("category", OBJECT_CATEGORIES)
def test_parts_fit_the_size_box(category):
    size = np.array([0.8, 0.6, 1.0])
    for seed in range(5):
        verts = np.concatenate([m.vertices for m, _ in object_parts(category, size, seed)])
        lo, hi = verts.min(0), verts.max(0)
        assert lo[2] == pytest.approx(0.0, abs=1e-6)  # stands on its base
        assert np.all(hi - lo <= size + 0.05 + 1e-6)  # handles may stick out a little


def test_shapes_are_structured_by_category():
    size = (0.5, 0.5, 0.9)
    n_parts = {c: len(object_parts(c, size, 0)) for c in BUILDERS}
    assert n_parts["chair"] >= 6  # four legs, a seat, a back
    assert n_parts["couch"] >= 6  # base, back, two arms, cushions
    assert n_parts["toilet"] == 4  # pedestal, bowl, seat, tank
    assert n_parts["tv"] == 4  # stand, neck, bezel, glass
    chair = object_parts("chair", size, 0)
    legs = [m for m, _ in chair if m.extents[2] > 0.3 and m.extents[0] < 0.06]
    assert len(legs) >= 4
    tv = object_parts("tv", (1.0, 0.25, 0.9), 0)
    screen = max((m for m, _ in tv), key=lambda m: m.extents[0] * m.extents[2])
    assert screen.extents[1] <= 0.06  # a thin screen


# -- the rest of MP3D's categories --------------------------------------------------------------

NEW_SIZE_RANGES = {c: SIZE_RANGES[c] for c in MP3D_EXTRA_CATEGORIES}
"""(width, depth, height) ranges [m] the homes generator draws from; None depth: depth = width."""
SEEDS = (0, 1, 2, 3, 11, 1234, 98765)


def _range_ends(category):
    rw, rd, rh = NEW_SIZE_RANGES[category]
    return [(w, w if rd is None else d, h) for w in rw for d in (rd or (None,)) for h in rh]


def _mid(category):
    rw, rd, rh = NEW_SIZE_RANGES[category]
    w = float(np.mean(rw))
    return (w, w if rd is None else float(np.mean(rd)), float(np.mean(rh)))


def _relief(parts, size, n=24):
    """What a front and a top orthographic view see: per (x, z) cell the front-most y, per (x, y) cell
    the top-most z, both as fractions of the size box (-1 where nothing is), from surface samples."""
    mesh = trimesh.util.concatenate([m for m, _ in parts])
    pts, _ = trimesh.sample.sample_surface(mesh, 40000, seed=0)
    size = np.asarray(size, float)
    u = np.clip((pts + [size[0] / 2, size[1] / 2, 0]) / size, 0, 1 - 1e-9)
    i = (u * n).astype(int)
    front, top = np.full((n, n), -1.0), np.full((n, n), -1.0)
    np.maximum.at(front, (i[:, 0], i[:, 2]), u[:, 1])
    np.maximum.at(top, (i[:, 0], i[:, 1]), u[:, 2])
    return front, top


def test_new_categories_are_registered():
    assert set(NEW_SIZE_RANGES) <= set(BUILDERS)
    assert len(set(BUILDERS.values())) == len(BUILDERS)  # no two keys share a builder


@pytest.mark.parametrize("category", sorted(NEW_SIZE_RANGES))
def test_new_parts_lie_in_the_size_box(category):
    for size in _range_ends(category) + [_mid(category)]:
        for seed in SEEDS:
            parts = object_parts(category, size, seed)
            assert 1 <= len(parts) <= 40  # light meshes
            for m, shade in parts:
                assert len(m.faces) > 0 and m.area > 0 and m.is_volume and m.volume > 0
                assert 0.15 <= shade <= 1.35
            verts = np.concatenate([m.vertices for m, _ in parts])
            lo, hi = verts.min(0), verts.max(0)
            w, d, h = size
            assert np.all(lo >= np.array([-w / 2, -d / 2, 0.0]) - 1e-6), (size, seed, lo)
            assert np.all(hi <= np.array([w / 2, d / 2, h]) + 1e-6), (size, seed, hi)
            assert lo[2] == pytest.approx(0.0, abs=1e-6)  # stands on (or hangs from) its base


@pytest.mark.parametrize("category", sorted(NEW_SIZE_RANGES))
def test_new_categories_take_odd_sizes(category):
    """Sizes far outside a category's range still give valid parts inside the box."""
    for size in [(0.8, 0.6, 1.0), (0.5, 0.5, 0.9), (2.0, 0.05, 0.4), (0.3, 1.5, 2.2)]:
        for seed in (0, 1):
            parts = object_parts(category, size, seed)
            assert all(m.is_volume and m.volume > 0 for m, _ in parts)
            verts = np.concatenate([m.vertices for m, _ in parts])
            w, d, h = size
            assert np.all(verts.min(0) >= np.array([-w / 2, -d / 2, 0.0]) - 1e-6)
            assert np.all(verts.max(0) <= np.array([w / 2, d / 2, h]) + 1e-6)


def test_new_categories_vary_with_the_style_seed():
    for category in NEW_SIZE_RANGES:
        shapes = {tuple(np.round(_relief(object_parts(category, _mid(category), s), _mid(category), 12)[0].ravel(), 2))
                  for s in SEEDS}
        assert len(shapes) >= 2, category


@pytest.mark.parametrize("size", [(1.0, 0.5, 1.0), (0.45, 0.45, 0.75), (0.8, 0.03, 0.6)])
def test_categories_of_one_size_differ_in_shape(size):
    """Front and top views of any two categories of the same size differ (mean over cells)."""
    for seed in (0, 1):
        views = {c: np.concatenate([v.ravel() for v in _relief(object_parts(c, size, seed), size)]) for c in BUILDERS}
        cats = sorted(views)
        for i, a in enumerate(cats):
            for b in cats[i + 1:]:
                assert np.abs(views[a] - views[b]).mean() > 0.01, (a, b, size, seed)


def _parts(category, seed=0, size=None):
    size = size or _mid(category)
    return size, object_parts(category, size, seed)


def test_new_shapes_are_structured_by_category():
    for seed in SEEDS:
        # a picture: a frame standing proud of a recessed canvas
        (w, d, h), parts = _parts("picture", seed)
        front, _ = _relief(parts, (w, d, h))
        assert np.all(front[8:16, 8:16] < 0.8) and front[0, 12] == pytest.approx(1.0, abs=0.02)
        # a cushion: a bulging middle, thin round the edges
        size, parts = _parts("cushion", seed)
        front, _ = _relief(parts, size)
        assert front[12, 12] > 0.95 and front[0, 0] < 0.8 and front[23, 23] < 0.8
        # a chest of drawers: three to five rows of wide drawer fronts, one above the other
        (w, d, h), parts = _parts("chest of drawers", seed)
        fronts = [m for m, _ in parts if m.extents[1] < 0.03 and m.extents[0] > 0.3 * w and m.extents[2] < h / 3]
        assert len({round(m.bounds[0, 2], 3) for m in fronts}) >= 3
        # a stool: three or four long legs under a thin seat, nothing above the seat
        (w, d, h), parts = _parts("stool", seed)
        seat = max(parts, key=lambda p: p[0].bounds[1, 2])[0]
        assert seat.extents[2] < 0.06 and seat.extents[0] > 0.9 * w
        legs = [m for m, _ in parts if m.extents[2] > 0.8 * (h - seat.extents[2]) and m is not seat]
        assert len(legs) in (3, 4)
        # a towel: a rail across the top, the back layer hanging lower than the front one
        (w, d, h), parts = _parts("towel", seed)
        rail = parts[0][0]
        assert rail.extents[0] == pytest.approx(w) and rail.bounds[1, 2] > h - 0.03
        cloth = sorted((m for m, _ in parts if m.extents[2] > 0.2 * h), key=lambda m: m.bounds[0, 1])
        assert cloth[0].bounds[0, 2] == pytest.approx(0.0, abs=1e-9) and cloth[-1].bounds[0, 2] > 0.02
        # a shower: a low tray over the whole footprint, a head up high, an open front
        (w, d, h), parts = _parts("shower", seed)
        tray = parts[0][0]
        assert tray.bounds[1, 2] <= 0.1 and tray.extents[0] == pytest.approx(w) and tray.extents[1] == pytest.approx(d)
        assert any(m.bounds[0, 2] > h - 0.25 and m.bounds[1, 2] < h - 0.08 and m.extents[0] > 0.1 for m, _ in parts)
        front, _ = _relief(parts, (w, d, h))
        assert np.mean(front[2:22, 4:20] > 0.9) < 0.6  # mostly open: one sees the inside
        # a bathtub: hollow from above, a rim all round
        size, parts = _parts("bathtub", seed)
        _, top = _relief(parts, size)
        assert top[12, 12] < 0.5 and top[0, 12] > 0.7 and top[12, 0] > 0.7 and top[23, 12] > 0.7
        # a counter: a worktop over the whole width, the fronts set back under it, a recessed toe-kick
        (w, d, h), parts = _parts("counter", seed)
        assert max(m.extents[0] for m, _ in parts if m.bounds[0, 2] >= h - 0.07) > 0.3 * w
        below = np.concatenate([m.vertices for m, _ in parts if m.bounds[1, 2] < h - 0.07 + 1e-9])
        assert below[:, 1].max() < d / 2 - 0.005
        kick = below[below[:, 2] < 0.09]
        assert kick[:, 1].max() < d / 2 - 0.05
        # a fireplace: a dark firebox set back behind the surround, a hearth in front
        (w, d, h), parts = _parts("fireplace", seed)
        dark = [m for m, s in parts if s <= 0.25]
        assert dark and all(m.bounds[1, 1] < d / 2 - 0.2 for m in dark)
        hearth = parts[0][0]
        assert hearth.bounds[1, 2] <= 0.06 and hearth.bounds[1, 1] == pytest.approx(d / 2)
        # gym equipment: a treadmill's long dark belt or a bar with weight plates
        (w, d, h), parts = _parts("gym equipment", seed)
        belt = [m for m, s in parts if s <= 0.2 and m.extents[1] > 0.6 * d]
        plates = [m for m, s in parts if s <= 0.25 and m.extents[0] < 0.05 and m.extents[2] > 0.15]
        assert belt or len(plates) >= 2
        # seating: a padded top over the whole footprint, low and backless
        size, parts = _parts("seating", seed)
        _, top = _relief(parts, size)
        assert np.mean(top > 0.75) > 0.85
        # clothes: four to nine garments in planes across the rail
        (w, d, h), parts = _parts("clothes", seed)
        garments = [m for m, _ in parts if m.extents[0] <= 0.05 and m.extents[1] >= 0.08 and m.extents[2] >= 0.3]
        assert len({round(m.bounds[0, 0], 3) for m in garments}) >= 4


def test_wall_tv_is_a_flat_screen():
    for seed in range(5):
        size = (1.2, 0.05, 0.7)
        parts = object_parts("tv", size, seed)
        assert len(parts) == 2  # the screen and its glass: no stand, no neck
        verts = np.concatenate([m.vertices for m, _ in parts])
        assert verts[:, 2].min() == pytest.approx(0.0, abs=1e-9)
        assert np.allclose(verts.min(0), [-0.6, -0.025, 0.0]) and np.allclose(verts.max(0), [0.6, 0.025, 0.7])
        screen, glass = parts[0][0], parts[1][0]
        assert screen.bounds[0, 1] == pytest.approx(-0.025)  # the back against the wall
        assert glass.bounds[1, 1] == pytest.approx(0.025) and parts[1][1] < 0.5  # dark glass in front
        # what reaches down to the bottom tenth is the screen itself (bezel and glass), no stand or neck
        assert all(m.extents[0] >= 0.9 * size[0] and m.extents[2] >= 0.9 * size[2] for m, _ in parts)
    assert len(object_parts("tv", (1.0, 0.1, 0.6), 0)) == 4  # 0.1 m deep: still on a stand


OLD_DIGESTS = {  # the first ten builders' meshes before the new categories: old scenes render alike
    "chair": "017c35770c7ffb68", "couch": "8266c6345d4ab144", "bed": "92b617a82e47cca8",
    "toilet": "c0de3843838d8bab", "tv": "e6f173a18a66c187", "potted plant": "59c3321ebffa7e25",
    "sink": "219b53f003f54608", "table": "a2e59298e4cbcbc3", "cabinet": "eb9e6b3c5bbef21e",
    "shelf": "1c3b4bebfa52ea0c",
}


@pytest.mark.parametrize("category", sorted(OLD_DIGESTS))
def test_old_builders_are_unchanged(category):
    h = hashlib.sha256()
    for size in [(0.8, 0.6, 1.0), (1.2, 0.25, 0.7)]:
        for seed in range(3):
            for m, shade in object_parts(category, size, seed):
                h.update(np.round(m.vertices, 9).tobytes())
                h.update(m.faces.astype(np.int64).tobytes())
                h.update(np.float64(shade).tobytes())
    assert h.hexdigest()[:16] == OLD_DIGESTS[category]
