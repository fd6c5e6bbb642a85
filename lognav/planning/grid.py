"""Planning on an observed occupancy grid: where the robot's centre may go, frontiers, geodesic
neighbourhoods, straight-line checks and string pulling.

Shared by exploration (:mod:`lognav.explore.frontier`) and navigation: everything here reads only
the robot's own map (UNKNOWN / FREE / OCCUPIED cells, :mod:`lognav.memory.occupancy`), never
ground truth. Grid frame: :mod:`lognav.grid`.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from ..memory.occupancy import FREE, OCCUPIED, UNKNOWN

FOOTPRINT_SLACK_CELLS = 1.5
"""The robot's own footprint, where planning may cross unseen floor, is its radius plus this [cells]."""


def disk(radius_cells: float) -> np.ndarray:
    """(2r + 1, 2r + 1) bool: the cells within ``radius_cells`` of the centre cell."""
    r = int(np.ceil(radius_cells))
    yy, xx = np.mgrid[-r:r + 1, -r:r + 1]
    return (yy**2 + xx**2) <= radius_cells**2


def stamp(mask: np.ndarray, cell, footprint: np.ndarray) -> np.ndarray:
    """``mask`` with ``footprint`` (odd square bool) centred at ``cell`` set True (clipped)."""
    r = footprint.shape[0] // 2
    out = np.zeros_like(mask)
    r0, c0 = cell[0] - r, cell[1] - r
    rs, cs = slice(max(r0, 0), min(r0 + 2 * r + 1, mask.shape[0])), slice(max(c0, 0), min(c0 + 2 * r + 1, mask.shape[1]))
    out[rs, cs] = footprint[rs.start - r0:rs.stop - r0, cs.start - c0:cs.stop - c0]
    return out


def planning_mask(grid: np.ndarray, forbidden: np.ndarray, robot_cell, radius: float, agent_radius: float,
                  resolution: float) -> np.ndarray:
    """Cells the robot's centre may be planned through: observed free and ``radius`` clear.

    Parameters
    ----------
    grid : (rows, cols) int8, the observed occupancy (UNKNOWN, FREE, OCCUPIED)
    forbidden : (rows, cols) bool, cells the robot's centre cannot reach (bumper contacts: the
        robot was stopped on its way into them)
    robot_cell : (int, int), the robot's ``(row, col)``
    radius : float [m], clearance required from unknown and occupied cells
    agent_radius : float [m], clearance required from occupied cells in the footprint
    resolution : float [m]

    Returns
    -------
    (rows, cols) bool
        Unknown counts as blocked, except in the robot's own footprint (a disk of ``agent_radius``
        plus :data:`FOOTPRINT_SLACK_CELLS` round it), where only ``agent_radius`` clearance from
        occupied cells is asked: the robot can always leave a spot whose floor it has not seen
        (the floor under and right in front of the camera is out of its view).
    """
    occupied = grid == OCCUPIED
    ok = ndimage.distance_transform_edt(~(occupied | (grid == UNKNOWN))) * resolution > radius
    footprint = stamp(ok, robot_cell, disk(agent_radius / resolution + FOOTPRINT_SLACK_CELLS))
    if footprint.any():
        r0, c0 = np.nonzero(footprint)
        win = (slice(max(r0.min() - 20, 0), r0.max() + 21), slice(max(c0.min() - 20, 0), c0.max() + 21))
        clear = ndimage.distance_transform_edt(~occupied[win]) * resolution > agent_radius
        footprint[win] &= clear
    ok = (ok | footprint) & ~forbidden
    ok[robot_cell] = True  # the robot stands there (collision-checked by the ground truth)
    return ok


def frontier_mask(grid: np.ndarray, dead: np.ndarray, min_cells: int) -> tuple[np.ndarray, int]:
    """Frontier clusters: observed-free cells next to unknown ones, 8-connected, not dropped.

    Returns
    -------
    labels : (rows, cols) int, cluster id per cell (0 = none), only clusters of >= ``min_cells``
    n : int, the largest id
    """
    edge = (grid == FREE) & ndimage.binary_dilation(grid == UNKNOWN, structure=np.ones((3, 3))) & ~dead
    labels, n = ndimage.label(edge, structure=np.ones((3, 3)))
    if n == 0:
        return labels, 0
    sizes = np.bincount(labels.ravel())
    keep = sizes >= min_cells
    keep[0] = False
    remap = np.zeros(n + 1, int)
    remap[keep] = np.arange(1, keep.sum() + 1)
    return remap[labels], int(keep.sum())


def spread(labels: np.ndarray, free: np.ndarray, steps: int, with_steps: bool = False):
    """Grow labels ``steps`` cells through ``free`` (8-connected): a geodesic neighbourhood.

    Parameters
    ----------
    labels : (rows, cols) int, seeds (> 0)
    free : (rows, cols) bool, where labels may grow
    steps : int

    Returns
    -------
    grown : (rows, cols) int
    reached : (rows, cols) int, only with ``with_steps``: the step at which each cell was reached
        (0 for the seeds, -1 where not reached)
    """
    out = labels.copy()
    reached = np.where(labels > 0, 0, -1)
    seeds = np.nonzero(labels > 0)
    if len(seeds[0]):
        # only free cells within `steps` of a seed can change: work on that window
        rr, cc = np.nonzero(free)
        rr, cc = np.r_[rr, seeds[0]], np.r_[cc, seeds[1]]
        lo_r = max(seeds[0].min() - steps, rr.min()) - 1
        hi_r = min(seeds[0].max() + steps, rr.max()) + 2
        lo_c = max(seeds[1].min() - steps, cc.min()) - 1
        hi_c = min(seeds[1].max() + steps, cc.max()) + 2
        win = (slice(max(lo_r, 0), hi_r), slice(max(lo_c, 0), hi_c))
        o, f, r = out[win], free[win], reached[win]  # views: written in place
        for k in range(1, steps + 1):
            grown = ndimage.grey_dilation(o, size=(3, 3))
            new = (o == 0) & f & (grown > 0)
            if not new.any():
                break
            o[new] = grown[new]
            r[new] = k
    return (out, reached) if with_steps else out


def line_clear(mask: np.ndarray, a, b) -> bool:
    """Whether the straight segment between cells ``a`` and ``b`` stays on ``mask``."""
    n = int(np.ceil(np.hypot(b[0] - a[0], b[1] - a[1]) * 4)) + 1  # 4 samples per cell
    t = np.linspace(0.0, 1.0, n)
    r = np.round(a[0] + (b[0] - a[0]) * t).astype(int)
    c = np.round(a[1] + (b[1] - a[1]) * t).astype(int)
    return bool(mask[r, c].all())


def smooth_path(cells: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Greedy string pulling: keep a cell only where the straight shortcut would leave ``mask``.

    Parameters
    ----------
    cells : (n, 2) int, a connected ``(row, col)`` chain on ``mask``
    mask : (rows, cols) bool

    Returns
    -------
    (k, 2) int, the kept cells, first and last included
    """
    cells = np.asarray(cells)
    if len(cells) <= 2:
        return cells
    kept = [0]
    anchor = 0
    for j in range(2, len(cells)):
        if not line_clear(mask, cells[anchor], cells[j]):
            anchor = j - 1
            kept.append(anchor)
    kept.append(len(cells) - 1)
    return cells[kept]
