"""Floor evidence: where the depth camera looked for the floor and saw none.

A depth pixel whose ray meets the floor plane within the sensor's range must see the floor there,
unless something nearer blocks it (then it returns that nearer surface). If it returns nothing,
or a surface beyond the floor plane, there is no floor at that place: the outside seen through an
open exterior door, a drop. The occupancy map carves free space along each image column up to
its nearest obstacle (:meth:`lognav.memory.occupancy.OccupancyMap.integrate`), so through an open
exterior door it also carves the empty outside up to a wall beyond; the rooms are segmented
without the cells that were seen to have no floor (:func:`rooms_occupancy`).

The floor nearer than about 1.5 m is below a level camera's view, so where the robot stood in an
exterior doorway the carve just outside it cannot be checked by any pixel; free cells never seen
as floor that join the cells seen to have none have no floor either (``grow_unseen``), and the
growth stops at floor that was seen and where the robot itself stood.

Usage::

    evidence = FloorEvidence()
    for frame in frames:
        evidence.add(frame.depth, intrinsics, frame.world_T_cam, stride)
    room_map = rooms_occupancy(occupancy, evidence)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .occupancy import OccupancyMap


@dataclass(frozen=True)
class FloorEvidenceConfig:
    """Which pixels say "no floor here"."""

    floor_z: float = 0.0
    """Height of the floor plane, world frame [m]."""
    floor_band: float = 0.08
    """Points lower than this are floor [m] (as :class:`lognav.memory.occupancy.OccupancyConfig`)."""
    depth_range: tuple = (0.5, 5.0)
    """The sensor's valid z-depth range [m]: a floor outside it returns nothing and says nothing."""
    beyond_margin: float = 0.3
    """A return this much deeper than the floor plane [m] passed where the floor should be."""
    min_views: int = 2
    """Frames that saw no floor at a cell before it counts as having none (one stray frame is not)."""
    grow_unseen: bool = True
    """Free cells never seen as floor (nor stood on) that connect to cells seen to have no floor have
    none either: the floor within about 1.5 m of a level camera is below its view, so the carve
    through an open exterior door right in front of the robot is checked by no pixel."""
    grow_min_area: float = 1.0
    """Only a piece of no-floor cells at least this large grows [m^2]: the outside seen through a
    door is square metres of it, a stray patch beside furniture (a few tenths) is not."""
    footprint_radius: float = 0.18
    """Where the camera stood, the floor within this radius is proven (the robot stood on it) [m]."""
    spacing: float = 0.025
    """Between two neighbouring pixel rows of a column that both saw no floor, the floor between
    their two places on it is unseen too; it is sampled this finely [m] (far away, one pixel row
    spans tens of centimetres of floor)."""


class FloorEvidence:
    """Per frame, the world points where the floor was looked for and not seen, and where it was seen.

    Parameters
    ----------
    config : FloorEvidenceConfig
    """

    def __init__(self, config: FloorEvidenceConfig | None = None):
        self.config = config or FloorEvidenceConfig()
        self._missing: list[np.ndarray] = []
        self._seen: list[np.ndarray] = []
        ring = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
        radii = np.arange(0.0, self.config.footprint_radius + 1e-9, self.config.spacing)
        # (k, 2) [m]: offsets from the camera of the floor the robot stands on
        self._footprint = (radii[:, None, None] * np.stack([np.cos(ring), np.sin(ring)], -1)[None]).reshape(-1, 2)

    def add(self, depth: np.ndarray, intrinsics: np.ndarray, world_T_cam: np.ndarray, stride: int = 1) -> None:
        """Fold in one frame.

        Parameters
        ----------
        depth : (h, w) float [m], z-depth, 0 = no return
        intrinsics : (3, 3) float [px]
        world_T_cam : (4, 4) float
        stride : int
            Every ``stride``-th pixel row and column, as the occupancy map samples them.
        """
        cfg = self.config
        stride = max(1, int(stride))
        v, u = np.mgrid[0:depth.shape[0]:stride, 0:depth.shape[1]:stride]
        z = depth[v, u]
        ray_cam = np.stack([(u + 0.5 - intrinsics[0, 2]) / intrinsics[0, 0],
                            (v + 0.5 - intrinsics[1, 2]) / intrinsics[1, 1], np.ones(u.shape)], axis=-1)
        ray = ray_cam @ world_T_cam[:3, :3].T  # unit z in the camera frame: the ray parameter is z-depth
        origin = world_T_cam[:3, 3]
        down = ray[..., 2] < -1e-6
        t_floor = np.where(down, (cfg.floor_z - origin[2]) / np.where(down, ray[..., 2], -1.0), np.inf)
        lo, hi = cfg.depth_range
        expects_floor = down & (t_floor >= lo) & (t_floor <= hi)
        # only up to what the column itself saw beyond: a column with nothing valid (a wall nearer
        # than the sensor's minimum depth returns nothing too) says nothing about the floor
        valid = z > 0
        p = origin + ray * z[..., None]
        horizontal = np.linalg.norm(p[..., :2] - origin[:2], axis=-1)
        seen_beyond = np.where(valid, horizontal, -np.inf).max(axis=0)  # (w',) per column [m]
        floor_at = np.linalg.norm(ray[..., :2], axis=-1) * np.where(expects_floor, t_floor, 0.0)
        missing = expects_floor & ((z <= 0) | (z > t_floor + cfg.beyond_margin)) & (floor_at < seen_beyond[None, :])
        at = origin[:2] + ray[..., :2] * np.where(expects_floor, t_floor, 0.0)[..., None]  # (h', w', 2)
        if missing.any():
            self._missing.append(self._bins(np.concatenate([at[missing], self._between(missing, at)])))
        seen = valid & (p[..., 2] <= cfg.floor_z + cfg.floor_band)
        footprint = origin[:2] + self._footprint
        self._seen.append(self._bins(np.concatenate([p[seen][:, :2], self._between(seen, p[..., :2]), footprint])))

    def _between(self, mask: np.ndarray, at: np.ndarray) -> np.ndarray:
        """(k, 2) float [m]: points every ``spacing`` between the places ``at`` (h', w', 2) of
        vertically neighbouring pixels of one column that are both in ``mask`` (h', w')."""
        both = mask[:-1] & mask[1:]
        a, b = at[:-1][both], at[1:][both]
        if not len(a):
            return np.zeros((0, 2))
        n = int(min(64, np.ceil(np.linalg.norm(b - a, axis=1).max(initial=0.0) / self.config.spacing) + 1))
        s = np.linspace(0.0, 1.0, max(n, 2))[None, :, None]
        return (a[:, None] + (b - a)[:, None] * s).reshape(-1, 2)

    def _bins(self, xy: np.ndarray) -> np.ndarray:
        """(k, 2) int32: the distinct ``spacing``-sized bins the points (n, 2) [m] fall in (a frame's
        few hundred bins, not its thousands of points, are kept)."""
        return np.unique(np.floor(xy / self.config.spacing).astype(np.int32), axis=0)

    def _count(self, frames: list, occupancy: OccupancyMap) -> np.ndarray:
        """(rows, cols) int: in how many frames each cell holds at least one of the points."""
        counts = np.zeros(occupancy.shape, np.int32)
        if occupancy.origin is None:
            return counts
        for bins in frames:
            cells = occupancy.to_cells((bins + 0.5) * self.config.spacing)
            cells = np.unique(cells[occupancy.frame.inside(cells)], axis=0)
            counts[cells[:, 0], cells[:, 1]] += 1
        return counts

    def no_floor(self, occupancy: OccupancyMap) -> np.ndarray:
        """(rows, cols) bool on ``occupancy``'s grid: cells seen to have no floor in at least
        ``min_views`` frames and never seen as floor; with ``grow_unseen``, also the free cells never
        seen as floor connected to those (4-neighbours)."""
        seen = self._count(self._seen, occupancy) > 0
        none = (self._count(self._missing, occupancy) >= self.config.min_views) & ~seen
        if not self.config.grow_unseen or not none.any():
            return none
        # seen floor far away is sampled a column apart: one cell round it closes the gaps
        candidates = none | ((occupancy.free_count > 0) & ~ndimage.binary_dilation(seen))
        pieces, n = ndimage.label(none)
        areas = ndimage.sum_labels(np.ones(none.shape), pieces, np.arange(1, n + 1)) * occupancy.resolution**2
        large = np.isin(pieces, 1 + np.flatnonzero(areas >= self.config.grow_min_area))
        labels, _ = ndimage.label(candidates)
        grown = np.isin(labels, np.unique(labels[large])) & (labels > 0)  # label 0: not a candidate
        return none | grown


def rooms_occupancy(occupancy: OccupancyMap, evidence: FloorEvidence | None) -> OccupancyMap:
    """The occupancy the rooms are segmented on: ``occupancy`` with the free cells that were seen
    to have no floor made unknown (its obstacle hits unchanged). The map the robot plans on stays
    ``occupancy`` itself."""
    if evidence is None or occupancy.origin is None:
        return occupancy
    free_count = np.where(evidence.no_floor(occupancy), 0, occupancy.free_count)
    return OccupancyMap.from_arrays(occupancy.origin, occupancy.hits, free_count, occupancy.config, occupancy.overhead)


__all__ = ["FloorEvidence", "FloorEvidenceConfig", "rooms_occupancy"]
