"""Import ProcTHOR / AI2-THOR house JSON files as :class:`~lognav.scenes.model.Scene` objects.

The importer reads a house file unmodified (``rooms``, ``walls``, ``doors``, ``windows`` and nested
``objects``) and converts it to the package's scene model.

Frames and conventions
----------------------
THOR (Unity) is left-handed with ``y`` up; positions are metres. A THOR point ``(x, y, z)`` becomes
the world point ``(x, z, y)``: world ``x`` = THOR ``x``, world ``y`` = THOR ``z``, world ``z`` = THOR
``y`` (height). Swapping two axes turns Unity's left-handed frame into a proper right-handed one;
the floor stays at ``z = 0`` (THOR ``y = 0``) and distances and areas are unchanged.

A THOR yaw ``theta`` (degrees about ``+y``) becomes ``yaw = -radians(theta)`` about ``+z`` with **no
offset**: THOR assets face their local ``+z`` (chairs face their table, dressers face away from the
wall they stand against, checked on the shipped houses), which points to THOR ``(sin theta, cos
theta)`` on the floor; our object front ``+y`` at ``yaw`` points to ``(-sin yaw, cos yaw)``, the same
direction. The asset's local ``x`` (its width) maps to our local ``x``.

Walls
    Every interior wall is stored once per room plus ``wall|exterior|...`` back faces. Copies with the
    same centre-line segment (within 1 cm, either direction) become one :class:`Wall` of thickness
    :data:`WALL_THICKNESS`; ``metadata["wall_aliases"]`` maps every dropped id to the kept one.
Doors
    A door's ``holePolygon`` ``x`` is the distance along ``wall0`` from that wall polygon's first
    point (as ProcTHOR's generator measures it). The opening's end points are put in the world and
    projected on the kept wall, so holes are right whichever way the kept copy runs.
Windows
    Not cut into walls (they do not matter for navigation); listed in ``metadata["windows"]``.
Objects
    Object sizes are not stored by THOR, so :data:`ASSET_TABLE` maps asset-type prefixes to a
    category and a default size; anything else is skipped and counted in
    ``metadata["skipped_assets"]``. See :func:`load_procthor` for placement.
"""

from __future__ import annotations

import json
import math
import os
import re
import zlib
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import nearest_points

from ..categories import REGION_TYPES, UnknownCategoryError, region_type
from ..errors import SceneFormatError, SceneWarning
from ..grid import wrap_angle
from .model import Door, Room, Scene, SceneObject, Wall
from .palette import draw_color

__all__ = [
    "ASSET_TABLE",
    "AssetType",
    "ROOM_TYPE_MAP",
    "thor_room_type",
    "WALL_THICKNESS",
    "asset_type",
    "asset_category",
    "asset_size",
    "load_procthor",
    "scene_from_procthor",
    "procthor_dir",
    "procthor_houses",
]

WALL_THICKNESS = 0.1
"""Thickness [m] given to imported walls (THOR walls are zero-thickness planes)."""

SAME_WALL_TOL = 0.01
"""Two wall copies are the same wall when both end points agree within this distance [m]."""

HOLE_ON_WALL_TOL = 0.05
MAX_WALL_GAP = 0.3
"""A door's hole is also cut into its second room's wall (``wall1``) when that wall runs this close
to wall0's line [m] (floor plans drawn with a wall's thickness between the rooms); farther, a warning."""
"""How far [m] a door opening may run past its wall's ends before the file counts as malformed."""

FLOOR_SNAP = 0.05
"""A bottom face lower than this [m] above the floor is put on the floor."""

MAX_SHIFT = 0.3
"""Largest move [m] of an object's footprint to get it clear of the walls."""

MIN_SHRINK = 0.5
"""An object's width and depth are never shrunk below this fraction of the table size."""

FOOT = 0.3048
"""Metres per foot (countertop asset names give their size in feet)."""


# -- the per-type table ---------------------------------------------------------------------------


@dataclass(frozen=True)
class AssetType:
    """How one family of THOR assets is imported.

    Attributes
    ----------
    prefix : str
        Start of the ``assetId`` as THOR writes it (e.g. ``"Dining_Table"``). Matching ignores case,
        underscores and other non-alphanumerics (``DiningTable`` and ``Dining_Table`` are the same),
        and the longest matching prefix wins (``TV_Stand`` before ``TV``).
    category : str or None
        One of :data:`lognav.categories.OBJECT_CATEGORIES`; ``None`` marks a family that is skipped
        on purpose although a shorter prefix would map it (``Dog_Bed`` is not a ``Bed``).
    size : (3,) float or None
        Default ``(width, depth, height)`` [m] in the object frame (width along the asset's local
        ``x``, depth along its front axis).
    on_floor : bool
        A top-level instance stands on the floor (bottom at ``z = 0``). False for wall-mountable
        types (TVs), whose bottom is derived from THOR's centre height instead.
    support_size : (3,) float or None
        Size used when the object stands on another object (table-top plants are smaller).
    sized_by_name : bool
        The asset name carries its footprint in feet (``Countertop_L_8x10``); see :func:`asset_size`.
    """

    prefix: str
    category: str | None
    size: tuple | None = None
    on_floor: bool = True
    support_size: tuple | None = None
    sized_by_name: bool = False

    @property
    def key(self) -> str:
        """The normalised prefix used for matching."""
        return _norm(self.prefix)


_PLANT = (0.4, 0.4, 0.8)
_TABLE_PLANT = (0.3, 0.3, 0.5)  # plants on furniture are ~0.5 m tall in the shipped houses
_TV = (1.0, 0.06, 0.6)  # thin: a flat panel on the wall (no stand drawn)
_TV_ON_STAND = (1.0, 0.2, 0.6)  # on a TV stand: drawn with its own foot

ASSET_TABLE: tuple[AssetType, ...] = (
    # chair: dining and office chairs, armchairs (MP3D files armchairs under chair)
    AssetType("Chair", "chair", (0.45, 0.5, 0.9)),
    AssetType("Office_Chair", "chair", (0.6, 0.6, 1.0)),
    AssetType("RoboTHOR_chair", "chair", (0.45, 0.5, 0.8)),
    AssetType("RoboTHOR_office_chair", "chair", (0.6, 0.6, 1.0)),
    AssetType("ArmChair", "chair", (0.8, 0.8, 0.9)),
    AssetType("RoboTHOR_armchair", "chair", (0.8, 0.8, 0.9)),
    # couch
    AssetType("Sofa", "couch", (2.0, 0.9, 0.85)),
    AssetType("RoboTHOR_sofa", "couch", (2.0, 0.9, 0.85)),
    # potted plant
    AssetType("HousePlant", "potted plant", _PLANT, support_size=_TABLE_PLANT),
    AssetType("RoboTHOR_houseplant", "potted plant", _PLANT, support_size=_TABLE_PLANT),
    # tv: top-level TVs in ProcTHOR hang on walls (centres 1.1-2.1 m high)
    AssetType("Television", "tv", _TV, on_floor=False, support_size=_TV_ON_STAND),
    AssetType("TV", "tv", _TV, on_floor=False, support_size=_TV_ON_STAND),
    # bed: the box height includes the headboard (THOR bed boxes are 0.65-1.6 m tall, median 0.87)
    AssetType("Bed", "bed", (1.4, 2.0, 0.9)),
    AssetType("RoboTHOR_bed", "bed", (1.0, 2.0, 0.9)),  # RoboTHOR's are single beds
    AssetType("RoboTHOR_hemnes_day_bed", "bed", (0.9, 2.0, 0.9)),  # IKEA HEMNES day-bed, a bed
    AssetType("Dog_Bed", None),
    # toilet
    AssetType("Toilet", "toilet", (0.4, 0.7, 0.8)),
    AssetType("Toilet_Paper", None),
    # sink: bathroom pedestal / vanity sinks; SinkBasin is the bowl set into a counter
    AssetType("Sink", "sink", (0.55, 0.45, 0.9)),
    AssetType("SinkBasin", "sink", (0.5, 0.4, 0.2), on_floor=False),
    # table
    AssetType("Dining_Table", "table", (1.6, 0.9, 0.75)),
    AssetType("Coffee_Table", "table", (1.1, 0.6, 0.45)),
    AssetType("Side_Table", "table", (0.5, 0.5, 0.6)),
    AssetType("Desk", "table", (1.2, 0.6, 0.75)),
    AssetType("Desk_Lamp", None),
    AssetType("RoboTHOR_dining", "table", (1.6, 0.9, 0.75)),
    AssetType("RoboTHOR_coffee_table", "table", (1.1, 0.6, 0.45)),
    AssetType("RoboTHOR_desk", "table", (1.2, 0.6, 0.75)),
    AssetType("RoboTHOR_desk_lamp", None),
    AssetType("RoboTHOR_side", "table", (0.5, 0.5, 0.55)),
    # chest of drawers: THOR's dressers are MP3D's chest_of_drawers
    AssetType("Dresser", "chest of drawers", (1.0, 0.5, 0.9)),
    AssetType("RoboTHOR_dresser", "chest of drawers", (1.0, 0.5, 0.9)),
    # counter: kitchen counter runs
    AssetType("CounterTop", "counter", (1.2, 0.65, 0.9), sized_by_name=True),
    # cabinet: fridges, TV stands, cabinets
    AssetType("Fridge", "cabinet", (0.8, 0.75, 1.8)),
    AssetType("TV_Stand", "cabinet", (1.2, 0.45, 0.55)),
    AssetType("Cabinet", "cabinet", (0.8, 0.5, 0.9)),
    # shelf
    AssetType("Shelving_Unit", "shelf", (0.9, 0.4, 1.8)),
    AssetType("Shelving", "shelf", (0.9, 0.4, 1.8)),
    AssetType("RoboTHOR_hemnes", "shelf", (0.9, 0.4, 1.9)),  # HEMNES bookcases; the day-bed is above
    # stool: MP3D keeps stools apart from chairs
    AssetType("Stool", "stool", (0.4, 0.4, 0.65)),
    # picture: photos and paintings hung on walls (THOR's centres 1.0-2.2 m high)
    AssetType("Wall_Decor_Photo", "picture", (0.35, 0.03, 0.30), on_floor=False),
    AssetType("Wall_Decor_Painting", "picture", (0.80, 0.03, 0.60), on_floor=False),
    # cushion: pillows on sofas, beds and chairs
    AssetType("Pillow", "cushion", (0.45, 0.15, 0.42), on_floor=False),
)
"""Asset-type prefix -> category and default size; see :class:`AssetType` for the fields.

Everything not matched here (books, phones, cups, laptops, lamps, bins, statues...)
is skipped. Sizes are typical real furniture sizes, checked against the THOR centre heights of the
ten shipped houses (for a floor-standing asset twice the centre height is its real height).
"""


def _norm(text: str) -> str:
    return re.sub(r"[^a-z0-9]", "", text.lower())


_TABLE_BY_LENGTH = sorted(ASSET_TABLE, key=lambda a: len(a.key), reverse=True)


def asset_type(asset_id: str) -> AssetType | None:
    """The :data:`ASSET_TABLE` entry whose prefix matches ``asset_id`` (longest first), or None."""
    key = _norm(asset_id)
    for entry in _TABLE_BY_LENGTH:
        if key.startswith(entry.key):
            return entry
    return None


def asset_category(asset_id: str) -> str | None:
    """The object category an asset is imported as, or None when it is skipped."""
    entry = asset_type(asset_id)
    return None if entry is None else entry.category


_COUNTER_NAME = re.compile(r"_([A-Za-z])_(\d+(?:\.\d+)?)x(\d+(?:\.\d+)?)$")


def asset_size(asset_id: str, entry: AssetType, on_support: bool = False):
    """Footprint and height for one asset.

    Parameters
    ----------
    asset_id : str
    entry : AssetType
        Its table entry (with a category).
    on_support : bool
        It stands on another imported object.

    Returns
    -------
    size : (3,) float [m]
        ``(width, depth, height)``.
    back_offset : float [m]
        How far the box centre lies behind THOR's centre along the object's local ``-y``.

    Notes
    -----
    Countertops are named ``Countertop_<shape>_<W>x<D>`` with the bounding box in feet (``I_4x2`` is
    1.22 m x 0.61 m; the boxes built this way sit flush with the kitchen walls). ``I`` counters get
    that box. ``L`` and ``C`` counters are a run along the wall plus one or two arms; one box cannot
    describe them and the full bounding box would wall off the floor inside the corner, so they get
    the back run only (``W`` x 2 ft, pushed to the back of the bounding box).
    """
    size = entry.support_size if (on_support and entry.support_size) else entry.size
    size = tuple(float(v) for v in size)
    back = 0.0
    if entry.sized_by_name:
        m = _COUNTER_NAME.search(asset_id)
        if m:
            shape, w_ft, d_ft = m.group(1).upper(), float(m.group(2)), float(m.group(3))
            if w_ft > 0 and d_ft > 0:
                width, depth = w_ft * FOOT, d_ft * FOOT
                if shape != "I" and depth > 2 * FOOT:
                    back = (depth - 2 * FOOT) / 2
                    depth = 2 * FOOT
                size = (width, depth, size[2])
    return size, back


# -- room types ------------------------------------------------------------------------------------

ROOM_TYPE_MAP: dict[str, str] = {
    "livingroom": "living room",
    "diningroom": "dining room",
    "homeoffice": "office",
}
"""THOR ``roomType`` (compared lower-case without separators) -> :data:`lognav.categories.REGION_TYPES`,
where :func:`lognav.categories.region_type` would not find it; every other name goes through that
function (``"Bedroom"``, ``"Closet"``, ``"Pantry"``, MP3D's ``"laundryroom/mudroom"``, ...)."""


def thor_room_type(thor_type: str) -> str:
    """The region type of a THOR ``roomType`` (raises :class:`~lognav.categories.UnknownCategoryError`)."""
    return ROOM_TYPE_MAP.get(_norm(thor_type)) or region_type(thor_type)


# -- where the houses are --------------------------------------------------------------------------


def procthor_dir() -> Path:
    """Folder of the shipped ProcTHOR houses.

    ``$LOGNAV_PROCTHOR_DIR`` if set, else ``<repo root>/data/procthor`` (the ten houses copied
    byte for byte from the peer's ``shared/data/procthor``, with their Apache-2.0 licence and
    source note), else ``<repo root>/../shared/data/procthor``.
    """
    env = os.environ.get("LOGNAV_PROCTHOR_DIR")
    if env:
        return Path(env).expanduser()
    root = Path(__file__).resolve().parents[2]
    shipped = root / "data" / "procthor"
    if (shipped / "house_0.json").exists():
        return shipped
    return root.parent / "shared" / "data" / "procthor"


def procthor_tune_dir() -> Path:
    """Folder of the ProcTHOR tuning houses: ``<repo root>/data/procthor_tune``.

    Houses of ProcTHOR's own generator and room spec (``4-room``, as the shipped ones), drawn by
    ``scripts/generate_procthor_tune.py`` from their own seeds; the rules that read ProcTHOR's
    structure are chosen on these, and the shipped ten stay evaluation houses.
    """
    return Path(__file__).resolve().parents[2] / "data" / "procthor_tune"


def procthor_houses(split: str = "eval") -> list[Path]:
    """The house files ``house_<n>.json`` of a split, sorted by ``n``.

    Parameters
    ----------
    split : {"eval", "tune"}
        ``eval``: the ten shipped houses (:func:`procthor_dir`); ``tune``: the tuning houses
        (:func:`procthor_tune_dir`).

    Raises
    ------
    FileNotFoundError
        The folder does not exist or holds no house file.
    """
    if split not in ("eval", "tune"):
        raise ValueError(f"split must be 'eval' or 'tune', got {split!r}")
    folder = procthor_dir() if split == "eval" else procthor_tune_dir()
    if not folder.is_dir():
        raise FileNotFoundError(
            f"ProcTHOR house folder {folder} does not exist; set LOGNAV_PROCTHOR_DIR to the folder "
            "holding house_0.json ... house_9.json"
        )

    def index(p: Path):
        m = re.search(r"(\d+)$", p.stem)
        return (int(m.group(1)) if m else -1, p.name)

    houses = sorted(folder.glob("house_*.json"), key=index)
    if not houses:
        raise FileNotFoundError(f"no house_*.json files in {folder} (LOGNAV_PROCTHOR_DIR)")
    return houses


# -- checked access to the JSON ----------------------------------------------------------------------


class _Reader:
    """Type-checked field access; every failure is a :class:`SceneFormatError` naming the field."""

    def __init__(self, source):
        self.source = str(source)

    def fail(self, field: str, problem: str):
        raise SceneFormatError(self.source, field, problem)

    def obj(self, value, field: str) -> dict:
        if not isinstance(value, dict):
            self.fail(field, f"expected a JSON object, got {type(value).__name__}")
        return value

    def get(self, d: dict, key: str, field: str, kind, default=..., what: str | None = None):
        path = f"{field}.{key}" if field else key
        if key not in d or (d[key] is None and default is not ...):
            if default is ...:
                self.fail(path, "missing")
            return default
        value = d[key]
        if kind is float:
            return self.number(value, path)
        if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
            name = what or (kind.__name__ if isinstance(kind, type) else "/".join(k.__name__ for k in kind))
            self.fail(path, f"expected {name}, got {type(value).__name__}")
        return value

    def number(self, value, field: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(field, f"expected a number, got {type(value).__name__}")
        if not math.isfinite(value):
            self.fail(field, f"expected a finite number, got {value!r}")
        return float(value)

    def point(self, value, field: str, keys=("x", "y", "z")) -> tuple:
        value = self.obj(value, field)
        return tuple(self.get(value, k, field, float) for k in keys)

    def points(self, d: dict, key: str, field: str, keys, min_len: int) -> list[tuple]:
        items = self.get(d, key, field, list, what="a list of points")
        path = f"{field}.{key}"
        if len(items) < min_len:
            self.fail(path, f"needs at least {min_len} points, got {len(items)}")
        return [self.point(p, f"{path}[{i}]", keys) for i, p in enumerate(items)]


# -- geometry helpers ------------------------------------------------------------------------------


def _rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def _box_corners(center, yaw, w, d) -> np.ndarray:
    """(4, 2) float: footprint corners of a box (same convention as SceneObject.footprint)."""
    local = np.array([[-w / 2, -d / 2], [w / 2, -d / 2], [w / 2, d / 2], [-w / 2, d / 2]])
    return local @ _rot(yaw).T + np.asarray(center, dtype=float)


def _reach(poly: Polygon, center, direction, far: float = 1e3) -> float:
    """Distance [m] from ``center`` (inside ``poly``) to its boundary along ``direction``."""
    c = np.asarray(center, dtype=float)
    hit = poly.boundary.intersection(LineString([c, c + far * np.asarray(direction)]))
    pts = shapely.get_coordinates(hit)
    if len(pts) == 0:
        return 0.0
    dist = np.linalg.norm(pts - c, axis=1)
    dist = dist[dist > 1e-9]
    return float(dist.min()) if len(dist) else 0.0


def _shift_grid(radius: float, step: float = 0.01) -> np.ndarray:
    """(n, 2) float: candidate moves [m] within ``radius``, smallest first."""
    k = int(round(radius / step))
    g = np.arange(-k, k + 1) * step
    grid = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    norms = np.linalg.norm(grid, axis=1)
    keep = norms <= radius + 1e-9
    grid, norms = grid[keep], norms[keep]
    return grid[np.lexsort((grid[:, 1], grid[:, 0], norms))]


_SHIFTS = _shift_grid(MAX_SHIFT)


def _first_fit(usable, center, yaw, w, d):
    """The smallest move that puts the box inside ``usable``, or None."""
    corners = _box_corners(center, yaw, w, d)
    coords = corners[None, :, :] + _SHIFTS[:, None, :]
    boxes = shapely.polygons(coords)
    ok = shapely.covers(usable, boxes)
    idx = np.flatnonzero(ok)
    return None if len(idx) == 0 else _SHIFTS[idx[0]]


@dataclass
class _Fit:
    center: np.ndarray
    width: float
    depth: float
    adjusted: bool
    fitted: bool


def _fit_in_room(room_poly: Polygon, usable, center, yaw, w, d) -> _Fit:
    """Put a footprint inside a room, clear of the walls.

    THOR's centre is the real box centre and THOR walls have no thickness, so a default size that
    overflows the room polygon means the real object is smaller: shrink first (keeping the centre)
    to fit the room polygon, then move a little to clear our walls' half thickness (objects flush
    with a THOR wall overlap our 0.1 m walls by up to 5 cm).
    """
    c = np.asarray(center, dtype=float)
    if usable.covers(Polygon(_box_corners(c, yaw, w, d))):
        return _Fit(c, w, d, False, True)
    w0, d0 = w, d
    if room_poly.contains(Point(c)):
        ux, uy = _rot(yaw)[:, 0], _rot(yaw)[:, 1]
        half_w = min(_reach(room_poly, c, ux), _reach(room_poly, c, -ux))
        half_d = min(_reach(room_poly, c, uy), _reach(room_poly, c, -uy))
        w = max(min(w, 2 * half_w), MIN_SHRINK * w0)
        d = max(min(d, 2 * half_d), MIN_SHRINK * d0)
    for scale in (1.0, 0.85, 0.7, 0.55):
        ws, ds = max(w * scale, MIN_SHRINK * w0), max(d * scale, MIN_SHRINK * d0)
        shift = _first_fit(usable, c, yaw, ws, ds)
        if shift is not None:
            return _Fit(c + shift, ws, ds, True, True)
    # nothing fits: smallest size, centre pulled into the usable area
    ws, ds = MIN_SHRINK * w0, MIN_SHRINK * d0
    if not usable.contains(Point(c)):
        q = nearest_points(usable, Point(c))[0]
        c = np.array([q.x, q.y])
    return _Fit(c, ws, ds, True, False)


ROOM_ID_TOL = 0.5
"""How far [m] an object's centre may lie outside the room its id names (wall decor hangs on the
wall line) before its position, not its id, decides its room."""


DOOR_CLEARANCE = 0.45
"""Depth kept free on each side of a doorway [m]; ProcTHOR's real assets never block doors."""


def _keep_access(objects: list[SceneObject], doors: list[Door]) -> int:
    """Shrink floor objects (about their centres) that block a doorway or overlap each other.

    Our per-type sizes are generic, so an object may come out larger than THOR's real asset; in
    THOR no door is blocked and no two pieces of furniture interpenetrate, so where ours do, the
    generic size was wrong. Children are moved back onto their shrunk parents.

    Returns
    -------
    int
        Number of objects shrunk.
    """
    keep_out = []
    for door in doors:
        if door.kind != "door":
            continue
        u = np.array([math.cos(door.yaw), math.sin(door.yaw)])
        n = np.array([-u[1], u[0]])
        c, hw = door.position, door.width / 2
        keep_out.append(Polygon([c - u * hw - n * DOOR_CLEARANCE, c + u * hw - n * DOOR_CLEARANCE,
                                 c + u * hw + n * DOOR_CLEARANCE, c - u * hw + n * DOOR_CLEARANCE]))
    floor = [o for o in objects if o.parent is None]
    shrunk = set()
    for obj in floor:
        others = [Polygon(o.footprint()) for o in floor if o is not obj]
        for _ in range(8):  # 0.9^7 ~ 0.48: never below half the generic size
            shape = Polygon(obj.footprint())
            blocked = any(shape.intersects(k) for k in keep_out) or any(shape.intersection(o).area > 1e-4 for o in others)
            if not blocked or obj.size[0] * obj.size[1] < 0.05:
                break
            obj.size = np.array([obj.size[0] * 0.9, obj.size[1] * 0.9, obj.size[2]])
            shrunk.add(obj.instance_id)
    by_id = {o.instance_id: o for o in objects}
    for obj in objects:
        if obj.parent in shrunk:
            parent = by_id[obj.parent]
            obj.size = np.minimum(obj.size, np.append(parent.size[:2], obj.size[2]))
            obj.position[:2] = _clamp_on_parent(obj.position[:2], obj.yaw, obj.size[0], obj.size[1], parent)
    return len(shrunk)


def _clamp_on_parent(center, yaw, w, d, parent: SceneObject) -> np.ndarray:
    """Move a child's centre so its footprint lies on its parent's top (as far as it can)."""
    R = _rot(parent.yaw)
    local = R.T @ (np.asarray(center) - parent.position[:2])
    delta = yaw - parent.yaw
    cx, sx = abs(math.cos(delta)), abs(math.sin(delta))
    half = np.array([cx * w / 2 + sx * d / 2, sx * w / 2 + cx * d / 2])
    room = np.maximum(parent.size[:2] / 2 - half, 0.0)
    local = np.clip(local, -room, room)
    return parent.position[:2] + R @ local


def _thor_yaw(theta_deg: float) -> float:
    """Our yaw [rad] for a THOR yaw [deg]; snaps float noise (89.9999...) to the exact right angle."""
    q = round(theta_deg / 90.0) * 90.0
    if abs(theta_deg - q) < 1e-3:
        theta_deg = q
    return wrap_angle(-math.radians(theta_deg))


# -- the importer ----------------------------------------------------------------------------------


@dataclass
class _RawWall:
    wall_id: str
    start: np.ndarray
    end: np.ndarray
    height: float
    exterior: bool
    empty: bool = False
    room_id: str | None = None


def load_procthor(path, name: str | None = None) -> Scene:
    """Read a ProcTHOR house JSON file as a scene.

    Parameters
    ----------
    path : str or Path
        A ProcTHOR / AI2-THOR house file (read, never modified).
    name : str, optional
        Scene name; defaults to the file stem (``house_3``). It also seeds the objects' colours.

    Returns
    -------
    Scene
        Validated; world frame z-up, metres, radians (see the module docstring for the mapping).
        ``metadata`` holds ``format="procthor"``, ``source`` (the path), ``skipped_assets``
        (asset type -> count), ``wall_aliases``, ``windows``, ``agent_start`` and counts of
        objects whose footprint was adjusted.

    Raises
    ------
    SceneFormatError
        Malformed file; the message names the file and the field (``doors[1].wall0``).
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise SceneFormatError(path, "<file>", f"not valid JSON ({exc})") from exc
    except UnicodeDecodeError as exc:
        raise SceneFormatError(path, "<file>", f"not a UTF-8 text file ({exc})") from exc
    return scene_from_procthor(data, name=name if name is not None else path.stem, source=path)


def scene_from_procthor(data: dict, name: str, source="<dict>") -> Scene:
    """Convert an already parsed ProcTHOR house dict.

    Parameters
    ----------
    data : dict
        The house JSON (THOR frame: y up, metres, degrees).
    name : str
        Scene name; also seeds the objects' colours and style seeds.
    source : str or Path
        Names the input in errors and in ``metadata["source"]``.

    Returns
    -------
    Scene
        Validated, world frame (z up, metres, radians); see :func:`load_procthor`.

    Raises
    ------
    SceneFormatError
        Malformed input; names ``source`` and the field path (``objects[3].children[0].position``).

    Notes
    -----
    Object placement:

    * Category and default size from :data:`ASSET_TABLE`; unmatched assets are skipped but their
      children are still imported.
    * Footprint centre = THOR ``(x, z)``; yaw = ``-radians(rotation.y)``.
    * Bottom height: on the floor for top-level objects of floor-standing types (THOR's centre
      height is half the *real* height, so ``y - h/2`` with our default height would leave beds and
      dressers floating); ``z = max(0, y - h/2)`` for wall-mounted types (TVs) and for children of
      skipped objects; a child of an imported object stands on the top of its parent's box
      (``parent`` = that object's instance id) and is moved onto the parent's footprint if needed.
    * The footprint is fitted inside its room clear of the walls (``_fit_in_room``): shrunk about
      THOR's centre where the default size overflows the room, then moved at most
      :data:`MAX_SHIFT` to clear the walls' half thickness.
    * ``instance_id`` 1..N in file order (a parent before its children); ``room_id`` from the
      ``Type|<room>|n`` object id if that room exists, else the room containing the position;
      ``style_seed`` and ``color`` (:func:`~lognav.scenes.palette.draw_color`) from a generator
      seeded with ``zlib.crc32(f"{name}|{object id}")``, stable across runs and machines.
    """
    return _ProcthorImport(data, name, source).scene()


def _asset_family(asset_id: str) -> str:
    """``"Wall_Decor_Photo_1V"`` -> ``"Wall_Decor_Photo"``, ``"Book_3"`` -> ``"Book"`` (skip counts)."""
    out = []
    for t in asset_id.split("_"):
        if any(ch.isdigit() for ch in t):
            break
        out.append(t)
    return "_".join(out) or asset_id


class _ProcthorImport:
    """One house being converted, in named stages (each reads what the earlier ones built):
    :meth:`_rooms`, :meth:`_walls`, :meth:`_doors`, :meth:`_open_walls`, :meth:`_windows`,
    :meth:`_objects`, then :meth:`scene` assembles and validates."""

    def __init__(self, data: dict, name: str, source):
        self.rd = _Reader(source)
        if not isinstance(data, dict):
            self.rd.fail("<root>", f"expected a JSON object, got {type(data).__name__}")
        self.data, self.name, self.source = data, name, source
        self.rooms: list[Room] = []
        self.room_polys: dict[str, Polygon] = {}
        self.raw_walls: dict[str, _RawWall] = {}
        self.kept: list[_RawWall] = []  # one per wall segment
        self.alias: dict[str, int] = {}  # raw wall id -> index into kept
        self.copies: dict[int, list[_RawWall]] = {}  # index into kept -> the raw copies of it
        self.walls: list[Wall] = []
        self.house_height = 0.0
        self.doors: list[Door] = []
        self.open_walls: set[int] = set()
        self.windows: list[dict] = []
        self.objects: list[SceneObject] = []
        self.skipped: Counter = Counter()
        self.warnings: list[str] = []
        self.stats: Counter = Counter()
        self._usable: dict[str, object] = {}

    def _warn(self, message: str) -> None:
        """Something imported that is probably not what the file meant: kept in ``metadata["warnings"]``
        and raised as a :class:`~lognav.errors.SceneWarning`."""
        import warnings

        self.warnings.append(message)
        warnings.warn(SceneWarning(f"{self.source}: {message}"), stacklevel=4)

    def scene(self) -> Scene:
        self._rooms()
        self._walls()
        self._doors()
        self._open_walls()
        self._windows()
        self._objects()
        metadata = {
            "format": "procthor",
            "source": str(self.source),
            "skipped_assets": dict(sorted(self.skipped.items())),
            "wall_aliases": {rid: self.kept[k].wall_id for rid, k in sorted(self.alias.items())
                             if rid != self.kept[k].wall_id},
            "windows": self.windows,
            "objects_adjusted": int(self.stats["adjusted"]),
            "objects_unfitted": int(self.stats["unfitted"]),
            "frame": "world (x, y, z) = THOR (x, z, y); yaw = -radians(THOR rotation.y)",
            "warnings": self.warnings,
        }
        agent = _agent_start(self.data)
        if agent is not None:
            metadata["agent_start"] = agent
        self.stats["shrunk_for_access"] = _keep_access(self.objects, self.doors)
        metadata["objects_shrunk_for_access"] = int(self.stats["shrunk_for_access"])
        solid_walls = [w for k, w in enumerate(self.walls) if k not in self.open_walls]
        scene = Scene(name=self.name, rooms=self.rooms, walls=solid_walls, doors=self.doors, objects=self.objects,
                      metadata=metadata)
        return scene.validate()

    # -- rooms ---------------------------------------------------------------------------------------
    def _rooms(self) -> None:
        rd = self.rd
        for i, raw in enumerate(rd.get(self.data, "rooms", "", list, what="a list")):
            f = f"rooms[{i}]"
            raw = rd.obj(raw, f)
            room_id = rd.get(raw, "id", f, str)
            if room_id in self.room_polys:
                rd.fail(f"{f}.id", f"duplicate room id {room_id!r}")
            thor_type = rd.get(raw, "roomType", f, str)
            try:
                room_type = thor_room_type(thor_type)
            except UnknownCategoryError:
                rd.fail(f"{f}.roomType", f"unknown room type {thor_type!r}; use one of "
                        f"{', '.join(REGION_TYPES)} (MP3D's region types; THOR's names such as "
                        f"'LivingRoom' and other names such as 'Pantry' or 'Foyer' are mapped)")
            pts = rd.points(raw, "floorPolygon", f, ("x", "z"), 3)
            if len(pts) > 3 and np.allclose(pts[0], pts[-1]):
                pts = pts[:-1]  # a closed ring
            poly = Polygon(pts)
            if not poly.is_valid or poly.area <= 1e-6:
                rd.fail(f"{f}.floorPolygon", "degenerate or self-intersecting floor polygon")
            poly = orient(poly, 1.0)
            coords = np.asarray(poly.exterior.coords)[:-1]
            self.rooms.append(Room(room_id=room_id, room_type=room_type, polygon=coords))
            self.room_polys[room_id] = Polygon(coords)

    # -- walls: read every copy, keep one per segment ------------------------------------------------
    def _walls(self) -> None:
        rd = self.rd
        for i, raw in enumerate(rd.get(self.data, "walls", "", list, default=[], what="a list")):
            f = f"walls[{i}]"
            raw = rd.obj(raw, f)
            wall_id = rd.get(raw, "id", f, str)
            if wall_id in self.raw_walls:
                rd.fail(f"{f}.id", f"duplicate wall id {wall_id!r}")
            pts = np.array(rd.points(raw, "polygon", f, ("x", "y", "z"), 2))
            xy = pts[:, [0, 2]]
            start = xy[0]
            # the far end: the footprint point farthest from the polygon's first point
            end = xy[np.argmax(np.linalg.norm(xy - start, axis=1))]
            if np.linalg.norm(end - start) < 1e-3:
                rd.fail(f"{f}.polygon", "zero-length wall")
            empty = raw.get("empty", False)
            if not isinstance(empty, bool):
                rd.fail(f"{f}.empty", f"expected true or false, got {empty!r}")
            room_id = raw.get("roomId")
            self.raw_walls[wall_id] = _RawWall(wall_id, start, end, float(pts[:, 1].max()), "exterior" in wall_id,
                                               empty, room_id if isinstance(room_id, str) else None)
        kept, alias, copies = self.kept, self.alias, self.copies
        # room copies first so the kept id is a room wall rather than an exterior back face
        for rw in sorted(self.raw_walls.values(), key=lambda w: w.exterior):
            for k, kw in enumerate(kept):
                same = (np.linalg.norm(rw.start - kw.start) < SAME_WALL_TOL
                        and np.linalg.norm(rw.end - kw.end) < SAME_WALL_TOL)
                flipped = (np.linalg.norm(rw.start - kw.end) < SAME_WALL_TOL
                           and np.linalg.norm(rw.end - kw.start) < SAME_WALL_TOL)
                if same or flipped:
                    kw.height = max(kw.height, rw.height)
                    alias[rw.wall_id] = k
                    copies[k].append(rw)
                    break
            else:
                alias[rw.wall_id] = len(kept)
                copies[len(kept)] = [rw]
                kept.append(_RawWall(rw.wall_id, rw.start.copy(), rw.end.copy(), rw.height, rw.exterior))
        self.house_height = max((w.height for w in kept), default=0.0)
        if self.house_height <= 0:
            self.house_height = 2.6
        self.walls = [Wall(wall_id=w.wall_id, start=w.start, end=w.end, thickness=WALL_THICKNESS,
                           height=w.height if w.height > 0 else self.house_height) for w in kept]

    def _opening(self, raw: dict, f: str):
        """World end points of an opening on wall0, its (bottom, top) heights and the kept walls it cuts."""
        rd = self.rd
        wall0 = rd.get(raw, "wall0", f, str)
        if wall0 not in self.raw_walls:
            rd.fail(f"{f}.wall0", f"names wall {wall0!r}, which is not in 'walls'")
        wall1 = rd.get(raw, "wall1", f, str, default=None)
        if wall1 is not None and wall1 not in self.raw_walls:
            rd.fail(f"{f}.wall1", f"names wall {wall1!r}, which is not in 'walls'")
        hole = rd.points(raw, "holePolygon", f, ("x", "y"), 2)
        xs, ys = [p[0] for p in hole], [p[1] for p in hole]
        rw = self.raw_walls[wall0]
        length = float(np.linalg.norm(rw.end - rw.start))
        if min(xs) < -HOLE_ON_WALL_TOL or max(xs) > length + HOLE_ON_WALL_TOL:
            rd.fail(f"{f}.holePolygon", f"opening [{min(xs):.3f}, {max(xs):.3f}] m runs off wall {wall0!r} "
                    f"of length {length:.3f} m")
        if max(xs) - min(xs) <= 1e-6:
            rd.fail(f"{f}.holePolygon", "opening has no width")
        u = (rw.end - rw.start) / length
        a, b = rw.start + u * min(xs), rw.start + u * max(xs)
        alias = self.alias
        walls_hit = [alias[wall0]] + ([alias[wall1]] if wall1 is not None and alias[wall1] != alias[wall0] else [])
        return a, b, min(ys), max(ys), walls_hit

    def _project(self, k: int, a, b, across: float = 2 * SAME_WALL_TOL):
        """(along_start, along_end) of world points a, b on kept wall k, or None when they lie more
        than ``across`` [m] off its line (copies agree within SAME_WALL_TOL at each end, hence twice
        that by default)."""
        w = self.walls[k]
        u = (w.end - w.start) / w.length
        n = np.array([-u[1], u[0]])
        if max(abs(np.dot(a - w.start, n)), abs(np.dot(b - w.start, n))) > across:
            return None
        s, e = sorted((float(np.dot(a - w.start, u)), float(np.dot(b - w.start, u))))
        return max(0.0, s), min(w.length, e)

    # -- doors, open-plan openings, windows -----------------------------------------------------------
    def _doors(self) -> None:
        rd = self.rd
        for i, raw in enumerate(rd.get(self.data, "doors", "", list, default=[], what="a list")):
            f = f"doors[{i}]"
            raw = rd.obj(raw, f)
            door_id = rd.get(raw, "id", f, str)
            room0 = rd.get(raw, "room0", f, str)
            room1 = rd.get(raw, "room1", f, str, default=None)
            a, b, bottom, top, hit = self._opening(raw, f)
            for j, k in enumerate(hit):
                # the second room's wall may be drawn apart from the first (a floor plan with a wall's
                # thickness between rooms): cut it too while it is parallel and within MAX_WALL_GAP
                span = self._project(k, a, b, 2 * SAME_WALL_TOL if j == 0 else MAX_WALL_GAP)
                if span is not None:
                    self.walls[k].holes.append((span[0], span[1], bottom, top))
                else:
                    w = self.walls[k]
                    u = (w.end - w.start) / w.length
                    off = abs(float(np.dot((a + b) / 2 - w.start, np.array([-u[1], u[0]]))))
                    self._warn(f"{f} ({door_id!r}): its hole could not be cut into wall {w.wall_id!r}, which lies "
                               f"{off:.3f} m from wall0's line (more than {MAX_WALL_GAP} m) or not along it: that "
                               "wall may block the door; give both rooms' copies of the wall the same line")
            k = hit[0]
            w = self.walls[k]
            u = (w.end - w.start) / w.length
            s, e = self._project(k, a, b)
            r0 = room0 if room0 in self.room_polys else None
            r1 = room1 if (room1 in self.room_polys and room1 != room0) else None
            if r0 is not None and r1 is not None:
                gap = self.room_polys[r0].distance(self.room_polys[r1])
                if gap > SAME_WALL_TOL:
                    self._warn(f"{f} ({door_id!r}): rooms {r0!r} and {r1!r} do not touch ({gap:.3f} m apart): the "
                               "navigable floor joins them through this door only, and the rendered floor has a "
                               "gap there; draw the floor polygons up to the wall's centre line")
            self.doors.append(Door(door_id=door_id, position=w.start + u * (s + e) / 2,
                                   width=float(np.linalg.norm(b - a)), yaw=math.atan2(u[1], u[0]), rooms=(r0, r1),
                                   wall_id=w.wall_id, height=top))

    def _open_walls(self) -> None:
        """ "Empty" walls (ProcTHOR's open plan): no geometry, an opening joining the two rooms."""
        for k, group in self.copies.items():
            if not any(c.empty for c in group):
                continue
            self.open_walls.add(k)
            joined = sorted({c.room_id for c in group if c.room_id in self.room_polys and not c.exterior})
            if len(joined) == 2:
                w = self.walls[k]
                u = (w.end - w.start) / w.length
                self.doors.append(Door(door_id=f"opening|{w.wall_id}", position=(w.start + w.end) / 2, width=w.length,
                                       yaw=math.atan2(u[1], u[0]), rooms=tuple(joined), wall_id=None,
                                       height=w.height, kind="opening"))

    def _windows(self) -> None:
        """Windows: metadata only."""
        rd = self.rd
        for i, raw in enumerate(rd.get(self.data, "windows", "", list, default=[], what="a list")):
            f = f"windows[{i}]"
            raw = rd.obj(raw, f)
            a, b, bottom, top, hit = self._opening(raw, f)
            s, e = self._project(hit[0], a, b)
            self.windows.append({"window_id": rd.get(raw, "id", f, str, default=f),
                                 "wall_id": self.walls[hit[0]].wall_id,
                                 "along_start": s, "along_end": e, "bottom": bottom, "top": top})

    # -- objects ---------------------------------------------------------------------------------------
    def _usable_area(self, room_id: str):
        """The room's floor shrunk by half a wall's thickness (prepared for fast tests)."""
        if room_id not in self._usable:
            inner = self.room_polys[room_id].buffer(-WALL_THICKNESS / 2, join_style="mitre")
            if inner.is_empty:
                inner = self.room_polys[room_id]
            shapely.prepare(inner)
            self._usable[room_id] = inner
        return self._usable[room_id]

    def _room_for(self, obj_id: str, xy) -> str | None:
        """The room an object belongs to: the one its id names (``Type|<room>|<n>``) when its centre
        ``xy`` lies within :data:`ROOM_ID_TOL` of it, else the room around (or nearest to) ``xy``."""
        room_polys = self.room_polys
        p = Point(float(xy[0]), float(xy[1]))
        parts = obj_id.split("|")
        if len(parts) >= 2:
            rid = f"room|{parts[1]}"
            for cand in (rid, parts[1]):
                if cand in room_polys:
                    off = room_polys[cand].distance(p)
                    if off <= ROOM_ID_TOL:
                        return cand
                    # fitted into the named room it would be moved across the house (into a doorway)
                    self._warn(f"object {obj_id!r}: its id names room {cand!r}, but its centre lies {off:.2f} m "
                               "outside that room; placed by its position instead")
                    break
        inside = [r for r, poly in room_polys.items() if poly.buffer(1e-6).contains(p)]
        if inside:
            return inside[0]
        if not room_polys:
            return None
        return min(room_polys, key=lambda r: room_polys[r].distance(p))

    def _objects(self) -> None:
        for i, raw in enumerate(self.rd.get(self.data, "objects", "", list, default=[], what="a list")):
            self._visit(raw, f"objects[{i}]", None, False)

    def _visit(self, raw, f: str, parent: SceneObject | None, nested: bool) -> None:
        rd = self.rd
        raw = rd.obj(raw, f)
        asset_id = rd.get(raw, "assetId", f, str)
        obj_id = rd.get(raw, "id", f, str)
        x, y, z = rd.point(rd.get(raw, "position", f, dict), f"{f}.position")
        rot = rd.get(raw, "rotation", f, dict, default={})
        theta = rd.get(rot, "y", f"{f}.rotation", float, default=0.0)
        children = rd.get(raw, "children", f, list, default=[])
        entry = asset_type(asset_id)
        made = None
        if entry is None or entry.category is None:
            self.skipped[_asset_family(asset_id)] += 1
        else:
            made = self._place(entry, asset_id, obj_id, (x, y, z), theta, parent, nested)
        for j, child in enumerate(children):
            # children of skipped objects are still imported, standing on nothing we model
            self._visit(child, f"{f}.children[{j}]", made, True)

    def _place(self, entry, asset_id, obj_id, thor_pos, theta, parent, nested) -> SceneObject:
        tx, ty, tz = thor_pos
        yaw = _thor_yaw(theta)
        (w, d, h), back = asset_size(asset_id, entry, on_support=parent is not None)
        xy = np.array([tx, tz]) + _rot(yaw) @ np.array([0.0, -back])
        room_id = self._room_for(obj_id, xy)
        if room_id is None:
            self.rd.fail("rooms", "no rooms to put objects in")
        if parent is not None:
            bottom = float(parent.position[2] + parent.size[2])
            if entry.category == "cushion" and parent.category in SEATS:
                # on the seat or mattress, not on the top of the back- or headboard
                bottom = float(parent.position[2] + parent.size[2] * SEATS[parent.category])
            xy = _clamp_on_parent(xy, yaw, w, d, parent)
        elif entry.on_floor and not nested:
            bottom = 0.0
        else:
            bottom = max(0.0, ty - h / 2)
        if bottom < FLOOR_SNAP:
            bottom = 0.0
        fit = _fit_in_room(self.room_polys[room_id], self._usable_area(room_id), xy, yaw, w, d)
        xy, w, d = fit.center, fit.width, fit.depth
        if parent is not None and fit.adjusted:
            xy = _clamp_on_parent(xy, yaw, 0.0, 0.0, parent)
        self.stats["adjusted"] += fit.adjusted
        self.stats["unfitted"] += not fit.fitted
        # keep the box under the ceiling
        h = min(h, self.house_height - 0.01)
        bottom = min(bottom, max(0.0, self.house_height - h))
        rng = np.random.default_rng(zlib.crc32(f"{self.name}|{obj_id}".encode("utf-8")))
        style_seed = int(rng.integers(0, 2**31 - 1))
        color = draw_color(rng)
        obj = SceneObject(
            instance_id=len(self.objects) + 1, category=entry.category, room_id=room_id,
            position=np.array([xy[0], xy[1], bottom]), yaw=yaw, size=np.array([w, d, h]),
            color=color, style_seed=style_seed, parent=None if parent is None else parent.instance_id,
            source=asset_id,
        )
        self.objects.append(obj)
        return obj


SEATS = {"couch": 0.5, "bed": 0.5, "chair": 0.48}
"""Category -> height of its seat (mattress) as a share of its box height: cushions lie there."""


def _agent_start(data: dict):
    """THOR's agent start pose in our frame, when the file gives a well-formed one (informative)."""
    try:
        agent = data["metadata"]["agent"]
        p, r = agent["position"], agent.get("rotation", {})
        x, z, theta = float(p["x"]), float(p["z"]), float(r.get("y", 0.0))
    except (KeyError, TypeError, ValueError, AttributeError):
        return None
    # THOR's agent looks along its local +z, i.e. (sin theta, cos theta) on our floor
    return {"xy": [x, z], "heading": wrap_angle(math.pi / 2 - math.radians(theta)),
            "heading_convention": "radians CCW from +x of the direction the agent faces"}
