"""Grid planning on the robot's own map: frontiers, the planning mask, string pulling."""

import numpy as np

from lognav.memory.occupancy import FREE, OCCUPIED, UNKNOWN
from lognav.planning import grid as G


def test_frontiers_and_planning_mask_on_a_toy_map():
    grid = np.full((40, 40), UNKNOWN, np.int8)
    grid[5:35, 5:20] = FREE
    grid[5:35, 20] = OCCUPIED
    grid[18:22, 20] = FREE  # a gap in the wall, unknown behind it
    labels, n = G.frontier_mask(grid, np.zeros_like(grid, bool), min_cells=3)
    assert n >= 1 and labels[20, 20] > 0  # the gap is a frontier
    assert (labels[grid != FREE] == 0).all()
    ok = G.planning_mask(grid, np.zeros_like(grid, bool), (20, 6), 0.23, 0.18, 0.05)
    assert ok[20, 12] and not ok[20, 19]  # clear in the middle, not next to the wall
    assert ok[20, 6]  # own cell, although 0.05 m from the unknown border
    rr, cc = np.nonzero(ok & (grid == UNKNOWN))  # unseen cells only inside the robot's own footprint
    assert len(rr) and (np.hypot(rr - 20, cc - 6) <= 0.18 / 0.05 + G.FOOTPRINT_SLACK_CELLS).all()
    chain = np.array([(20, c) for c in range(6, 15)])
    assert len(G.smooth_path(chain, ok)) == 2
