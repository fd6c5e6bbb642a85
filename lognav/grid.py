"""Planar geometry shared by every layer: the grid frame of every 2D map, and angles.

The grid frame is shared by every 2D map: the ground-truth navigable grid, the robot's occupancy
map, its room segmentation and the topometric graph's label image.

Cell ``(row, col)`` covers ``origin + [col, col + 1) * res`` in x and ``origin + [row, row + 1) * res``
in y (world frame, z up); its centre is ``origin + ((col + 0.5) * res, (row + 0.5) * res)``. Rows
grow with y, columns with x, so an image of the grid shows the world flipped vertically.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def wrap_angle(angle: float) -> float:
    """Angle wrapped to ``[-pi, pi)`` [rad]."""
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


@dataclass(frozen=True)
class GridFrame:
    """Where a grid lies in the world.

    Attributes
    ----------
    origin : (2,) float, world frame [m], the outer corner of cell (0, 0)
    resolution : float, cell side [m]
    shape : (rows, cols)
    """

    origin: tuple
    resolution: float
    shape: tuple

    @classmethod
    def of(cls, origin, resolution: float, shape) -> "GridFrame":
        return cls(tuple(float(v) for v in np.asarray(origin, float).reshape(2)), float(resolution),
                   tuple(int(v) for v in shape))

    def to_cells(self, xy) -> np.ndarray:
        """(n, 2) int ``(row, col)`` of the cells containing world points ``xy`` (n, 2) [m]."""
        rc = np.floor((np.asarray(xy, float).reshape(-1, 2) - self.origin) / self.resolution).astype(int)
        return rc[:, ::-1]

    def to_world(self, cells) -> np.ndarray:
        """(n, 2) float [m]: world centres of ``cells`` (n, 2) int ``(row, col)``."""
        cells = np.asarray(cells).reshape(-1, 2)
        return np.asarray(self.origin) + (cells[:, ::-1] + 0.5) * self.resolution

    def to_fractional(self, xy) -> np.ndarray:
        """(..., 2) float ``(col, row)`` coordinates of world points ``xy`` (..., 2) in cell units,
        cell centres at integers (what scikit-image's ``draw`` functions rasterise)."""
        return (np.asarray(xy, float) - np.asarray(self.origin)) / self.resolution - 0.5

    def cell_centers(self) -> tuple[np.ndarray, np.ndarray]:
        """World x and y of every cell centre, each (rows, cols) float [m]."""
        rows, cols = self.shape
        xs = self.origin[0] + (np.arange(cols) + 0.5) * self.resolution
        ys = self.origin[1] + (np.arange(rows) + 0.5) * self.resolution
        return np.meshgrid(xs, ys)

    def inside(self, cells) -> np.ndarray:
        """(n,) bool: which ``(row, col)`` cells lie on the grid."""
        cells = np.asarray(cells).reshape(-1, 2)
        return (cells[:, 0] >= 0) & (cells[:, 0] < self.shape[0]) & (cells[:, 1] >= 0) & (cells[:, 1] < self.shape[1])
