"""Regions (rooms) and entrances (doors) segmented from an observed occupancy map.

Only what the robot observed is used: the free, occupied and unknown cells of an
:class:`~lognav.memory.occupancy.OccupancyMap`. No ground truth enters.

Algorithm (walls, doorway gaps, watershed)
------------------------------------------
HOV-SG segments rooms from a wall skeleton with a distance transform and a watershed; doors are
where the free space narrows between walls. We keep that shape but find doorways explicitly as
*gaps in wall lines*, which also works for the 2 m wide doorways of ProcTHOR houses (as wide as a
small room, so no clearance threshold can tell them from the room)::

    1. orientation   the dominant wall direction (Manhattan world: walls in two perpendicular
                     directions) is estimated from the occupied cells' edge orientations and refined
                     by profile sharpness; the map is resampled so that walls run along the grid axes
                     (nothing happens for an axis-aligned house);
    2. walls         occupied cells in long (>= wall_min_length) and thin (<= wall_max_thickness)
                     straight runs. A piece seen from both sides (free space within jamb_face_depth
                     on both sides over wall_min_faced) is a wall between rooms: it is extended along
                     its line until free space (through furniture standing against it and what that
                     furniture hides), stopping after it crosses a perpendicular wall; a piece seen
                     from one side only (a furniture face, an outer wall) only through occupied cells;
    3. doorways      from each end of a two-sided wall, walk along its line: observed-free cells
                     followed by an occupied cell (the other jamb) after door_min_width..door_max_width
                     make a doorway when both jambs are walls seen from both sides right at the gap
                     (not furniture; not a perpendicular wall, which is how a corridor crossing looks;
                     a doorway may end at a crossing wall only from a free wall end, not a corner),
                     both jambs reach above door height (overhead hits along them: a shower panel,
                     a shelf or gym equipment seen from both sides does not) and the space on both
                     sides of the gap is observed free; the jambs' lines are continued as walls
                     through what is not free space;
       Doorways are also found under *lintels* (``lintels``): passable cells with overhead
                     structure (points 2.2-2.45 m high) in a thin straight band whose floor was seen,
                     with free space right beside it on both sides, which finds a door that fills a
                     whole wall between two corners, where no jamb shows;
    4. seeds         connected components of observed-free cells (eroded by seed_erosion, so sensing
                     slits at wall joints join nothing) with walls and doorway gaps removed;
    5. watershed     the seeds flood the house's interior (free, furniture and enclosed unknown
                     cells) without crossing walls or doorway gaps (a breadth-first watershed);
    6. merging       regions touching over more than merge_contact without a wall between them (one
                     room split by furniture) merge; regions smaller than min_region_area, and
                     regions no doorway leads into (a room part cut off by a furniture line), join
                     the neighbour they touch most without a two-sided wall between;
    7. entrances     a doorway with different regions on its two sides becomes an entrance between
                     them ("door"); regions that still touch without a doorway get a "passage"
                     entrance at the middle of their contact.

Rooms joined by an open-plan opening (no wall) cannot be separated by geometry alone and come out
as one region.

Grid frame: the occupancy map's (``cell (row, col)`` centre at ``origin + ((col + 0.5) * res,
(row + 0.5) * res)``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from scipy import ndimage

from ..grid import GridFrame
from .occupancy import FREE, OCCUPIED, OccupancyMap


@dataclass(frozen=True)
class RoomSegConfig:
    """Parameters of :func:`segment_regions` (chosen on ``lognav.seeds.TUNE_HOUSE_SEEDS`` houses)."""

    wall_min_length: float = 0.3
    """Shortest straight occupied run that counts as a wall piece [m]."""
    wall_min_faced: float = 0.2
    """Length of a wall piece that must be seen from both sides [m] (else: furniture or outer wall)."""
    wall_max_thickness: float = 0.3
    """Thickest occupied run across a wall [m] (walls are ~0.1 m plus sensing noise)."""
    door_min_width: float = 0.5
    """Narrowest doorway gap [m]."""
    door_max_width: float = 2.6
    """Widest doorway gap [m]; wider gaps are open-plan openings."""
    jamb_length: float = 0.5
    """Length of wall examined beside a doorway gap [m]."""
    jamb_face_depth: float = 0.15
    """A wall is seen from a side when free space lies this close to it [m]."""
    jamb_min_faced: float = 0.15
    """Length of each jamb that must be seen from both sides [m] (a real wall between two rooms)."""
    crossing_wall_length: float = 0.3
    """A doorway may end at a wall crossing its line (a door flush with a corner) that reaches this
    far beyond the line on both sides [m]."""
    corner_door_wall_length: float = 0.8
    """... when the wall on the other side of the gap is at least this long, thicker than one cell
    and seen from both sides along most of it [m]."""
    passage_depth: float = 0.3
    """A doorway needs observed free space this deep on both sides [m]."""
    passage_free_fraction: float = 0.6
    """Share of free cells required in that space."""
    seed_erosion: float = 0.1
    """Free space is eroded by this radius before seeding, so narrower slits join no seeds [m]."""
    seed_min_area: float = 0.25
    """Free-space components smaller than this do not seed a region [m^2]."""
    min_region_area: float = 1.5
    """Regions smaller than this join their neighbour [m^2], unless a doorway leads into them
    (see ``door_room_min_area``)."""
    door_room_min_area: float = 0.4
    """A region that a doorway from another region leads into stays a room down to this area [m^2]:
    closets, pantries and toilets of 0.5-1.5 m^2 are rooms with a door of their own."""
    hidden_wall_max_length: float = 3.0
    """A straight occupied run from the end of a wall between rooms to another wall (between rooms
    or the outer wall), up to this long, is a wall too [m], however thick: the wall behind
    furniture that stands flush against it (a bed, a table: wall and furniture are one occupied
    block, too thick for a wall piece), where the boundary between two rooms jogs. 0 disables it."""
    merge_doorless: bool = True
    """Merge regions that no doorway leads into with the neighbour they touch most."""
    merge_contact: float = 0.8
    """Regions touching over more than this without a wall or doorway between them merge [m]."""
    manhattan: bool = True
    """Estimate the dominant wall direction and rotate the map so walls run along the axes."""
    lintels: bool = True
    """Also find doorways under a lintel: passable cells with overhead structure over them
    (:attr:`OccupancyMap.overhead`) in a thin straight band between door_min_width and
    door_max_width long. This finds doors that fill a whole wall between two corners, where no
    jamb geometry shows."""
    lintel_min_hits: int = 2
    """Overhead hits before a cell counts as under a lintel."""
    lintel_max_depth: float = 0.45
    """Thickest band of lintel cells across the doorway [m] (a wall plus sensing spread)."""
    lintel_min_free: float = 0.8
    """Share of a lintel band's cells observed free (the floor under a doorway is seen)."""
    jamb_min_tall: float = 0.25
    """Share of each doorway jamb's length (up to ``jamb_length``) with overhead structure
    (:attr:`OccupancyMap.overhead`, points above door height) along it: walls reach the ceiling,
    furniture (a shower screen, a shelf, gym equipment seen from both sides) does not. Not applied
    to a map without overhead hits (a 2D scan); 0 disables it."""


@dataclass
class Doorway:
    """A gap in a wall line.

    Attributes
    ----------
    position : (2,) float, world frame [m]
        Centre of the gap.
    width : float [m]
    yaw : float [rad]
        Direction of the wall line.
    regions : tuple of (int, int)
        Region labels on the two sides (0 = none).
    kind : {"door", "passage"}
    """

    position: np.ndarray
    width: float
    yaw: float
    regions: tuple = (0, 0)
    kind: str = "door"


@dataclass
class Segmentation:
    """Result of :func:`segment_regions`.

    Attributes
    ----------
    labels : (rows, cols) int32
        Region label per cell of the occupancy grid (0 = no region: outside, walls).
    walls : (rows, cols) bool
        Cells of detected wall lines.
    doorways : list of Doorway
        Entrances between two different regions (doors and passages).
    origin : (2,) float [m], resolution : float [m]
        The grid frame (the occupancy map's).
    angle : float [rad]
        The dominant wall direction that was removed before processing.
    """

    labels: np.ndarray
    walls: np.ndarray
    doorways: list = field(default_factory=list)
    origin: np.ndarray = None
    resolution: float = 0.05
    angle: float = 0.0

    @property
    def region_ids(self) -> list[int]:
        return [int(v) for v in np.unique(self.labels) if v > 0]

    @property
    def frame(self) -> GridFrame:
        """Where the label image lies in the world (:class:`lognav.grid.GridFrame`)."""
        return GridFrame.of(self.origin, self.resolution, self.labels.shape)

    def to_world(self, cells) -> np.ndarray:
        """(n, 2) float [m]: centres of ``cells`` (n, 2) int ``(row, col)``."""
        return self.frame.to_world(cells)

    def to_cells(self, xy) -> np.ndarray:
        """(n, 2) int ``(row, col)`` of world points ``xy`` (n, 2) [m]."""
        return self.frame.to_cells(xy)


# -- small array helpers ---------------------------------------------------------------------------
def run_lengths(mask: np.ndarray) -> np.ndarray:
    """Length of the horizontal run of True cells each cell belongs to (0 where False).

    Parameters
    ----------
    mask : (rows, cols) bool

    Returns
    -------
    (rows, cols) int
    """
    rows, cols = mask.shape
    padded = np.zeros((rows, cols + 2), bool)
    padded[:, 1:-1] = mask
    flat = padded.ravel().astype(np.int8)
    d = np.diff(flat)
    starts = np.flatnonzero(d == 1) + 1
    ends = np.flatnonzero(d == -1) + 1
    out = np.zeros(flat.size, np.int32)
    lengths = ends - starts
    if len(lengths):
        marks = np.zeros(flat.size + 1, np.int64)
        np.add.at(marks, starts, lengths)
        np.add.at(marks, ends, -lengths)
        out = np.cumsum(marks)[:-1].astype(np.int32)
    return out.reshape(rows, cols + 2)[:, 1:-1]


def dominant_angle(occupied: np.ndarray) -> float:
    """Dominant wall direction modulo 90 deg [rad], in ``[-pi/4, pi/4)``, from occupied cells.

    Uses the orientation histogram of the occupancy edges (structure-tensor style, doubled angles
    folded to 4x so that perpendicular walls vote together).
    """
    img = ndimage.gaussian_filter(occupied.astype(float), 1.0)
    gy, gx = ndimage.sobel(img, 0), ndimage.sobel(img, 1)
    mag = np.hypot(gx, gy)
    keep = mag > 0.1 * (mag.max() + 1e-12)
    if keep.sum() < 20:
        return 0.0
    theta = np.arctan2(gy[keep], gx[keep])
    z = np.sum(mag[keep] * np.exp(4j * theta))
    return float(np.angle(z) / 4.0)


class _Frame:
    """A grid rotated by ``angle`` about its centre so that walls at ``angle`` run along the axes.

    ``orig_rc = M @ work_rc + offset`` with ``M = [[cos, sin], [-sin, cos]]`` on ``(row, col)``
    (rows are world y, columns world x).
    """

    def __init__(self, shape, angle: float):
        self.angle = float(angle)
        self.shape = tuple(shape)
        c, s = np.cos(angle), np.sin(angle)
        self.M = np.array([[c, s], [-s, c]])
        rows, cols = shape
        self.work_shape = (int(np.ceil(abs(c) * rows + abs(s) * cols)) + 2,
                           int(np.ceil(abs(s) * rows + abs(c) * cols)) + 2)
        self.c_orig = (np.array(shape) - 1) / 2.0
        self.c_work = (np.array(self.work_shape) - 1) / 2.0
        self.offset = self.c_orig - self.M @ self.c_work

    def to_work(self, arr: np.ndarray, cval) -> np.ndarray:
        """Resample an original grid onto the work grid (nearest cell)."""
        return ndimage.affine_transform(arr, self.M, offset=self.offset, output_shape=self.work_shape,
                                        order=0, mode="constant", cval=cval, prefilter=False)

    def to_orig(self, arr: np.ndarray, cval=0) -> np.ndarray:
        """Resample a work grid back onto the original grid (nearest cell)."""
        Mi = self.M.T
        return ndimage.affine_transform(arr, Mi, offset=self.c_work - Mi @ self.c_orig, output_shape=self.shape,
                                        order=0, mode="constant", cval=cval, prefilter=False)

    def rc_to_orig(self, rc) -> np.ndarray:
        """(row, col) float of the work grid -> of the original grid."""
        return self.M @ np.asarray(rc, float) + self.offset


def _refine_angle(occupied: np.ndarray, angle: float, span_deg: float = 1.5, step_deg: float = 0.1) -> float:
    """The angle near ``angle`` whose rotation makes the occupied cells' row and column profiles
    sharpest (walls fall in few rows/columns)."""
    best, best_score = angle, -np.inf
    occ = occupied.astype(np.uint8)
    for d in np.arange(-span_deg, span_deg + 1e-9, step_deg):
        a = angle + np.deg2rad(d)
        w = _Frame(occ.shape, a).to_work(occ, 0).astype(float)
        score = np.sum(w.sum(1) ** 2) + np.sum(w.sum(0) ** 2)
        if score > best_score:
            best, best_score = a, score
    return float(best)


# -- the segmentation -------------------------------------------------------------------------------
def _wall_pieces(occ: np.ndarray, free: np.ndarray, inside: np.ndarray, res: float, cfg: RoomSegConfig,
                 perpendicular: np.ndarray | None = None):
    """Horizontal wall pieces.

    Returns
    -------
    pieces : list of (r0, r1, c0, c1)
        Inclusive boxes of the walls seen from both sides, extended along their line.
    wall, strong : (rows, cols) bool
        All wall cells; those of walls seen from both sides.
    core : (rows, cols) bool
        The thin runs of walls seen from both sides, not extended.
    """
    min_len = max(2, int(round(cfg.wall_min_length / res)))
    max_th = max(1, int(round(cfg.wall_max_thickness / res)))
    hrun = run_lengths(occ)
    vrun = run_lengths(occ.T).T
    thin_long = occ & (hrun >= min_len) & (vrun <= max_th)
    if perpendicular is None:
        perpendicular = np.zeros_like(occ)
    face = max(1, int(round(cfg.jamb_face_depth / res)))
    min_faced = max(1, int(round(cfg.wall_min_faced / res)))
    labels, n = ndimage.label(thin_long, structure=np.ones((3, 3)))
    pieces = []
    wall = np.zeros_like(occ)
    strong = np.zeros_like(occ)
    core_mask = np.zeros_like(occ)
    for k, sl in enumerate(ndimage.find_objects(labels), start=1):
        if sl is None:
            continue
        c0, c1 = sl[1].start, sl[1].stop - 1
        if c1 - c0 + 1 < min_len:
            continue
        # the wall's core band: rows the piece fills along much of its length (bits of furniture
        # touching the wall do not widen it)
        per_row = (labels[sl] == k).sum(1)
        core = np.flatnonzero(per_row >= 0.3 * per_row.max())
        r0, r1 = sl[0].start + int(core.min()), sl[0].start + int(core.max())
        if r1 - r0 + 1 > max_th + 2:
            continue
        # a wall between rooms is seen from both sides somewhere; a furniture face seen from the
        # room (unknown behind it) or the house's outer wall is not a room boundary
        above = free[r1 + 1:r1 + 1 + face, c0:c1 + 1].any(0)
        below = free[max(0, r0 - face):r0, c0:c1 + 1].any(0)
        two_faced = (above & below).sum() >= min_faced
        # extend along the line: a wall seen from both sides until free space (through furniture
        # against it and what furniture hides: a wall with a bed on one side and a wardrobe on the
        # other); a one-sided piece (a furniture face, a wall of an unvisited room) only through
        # occupied cells
        band = slice(r0, r1 + 1)
        e0, e1 = c0, c1
        if two_faced:
            # (a band that the resampling of a rotated map widened may show free cells beside a
            # wall that is still there: half the band occupied continues it)
            go = lambda c: ((free[band, c].mean() < 0.5 or occ[band, c].mean() >= 0.5)  # noqa: E731
                            and inside[band, c].all())
        else:
            go = lambda c: occ[band, c].mean() >= 0.5  # noqa: E731
        e1 = _walk(e1, 1, go, perpendicular, band, occ.shape[1])
        e0 = _walk(e0, -1, go, perpendicular, band, occ.shape[1])
        if two_faced:  # doorways are searched from the ends of walls between rooms only
            pieces.append((r0, r1, e0, e1))
        wall[band, e0:e1 + 1] = True
        if two_faced:
            strong[band, e0:e1 + 1] = True
            core_mask[labels == k] = True
        wall[labels == k] = True
    return pieces, wall, strong, core_mask


def _run_columns(occ, r0, r1, c, step, length):
    """Columns of the occupied run crossing the band ``r0..r1``, from column ``c`` walking ``step``
    (at most ``length``)."""
    for _ in range(length):
        if not (0 <= c < occ.shape[1]) or not occ[r0:r1 + 1, c].any():
            return
        yield c
        c += step


def _faced(occ, free, r0, r1, c, step, length, face) -> int:
    """Columns of the occupied run starting at column ``c`` (walking ``step``) with free cells
    within ``face`` cells on both sides of the band ``r0..r1``."""
    below, above = slice(max(0, r0 - face), r0), slice(r1 + 1, min(occ.shape[0], r1 + 1 + face))
    return sum(int(free[below, cc].any() and free[above, cc].any()) for cc in _run_columns(occ, r0, r1, c, step, length))


def _crossing_wall(occ, r0, r1, c, step, length: int) -> bool:
    """Whether an occupied run crosses the band ``r0..r1`` at column ``c`` (or the next two
    columns along ``step``), reaching ``length`` cells beyond the band on both sides."""
    rows, cols = occ.shape
    for k in range(3):
        cc = c + k * step
        if not (0 <= cc < cols):
            break
        col = occ[:, cc]
        up = col[r1 + 1:min(rows, r1 + 1 + length)]
        down = col[max(0, r0 - length):r0]
        if len(up) == length and len(down) == length and up.all() and down.all():
            return True
    return False


def _tall_share(occ, tall, r0, r1, c, step, length) -> float:
    """Share of the columns of the occupied run starting at column ``c`` (walking ``step``, at
    most ``length``) with overhead structure beside or over the band ``r0..r1``."""
    band = slice(max(0, r0 - 2), r1 + 3)
    flags = [bool(tall[band, cc].any()) for cc in _run_columns(occ, r0, r1, c, step, length)]
    return sum(flags) / len(flags) if flags else 0.0


def _corner_end(occ, r0, r1, c, step, length: int) -> bool:
    """Whether an occupied run leaves the band ``r0..r1`` at column ``c`` (or the next two
    columns along ``step``) for ``length`` cells on one side at least (the wall turns a corner)."""
    rows, cols = occ.shape
    for k in range(3):
        cc = c + k * step
        if not (0 <= cc < cols):
            break
        up = occ[r1 + 1:min(rows, r1 + 1 + length), cc]
        down = occ[max(0, r0 - length):r0, cc]
        if (len(up) == length and up.all()) or (len(down) == length and down.all()):
            return True
    return False


def _doorway_gaps(pieces, occ: np.ndarray, free: np.ndarray, res: float, cfg: RoomSegConfig,
                  tall: np.ndarray | None = None):
    """Gaps along horizontal wall lines: list of (r0, r1, c0, c1) inclusive boxes of the gap.
    ``tall`` (rows, cols) bool marks cells with overhead structure (None: not checked)."""
    rows, cols = occ.shape
    min_gap = int(np.ceil(cfg.door_min_width / res))
    max_gap = int(np.floor(cfg.door_max_width / res))
    depth = max(1, int(round(cfg.passage_depth / res)))
    jamb = max(1, int(round(cfg.jamb_length / res)))
    face = max(1, int(round(cfg.jamb_face_depth / res)))
    min_faced = max(1, int(round(cfg.jamb_min_faced / res)))
    end = max(1, int(round(0.2 / res)))
    min_end = max(1, end // 2)
    cross = max(1, int(round(cfg.crossing_wall_length / res)))
    occ_or_tall = occ | tall if tall is not None else None
    corner_len = max(1, int(round(cfg.corner_door_wall_length / res)))
    gaps = []
    for r0, r1, c0, c1 in pieces:
        band = slice(r0, r1 + 1)
        for step, start in ((1, c1 + 1), (-1, c0 - 1)):
            # skip a ragged wall end (some rows of the band reach a cell or two farther)
            for _ in range(3):
                if 0 <= start < cols and occ[band, start].any():
                    start += step
            c, width, hit = start, 0, False
            while 0 <= c < cols and width <= max_gap:
                if occ[band, c].any():
                    hit = True
                    break
                if free[band, c].mean() < 0.5:
                    break
                width += 1
                c += step
            if not hit or not (min_gap <= width <= max_gap):
                continue
            # the near jamb (this wall's end) must be a wall seen from both sides, right at the gap
            # too: a wall whose line runs into a T-junction and on across a corridor is no door
            if (_faced(occ, free, r0, r1, start - step, -step, jamb, face) < min_faced
                    or _faced(occ, free, r0, r1, start - step, -step, end, face) < min_end):
                continue
            # the far jamb: the same, or a wall crossing the line (a door flush with a corner)
            far_wall = (_faced(occ, free, r0, r1, c, step, jamb, face) >= min_faced
                        and _faced(occ, free, r0, r1, c, step, end, face) >= min_end)
            if not far_wall:
                # only a solid wall may end at one: thicker than a furniture face, seen from both
                # sides along most of a long stretch
                if r1 - r0 + 1 < 2 or not _crossing_wall(occ, r0, r1, c, step, cross):
                    continue
                seg_len = c1 - c0 + 1
                if seg_len < corner_len or _faced(occ, free, r0, r1, start - step, -step, seg_len, face) < 0.6 * seg_len:
                    continue
                # ... and only from a free wall end: a gap from a corner (this wall turning) to a
                # crossing wall is the side of a box standing in a room (a closet in a kitchen's
                # corner), or a door filling a whole wall, which only its lintel tells
                if _corner_end(occ, r0, r1, start - step, -step, max(2, cross // 2)):
                    continue
                # (the wall may turn into a doorway at once: the lintel over it turns the corner;
                # a door's width of it, more than a wall's own overhead spread)
                if occ_or_tall is not None and _corner_end(occ_or_tall, r0, r1, start - step, -step, min_gap):
                    continue
            # both jambs reach above door height (furniture seen from both sides does not)
            if tall is not None and cfg.jamb_min_tall > 0 and min(
                    _tall_share(occ, tall, r0, r1, start - step, -step, jamb),
                    _tall_share(occ, tall, r0, r1, c, step, jamb)) < cfg.jamb_min_tall:
                continue
            g0, g1 = (start, c - 1) if step == 1 else (c + 1, start)
            # free space on both sides of the middle of the gap
            m = max(1, (g1 - g0 + 1) // 5)
            mid = slice(g0 + m, g1 - m + 1)
            below = free[max(0, r0 - depth):r0, mid]
            above = free[r1 + 1:min(rows, r1 + 1 + depth), mid]
            if below.size == 0 or above.size == 0:
                continue
            if below.mean() < cfg.passage_free_fraction or above.mean() < cfg.passage_free_fraction:
                continue
            gaps.append((r0, r1, g0, g1))
    # de-duplicate (the two jambs find the same gap)
    out = []
    for g in sorted(gaps, key=lambda g: (g[2], g[0])):
        for i, h in enumerate(out):
            if g[2] <= h[3] and h[2] <= g[3] and abs((g[0] + g[1]) - (h[0] + h[1])) <= 4:
                out[i] = (min(g[0], h[0]), max(g[1], h[1]), min(g[2], h[2]), max(g[3], h[3]))
                break
        else:
            out.append(g)
    return out


def _walk(c: int, step: int, go, perpendicular, band, n_cols: int) -> int:
    """Last column reached from ``c`` walking ``step`` while ``go(column)``; a walk stops after
    crossing a perpendicular wall (a wall line does not run on into the next room)."""
    crossing = False
    while 0 <= c + step < n_cols and go(c + step):
        nxt = perpendicular[band, c + step].any()
        if crossing and not nxt:
            break
        crossing = crossing or nxt
        c += step
    return c


def _extend_line(walls, occ, free, inside, perpendicular, r0, r1, c, step) -> None:
    """Mark band ``r0..r1`` as wall from column ``c`` on (walking ``step``) until free space
    (the first few columns, a ragged jamb, only need an occupied cell)."""
    band = slice(r0, r1 + 1)
    start = c

    def go(col):
        if not inside[band, col].all():
            return False
        return free[band, col].mean() < 0.5 or (abs(col - start) < 3 and occ[band, col].any())

    if not (0 <= c < walls.shape[1]) or not go(c):
        return
    end = _walk(c, step, go, perpendicular, band, walls.shape[1])
    lo, hi = min(c, end), max(c, end)
    walls[band, lo:hi + 1] = True


def _contacts(labels: np.ndarray) -> dict:
    """Count 4-neighbour label contacts: {(a, b): number of touching cell pairs}, a < b."""
    out: dict = {}
    for a, b in ((labels[:, :-1], labels[:, 1:]), (labels[:-1, :], labels[1:, :])):
        m = (a > 0) & (b > 0) & (a != b)
        if not m.any():
            continue
        lo, hi = np.minimum(a[m], b[m]), np.maximum(a[m], b[m])
        pairs, counts = np.unique(np.stack([lo, hi], 1), axis=0, return_counts=True)
        for (p, q), n in zip(pairs, counts):
            out[(int(p), int(q))] = out.get((int(p), int(q)), 0) + int(n)
    return out


def _relabel(labels: np.ndarray, mapping: dict) -> np.ndarray:
    lut = np.arange(labels.max() + 1)
    for k, v in mapping.items():
        lut[k] = v
    # resolve chains
    for _ in range(len(mapping) + 1):
        nxt = lut[lut]
        if np.array_equal(nxt, lut):
            break
        lut = nxt
    return lut[labels]


def _lintel_gaps(lintel: np.ndarray, occ: np.ndarray, free: np.ndarray, res: float, cfg: RoomSegConfig, existing):
    """Doorways under lintels: gap boxes ``(axis, r0, r1, c0, c1)`` as in :func:`_doorway_gaps`
    (for ``"v"`` in the transposed grid), skipping those overlapping an ``existing`` gap."""
    under = ndimage.binary_closing(lintel & ~occ, structure=np.ones((3, 3))) & ~occ
    labels, n = ndimage.label(under, structure=np.ones((3, 3)))
    min_len = int(np.ceil(cfg.door_min_width / res))
    max_len = int(np.floor(cfg.door_max_width / res))
    max_depth = max(1, int(round(cfg.lintel_max_depth / res)))
    depth = max(1, int(round(cfg.passage_depth / res)))
    rows, cols = occ.shape

    def taken(axis, r0, r1, c0, c1):
        for a, q0, q1, d0, d1 in existing:
            if a == axis and c0 <= d1 and d0 <= c1 and r0 - 3 <= q1 and q0 <= r1 + 3:
                return True
        return False

    out = []
    for k, box in enumerate(ndimage.find_objects(labels), start=1):
        if box is None:
            continue
        (rs, cs) = box
        r0, r1, c0, c1 = rs.start, rs.stop - 1, cs.start, cs.stop - 1
        h, w = r1 - r0 + 1, c1 - c0 + 1
        if h <= max_depth and min_len <= w <= max_len:  # a band along a horizontal wall line
            axis, g, f = "h", (r0, r1, c0, c1), free
        elif w <= max_depth and min_len <= h <= max_len:  # along a vertical one: transposed grid
            axis, g, f = "v", (c0, c1, r0, r1), free.T
        else:
            continue
        q0, q1, d0, d1 = g
        m = max(1, (d1 - d0 + 1) // 5)
        mid = slice(d0 + m, d1 - m + 1)
        # the robot sees the floor under a doorway and right in front of it on both sides; a band
        # of wall-face spread hugging a wall (behind furniture, or beside it) has neither
        if f[q0:q1 + 1, d0:d1 + 1].mean() < cfg.lintel_min_free:
            continue
        beside = (f[max(0, q0 - 2):q0, mid], f[q1 + 1:min(f.shape[0], q1 + 3), mid])
        if min(b.mean() if b.size else 0.0 for b in beside) < cfg.passage_free_fraction:
            continue
        below = f[max(0, q0 - depth):q0, mid]
        above = f[q1 + 1:min(f.shape[0], q1 + 1 + depth), mid]
        if below.size == 0 or above.size == 0:
            continue
        if below.mean() < cfg.passage_free_fraction or above.mean() < cfg.passage_free_fraction:
            continue
        if not taken(axis, *g):
            out.append((axis,) + g)
    return out


class Gap(NamedTuple):
    """A doorway gap in a wall line: an inclusive cell box ``rows r0..r1, cols c0..c1``.

    For ``axis == "h"`` the wall line runs along the rows of the grid; for ``"v"`` the box is in
    the *transposed* grid (a vertical wall line read as a horizontal one).
    """

    axis: str
    r0: int
    r1: int
    c0: int
    c1: int


@dataclass
class _Structure:
    """What the wall analysis of an axis-aligned grid finds."""

    occ: np.ndarray  # (rows, cols) bool, occupied (closed over 1-cell slits)
    free: np.ndarray  # (rows, cols) bool, observed free and not occupied
    inside: np.ndarray  # (rows, cols) bool, the house: everything observed plus what it encloses
    walls: np.ndarray  # (rows, cols) bool, wall lines (jambs extended through doorways' sides)
    strong: np.ndarray  # (rows, cols) bool, walls seen from both sides (room boundaries)
    gaps: list  # of Gap


def _find_structure(grid: np.ndarray, res: float, cfg: RoomSegConfig, lintel: np.ndarray | None) -> _Structure:
    """Stage 1: wall lines seen from the free space, doorway gaps in them (and under lintels).
    ``lintel`` (rows, cols) bool: cells with overhead structure (None: the map has none)."""
    occ = grid == OCCUPIED
    free = grid == FREE
    occ = ndimage.binary_closing(occ, structure=np.ones((3, 3))) | occ
    free &= ~occ
    # interior of the house: everything observed plus what it encloses
    known = ndimage.binary_closing(occ | free, structure=np.ones((5, 5)), border_value=0) | occ | free
    inside = ndimage.binary_fill_holes(known)
    # the walls seen from both sides in each direction first: a wall line extended along itself
    # stops after crossing one of those (it does not run on into the next room)
    tall = lintel if lintel is not None and lintel.any() else None
    perp_h = _wall_pieces(occ, free, inside, res, cfg)[3]
    perp_v = _wall_pieces(occ.T, free.T, inside.T, res, cfg)[3].T
    pieces_h, wall_h, strong_h, _ = _wall_pieces(occ, free, inside, res, cfg, perp_v)
    pieces_v, wall_v, strong_v, _ = _wall_pieces(occ.T, free.T, inside.T, res, cfg, perp_h.T)
    walls = wall_h | wall_v.T
    strong = strong_h | strong_v.T
    gaps = [Gap("h", *g) for g in _doorway_gaps(pieces_h, occ, free, res, cfg, tall)]
    gaps += [Gap("v", *g) for g in _doorway_gaps(pieces_v, occ.T, free.T, res, cfg,
                                                None if tall is None else tall.T)]
    if lintel is not None and cfg.lintels:
        gaps += [Gap(*g) for g in _lintel_gaps(lintel, occ, free, res, cfg, gaps)]
    # a doorway's jambs are walls: continue both along the line through what is not free space
    # (the wall beside a door may be hidden by furniture on both of its sides)
    for axis, r0, r1, c0, c1 in gaps:
        for w in (walls, strong):
            if axis == "h":
                w, o, f, ins, perp = w, occ, free, inside, perp_v
            else:
                w, o, f, ins, perp = w.T, occ.T, free.T, inside.T, perp_h.T
            for c, step in ((c1 + 1, 1), (c0 - 1, -1)):
                _extend_line(w, o, f, ins, perp, r0, r1, c, step)
    if cfg.hidden_wall_max_length > 0:
        found, walls_before = strong.copy(), walls.copy()
        _hidden_walls(pieces_h, occ, inside, found, walls_before, walls, strong, res, cfg)
        _hidden_walls(pieces_v, occ.T, inside.T, found.T, walls_before.T, walls.T, strong.T, res, cfg)
    return _Structure(occ, free, inside, walls, strong, gaps)


def _hidden_walls(pieces, occ, inside, found, walls_before, walls, strong, res: float, cfg: RoomSegConfig) -> None:
    """Mark the walls hidden in furniture that joins a wall between rooms to another wall (stage 1, in place).

    From each end of a horizontal wall seen from both sides (``pieces``), walk up and down one of
    its last three columns through occupied cells inside the house, up to a wall between rooms
    (``found``, the strong walls before this step). A walk of ``wall_min_length`` to
    ``hidden_wall_max_length`` that ends at such a wall or in any other wall (``walls_before``, every
    wall before this step: the house's outer wall too, where a jog ends there) marks its column as a wall
    between rooms in ``walls`` and ``strong`` (views: the transposed arrays for vertical pieces).
    Walls form one network, so an occupied run that links two of them end to end is one as well,
    whatever stands against it. The walk goes on through wall pieces seen from one side only:
    furniture's own edges can look like those.
    """
    rows, cols = occ.shape
    min_len = max(2, int(round(cfg.wall_min_length / res)))
    max_len = int(round(cfg.hidden_wall_max_length / res))
    for r0, r1, e0, e1 in pieces:
        for end, inward in ((e1, -1), (e0, 1)):
            for c in (end, end + inward, end + 2 * inward):
                if not (0 <= c < cols):
                    continue
                marked = False
                for direction, r in ((1, r1 + 1), (-1, r0 - 1)):
                    while 0 <= r < rows and found[r, c] and abs(r - (r1 if direction > 0 else r0)) <= 2:
                        r += direction  # the wall's own ragged edge
                    start, n = r, 0
                    while 0 <= r < rows and n <= max_len and occ[r, c] and inside[r, c] and not found[r, c]:
                        r += direction
                        n += 1
                    at_wall = 0 <= r < rows and (found[r, c] or walls_before[r, c])
                    in_wall = n > 0 and walls_before[r - direction, c]
                    if min_len <= n <= max_len and (at_wall or in_wall):
                        lo, hi = sorted((start, r - direction))
                        walls[lo:hi + 1, c] = True
                        strong[lo:hi + 1, c] = True
                        marked = True
                if marked:
                    break


def _gap_bridges(gaps: list, shape) -> np.ndarray:
    """(rows, cols) bool: every doorway gap's box grown by one cell (closes the doorway)."""
    bridge = np.zeros(shape, bool)
    for axis, r0, r1, c0, c1 in gaps:
        rr = slice(max(0, r0 - 1), r1 + 2)
        cc = slice(max(0, c0 - 1), c1 + 2)
        if axis == "h":
            bridge[rr, cc] = True
        else:
            bridge[cc, rr] = True
    return bridge


def _flood_regions(st: _Structure, res: float, cfg: RoomSegConfig) -> np.ndarray | None:
    """Stage 2: seeds (free space with doorways closed), flooded over the house without crossing
    walls or doorways. None when there is no seed."""
    from skimage.segmentation import watershed

    bridge = _gap_bridges(st.gaps, st.occ.shape)
    seed_mask = st.free & ~bridge & ~st.walls
    if cfg.seed_erosion > 0:  # slits (sensing leaks at wall joints) do not join two seeds
        k = int(round(cfg.seed_erosion / res))
        disk = np.add.outer(np.arange(-k, k + 1) ** 2, np.arange(-k, k + 1) ** 2) <= k * k
        seed_mask = ndimage.binary_erosion(seed_mask, structure=disk)
    seeds, n = ndimage.label(seed_mask)
    if n == 0:
        return None
    sizes = np.bincount(seeds.ravel(), minlength=n + 1)
    small = sizes * res * res < cfg.seed_min_area
    small[0] = True
    seeds[small[seeds]] = 0
    flood_mask = st.inside & ~st.walls & ~bridge
    labels = watershed(np.zeros(st.occ.shape, np.float32), markers=seeds, mask=flood_mask, connectivity=1)
    return labels.astype(np.int32)


MAX_MERGE_ROUNDS = 50
"""Each merge stage repeats until nothing changes, at most this often."""


def _merge_furniture_splits(labels: np.ndarray, res: float, cfg: RoomSegConfig) -> np.ndarray:
    """Stage 3: regions of one room split by furniture touch long without a wall between them."""
    contact_cells = max(1, int(round(cfg.merge_contact / res)))
    for _ in range(MAX_MERGE_ROUNDS):
        contacts = _contacts(labels)
        merge = {b: a for (a, b), n_touch in contacts.items() if n_touch >= contact_cells}
        if not merge:
            break
        labels = _relabel(labels, merge)
    return labels


def _merge_small_regions(labels: np.ndarray, strong: np.ndarray, res: float, cfg: RoomSegConfig,
                         gaps=()) -> np.ndarray:
    """Stage 4: regions under ``min_region_area`` join the neighbour they touch most (through
    walls too, by one dilation; not across a wall between rooms). A region a doorway leads into
    (from another region) is kept down to ``door_room_min_area``: a closet behind its door."""
    min_cells = cfg.min_region_area / (res * res)
    door_min_cells = cfg.door_room_min_area / (res * res)
    for _ in range(MAX_MERGE_ROUNDS):
        ids, sizes = np.unique(labels[labels > 0], return_counts=True)
        with_door = {r for a, b in _gap_sides(labels, gaps, res) if a and b and a != b for r in (a, b)}
        small_ids = [int(i) for i, s in zip(ids, sizes)
                     if s < (door_min_cells if int(i) in with_door else min_cells)]
        if not small_ids:
            break
        grown = _grow(labels, 4)
        grown[strong] = 0  # touching across a wall between rooms does not count
        contacts = _contacts(grown)
        mapping = {}
        for s in small_ids:
            best, best_n = 0, 0
            for (a, b), n_touch in contacts.items():
                if s in (a, b):
                    other = b if a == s else a
                    if other not in small_ids or other < s:
                        if n_touch > best_n:
                            best, best_n = other, n_touch
            mapping[s] = best
        labels = _relabel(labels, mapping)
        if all(v == 0 for v in mapping.values()):
            break
    return labels


def _merge_doorless_regions(labels: np.ndarray, st: _Structure, res: float) -> np.ndarray:
    """Stage 5: a region no doorway leads into is a piece of a room cut off by a furniture line
    seen from both sides (a dining set across a narrow room): it joins the neighbour it touches most."""
    for _ in range(MAX_MERGE_ROUNDS):
        ids = [int(i) for i in np.unique(labels) if i > 0]
        if len(ids) < 2:
            break
        with_door = {r for a, b in _gap_sides(labels, st.gaps, res) if a != b for r in (a, b)}
        doorless = [i for i in ids if i not in with_door]
        if not doorless:
            break
        grown = _grow(labels, 4)
        grown[st.strong] = 0
        contacts = _contacts(grown)
        merge = None
        for d in doorless:
            touching = {(b if a == d else a): n for (a, b), n in contacts.items() if d in (a, b)}
            if touching:
                merge = (d, max(touching, key=touching.get))
                break
        if merge is None:
            break
        labels = _relabel(labels, {merge[0]: merge[1]})
    return labels


def _segment_aligned(grid: np.ndarray, res: float, cfg: RoomSegConfig, lintel: np.ndarray | None = None):
    """Segment an axis-aligned grid in named stages; returns ``(labels, walls, gaps)``.

    Returns
    -------
    labels : (rows, cols) int32, region id per cell (0 = none)
    walls : (rows, cols) bool
    gaps : list of Gap
    """
    st = _find_structure(grid, res, cfg, lintel)
    labels = _flood_regions(st, res, cfg)
    if labels is None:
        return np.zeros(grid.shape, np.int32), st.walls, []
    labels = _merge_furniture_splits(labels, res, cfg)
    labels = _merge_small_regions(labels, st.strong, res, cfg, st.gaps)
    if cfg.merge_doorless:
        labels = _merge_doorless_regions(labels, st, res)
    return labels, st.walls, st.gaps


def _gap_sides(labels: np.ndarray, gaps, res: float) -> list[tuple[int, int]]:
    """Region labels on the two sides of each doorway gap (0 = none), in the gaps' order."""
    depth = max(2, int(round(0.5 / res)))
    rows, cols = labels.shape
    out = []
    for axis, r0, r1, c0, c1 in gaps:
        sides = []
        for direction in (-1, 1):
            found = 0
            start = r0 - 2 if direction < 0 else r1 + 2
            for k in range(depth):
                r = start + direction * k
                if axis == "h":
                    line = labels[r, c0:c1 + 1] if 0 <= r < rows else np.zeros(0, int)
                else:
                    line = labels[c0:c1 + 1, r] if 0 <= r < cols else np.zeros(0, int)
                line = line[line > 0]
                if line.size:
                    found = int(np.bincount(line).argmax())
                    break
            sides.append(found)
        out.append(tuple(sides))
    return out


def _grow(labels: np.ndarray, cells: int) -> np.ndarray:
    from skimage.segmentation import expand_labels

    return expand_labels(labels, cells)


def segment_regions(occupancy: OccupancyMap, config: RoomSegConfig | None = None) -> Segmentation:
    """Segment an observed occupancy map into regions and find the doorways between them.

    Parameters
    ----------
    occupancy : OccupancyMap
        Observed occupancy (its ``grid``); nothing else is read.
    config : RoomSegConfig

    Returns
    -------
    Segmentation
    """
    cfg = config or RoomSegConfig()
    res = occupancy.resolution
    grid = occupancy.grid
    if grid.size == 0:
        return Segmentation(np.zeros((0, 0), np.int32), np.zeros((0, 0), bool), [], np.zeros(2), res)
    angle = dominant_angle(grid == OCCUPIED) if cfg.manhattan else 0.0
    rotated = abs(angle) > np.deg2rad(1.0)
    frame = None
    overhead = getattr(occupancy, "overhead", None)
    lintel = None if overhead is None or overhead.shape != grid.shape else overhead >= cfg.lintel_min_hits
    if rotated:
        angle = _refine_angle(grid == OCCUPIED, angle)
        frame = _Frame(grid.shape, angle)
        work = frame.to_work(grid, cval=-1).astype(np.int8)
        if lintel is not None:
            lintel = frame.to_work(lintel.astype(np.uint8), cval=0) > 0
    else:
        angle, work = 0.0, grid
    labels_w, walls_w, gaps = _segment_aligned(work, res, cfg, lintel)
    if rotated:
        labels = frame.to_orig(labels_w, 0)
        walls = frame.to_orig(walls_w.astype(np.uint8), 0) > 0
    else:
        labels, walls = labels_w, walls_w
    # tidy label ids 1..n (a region lost in the resampling disappears)
    ids = [v for v in np.unique(labels) if v > 0]
    lut = np.zeros(int(max(labels.max(), labels_w.max())) + 1, np.int32)
    for i, v in enumerate(ids, start=1):
        lut[v] = i
    labels = lut[labels]
    labels_w = lut[labels_w]
    seg = Segmentation(labels, walls, [], np.asarray(occupancy.origin, float), res, angle)
    seg.doorways = _doorways(seg, labels_w, gaps, frame, grid == FREE)
    return seg


def _doorways(seg: Segmentation, labels_w, gaps, frame, free) -> list:
    """Entrances: doorway gaps with two different regions beside them, then passages."""
    res = seg.resolution
    out = []
    pairs_with_door = set()
    for (axis, r0, r1, c0, c1), sides in zip(gaps, _gap_sides(labels_w, gaps, res)):
        if sides[0] == 0 or sides[1] == 0 or sides[0] == sides[1]:
            continue
        rm, cm = (r0 + r1) / 2.0, (c0 + c1) / 2.0
        centre_rc = np.array([rm, cm]) if axis == "h" else np.array([cm, rm])
        if frame is not None:
            centre_rc = frame.rc_to_orig(centre_rc)
        position = seg.origin + (centre_rc[::-1] + 0.5) * res
        yaw = (0.0 if axis == "h" else np.pi / 2) + seg.angle
        a, b = sorted(sides)
        pairs_with_door.add((a, b))
        out.append(Doorway(position, float((c1 - c0 + 1) * res), float(yaw), (a, b), "door"))
    # passages: regions that touch through observed free space without a doorway between them
    labels = seg.labels
    for (a, b), n in _contacts(labels).items():
        if (a, b) in pairs_with_door:
            continue
        m = np.zeros(labels.shape, bool)
        x, y = labels[:, :-1], labels[:, 1:]
        m[:, :-1] |= ((x == a) & (y == b)) | ((x == b) & (y == a))
        x, y = labels[:-1, :], labels[1:, :]
        m[:-1, :] |= ((x == a) & (y == b)) | ((x == b) & (y == a))
        cells = np.argwhere(m & free)
        if len(cells) < 3:
            continue
        centre = cells[np.argmin(np.linalg.norm(cells - cells.mean(0), axis=1))]
        out.append(Doorway(seg.to_world(centre)[0], float(len(cells) * res), 0.0, (a, b), "passage"))
    return out
