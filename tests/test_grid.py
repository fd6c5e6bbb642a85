"""The shared grid frame: cells and world points round-trip, the maps use the same convention."""

import numpy as np

from lognav.grid import GridFrame


def test_cells_and_world_points_round_trip():
    frame = GridFrame.of((-1.0, 2.0), 0.05, (40, 60))
    cells = np.array([[0, 0], [3, 7], [39, 59]])
    centres = frame.to_world(cells)
    np.testing.assert_allclose(centres[0], [-0.975, 2.025])
    np.testing.assert_array_equal(frame.to_cells(centres), cells)
    # a point anywhere inside a cell maps to it; rows follow y, columns follow x
    assert frame.to_cells([[-1.0 + 7 * 0.05 + 0.049, 2.0 + 3 * 0.05 + 0.001]]).tolist() == [[3, 7]]
    np.testing.assert_allclose(frame.to_fractional(centres), cells[:, ::-1], atol=1e-9)
    xs, ys = frame.cell_centers()
    assert xs.shape == (40, 60) and xs[0, 7] == centres[1, 0] and ys[3, 0] == centres[1, 1]
    assert frame.inside([[0, 0], [40, 0], [-1, 5], [39, 59]]).tolist() == [True, False, False, True]


def test_navgrid_and_occupancy_share_the_frame(small_grid):
    from lognav.memory.occupancy import OccupancyMap

    occ = OccupancyMap(origin=small_grid.origin, shape=small_grid.shape)
    xy = np.array([[1.234, 2.345], [3.3, 0.71]])
    np.testing.assert_array_equal(occ.to_cells(xy), small_grid.frame.to_cells(xy))
    assert small_grid.to_cell(xy[0]) == tuple(small_grid.frame.to_cells(xy[:1])[0])
