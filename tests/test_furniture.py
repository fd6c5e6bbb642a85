import numpy as np
import pytest

from lognav.categories import OBJECT_CATEGORIES
from lognav.scenes.furniture import BUILDERS, object_parts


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
