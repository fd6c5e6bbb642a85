"""Seeded procedural homes with realistic floor plans.

Where :mod:`lognav.scenes.procedural` lines rectangles up along one hallway, this generator draws
the floor plans of real homes: a room *program* (which rooms, how many) is drawn first, then laid
out in a house-local frame on a 0.05 m lattice, then furnished, optionally rotated, and checked.

Layout (house-local frame, ``x`` along the house, metres)
    * A *public band* (``y`` from 0: laundry room, kitchen, dining room, living room, an entryway,
      a family room) and a *private band* (bedrooms, bathrooms, offices) lie on either side of a
      hallway strip (houses of ``hallway_from`` rooms or more; smaller ones put the bands back to
      back and enter the private rooms from the public ones). Each band is cut into slices across
      its length, one room (a *unit*) each.
    * Larger houses (``branch_from`` rooms) may get a bedroom *wing* at one end: the hallway branches
      into it (one T- or L-shaped hallway polygon) with rooms on both sides of the branch.
    * Small rooms are carved out of the corners of their host: an en-suite bathroom and a walk-in or
      reach-in closet out of a bedroom (which becomes an L), a pantry out of the kitchen, linen
      closets and a separate toilet on the hallway side of a private room, the entryway (with the
      front door) out of the living room's street-side corner, a utility room out of the garage.
    * A garage is attached at the laundry/kitchen end (a door to the house, a wide exterior door), a
      porch in front of the living room (a patio door; a 1.0 m railing instead of walls on its open
      sides, with steps as an exterior door).
    * One exterior corner may be cut at 45 degrees (a diagonal wall), and the whole house rotated
      by an angle that is not a multiple of 90 degrees.

Walls are the rooms' rectangle edges split at every corner lying on them; a piece is kept when
the two sides (probed 0.05 m off its midpoint) are different rooms or a room and the outside, and
dropped inside one room. *Open plan*: kitchen, dining and living rooms may be joined without a
wall over their whole shared edge, recorded as a :class:`Door` of ``kind="opening"`` whose width is
the edge's length (as :mod:`lognav.scenes.procthor` imports ProcTHOR's empty walls); the door-width
ranges of :class:`HomeConfig` apply to ``kind="door"`` only. Doors are holes ``(along - w/2,
along + w/2, 0, DOOR_HEIGHT)`` in one wall piece at least ``w + 0.3`` m long; doors to the outside
name the rooms ``(room_id, None)``. Windows are holes in exterior walls from a sill at 0.9-1.0 m to
2.0-2.1 m, with no :class:`Door`.

A layout that is invalid, or in which the agent cannot reach every room (:class:`NavGrid`,
:func:`lognav.scenes.procedural.unreachable_rooms`), is re-drawn from the next sub-seed
(``default_rng([seed, attempt])``), so :func:`generate_home` is a pure function of its arguments.
The parameters are the fields of :class:`HomeConfig` (their docstrings say what each means).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import LineString, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import unary_union

from ..errors import SceneError
from .model import Door, Room, Scene, Wall
from .navigability import NavGrid
from .procedural import (
    DOOR_HEIGHT,
    ROOM_FURNITURE,
    WALL_HEIGHT,
    WALL_THICKNESS,
    _atomic_walls,
    _door_keep_out,
    _furnish,
    unreachable_rooms,
)

__all__ = ["FURNITURE", "HOME_FURNITURE", "HomeConfig", "cut_off_rooms", "generate_home"]

LATTICE = 0.05
"""Grid step of every coordinate of the house-local layout [m]."""
_PER_M = 20  # lattice steps per metre: the layout works in integers of LATTICE

RAILING_HEIGHT = 1.0
"""Height of the walls on a porch's open sides [m]."""

DOOR_MARGIN = 0.15
"""Least wall [m] left between a door hole and either end of its wall piece (so a piece must be
at least the door's width + 0.3 m long)."""

ROOM_LIMITS = (2, 24)
"""Room counts the room program can fill (``HomeConfig.min_rooms`` / ``max_rooms`` must lie in it)."""


@dataclass(frozen=True)
class HomeConfig:
    """Parameters of the home generator (see the module docstring for how they are used)."""

    min_rooms: int = 2
    """Fewest rooms, hallway, closets, garage and porch included."""
    max_rooms: int = 20
    """Most rooms, everything included."""
    min_area: float = 30.0
    """Smallest total floor area (sum of the room polygons) [m^2]."""
    max_area: float = 300.0
    """Largest total floor area [m^2]."""
    area_per_room: tuple = (9.0, 15.0)
    """Range of the target mean floor area per room [m^2]; the target is clipped to the area range."""
    closet_area: tuple = (0.5, 2.0)
    """Range of a closet's (walk-in, reach-in, linen closet, pantry) floor area [m^2]."""
    hallway_from: int = 6
    """Houses with at least this many rooms get a hallway between the public and private bands."""
    branch_from: int = 12
    """Houses with at least this many rooms may get a bedroom wing on a branch of the hallway."""
    door_width: tuple = (0.8, 0.9)
    """Range of ordinary doors' widths (rooms, garage to house) [m]."""
    bathroom_door_width: tuple = (0.7, 0.8)
    """Range of bathroom and toilet doors' widths [m]."""
    closet_door_width: tuple = (0.6, 0.8)
    """Range of hinged closet and pantry doors' widths [m]."""
    sliding_door_width: tuple = (1.2, 1.9)
    """Range of sliding (reach-in) closet doors' widths [m]."""
    patio_door_width: tuple = (1.5, 2.0)
    """Range of patio doors' widths (living area to the outside or to the porch) [m]."""
    front_door_width: tuple = (0.9, 1.0)
    """Range of the front door's and porch steps' widths [m]."""
    garage_door_width: tuple = (1.6, 2.0)
    """Range of the garage's exterior door widths [m] (kept within the 2.0 m doors may have)."""
    min_opening: float = 1.5
    """Shortest shared edge [m] made an open-plan opening; rooms sharing less get a door."""
    open_plan_prob: float = 0.6
    """Probability that kitchen, dining and living room are joined by openings instead of doors."""
    ensuite_prob: float = 0.6
    """Probability, per pass of the room program, of an en-suite bathroom in a bedroom (two at most)."""
    walk_in_prob: float = 0.5
    """Probability, per pass, of a closet carved out of a bedroom; half of them walk-in, half reach-in."""
    garage_prob: float = 0.35
    """Probability, per pass, of a garage (houses of 7 rooms and 90 m^2 or more)."""
    laundry_prob: float = 0.5
    """Probability, per pass, of a laundry room (houses of 6 rooms or more)."""
    porch_prob: float = 0.3
    """Probability, per pass, of a porch in front of the living room (houses of 5 rooms or more)."""
    branch_prob: float = 0.6
    """Probability that a house of ``branch_from`` rooms or more gets a branching hallway and wing."""
    rotation_prob: float = 0.4
    """Probability that the whole house is rotated by an angle that is not a multiple of 90 degrees."""
    chamfer_prob: float = 0.25
    """Probability that one exterior corner is cut at 45 degrees."""
    window_prob: float = 0.6
    """Probability of a window in each exterior wall piece (not in closets and on porches)."""
    window_sill: tuple = (0.9, 1.0)
    """Range of window sill heights (the hole's bottom) [m]."""
    window_top: tuple = (2.0, 2.1)
    """Range of window head heights (the hole's top) [m]."""
    max_attempts: int = 30
    """Sub-seeds tried before giving up on a valid, reachable layout."""


# -- furniture --------------------------------------------------------------------------------------
# (category, probability, count range, placement). Placements: "wall" (back to a wall), "corner",
# "center" (dining set), "front" (coffee table), "mounted" (hung on a wall: pictures, towels, flat
# TVs), "on:HOST" (cushions on a couch), "front:HOST" (stools at a counter). "tv" with "wall" stands
# on a cabinet or on its own stand, as in the old generator; a flat TV on the wall is "mounted".
_OLD_EXTRA = {
    "bedroom": [("chest of drawers", 0.5, (1, 1), "wall"), ("clothes", 0.3, (1, 1), "wall"),
                ("seating", 0.25, (1, 1), "wall"), ("picture", 0.6, (1, 2), "mounted"),
                ("tv", 0.15, (1, 1), "mounted")],
    "living room": [("cushion", 0.8, (1, 3), "on:couch"), ("seating", 0.3, (1, 1), "wall"),
                    ("picture", 0.8, (1, 3), "mounted")],
    "dining room": [("chest of drawers", 0.2, (1, 1), "wall"), ("picture", 0.7, (1, 2), "mounted")],
    "office": [("gym equipment", 0.3, (1, 1), "wall"), ("picture", 0.5, (1, 1), "mounted")],
    "hallway": [("seating", 0.2, (1, 1), "wall"), ("picture", 0.6, (1, 2), "mounted")],
}
_OLD_FIRST = {
    # what needs a long free wall or a corner goes before the old lists fill them
    "bathroom": [("shower", 0.4, (1, 1), "corner"), ("bathtub", 0.5, (1, 1), "wall"),
                 ("toilet", 1.0, (1, 1), "wall"), ("towel", 0.9, (1, 2), "mounted")],
    "kitchen": [("counter", 0.9, (1, 2), "wall"), ("stool", 0.5, (2, 3), "front:counter"),
                ("picture", 0.2, (1, 1), "mounted")],
    "living room": [("fireplace", 0.35, (1, 1), "wall")],
}
HOME_FURNITURE = {
    "closet": [("clothes", 0.8, (1, 1), "wall"), ("shelf", 0.6, (1, 1), "wall"), ("cabinet", 0.3, (1, 1), "wall")],
    "toilet": [("toilet", 1.0, (1, 1), "wall"), ("sink", 0.8, (1, 1), "wall"), ("towel", 0.8, (1, 1), "mounted"),
               ("picture", 0.2, (1, 1), "mounted")],
    "laundry room": [("cabinet", 1.0, (1, 2), "wall"), ("sink", 0.7, (1, 1), "wall"), ("shelf", 0.5, (1, 1), "wall"),
                     ("clothes", 0.4, (1, 1), "wall"), ("towel", 0.4, (1, 1), "mounted")],
    "garage": [("gym equipment", 0.8, (1, 2), "wall"), ("shelf", 0.9, (1, 2), "wall"), ("cabinet", 0.6, (1, 2), "wall")],
    "entryway": [("cabinet", 0.7, (1, 1), "wall"), ("seating", 0.5, (1, 1), "wall"),
                 ("potted plant", 0.6, (1, 1), "corner"), ("shelf", 0.2, (1, 1), "wall"),
                 ("picture", 0.5, (1, 1), "mounted")],
    "family room": [("couch", 1.0, (1, 2), "wall"), ("fireplace", 0.3, (1, 1), "wall"),
                    ("gym equipment", 0.5, (1, 1), "wall"), ("tv", 0.5, (1, 1), "wall"),
                    ("chair", 0.7, (1, 2), "wall"), ("cushion", 0.7, (1, 2), "on:couch"), ("potted plant", 0.6, (1, 2), "corner"),
                    ("shelf", 0.3, (1, 1), "wall"), ("tv", 0.4, (1, 1), "mounted"),
                    ("picture", 0.6, (1, 2), "mounted")],
    "utility room": [("gym equipment", 0.5, (1, 1), "wall"), ("cabinet", 0.8, (1, 1), "wall"),
                     ("shelf", 0.7, (1, 1), "wall")],
    "porch": [("chair", 0.9, (1, 2), "wall"), ("seating", 0.5, (1, 1), "wall"),
              ("potted plant", 0.8, (1, 2), "corner"), ("table", 0.3, (1, 1), "wall")],
}
"""Region type -> furniture, for the room types :data:`procedural.ROOM_FURNITURE` lacks."""

def _old_type_list(room_type: str) -> list:
    first = _OLD_FIRST.get(room_type, [])
    kinds = {e[0] for e in first}
    return first + [e for e in ROOM_FURNITURE[room_type] if e[0] not in kinds] + _OLD_EXTRA.get(room_type, [])


FURNITURE = {**{t: _old_type_list(t) for t in ROOM_FURNITURE}, **HOME_FURNITURE}
"""Furniture of every room type the generator uses: the old types keep the old generator's lists
(dining sets, desks, coffee tables, TVs on stands) with the rest of MP3D's categories added."""

CLOSET_FURNISH_MIN_SIDE = 1.0
"""Closets narrower than this [m] stay empty: a shelf would leave the agent no room inside."""


def _solid_walls(walls) -> Polygon | None:
    """Where things may hang: a band of +-0.07 m around the centre line of every wall, less its
    holes (doors, windows) and 0.1 m beside them."""
    lines = []
    for wall in walls:
        a, b = np.asarray(wall.start, float)[:2], np.asarray(wall.end, float)[:2]
        length = float(np.linalg.norm(b - a))
        u = (b - a) / max(length, 1e-9)
        cuts = sorted((max(0.0, s0 - 0.1), min(length, s1 + 0.1)) for s0, s1, _z0, _z1 in wall.holes)
        t = 0.0
        for s0, s1 in cuts + [(length, length)]:
            if s0 - t > 0.2:
                lines.append(LineString([a + u * t, a + u * s0]))
            t = max(t, s1)
    return unary_union(lines).buffer(0.07, cap_style="flat") if lines else None


def _furnish_room(rect, room_id, room_type, keep_out, rng, next_id, furniture=None, hang_walls=None):
    """Furnish one room inside ``rect = (x0, y0, x1, y1)`` (house-local frame [m]) from
    ``furniture[room_type]`` (default :data:`FURNITURE`) with :func:`procedural._furnish`.

    Returns
    -------
    objects : list of SceneObject
    next_id : int
        The next free instance id.
    """
    furniture = FURNITURE if furniture is None else furniture
    return _furnish(rect, room_id, room_type, keep_out, rng, next_id, entries=furniture.get(room_type, []),
                    hang_walls=hang_walls)


# -- the room program -----------------------------------------------------------------------------
def _program(k: int, area: float, cfg: HomeConfig, rng) -> dict:
    """How many rooms of each kind: a dict summing to ``k``."""
    n = {"living": 1, "bath": 1, "kitchen": int(k >= 3), "bed": int(k >= 4), "hall": int(k >= cfg.hallway_from),
         "entry": 0, "dining": 0, "ensuite": 0, "bedcloset": 0, "pantry": 0, "laundry": 0, "linen": 0,
         "garage": 0, "toilet": 0, "porch": 0, "office": 0, "family": 0, "utility": 0}
    cands = [  # (name, probability, condition)
        ("entry", 0.8, lambda: k >= 5 and n["entry"] < 1),
        ("bed", 0.9, lambda: n["bed"] < (5 if n["hall"] else 2)),
        ("dining", 0.7, lambda: n["kitchen"] and n["dining"] < 1),
        ("ensuite", cfg.ensuite_prob, lambda: n["ensuite"] < min(2, n["bed"])),
        ("bedcloset", cfg.walk_in_prob, lambda: n["bedcloset"] < n["bed"]),
        ("pantry", 0.45, lambda: n["kitchen"] and n["pantry"] < 1),
        ("laundry", cfg.laundry_prob, lambda: k >= 6 and n["laundry"] < 1),
        ("linen", 0.5, lambda: n["hall"] and n["linen"] < 2),
        ("garage", cfg.garage_prob, lambda: k >= 7 and area >= 90.0 and n["garage"] < 1),
        ("toilet", 0.4, lambda: k >= 7 and n["toilet"] < 1),
        ("porch", cfg.porch_prob, lambda: k >= 5 and n["porch"] < 1),
        ("office", 0.4, lambda: n["office"] < 2),
        ("family", 0.35, lambda: k >= 12 and n["family"] < 1),
        ("bath", 0.5, lambda: n["hall"] and n["bath"] < 3),
        ("utility", 0.25, lambda: n["garage"] and n["utility"] < 1),
    ]
    # a home of k rooms has about as many bedrooms as real ones do before anything optional
    n["bed"] = max(n["bed"], min(sum((k >= 4, k >= 7, k >= 10, k >= 14, k >= 18)), 5 if n["hall"] else 2))
    fallback = ("bed", "office", "bath", "bedcloset", "linen", "dining", "entry", "pantry")
    while sum(n.values()) < k:
        added = False
        for name, prob, cond in cands:
            if sum(n.values()) >= k:
                break
            if cond() and rng.random() < prob:
                n[name] += 1
                added = True
        if not added:  # a pass that drew nothing: take the first kind that still fits
            conds = dict((c[0], c[2]) for c in cands)
            for name in fallback:
                if conds[name]():
                    n[name] += 1
                    break
            else:
                raise SceneError(f"the room program cannot fill {k} rooms")
    return n


# -- layout in lattice units ------------------------------------------------------------------------
@dataclass
class _Carve:
    """A small room cut out of a corner of its host unit, in the unit's access frame [m]:
    ``u`` along the access edge, ``v`` away from it (``far`` puts it against the opposite edge)."""

    room_type: str
    role: str  # "en-suite", "walk-in", "reach-in", "pantry", "linen", "toilet", "entry", "bath"
    far: bool
    end: str  # "lo" or "hi" end of the access edge
    off: float  # [m] from that end (a closet next to an en-suite)
    cu: float  # [m] along the access edge
    cv: float  # [m] away from it
    link: str  # door kind: "door", "bath", "closet", "sliding" (widths from HomeConfig)
    to_hall: bool = False  # entered from the hallway (else from the host)


@dataclass
class _Unit:
    """One slice of a band: a room with the rooms carved out of it."""

    room_type: str
    weight: float  # share of the area scale (its floor is weight * a [m^2] plus its carves)
    base_min: float  # least extent along the access edge [m]
    role: str = ""
    carves: list = field(default_factory=list)
    far_extra: float = 0.0  # free far-side wall it needs besides its carves [m] (a porch)

    @property
    def min_w(self) -> float:
        """Least extent along the access edge [m]: the carves plus room for the unit's own door."""
        far = sum(c.cu for c in self.carves if c.far) + self.far_extra
        near = sum(c.cu for c in self.carves if not c.far)
        return max(self.base_min, far + 1.2 if far else 0.0, near + 1.4 if near else 0.0)

    @property
    def min_v(self) -> float:
        """Least depth away from the access edge [m]."""
        far = max((c.cv for c in self.carves if c.far), default=0.0)
        near = max((c.cv for c in self.carves if not c.far), default=0.0)
        return max(2.4, far + near + 1.2, far + 2.0, near + 2.0)

    def area(self, a: float) -> float:
        """Floor area [m^2] for the area scale ``a``, carves included."""
        return self.weight * a + sum(c.cu * c.cv for c in self.carves)


@dataclass
class _Plan:
    """A room in lattice units while the layout is built."""

    room_type: str
    rects: list
    parents: list = field(default_factory=list)
    link: str = "door"
    role: str = ""
    band: str = ""  # "pub", "priv" or "wing" for the units (their parents are set by room type)


def _m(v) -> int:
    return int(round(float(v) * _PER_M))


def _closet_dims(style: str, cfg: HomeConfig, rng) -> tuple:
    """(cu, cv) [m] of a closet: ``cu`` along the side its door is on."""
    if style == "reach-in":
        cu, cv = rng.uniform(1.6, 2.6), rng.uniform(0.7, 0.8)
    elif style == "linen":
        cu, cv = rng.uniform(0.9, 1.4), rng.uniform(0.7, 1.1)
    else:  # walk-in, pantry
        cu, cv = rng.uniform(0.95, 1.5), rng.uniform(0.9, 1.5)
    cu, cv = _m(cu) / _PER_M, _m(cv) / _PER_M
    lo, hi = cfg.closet_area
    while cu * cv > hi + 1e-9:  # shrink the longer side on the lattice until it fits
        if cu >= cv:
            cu -= LATTICE
        else:
            cv -= LATTICE
    while cu * cv < lo - 1e-9:
        cu += LATTICE
    return round(cu, 2), round(cv, 2)


def _cuts(start: int, end: int, widths) -> list:
    """Lattice boundaries from ``start`` to ``end`` splitting it in proportion to ``widths``."""
    w = np.asarray(widths, float)
    xs = start + np.concatenate([[0.0], np.cumsum(w)]) / w.sum() * (end - start)
    out = [int(round(v)) for v in xs]
    out[0], out[-1] = start, end
    return out


def _local_rect(rect, access: str, u0: int, u1: int, v0: int, v1: int):
    x0, y0, x1, y1 = rect
    if access == "S":
        return (x0 + u0, y0 + v0, x0 + u1, y0 + v1)
    if access == "N":
        return (x0 + u0, y1 - v1, x0 + u1, y1 - v0)
    if access == "E":
        return (x1 - v1, y0 + u0, x1 - v0, y0 + u1)
    return (x0 + v0, y0 + u0, x0 + v1, y0 + u1)  # W


def _subtract(rects, cut) -> list:
    """Rectangles covering ``rects`` minus ``cut`` (all (x0, y0, x1, y1) on the lattice)."""
    cx0, cy0, cx1, cy1 = cut
    out = []
    for r in rects:
        x0, y0, x1, y1 = r
        if cx0 >= x1 or cx1 <= x0 or cy0 >= y1 or cy1 <= y0:
            out.append(r)
            continue
        if x0 < cx0:
            out.append((x0, y0, cx0, y1))
        if cx1 < x1:
            out.append((cx1, y0, x1, y1))
        ix0, ix1 = max(x0, cx0), min(x1, cx1)
        if y0 < cy0:
            out.append((ix0, y0, ix1, cy0))
        if cy1 < y1:
            out.append((ix0, cy1, ix1, y1))
    return out


def _rect_area(r) -> int:
    return (r[2] - r[0]) * (r[3] - r[1])


def _largest_rect(rects):
    """The largest lattice rectangle inside the union of disjoint ``rects``."""
    xs = sorted({v for r in rects for v in (r[0], r[2])})
    ys = sorted({v for r in rects for v in (r[1], r[3])})
    best, best_area = rects[0], 0
    for i, xa in enumerate(xs):
        for xb in xs[i + 1:]:
            for j, ya in enumerate(ys):
                for yb in ys[j + 1:]:
                    area = (xb - xa) * (yb - ya)
                    if area <= best_area:
                        continue
                    covered = sum(max(0, min(xb, r[2]) - max(xa, r[0])) * max(0, min(yb, r[3]) - max(ya, r[1]))
                                  for r in rects)
                    if covered == area:
                        best, best_area = (xa, ya, xb, yb), area
    return best


class _Layout:
    """Draws the parameters of one house, then lays it out for a given area scale."""

    def __init__(self, k: int, area: float, cfg: HomeConfig, rng):
        self.cfg, self.k, self.area = cfg, k, area
        n = self.n = _program(k, area, cfg, rng)
        self.hall = bool(n["hall"])
        self.open_plan = n["kitchen"] and rng.random() < cfg.open_plan_prob
        self.h = rng.uniform(1.2, 1.5) if self.hall else 0.0
        # public band, west to east: service end, kitchen, dining, living, entry slice, family room
        pub = []
        if n["laundry"]:
            pub.append(_Unit("laundry room", 0.45, 1.8))
        if n["kitchen"]:
            kitchen = _Unit("kitchen", 1.0, 2.6)
            if n["pantry"]:
                cu, cv = _closet_dims("pantry", cfg, rng)
                kitchen.carves.append(_Carve("closet", "pantry", bool(rng.random() < 0.5), "lo", 0.0, cu, cv, "closet"))
            pub.append(kitchen)
        if n["dining"]:
            pub.append(_Unit("dining room", 1.0, 2.8))
        living = _Unit("living room", 1.7, 3.4)
        pub.append(living)
        self.entry_slice = bool(n["entry"] and self.hall and k >= 8 and rng.random() < 0.4)
        if n["entry"] and self.entry_slice:
            pub.append(_Unit("entryway", 0.55, 1.8, role="entry"))
        elif n["entry"]:
            end = "hi" if rng.random() < 0.7 else "lo"
            living.carves.append(_Carve("entryway", "entry", True, end, 0.0, _m(rng.uniform(1.6, 2.4)) / _PER_M,
                                        _m(rng.uniform(1.6, 2.3)) / _PER_M, "door"))
        if n["family"]:
            pub.append(_Unit("family room", 1.4, 3.2))
        if k <= 3:  # no private band: the bathroom is carved out of a public room
            host = pub[int(rng.integers(len(pub)))]
            host.carves.append(_Carve("bathroom", "bath", False, "hi" if rng.random() < 0.5 else "lo", 0.0,
                                      _m(rng.uniform(1.6, 2.2)) / _PER_M, _m(rng.uniform(1.8, 2.3)) / _PER_M, "bath"))
        self.porch = None
        if n["porch"]:
            self.porch = (rng.uniform(2.4, 4.5), _m(rng.uniform(1.5, 2.4)) / _PER_M, rng.uniform(0.0, 1.0))
            living.far_extra = 2.8  # the porch's patio door needs this much free street-side wall
        # private band: bedrooms (the first is the master), bathrooms, offices
        priv = []
        if k >= 4:
            beds = [_Unit("bedroom", 1.35 if i == 0 else 1.1, 2.8, role="master" if i == 0 else "") for i in range(n["bed"])]
            for i in range(n["ensuite"]):
                beds[i].carves.append(_Carve("bathroom", "en-suite", True, "lo" if rng.random() < 0.5 else "hi", 0.0,
                                             _m(rng.uniform(1.6, 2.3)) / _PER_M, _m(rng.uniform(1.8, 2.4)) / _PER_M,
                                             "bath"))
            for i in range(n["bedcloset"]):
                _bedroom_closet(self, beds[i], rng)
            priv = beds + [_Unit("bathroom", 0.45, 1.7) for _ in range(n["bath"])]
            priv += [_Unit("office", 0.8, 2.5) for _ in range(n["office"])]
            priv = [priv[i] for i in rng.permutation(len(priv))]
        elif n["office"]:
            pub.append(_Unit("office", 0.8, 2.5))
        self.pub, self.priv = pub, priv
        # small rooms on the hallway side of a private room
        hosts = [u for u in priv if u.role != "master" and not any(not c.far for c in u.carves)]
        for _ in range(n["toilet"]):
            c = _Carve("toilet", "toilet", False, "lo" if rng.random() < 0.5 else "hi", 0.0,
                       _m(rng.uniform(1.0, 1.4)) / _PER_M, _m(rng.uniform(1.9, 2.3)) / _PER_M, "bath", to_hall=self.hall)
            (hosts.pop(0) if (hosts and self.hall) else living).carves.append(c)
        for _ in range(n["linen"]):
            style = "reach-in" if rng.random() < 0.3 else "linen"
            cu, cv = _closet_dims(style, cfg, rng)
            c = _Carve("closet", "linen", False, "lo" if rng.random() < 0.5 else "hi", 0.0, cu, cv,
                       "sliding" if style == "reach-in" else "closet", to_hall=True)
            host = hosts.pop(0) if hosts else next((u for u in priv if not any(not x.far for x in u.carves)), None)
            if host is None:
                raise SceneError("no room left to carve a linen closet from")
            host.carves.append(c)
        # a bedroom wing on a branch of the hallway
        self.wing = None
        if self.hall and k >= cfg.branch_from and len(priv) >= 4 and rng.random() < cfg.branch_prob:
            n_w = int(min(len(priv) - 2, rng.integers(2, 5)))
            # the wing takes the master suite and the bedrooms (a lone bathroom would be stretched
            # along a whole column); each goes to the column with less floor so far
            rank = {"bedroom": 0, "office": 1, "bathroom": 2}
            wing = sorted(priv, key=lambda u: (u.role != "master", rank[u.room_type]))[:n_w]
            self.priv = [u for u in priv if all(u is not w for w in wing)]
            cols = ([], [])
            for u in wing:
                cols[int(sum(x.weight for x in cols[1]) < sum(x.weight for x in cols[0]))].append(u)
            self.wing = {"left": cols[0], "right": cols[1], "T": bool(rng.random() < 0.5),
                         "cw": (rng.uniform(3.2, 4.4), rng.uniform(3.2, 4.4))}
        self.depths = (rng.uniform(3.8, 5.6), rng.uniform(3.4, 4.8))
        self.garage = None
        if n["garage"]:
            self.garage = {"w": _m(rng.uniform(3.2, 6.2)), "d": _m(rng.uniform(5.6, 6.8)),
                           "utility": (_m(rng.uniform(1.4, 2.0)), _m(rng.uniform(1.4, 2.0))) if n["utility"] else None}
        self.chamfer = rng.random() < cfg.chamfer_prob
        self.chamfer_pick = (rng.random(), _m(rng.uniform(1.0, 2.0)))
        self.mirror = rng.random() < 0.5
        self.entry_link = "opening" if rng.random() < 0.35 else "door"
        # extra doors that make loops: kitchen to hallway, kitchen to dining room
        self.extra_kitchen_hall = self.hall and rng.random() < 0.4
        self.extra_kitchen_dining = (not self.open_plan) and rng.random() < 0.5


def _bedroom_closet(layout: _Layout, bed: _Unit, rng) -> None:
    """Carve a walk-in (hinged door) or reach-in (sliding door) closet out of a bedroom."""
    style = "walk-in" if rng.random() < 0.5 else "reach-in"
    cu, cv = _closet_dims(style, layout.cfg, rng)
    link = "sliding" if style == "reach-in" else "closet"
    ensuite = next((c for c in bed.carves if c.role == "en-suite"), None)
    if ensuite is None:
        far = style == "reach-in" or rng.random() < 0.6
        bed.carves.append(_Carve("closet", style, far, "lo" if rng.random() < 0.5 else "hi", 0.0, cu, cv, link))
        return
    r = rng.random()
    if r < 0.5:  # next to the en-suite along the far wall
        bed.carves.append(_Carve("closet", style, True, ensuite.end, ensuite.cu, cu, cv, link))
    elif r < 0.75 and style == "walk-in":  # by the bedroom door, under the en-suite
        bed.carves.append(_Carve("closet", style, False, ensuite.end, 0.0, cu, cv, link))
    else:  # at the other end of the far wall
        bed.carves.append(_Carve("closet", style, True, "hi" if ensuite.end == "lo" else "lo", 0.0, cu, cv, link))


def _overlap(a, b) -> bool:
    return min(a[2], b[2]) > max(a[0], b[0]) and min(a[3], b[3]) > max(a[1], b[1])


def _plans(layout: _Layout, a: float) -> tuple:
    """Lay the house out for the area scale ``a`` [m^2 per unit of room weight]; draws nothing.

    Returns
    -------
    plans : list of _Plan
        Rooms as lattice rectangles, house-local frame (``LATTICE`` per unit), their parents set.
    info : dict
        Indices of the hallway, garage, porch (or None), the garage's street-side ``y`` and the
        fixed (not scaled) floor area [m^2].
    """
    L = layout
    pub, priv, wing = L.pub, L.priv, L.wing
    dp = max(L.depths[0], max(u.min_v for u in pub))
    dq = max(L.depths[1], max(u.min_v for u in priv)) if priv else 0.0

    def widths(units, depth):
        return [max(u.area(a) / depth, u.min_w) for u in units]

    ww = cwl = cwr = 0.0
    if wing:
        cwl = max(wing["cw"][0], max(u.min_v for u in wing["left"]))
        cwr = max(wing["cw"][1], max(u.min_v for u in wing["right"]))
        ww = cwl + L.h + cwr
    lp, lq = sum(widths(pub, dp)), sum(widths(priv, dq)) if priv else 0.0
    if priv:  # balance the bands: the shorter one gets shallower, hence longer
        if lp > lq + ww and lp - ww > 0:
            dq = max(3.0, max(u.min_v for u in priv), dq * lq / (lp - ww))
        elif lq + ww > lp:
            dp = max(3.4, max(u.min_v for u in pub), dp * lp / (lq + ww))
        lp, lq = sum(widths(pub, dp)), sum(widths(priv, dq))
    W = max(lp, lq + ww)
    Wu, dpu, hu, dqu = _m(W), _m(dp), _m(L.h), _m(dq)
    yh0, yh1 = dpu, dpu + hu
    D = yh1 + dqu if priv else dpu

    plans: list[_Plan] = []
    hall = None
    if L.hall:
        hall = 0
        plans.append(_Plan("hallway", [], role="hallway"))

    def add_unit(u: _Unit, rect, access: str, band: str) -> int:
        x0, y0, x1, y1 = rect
        U, V = (x1 - x0, y1 - y0) if access in "SN" else (y1 - y0, x1 - x0)
        i = len(plans)
        host = _Plan(u.room_type, [rect], role=u.role or u.room_type, band=band)
        plans.append(host)
        cuts = []
        for c in u.carves:
            cu, cv, off = _m(c.cu), _m(c.cv), _m(c.off)
            u0 = off if c.end == "lo" else U - off - cu
            v0 = V - cv if c.far else 0
            if u0 < 0 or u0 + cu > U or v0 < 0:
                raise SceneError(f"{c.role} does not fit in its {u.room_type}")
            r = _local_rect(rect, access, u0, u0 + cu, v0, v0 + cv)
            if any(_overlap(r, other) for other in cuts):
                raise SceneError(f"{c.role} overlaps another room carved out of the {u.room_type}")
            cuts.append(r)
            parents = [hall, i] if (c.to_hall and hall is not None) else [i]
            link = L.entry_link if c.role == "entry" else c.link
            plans.append(_Plan(c.room_type, [r], parents, link, role=c.role))
        for r in cuts:
            host.rects = _subtract(host.rects, r)
        return i

    xs = _cuts(0, Wu, widths(pub, dp))
    pub_idx = [add_unit(u, (xs[i], 0, xs[i + 1], yh0), "N", "pub") for i, u in enumerate(pub)]
    # a private band much shorter than the public one: rather than stretch its rooms, the public room
    # at the end runs through to the back of the house (an L-shaped living room)
    end_x = Wu
    if priv and not wing and pub[-1].room_type in ("living room", "family room", "dining room") and len(pub) > 1:
        e = max(_m(lq), xs[-2] + _m(1.6))
        if lp - lq > 2.0 and Wu - e >= _m(2.4):
            end_x = e
            plans[pub_idx[-1]].rects.append((e, yh0, Wu, D))
    priv_idx = []
    if priv:
        xw0 = Wu - _m(ww) if wing else end_x
        xq = _cuts(0, xw0, widths(priv, dq))
        priv_idx = [add_unit(u, (xq[i], yh1, xq[i + 1], D), "S", "priv") for i, u in enumerate(priv)]
    top = D
    if hall is not None:
        strip_end = end_x
        if wing:
            xw0 = Wu - _m(ww)
            xb0 = xw0 + _m(cwl)
            xb1 = xb0 + hu
            # an L-shaped hallway only if the public room below its turn keeps 1.6 m of it for a door
            t_shape = wing["T"] or xb1 - xs[-2] < _m(1.6)
            r_start = yh1 if t_shape else yh0
            len_l = [max(u.area(a) / cwl, u.min_w) for u in wing["left"]]
            len_r = [max(u.area(a) / cwr, u.min_w) for u in wing["right"]]
            top = max(D, yh1 + _m(sum(len_l)), r_start + _m(sum(len_r)))
            ys = _cuts(yh1, top, len_l)
            for i, u in enumerate(wing["left"]):
                add_unit(u, (xw0, ys[i], xb0, ys[i + 1]), "E", "wing")
            ys = _cuts(r_start, top, len_r)
            for i, u in enumerate(wing["right"]):
                add_unit(u, (xb1, ys[i], Wu, ys[i + 1]), "W", "wing")
            plans[hall].rects.append((xb0, yh1, xb1, top))
            if not t_shape:
                strip_end = xb1  # the hallway turns into the branch: an L
        plans[hall].rects.insert(0, (0, yh0, strip_end, yh1))

    def first(room_type, role=None):
        return next((i for i, p in enumerate(plans) if p.room_type == room_type and p.band == "pub"
                     and (role is None or p.role == role)), None)

    living, kitchen, dining = first("living room"), first("kitchen"), first("dining room")
    laundry, family = first("laundry room"), first("family room")
    entry = next((i for i, p in enumerate(plans) if p.role == "entry"), None)
    opt = [v for v in (hall,) if v is not None]
    public_order = [i for i in (living, dining, kitchen, family, entry, laundry) if i is not None]
    for i, p in enumerate(plans):
        band = p.band
        if not band:
            continue
        t = p.room_type
        if band in ("priv", "wing"):
            p.parents = opt if hall is not None else public_order
            if hall is None and t == "bathroom" and kitchen is not None:
                p.parents = [v for v in public_order if v != kitchen] + [kitchen]
            p.link = "bath" if t == "bathroom" else "door"
        elif t == "living room":
            p.parents = opt
        elif t == "entryway":
            p.parents, p.link = opt + [living], L.entry_link
        elif t == "kitchen":
            if L.open_plan:
                p.parents, p.link = [v for v in (dining if dining is not None else living, hall) if v is not None], "opening"
            else:
                p.parents = [v for v in (hall, dining, living) if v is not None]
        elif t == "dining room":
            if L.open_plan:
                p.parents, p.link = [v for v in (living, hall) if v is not None], "opening"
            else:
                p.parents = [v for v in (living, hall, kitchen) if v is not None]
        elif t == "laundry room":
            p.parents = [v for v in (hall, kitchen) if v is not None]
        elif t == "family room":
            p.parents = [v for v in (hall, living, entry) if v is not None]
        else:  # an office in the public band
            p.parents = [v for v in (hall, living) if v is not None]

    fixed = 0.0
    garage = porch = None
    if L.porch is not None:
        pw, pd, frac = L.porch
        edges = sorted((r[0], r[2]) for r in plans[living].rects if r[1] == 0)
        merged = []
        for s, e in edges:
            if merged and merged[-1][1] == s:
                merged[-1] = (merged[-1][0], e)
            else:
                merged.append((s, e))
        ia, ib = max(merged, key=lambda se: se[1] - se[0])
        pwu = min(_m(pw), ib - ia - 8)
        if pwu < _m(2.4):
            raise SceneError("the living room has too little street-side wall for a porch")
        px0 = ia + 4 + int(round(frac * (ib - ia - 8 - pwu)))
        porch = len(plans)
        plans.append(_Plan("porch", [(px0, -_m(pd), px0 + pwu, 0)], [living], "patio", role="porch"))
        fixed += pwu * _m(pd) / _PER_M**2
    garage_y = None
    if L.garage is not None:
        g = L.garage
        gd = min(g["d"], D)
        grect = (-g["w"], 0, 0, gd)
        garage = len(plans)
        parents = [v for v in (laundry, hall, pub_idx[0], priv_idx[0] if priv_idx else None) if v is not None]
        plans.append(_Plan("garage", [grect], parents, "garage", role="garage"))
        garage_y = 0
        fixed += g["w"] * gd / _PER_M**2
        if g["utility"] is not None:
            cu, cv = g["utility"]
            if gd - cu < _m(2.0):
                raise SceneError("the garage is too shallow for a utility room")
            r = _local_rect(grect, "E", gd - cu, gd, g["w"] - cv, g["w"])
            plans[garage].rects = _subtract(plans[garage].rects, r)
            plans.append(_Plan("utility room", [r], [garage], "door", role="utility"))
    extras = []
    if kitchen is not None and hall is not None and L.extra_kitchen_hall:
        extras.append((kitchen, hall))
    if kitchen is not None and dining is not None and L.extra_kitchen_dining:
        extras.append((kitchen, dining))
    if entry is not None and L.entry_slice:
        extras.append((entry, living))
    # mirror (variety), then put the house's lower-left corner at the origin
    sx = -1 if L.mirror else 1
    for p in plans:
        p.rects = [(min(sx * r[0], sx * r[2]), r[1], max(sx * r[0], sx * r[2]), r[3]) for r in p.rects]
    x_min = min(r[0] for p in plans for r in p.rects)
    y_min = min(r[1] for p in plans for r in p.rects)
    for p in plans:
        p.rects = [(r[0] - x_min, r[1] - y_min, r[2] - x_min, r[3] - y_min) for r in p.rects]
    info = {"hall": hall, "garage": garage, "porch": porch, "fixed_area": fixed, "extras": extras,
            "living": living, "entry": entry, "laundry": laundry, "dining": dining, "family": family,
            "garage_y": None if garage_y is None else garage_y - y_min}
    return plans, info


def _runs(segments) -> list:
    """Collinear, touching lattice segments ``((x, y), (x, y))`` merged into maximal runs."""
    lines = {}
    for p, q in segments:
        key = ("h", p[1]) if p[1] == q[1] else ("v", p[0])
        k = 0 if key[0] == "h" else 1
        lines.setdefault(key, []).append(tuple(sorted((p[k], q[k]))))
    runs = []
    for (orient_, c), spans in sorted(lines.items()):
        spans.sort()
        merged = [list(spans[0])]
        for s, e in spans[1:]:
            if s == merged[-1][1]:
                merged[-1][1] = e
            else:
                merged.append([s, e])
        for s, e in merged:
            runs.append(((s, c), (e, c)) if orient_ == "h" else ((c, s), (c, e)))
    return runs


def _free_along(wall: Wall, width: float, rng, margin: float, gap: float = 0.3):
    """A random distance along ``wall`` [m] where a hole ``width`` wide fits ``margin`` from its ends
    and ``gap`` from its other holes; None if there is none."""
    lo, hi = margin + width / 2, wall.length - margin - width / 2
    if hi < lo:
        return None
    spans = [(lo, hi)]  # where the hole's centre may go
    for a, b, _, _ in wall.holes:
        block = (a - gap - width / 2, b + gap + width / 2)
        spans = [piece for s, e in spans for piece in ((s, min(e, block[0])), (max(s, block[1]), e)) if piece[1] >= piece[0]]
    if not spans:
        return None
    lengths = np.array([e - s for s, e in spans])
    if lengths.sum() <= 0:
        return float(spans[0][0])
    k = int(rng.choice(len(spans), p=lengths / lengths.sum()))
    return float(rng.uniform(*spans[k]))


_FURNISHED_CORNERS = ("living room", "dining room", "bedroom", "office", "family room", "kitchen")
"""Room types whose exterior corner may be cut at 45 degrees."""


def _chamfer_candidates(plans, owner, size: int) -> list:
    """(room index, corner, (sx, sy), legs) of the footprint's convex corners that can be cut."""
    out = []
    for i, p in enumerate(plans):
        if p.room_type not in _FURNISHED_CORNERS:
            continue
        for r in p.rects:
            c = min(size, r[2] - r[0] - _m(1.2), r[3] - r[1] - _m(1.2))
            if c < _m(0.8):
                continue
            for cx, cy, sx, sy in ((r[0], r[1], 1, 1), (r[2], r[1], -1, 1), (r[2], r[3], -1, -1), (r[0], r[3], 1, -1)):
                outside = all(owner(cx + dx * 0.5, cy + dy * 0.5) is None for dx, dy in ((-sx, -sy), (sx, -sy), (-sx, sy)))
                legs_out = outside and all(owner(cx + sx * (t + 0.5), cy - sy * 0.5) is None
                                           and owner(cx - sx * 0.5, cy + sy * (t + 0.5)) is None for t in range(c))
                if legs_out:
                    out.append((i, (cx, cy), (sx, sy), c))
    return out


def _clip_span(s0, s1, r0, r1) -> list:
    """The pieces of the span [s0, s1] outside [r0, r1]."""
    return [(a, b) for a, b in ((s0, min(s1, r0)), (max(s0, r1), s1)) if b > a]


def _build(seed, attempt, k, area, cfg: HomeConfig, rng) -> Scene:
    layout = _Layout(k, area, cfg, rng)
    units = layout.pub + layout.priv + (layout.wing["left"] + layout.wing["right"] if layout.wing else [])
    a = area / (sum(u.weight for u in units) * 1.25)
    for _ in range(4):  # scale the rooms until the floor area is near the target
        plans, info = _plans(layout, a)
        total = sum(_rect_area(r) for p in plans for r in p.rects) / _PER_M**2
        fixed = info["fixed_area"]
        a = max(0.5, a * max(area - fixed, 0.2 * area) / max(total - fixed, 1e-6))
    plans, info = _plans(layout, a)
    rotation_deg = float(90 * int(rng.integers(4)) + rng.uniform(10.0, 80.0)) if rng.random() < cfg.rotation_prob else 0.0

    owners = [(r, i) for i, p in enumerate(plans) for r in p.rects]

    def owner(x, y):
        for (x0, y0, x1, y1), i in owners:
            if x0 < x < x1 and y0 < y < y1:
                return i
        return None

    # wall pieces and the rooms on their two sides
    segs = []
    for p, q in _atomic_walls([r for r, _ in owners]):
        p, q = tuple(int(v) for v in p), tuple(int(v) for v in q)
        if p[1] == q[1]:
            m = (p[0] + q[0]) / 2
            sides = (owner(m, p[1] - 0.5), owner(m, p[1] + 0.5))
        else:
            m = (p[1] + q[1]) / 2
            sides = (owner(p[0] - 0.5, m), owner(p[0] + 0.5, m))
        if sides[0] != sides[1]:
            segs.append([p, q, sides[0], sides[1]])
    # pieces with the same rooms on both sides that touch end to end are one wall (no third wall can
    # meet them there): longer walls leave more room for doors and windows
    groups = {}
    for p, q, s0, s1 in segs:
        key = (p[1] == q[1], p[1] if p[1] == q[1] else p[0], -1 if s0 is None else s0, -1 if s1 is None else s1)
        groups.setdefault(key, []).append((p, q))
    segs = []
    for (horizontal, c, s0, s1), pieces in sorted(groups.items()):
        for p, q in _runs(pieces):
            segs.append([p, q, None if s0 < 0 else s0, None if s1 < 0 else s1])
    # a corner cut at 45 degrees: clip the exterior pieces on its legs, add the diagonal
    cut = None
    if layout.chamfer:
        cands = _chamfer_candidates(plans, owner, layout.chamfer_pick[1])
        if cands:
            i, (cx, cy), (sx, sy), c = cands[int(layout.chamfer_pick[0] * len(cands))]
            cut = (i, Polygon([(cx, cy), (cx + sx * c, cy), (cx, cy + sy * c)]))
            kept = []
            for p, q, s0, s1 in segs:
                if None in (s0, s1) and i in (s0, s1) and p[1] == q[1] == cy:
                    kept += [[(a_, cy), (b_, cy), s0, s1] for a_, b_ in _clip_span(p[0], q[0], *sorted((cx, cx + sx * c)))]
                elif None in (s0, s1) and i in (s0, s1) and p[0] == q[0] == cx:
                    kept += [[(cx, a_), (cx, b_), s0, s1] for a_, b_ in _clip_span(p[1], q[1], *sorted((cy, cy + sy * c)))]
                else:
                    kept.append([p, q, s0, s1])
            segs = kept + [[(cx + sx * c, cy), (cx, cy + sy * c), i, None]]

    def seg_len(si) -> float:
        p, q = segs[si][0], segs[si][1]
        return float(np.hypot(q[0] - p[0], q[1] - p[1])) / _PER_M

    pair_segs = {}
    for si, (p, q, s0, s1) in enumerate(segs):
        if s0 is not None and s1 is not None:
            pair_segs.setdefault(tuple(sorted((s0, s1))), []).append(si)
    width_of = {"door": cfg.door_width, "bath": cfg.bathroom_door_width, "closet": cfg.closet_door_width,
                "sliding": cfg.sliding_door_width, "garage": cfg.door_width, "patio": cfg.patio_door_width}
    open_pairs, planned, joined = set(), [], set()

    def plan_door(r, par, kind) -> bool:
        key = tuple(sorted((r, par)))
        cands = pair_segs.get(key, [])
        if not cands or key in joined:
            return False
        lo, hi = width_of[kind]
        w = float(rng.uniform(lo, hi))
        fits = [si for si in cands if seg_len(si) >= w + 2 * DOOR_MARGIN]
        if fits:
            si = fits[int(rng.integers(len(fits)))]
        else:  # the longest piece, with the door narrowed to fit (never below the kind's range)
            si = max(cands, key=seg_len)
            w = seg_len(si) - 2 * DOOR_MARGIN - 1e-6
            if w < lo:
                return False
        planned.append((si, w, key))
        joined.add(key)
        return True

    def plan_opening(r, par) -> bool:
        key = tuple(sorted((r, par)))
        runs = _runs([(segs[si][0], segs[si][1]) for si in pair_segs.get(key, [])])
        if not runs or max(np.hypot(q[0] - p[0], q[1] - p[1]) for p, q in runs) / _PER_M < cfg.min_opening:
            return False
        open_pairs.add(key)
        joined.add(key)
        return True

    for r, plan in enumerate(plans):
        if not plan.parents:
            continue
        for j, par in enumerate(plan.parents):
            if plan.link == "opening" and j == 0 and plan_opening(r, par):
                break
            if plan_door(r, par, "door" if plan.link == "opening" else plan.link):
                break
        else:
            raise SceneError(f"the {plan.role} has no wall long enough for a door to the room it is entered from")
    for r, par in info["extras"]:
        plan_door(r, par, "door")
    parent_of = list(range(len(plans)))  # union-find: every room must be joined to every other

    def find(i):
        while parent_of[i] != i:
            parent_of[i] = parent_of[parent_of[i]]
            i = parent_of[i]
        return i

    for a_, b_ in joined:
        parent_of[find(a_)] = find(b_)
    if len({find(i) for i in range(len(plans))}) > 1:
        raise SceneError("the doors do not join every room")

    # walls (none over open-plan edges; porch railings), openings, door holes
    room_ids = [f"room_{i}" for i in range(len(plans))]
    walls, seg_wall, exterior = [], {}, []
    for si, (p, q, s0, s1) in enumerate(segs):
        if s0 is not None and s1 is not None and tuple(sorted((s0, s1))) in open_pairs:
            continue
        railing = info["porch"] is not None and info["porch"] in (s0, s1) and None in (s0, s1)
        wall = Wall(f"wall_{len(walls)}", np.array(p, float) / _PER_M, np.array(q, float) / _PER_M, WALL_THICKNESS,
                    RAILING_HEIGHT if railing else WALL_HEIGHT)
        walls.append(wall)
        seg_wall[si] = wall
        if None in (s0, s1):
            exterior.append((wall, s0 if s1 is None else s1, segs[si]))
    doors = []
    for key in sorted(open_pairs):
        for p, q in _runs([(segs[si][0], segs[si][1]) for si in pair_segs[key]]):
            p, q = np.array(p, float) / _PER_M, np.array(q, float) / _PER_M
            d = q - p
            doors.append(Door(f"door_{len(doors)}", (p + q) / 2, float(np.linalg.norm(d)), float(np.arctan2(d[1], d[0])),
                              (room_ids[key[0]], room_ids[key[1]]), None, WALL_HEIGHT, kind="opening"))

    def cut_door(wall, w, rooms) -> bool:
        along = _free_along(wall, w, rng, DOOR_MARGIN)
        if along is None:
            return False
        wall.holes.append((along - w / 2, along + w / 2, 0.0, DOOR_HEIGHT))
        u = (wall.end - wall.start) / wall.length
        doors.append(Door(f"door_{len(doors)}", wall.start + u * along, float(w), float(np.arctan2(u[1], u[0])),
                          rooms, wall.wall_id, DOOR_HEIGHT))
        return True

    for si, w, (r0, r1) in planned:
        if not cut_door(seg_wall[si], w, (room_ids[r0], room_ids[r1])):
            raise SceneError("a door does not fit in its wall")

    def outside_door(room, width_range, street=None) -> bool:
        if room is None:
            return False
        cands = [(wall, seg) for wall, i, seg in exterior if i == room]
        if street is not None:  # the garage door faces the street
            cands = [c for c in cands if c[1][0][1] == c[1][1][1] == street] or cands
        for k_ in rng.permutation(len(cands)):
            if cut_door(cands[k_][0], float(rng.uniform(*width_range)), (room_ids[room], None)):
                return True
        return False

    front = info["entry"] if info["entry"] is not None else info["living"]
    if not outside_door(front, cfg.front_door_width):
        raise SceneError("no exterior wall for the front door")
    if info["porch"] is not None:
        if not outside_door(info["porch"], cfg.front_door_width):
            raise SceneError("no railing for the porch steps")
    elif rng.random() < 0.6:
        outside_door(next((i for i in (info["living"], info["dining"], info["family"])
                           if i is not None and rng.random() < 0.6), info["living"]), cfg.patio_door_width)
    if info["garage"] is not None:
        if not outside_door(info["garage"], cfg.garage_door_width, street=info["garage_y"]):
            raise SceneError("no exterior wall for the garage door")
        if rng.random() < 0.3:
            outside_door(info["garage"], cfg.door_width)
    if info["laundry"] is not None and rng.random() < 0.3:
        outside_door(info["laundry"], cfg.door_width)
    if info["hall"] is not None and rng.random() < 0.4:
        outside_door(info["hall"], cfg.door_width)
    # windows: holes in exterior walls from the sill to the head, no Door
    small = ("bathroom", "toilet", "laundry room", "utility room", "hallway", "entryway")
    for wall, i, _ in exterior:
        t = plans[i].room_type
        if t in ("closet", "porch") or rng.random() >= cfg.window_prob:
            continue
        w = float(rng.uniform(0.5, 0.9) if t in small else rng.uniform(0.9, 1.8))
        along = _free_along(wall, w, rng, 0.3)
        if along is not None:
            wall.holes.append((along - w / 2, along + w / 2, float(rng.uniform(*cfg.window_sill)),
                               float(rng.uniform(*cfg.window_top))))

    # room polygons, furniture (house-local frame [m])
    cut_m = None
    if cut is not None:
        cut_m = Polygon(np.asarray(cut[1].exterior.coords) / _PER_M)
    rooms = []
    for i, (rid, p) in enumerate(zip(room_ids, plans)):
        shape = unary_union([Polygon([(r[0], r[1]), (r[2], r[1]), (r[2], r[3]), (r[0], r[3])]) for r in p.rects])
        if cut is not None and cut[0] == i:
            shape = shape.difference(cut[1])
        if shape.geom_type != "Polygon" or len(shape.interiors):
            raise SceneError(f"the {p.role} is not one simple polygon")
        shape = orient(shape.simplify(0), 1.0)
        rooms.append(Room(rid, p.room_type, np.asarray(shape.exterior.coords)[:-1] / _PER_M))
    keep_out = _door_keep_out(doors)
    hang_walls = _solid_walls(walls)
    if cut_m is not None:
        keep_out = unary_union([keep_out, cut_m.buffer(WALL_THICKNESS + 0.05)])
    objects, next_id = [], 1
    for rid, p in zip(room_ids, plans):
        rect = tuple(v / _PER_M for v in _largest_rect(p.rects))
        if p.room_type == "closet" and min(rect[2] - rect[0], rect[3] - rect[1]) < CLOSET_FURNISH_MIN_SIDE:
            continue
        placed, next_id = _furnish_room(rect, rid, p.room_type, keep_out, rng, next_id, hang_walls=hang_walls)
        objects += placed
    scene = Scene(f"home_{seed}", rooms, walls, doors, objects,
                  metadata={"generator": "lognav.scenes.homes", "seed": int(seed), "attempt": int(attempt),
                            "n_rooms": int(k), "target_area": float(area), "rotation_deg": rotation_deg})
    if rotation_deg:
        _rotate(scene, np.deg2rad(rotation_deg))
    if not (cfg.min_area - 1e-6 <= scene.floor_area <= cfg.max_area + 1e-6):
        raise SceneError(f"floor area {scene.floor_area:.1f} m^2 is outside [{cfg.min_area}, {cfg.max_area}]")
    return scene.validate()


def _rotate(scene: Scene, theta: float) -> None:
    """Rotate the whole scene in place by ``theta`` [rad] about the world origin (``+z``)."""
    c, s = np.cos(theta), np.sin(theta)
    rot = np.array([[c, -s], [s, c]])
    for room in scene.rooms:
        room.polygon = room.polygon @ rot.T
    for wall in scene.walls:
        wall.start, wall.end = rot @ wall.start, rot @ wall.end
    for door in scene.doors:
        door.position = rot @ door.position
        door.yaw = float(np.arctan2(np.sin(door.yaw + theta), np.cos(door.yaw + theta)))
    for obj in scene.objects:
        obj.position = np.concatenate([rot @ obj.position[:2], obj.position[2:]])
        obj.yaw = float(np.arctan2(np.sin(obj.yaw + theta), np.cos(obj.yaw + theta)))


def cut_off_rooms(grid: NavGrid) -> list[str]:
    """Ids of rooms the agent cannot reach from the main piece of floor (or cannot stand in).

    Stricter than :func:`lognav.scenes.procedural.unreachable_rooms`, which passes a room when any
    cell of its polygon (a border cell shared with a neighbour, say) is in the largest piece; this
    is :meth:`NavGrid.room_pieces`, the rule NavGrid warns with ("the floor falls apart").
    """
    groups, no_floor = grid.room_pieces()
    return sorted([r for g in groups[1:] for r in g] + no_floor)


def generate_home(seed: int, n_rooms: int | None = None, config: HomeConfig | None = None) -> Scene:
    """Generate a furnished home with a realistic floor plan.

    Parameters
    ----------
    seed : int
        Non-negative seed of everything drawn; the same arguments give the same home.
    n_rooms : int, optional
        Number of rooms, hallway, closets, garage and porch included; drawn from
        ``[config.min_rooms, config.max_rooms]`` if not given.
    config : HomeConfig, optional

    Returns
    -------
    Scene
        World frame z up [m]: the house-local frame (lower-left corner of the layout's bounding box
        at the origin) rotated by ``metadata["rotation_deg"]`` about the origin.

    Raises
    ------
    ValueError
        If ``seed``, ``n_rooms`` or ``config`` are out of range.
    SceneError
        If no valid, reachable layout was found in ``config.max_attempts`` sub-seeds.
    """
    cfg = config or HomeConfig()
    lo, hi = ROOM_LIMITS
    if not (lo <= cfg.min_rooms <= cfg.max_rooms <= hi):
        raise ValueError(f"HomeConfig needs {lo} <= min_rooms <= max_rooms <= {hi}, got min_rooms={cfg.min_rooms}, "
                         f"max_rooms={cfg.max_rooms}")
    if not (0 < cfg.min_area <= cfg.max_area):
        raise ValueError(f"HomeConfig needs 0 < min_area <= max_area, got {cfg.min_area} and {cfg.max_area}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if n_rooms is not None:
        if isinstance(n_rooms, bool) or not isinstance(n_rooms, (int, np.integer)):
            raise ValueError(f"n_rooms must be an integer or None, got {n_rooms!r}")
        if not (cfg.min_rooms <= n_rooms <= cfg.max_rooms):
            raise ValueError(f"n_rooms must be between {cfg.min_rooms} and {cfg.max_rooms} (HomeConfig.min_rooms/"
                             f"max_rooms), got {n_rooms}")
    import warnings

    from ..errors import SceneWarning

    last_error = None
    for attempt in range(cfg.max_attempts):
        rng = np.random.default_rng([int(seed), attempt])
        k = int(n_rooms) if n_rooms is not None else int(rng.integers(cfg.min_rooms, cfg.max_rooms + 1))
        # aim a little inside the area range: the lattice, the rooms' least sizes and a cut corner
        # (up to 2 m^2) move the floor area a bit
        area = float(np.clip(k * rng.uniform(*cfg.area_per_room), cfg.min_area + 2.5, cfg.max_area - 3.0))
        try:
            scene = _build(seed, attempt, k, area, cfg, rng)
            with warnings.catch_warnings():  # a floor in pieces is caught below and re-drawn
                warnings.simplefilter("ignore", SceneWarning)
                grid = NavGrid(scene)
        except SceneError as exc:
            last_error = exc
            continue
        problem = unreachable_rooms(scene, grid) or cut_off_rooms(grid)
        if not problem:
            return scene
        last_error = SceneError(f"rooms {problem} not reachable")
    raise SceneError(f"no valid, reachable home for seed {seed} in {cfg.max_attempts} attempts: {last_error}")
