"""Seeded procedural multi-room houses, MP3D-like.

A house is a rectangle cut into axis-aligned rooms: with six or more rooms a hallway runs along
the house's long axis and rooms line both sides of it; smaller houses are cut by binary space
partition. Doors join rooms (every room to the hallway, a spanning tree of neighbours otherwise,
plus a few extra doors between neighbours). Furniture is placed by room type, against walls or
around tables, keeping door areas and walking space clear; a layout in which the agent cannot
reach every room is re-drawn from the next sub-seed, so ``generate_house(seed)`` is a pure function
of its arguments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import LineString, Polygon
from shapely.geometry import box as shapely_box
from shapely.ops import unary_union

from ..errors import SceneError
from .model import Door, Room, Scene, SceneObject, Wall
from .navigability import NavGrid
from .palette import draw_color

WALL_THICKNESS = 0.1
WALL_HEIGHT = 2.6
DOOR_HEIGHT = 2.1


@dataclass(frozen=True)
class HouseConfig:
    """Parameters of the procedural generator."""

    min_rooms: int = 4
    """Fewest rooms, hallway included."""
    max_rooms: int = 15
    """Most rooms, hallway included."""
    min_area: float = 50.0
    """Smallest total floor area [m^2]."""
    max_area: float = 250.0
    """Largest total floor area [m^2]."""
    area_per_room: tuple = (11.0, 17.0)
    """Range of the mean floor area per room [m^2]."""
    hallway_from: int = 6
    """Houses with at least this many rooms get a central hallway."""
    door_width: tuple = (0.9, 1.1)
    """Range of door widths [m]."""
    max_attempts: int = 20
    """Sub-seeds tried before giving up on a reachable layout."""


# -- layout --------------------------------------------------------------------------------------
def _split_lengths(total: float, k: int, rng: np.random.Generator, min_len: float) -> np.ndarray:
    weights = rng.uniform(0.7, 1.3, size=k)
    lengths = total * weights / weights.sum()
    if lengths.min() < min_len:
        lengths = np.full(k, total / k)
    return lengths


def _bsp(rect, k: int, rng: np.random.Generator, min_side: float = 2.4) -> list:
    """Cut ``rect = (x0, y0, x1, y1)`` into ``k`` rectangles."""
    if k == 1:
        return [rect]
    x0, y0, x1, y1 = rect
    w, h = x1 - x0, y1 - y0
    k_left = k // 2 if rng.random() < 0.5 else k - k // 2
    frac = np.clip(k_left / k + rng.uniform(-0.08, 0.08), 0.2, 0.8)
    if w >= h:
        xm = x0 + w * frac
        return _bsp((x0, y0, xm, y1), k_left, rng, min_side) + _bsp((xm, y0, x1, y1), k - k_left, rng, min_side)
    ym = y0 + h * frac
    return _bsp((x0, y0, x1, ym), k_left, rng, min_side) + _bsp((x0, ym, x1, y1), k - k_left, rng, min_side)


def _layout(n_rooms: int, area: float, cfg: HouseConfig, rng: np.random.Generator):
    """Room rectangles; the hallway (if any) first."""
    aspect = rng.uniform(1.1, 1.7)
    length = float(np.sqrt(area * aspect))
    depth = area / length
    if n_rooms >= cfg.hallway_from:
        hall_w = rng.uniform(1.3, 1.6)
        strip = (depth - hall_w) / 2
        n_side = n_rooms - 1
        n_top = n_side // 2 if rng.random() < 0.5 else n_side - n_side // 2
        rects = [(0.0, strip, length, strip + hall_w)]
        for k, (y0, y1) in ((n_top, (strip + hall_w, depth)), (n_side - n_top, (0.0, strip))):
            xs = np.concatenate([[0.0], np.cumsum(_split_lengths(length, k, rng, 2.4))])
            xs[-1] = length
            rects += [(xs[i], y0, xs[i + 1], y1) for i in range(k)]
        return rects, True
    return _bsp((0.0, 0.0, length, depth), n_rooms, rng), False


def _shared_edge(a, b, tol=1e-6):
    """The segment two touching rectangles share, as ((x, y), (x, y)), or None."""
    ax0, ay0, ax1, ay1 = a
    bx0, by0, bx1, by1 = b
    for xa, xb in ((ax1, bx0), (ax0, bx1)):
        if abs(xa - xb) < tol:
            lo, hi = max(ay0, by0), min(ay1, by1)
            if hi - lo > tol:
                return (xa, lo), (xa, hi)
    for ya, yb in ((ay1, by0), (ay0, by1)):
        if abs(ya - yb) < tol:
            lo, hi = max(ax0, bx0), min(ax1, bx1)
            if hi - lo > tol:
                return (lo, ya), (hi, ya)
    return None


def _atomic_walls(rects) -> list:
    """Every room edge split at the corners lying on it, de-duplicated: ((x, y), (x, y)) segments."""
    corners = {(round(x, 6), round(y, 6)) for r in rects for x, y in ((r[0], r[1]), (r[2], r[1]), (r[2], r[3]), (r[0], r[3]))}
    segments = set()
    for rect in rects:
        x0, y0, x1, y1 = (round(v, 6) for v in rect)
        for (ax, ay), (bx, by) in (((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x0, y1), (x1, y1)), ((x0, y0), (x0, y1))):
            if abs(ay - by) < 1e-9:  # horizontal
                cuts = sorted({ax, bx} | {cx for cx, cy in corners if abs(cy - ay) < 1e-6 and ax < cx < bx})
                pts = [(c, ay) for c in cuts]
            else:
                cuts = sorted({ay, by} | {cy for cx, cy in corners if abs(cx - ax) < 1e-6 and ay < cy < by})
                pts = [(ax, c) for c in cuts]
            for p, q in zip(pts[:-1], pts[1:]):
                segments.add((tuple(round(v, 6) for v in p), tuple(round(v, 6) for v in q)))
    return sorted(segments)


ROOM_TYPE_ORDER = ("living room", "kitchen", "bedroom", "bathroom", "dining room", "office",
                   "bedroom", "bathroom", "bedroom", "office", "dining room", "bedroom", "bathroom", "office")


def _assign_types(rects, has_hall: bool, rng) -> list[str]:
    types = ["hallway"] if has_hall else []
    rooms = list(range(1 if has_hall else 0, len(rects)))
    # the largest room becomes the living room, the smallest ones bathrooms
    areas = {i: (rects[i][2] - rects[i][0]) * (rects[i][3] - rects[i][1]) for i in rooms}
    # beyond the listed order (more than 15 rooms), keep adding bedrooms, offices and bathrooms
    extra = ("bedroom", "office", "bathroom")
    wanted = [ROOM_TYPE_ORDER[i] if i < len(ROOM_TYPE_ORDER) else extra[i % 3] for i in range(len(rooms))]
    by_area = sorted(rooms, key=lambda i: -areas[i])
    assignment = {}
    n_bath = wanted.count("bathroom")
    for i in sorted(rooms, key=lambda i: areas[i])[:n_bath]:
        assignment[i] = "bathroom"
    rest = [t for t in wanted if t != "bathroom"]
    rest = [rest[0]] + list(rng.permutation(rest[1:])) if rest else rest
    free = [i for i in by_area if i not in assignment]
    for i, t in zip(free, rest):
        assignment[i] = t
    return types + [assignment[i] for i in rooms]


def _plan_doors(rects, has_hall: bool, rng) -> list:
    """Pairs of room indices to join with a door (a connected set)."""
    n = len(rects)
    neighbours = {}
    for i in range(n):
        for j in range(i + 1, n):
            edge = _shared_edge(rects[i], rects[j])
            if edge is not None and np.linalg.norm(np.subtract(edge[1], edge[0])) >= 1.3:
                neighbours[(i, j)] = edge
    pairs = []
    if has_hall:
        pairs = [(0, j) for j in range(1, n) if (0, j) in neighbours]
    # spanning tree over what is left unconnected (random order), then an extra door or two
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in pairs:
        parent[find(a)] = find(b)
    keys = list(neighbours)
    rng.shuffle(keys)
    extra = []
    for a, b in keys:
        if (a, b) in pairs:
            continue
        if find(a) != find(b):
            parent[find(a)] = find(b)
            pairs.append((a, b))
        else:
            extra.append((a, b))
    if len({find(i) for i in range(n)}) > 1:
        raise SceneError("procedural layout is not connected")
    pairs += extra[: int(rng.integers(0, 3))]
    return [(a, b, neighbours[(a, b)]) for a, b in pairs]


# -- furniture -------------------------------------------------------------------------------------
SIZE_RANGES = {
    "chair": ((0.42, 0.55), (0.45, 0.55), (0.80, 1.00)),
    "couch": ((1.60, 2.30), (0.80, 1.00), (0.75, 0.95)),
    "bed": ((0.90, 1.80), (1.90, 2.20), (0.90, 1.20)),
    "toilet": ((0.38, 0.45), (0.60, 0.72), (0.70, 0.85)),
    "tv": ((0.80, 1.40), (0.20, 0.30), (0.90, 1.30)),
    "potted plant": ((0.30, 0.60), None, (0.50, 1.30)),
    "sink": ((0.50, 0.90), (0.45, 0.55), (0.85, 0.95)),
    "table": ((1.20, 1.80), (0.80, 1.00), (0.72, 0.78)),
    "cabinet": ((0.60, 1.40), (0.40, 0.60), (0.50, 1.90)),
    "shelf": ((0.60, 1.20), (0.30, 0.40), (1.20, 2.00)),
    # the rest of MP3D's categories; only the homes generator places them
    "picture": ((0.40, 1.20), (0.02, 0.04), (0.30, 0.90)),
    "cushion": ((0.35, 0.50), (0.12, 0.20), (0.35, 0.50)),
    "chest of drawers": ((0.70, 1.40), (0.40, 0.55), (0.70, 1.30)),
    "stool": ((0.32, 0.45), None, (0.45, 0.80)),
    "towel": ((0.30, 0.70), (0.04, 0.08), (0.40, 0.90)),
    "shower": ((0.80, 1.00), (0.80, 1.00), (1.90, 2.10)),
    "bathtub": ((1.40, 1.80), (0.70, 0.85), (0.50, 0.65)),
    "counter": ((1.20, 2.60), (0.60, 0.70), (0.88, 0.95)),
    "fireplace": ((1.10, 1.70), (0.35, 0.55), (0.90, 1.40)),
    "gym equipment": ((0.60, 0.90), (1.40, 2.00), (1.10, 1.50)),
    "seating": ((0.80, 1.60), (0.35, 0.60), (0.40, 0.50)),
    "clothes": ((0.80, 1.50), (0.40, 0.55), (1.50, 1.80)),
}
"""Category -> (width, depth, height) ranges [m]; ``None`` depth means depth = width."""

WALL_TV_SIZE = ((0.80, 1.50), (0.04, 0.07), (0.50, 0.85))
"""(width, depth, height) ranges of a flat TV hung on a wall [m] (thin: the mesh has no stand)."""

MOUNT_HEIGHTS = {"picture": (1.10, 1.50), "towel": (0.75, 1.05), "tv": (0.90, 1.20)}
"""Category -> range of the bottom edge's height above the floor when hung on a wall [m]."""

ROOM_FURNITURE = {
    # (category, probability, count range, placement)
    "bedroom": [("bed", 1.0, (1, 1), "wall"), ("cabinet", 0.7, (1, 2), "wall"), ("tv", 0.3, (1, 1), "wall"),
                ("potted plant", 0.4, (1, 1), "corner"), ("shelf", 0.3, (1, 1), "wall"), ("desk", 0.3, (1, 1), "wall")],
    "bathroom": [("toilet", 1.0, (1, 1), "wall"), ("sink", 1.0, (1, 1), "wall"), ("cabinet", 0.3, (1, 1), "wall"),
                 ("potted plant", 0.2, (1, 1), "corner")],
    "kitchen": [("cabinet", 1.0, (1, 3), "wall"), ("sink", 0.8, (1, 1), "wall"), ("dining", 0.5, (1, 1), "center"),
                ("potted plant", 0.3, (1, 1), "corner"), ("shelf", 0.2, (1, 1), "wall")],
    "living room": [("couch", 1.0, (1, 2), "wall"), ("tv", 1.0, (1, 1), "wall"), ("coffee", 0.7, (1, 1), "front"),
                    ("chair", 0.6, (1, 2), "wall"), ("potted plant", 0.7, (1, 2), "corner"), ("shelf", 0.5, (1, 1), "wall")],
    "dining room": [("dining", 1.0, (1, 1), "center"), ("cabinet", 0.5, (1, 1), "wall"),
                    ("potted plant", 0.6, (1, 1), "corner"), ("tv", 0.2, (1, 1), "wall")],
    "office": [("desk", 1.0, (1, 1), "wall"), ("shelf", 0.7, (1, 2), "wall"), ("cabinet", 0.4, (1, 1), "wall"),
               ("potted plant", 0.5, (1, 1), "corner"), ("chair", 0.3, (1, 1), "wall"), ("tv", 0.2, (1, 1), "wall")],
    "hallway": [("potted plant", 0.5, (1, 2), "corner"), ("cabinet", 0.3, (1, 1), "wall"), ("shelf", 0.2, (1, 1), "wall")],
}


def _size(category: str, rng) -> np.ndarray:
    w_rng, d_rng, h_rng = SIZE_RANGES[category]
    w = rng.uniform(*w_rng)
    d = w if d_rng is None else rng.uniform(*d_rng)
    return np.array([w, d, rng.uniform(*h_rng)])


def _footprint(center, yaw, size) -> Polygon:
    w, d = size[0], size[1]
    local = np.array([[-w / 2, -d / 2], [w / 2, -d / 2], [w / 2, d / 2], [-w / 2, d / 2]])
    c, s = np.cos(yaw), np.sin(yaw)
    return Polygon(local @ np.array([[c, s], [-s, c]]) + np.asarray(center)[:2])


def _in_frame_of(host: SceneObject, lx: float, ly: float) -> tuple:
    """World ``(x, y)`` [m] of the point ``(lx, ly)`` in ``host``'s frame (+y its front)."""
    c, s = np.cos(host.yaw), np.sin(host.yaw)
    return (host.position[0] + c * lx - s * ly, host.position[1] + s * lx + c * ly)


class _Furnisher:
    """Places the furniture of one room, keeping footprints apart and doors clear."""

    def __init__(self, rect, room_id, keep_out, rng, next_id):
        self.rect = rect
        self.room_id = room_id
        self.inner = shapely_box(rect[0] + WALL_THICKNESS / 2, rect[1] + WALL_THICKNESS / 2,
                                 rect[2] - WALL_THICKNESS / 2, rect[3] - WALL_THICKNESS / 2)
        self.keep_out = keep_out
        self.rng = rng
        self.next_id = next_id
        self.objects: list[SceneObject] = []
        self.shapes: list[Polygon] = []
        self.walkway: list[Polygon] = []
        self.mounted: list[Polygon] = []  # wall spans taken by things hung on walls
        self.hang_walls = None  # where things may hang: solid wall, a band around its centre line

    def _fits(self, shape: Polygon, gap: float) -> bool:
        if not self.inner.buffer(1e-6).contains(shape):
            return False
        if self.keep_out is not None and shape.intersects(self.keep_out):
            return False
        grown = shape.buffer(gap)
        return not any(grown.intersects(s) for s in self.shapes) and not any(shape.intersects(w) for w in self.walkway)

    def _add(self, category, center_xy, yaw, size, z=0.0, parent=None, gap=0.45,
             on_floor=True) -> SceneObject | None:
        shape = _footprint(center_xy, yaw, size)
        on_floor = on_floor and parent is None  # what stands on another or hangs takes no floor
        if on_floor and not self._fits(shape, gap):
            return None
        obj = SceneObject(
            instance_id=self.next_id, category=category, room_id=self.room_id,
            position=np.array([center_xy[0], center_xy[1], z]), yaw=float(yaw), size=size,
            color=draw_color(self.rng), style_seed=int(self.rng.integers(2**31)), parent=parent,
        )
        self.next_id += 1
        self.objects.append(obj)
        if on_floor:
            self.shapes.append(shape)
        return obj

    def against_wall(self, category, size, tries=30) -> SceneObject | None:
        """Back to a wall, facing into the room."""
        for _ in range(tries):
            yaw, along, c = self._wall_poses(size[0], size[1])
            if along[1] < along[0]:
                continue
            obj = self._add(category, c(self.rng.uniform(*along)), yaw, size)
            if obj is not None:
                return obj
        return None

    def _wall_poses(self, w, d):
        """A random wall of the room: ``(yaw, (lo, hi), centre(t))`` with the object's back to it
        (yaw turns its +y, the front, into the room; ``t`` runs along the wall in ``[lo, hi]``)."""
        x0, y0, x1, y1 = self.inner.bounds
        side = int(self.rng.integers(4))
        if side == 0:  # south wall, facing +y
            return 0.0, (x0 + w / 2, x1 - w / 2), lambda t: (t, y0 + d / 2)
        if side == 1:  # north wall, facing -y
            return np.pi, (x0 + w / 2, x1 - w / 2), lambda t: (t, y1 - d / 2)
        if side == 2:  # west wall, facing +x
            return -np.pi / 2, (y0 + w / 2, y1 - w / 2), lambda t: (x0 + d / 2, t)
        return np.pi / 2, (y0 + w / 2, y1 - w / 2), lambda t: (x1 - d / 2, t)  # east wall, facing -x

    def on_wall(self, category, size, tries=30) -> SceneObject | None:
        """Hung on a wall (a picture, a towel, a flat TV), its bottom edge at a height drawn from
        :data:`MOUNT_HEIGHTS`: its whole back on solid wall (``hang_walls``: not over a door,
        window or opening), not overlapping another hung thing, and above whatever stands under it."""
        z_lo, z_hi = MOUNT_HEIGHTS[category]
        for _ in range(tries):
            yaw, along, c = self._wall_poses(size[0], size[1])
            if along[1] < along[0]:
                continue
            z = float(self.rng.uniform(z_lo, z_hi))
            if z + size[2] > WALL_HEIGHT - 0.15:
                continue
            center = c(self.rng.uniform(*along))
            reach = _footprint(center, yaw, np.array([size[0], 0.6, 1.0]))  # the strip of wall and floor before it
            if self.keep_out is not None and reach.intersects(self.keep_out):
                continue
            if self.hang_walls is not None:
                corners = _footprint(center, yaw, size).exterior.coords
                if not self.hang_walls.contains(LineString([corners[0], corners[1]])):  # the back edge
                    continue
            if any(reach.buffer(0.15).intersects(m) for m in self.mounted):
                continue
            under = [o for o in self.objects if o.position[2] < 0.01 or o.parent is not None]
            under = [o for o in under if _footprint(o.position, o.yaw, o.size).intersects(reach)]
            if any(o.position[2] + o.size[2] > z - 0.05 for o in under):
                continue
            obj = self._add(category, center, yaw, size, z=z, on_floor=False)
            self.mounted.append(reach)
            return obj
        return None

    def on_seat(self, category, size, host: str) -> SceneObject | None:
        """Leaning against the back of a ``host`` already placed (cushions on a couch)."""
        hosts = [o for o in self.objects if o.category == host and o.parent is None]
        if not hosts:
            return None
        h = hosts[int(self.rng.integers(len(hosts)))]
        inner_w = h.size[0] * 0.7
        if size[0] > inner_w:
            return None
        lx = float(self.rng.uniform(-inner_w / 2 + size[0] / 2, inner_w / 2 - size[0] / 2))
        ly = -h.size[1] / 2 + h.size[1] * 0.25 + size[1] / 2
        return self._add(category, _in_frame_of(h, lx, ly), h.yaw, size, z=float(h.position[2] + h.size[2] * 0.5),
                         parent=h.instance_id)

    def in_front_of(self, category, size, host: str) -> SceneObject | None:
        """Facing a ``host`` already placed, just in front of it (stools at a counter)."""
        hosts = [o for o in self.objects if o.category == host and o.parent is None]
        for _ in range(8 if hosts else 0):
            h = hosts[int(self.rng.integers(len(hosts)))]
            lx = float(self.rng.uniform(-h.size[0] / 2 + size[0] / 2, h.size[0] / 2 - size[0] / 2))
            ly = h.size[1] / 2 + size[1] / 2 + 0.05
            obj = self._add(category, _in_frame_of(h, lx, ly), h.yaw + np.pi, size, gap=0.0)
            if obj is not None:
                return obj
        return None

    def in_corner(self, category, size) -> SceneObject | None:
        x0, y0, x1, y1 = self.inner.bounds
        corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        for k in self.rng.permutation(4):
            cx, cy = corners[k]
            sx = 1 if cx == x0 else -1
            sy = 1 if cy == y0 else -1
            center = (cx + sx * (size[0] / 2 + 0.05), cy + sy * (size[1] / 2 + 0.05))
            obj = self._add(category, center, float(self.rng.uniform(-np.pi, np.pi)) * 0, size, gap=0.4)
            if obj is not None:
                return obj
        return None

    def dining_set(self, table_size, n_chairs) -> SceneObject | None:
        """A table near the room centre with chairs around it, facing it."""
        x0, y0, x1, y1 = self.inner.bounds
        for _ in range(20):
            yaw = 0.0 if (x1 - x0) >= (y1 - y0) else np.pi / 2
            cx = (x0 + x1) / 2 + self.rng.uniform(-0.3, 0.3)
            cy = (y0 + y1) / 2 + self.rng.uniform(-0.3, 0.3)
            chair_size = _size("chair", self.rng)
            spots = []
            w, d = table_size[0], table_size[1]
            per_side = max(1, min(n_chairs // 2, int(w // 0.6)))
            for side in (-1, 1):
                for k in range(per_side):
                    along = -w / 2 + w * (k + 0.5) / per_side
                    spots.append((along, side * (d / 2 + chair_size[1] / 2 + 0.03), 0.0 if side < 0 else np.pi))
            c, s = np.cos(yaw), np.sin(yaw)
            placed_shapes = [_footprint((cx, cy), yaw, table_size)]
            chair_poses = []
            for lx, ly, lyaw in spots:
                px, py = cx + c * lx - s * ly, cy + s * lx + c * ly
                chair_poses.append(((px, py), yaw + lyaw))
                placed_shapes.append(_footprint((px, py), yaw + lyaw, chair_size))
            group = unary_union(placed_shapes)
            if not self._fits(group, 0.5):
                continue
            table = self._add("table", (cx, cy), yaw, table_size, gap=0.0)
            self.shapes[-1] = group  # the set keeps its walking space as a whole
            for (px, py), cyaw in chair_poses:
                obj = SceneObject(
                    instance_id=self.next_id, category="chair", room_id=self.room_id, position=np.array([px, py, 0.0]),
                    yaw=float(cyaw), size=chair_size.copy(), color=draw_color(self.rng),
                    style_seed=int(self.rng.integers(2**31)),
                )
                self.next_id += 1
                self.objects.append(obj)
            return table
        return None


def _furnish(rect, room_id, room_type, keep_out, rng, next_id, entries=None, hang_walls=None):
    """Furnish one room from ``entries`` (default: :data:`ROOM_FURNITURE` of its type), things
    hung on walls (placement ``"mounted"``) last, so they go above what stands."""
    f = _Furnisher(rect, room_id, keep_out, rng, next_id)
    f.hang_walls = hang_walls
    entries = ROOM_FURNITURE[room_type] if entries is None else entries
    entries = [e for e in entries if e[3] != "mounted"] + [e for e in entries if e[3] == "mounted"]
    for kind, prob, (lo, hi), placement in entries:
        if rng.random() > prob:
            continue
        for _ in range(int(rng.integers(lo, hi + 1))):
            if placement == "mounted":
                size = _size(kind, rng) if kind != "tv" else np.array([rng.uniform(*r) for r in WALL_TV_SIZE])
                f.on_wall(kind, size)
            elif placement.startswith("on:"):
                f.on_seat(kind, _size(kind, rng), placement[3:])
            elif placement.startswith("front:"):
                f.in_front_of(kind, _size(kind, rng), placement[6:])
            elif kind == "dining":
                size = _size("table", rng)
                f.dining_set(size, int(rng.integers(2, 7)))
            elif kind == "coffee":
                size = np.array([rng.uniform(0.8, 1.2), rng.uniform(0.5, 0.7), rng.uniform(0.4, 0.5)])
                couches = [o for o in f.objects if o.category == "couch"]
                placed = None
                if couches:
                    couch = couches[0]
                    fwd = np.array([-np.sin(couch.yaw), np.cos(couch.yaw)])
                    center = couch.position[:2] + fwd * (couch.size[1] / 2 + 0.45 + size[1] / 2)
                    placed = f._add("table", center, couch.yaw, size, gap=0.3)
                if placed is None:
                    f.against_wall("table", size)
            elif kind == "desk":
                size = np.array([rng.uniform(1.0, 1.5), rng.uniform(0.6, 0.75), rng.uniform(0.72, 0.78)])
                desk = f.against_wall("table", size)
                if desk is not None:
                    chair_size = _size("chair", rng)
                    fwd = np.array([-np.sin(desk.yaw), np.cos(desk.yaw)])
                    center = desk.position[:2] + fwd * (desk.size[1] / 2 + chair_size[1] / 2 + 0.03)
                    chair = f._add("chair", center, desk.yaw + np.pi, chair_size, gap=0.0)
                    if chair is not None:  # desk and chair keep one walking clearance together
                        f.shapes[-2] = unary_union([f.shapes[-2], f.shapes[-1]])
                        f.shapes.pop()
            elif kind == "tv" and rng.random() < 0.5:
                stand = np.array([rng.uniform(1.0, 1.6), rng.uniform(0.4, 0.5), rng.uniform(0.45, 0.6)])
                cab = f.against_wall("cabinet", stand)
                if cab is not None:
                    tv_size = np.array([min(stand[0] * 0.9, rng.uniform(0.8, 1.3)), 0.2, rng.uniform(0.5, 0.8)])
                    f._add("tv", cab.position[:2], cab.yaw, tv_size, z=float(cab.position[2] + cab.size[2]),
                           parent=cab.instance_id)
            elif placement == "corner":
                f.in_corner(kind, _size(kind, rng))
            else:
                f.against_wall(kind, _size(kind, rng))
    return f.objects, f.next_id


def _door_keep_out(doors: list[Door]) -> Polygon:
    """Areas in front of and behind every door that furniture must leave free."""
    shapes = []
    for d in doors:
        c, s = np.cos(d.yaw), np.sin(d.yaw)
        shapes.append(_footprint(d.position, d.yaw, np.array([d.width + 0.3, 2.2, 1.0])))
        _ = (c, s)
    return unary_union(shapes) if shapes else None


def generate_house(seed: int, n_rooms: int | None = None, config: HouseConfig | None = None) -> Scene:
    """Generate a furnished multi-room house.

    Parameters
    ----------
    seed : int
        Seed of everything drawn; the same arguments give the same house.
    n_rooms : int, optional
        Number of rooms, hallway included; drawn from ``[min_rooms, max_rooms]`` if not given.
    config : HouseConfig

    Returns
    -------
    Scene
        World frame z up, the house's south-west corner at the origin.

    Raises
    ------
    SceneError
        If no reachable layout was found in ``config.max_attempts`` sub-seeds.
    """
    cfg = config or HouseConfig()
    if n_rooms is not None and not (1 <= n_rooms <= 40):
        raise ValueError(f"n_rooms must be between 1 and 40, got {n_rooms}")
    last_error = None
    for attempt in range(cfg.max_attempts):
        rng = np.random.default_rng([int(seed), attempt])
        k = int(n_rooms) if n_rooms is not None else int(rng.integers(cfg.min_rooms, cfg.max_rooms + 1))
        area = float(np.clip(k * rng.uniform(*cfg.area_per_room), cfg.min_area, cfg.max_area))
        try:
            scene = _build(seed, attempt, k, area, cfg, rng)
            grid = NavGrid(scene)
        except SceneError as exc:
            last_error = exc
            continue
        problem = unreachable_rooms(scene, grid)
        if not problem:
            return scene
        last_error = SceneError(f"rooms {problem} not reachable")
    raise SceneError(f"no reachable layout for seed {seed} in {cfg.max_attempts} attempts: {last_error}")


def unreachable_rooms(scene: Scene, grid) -> list[str]:
    """Ids of rooms with no traversable cell in the grid's largest component."""
    xs, ys = grid.cell_centers()
    comp = grid.largest_component
    bad = []
    from skimage.draw import polygon as fill_polygon

    for room in scene.rooms:
        rc = grid.frame.to_fractional(room.polygon)
        rr, cc = fill_polygon(rc[:, 1], rc[:, 0], grid.shape)
        if not comp[rr, cc].any():
            bad.append(room.room_id)
    return bad


def _build(seed, attempt, n_rooms, area, cfg, rng) -> Scene:
    rects, has_hall = _layout(n_rooms, area, cfg, rng)
    types = _assign_types(rects, has_hall, rng)
    room_ids = [f"room_{i}" for i in range(len(rects))]
    rooms = [Room(rid, t, [(r[0], r[1]), (r[2], r[1]), (r[2], r[3]), (r[0], r[3])]) for rid, t, r in zip(room_ids, types, rects)]
    segments = _atomic_walls(rects)
    walls = [Wall(f"wall_{i}", p, q, WALL_THICKNESS, WALL_HEIGHT) for i, (p, q) in enumerate(segments)]
    doors = []
    for a, b, (p, q) in _plan_doors(rects, has_hall, rng):
        p, q = np.array(p), np.array(q)
        length = float(np.linalg.norm(q - p))
        width = float(min(rng.uniform(*cfg.door_width), length - 0.4))
        along = float(rng.uniform(0.2 + width / 2, length - 0.2 - width / 2))
        # the shared edge is one atomic wall (no other corner lies inside it)
        wall = next(w for w in walls if _same_segment(w, p, q))
        offset = float(np.linalg.norm(p - wall.start)) if np.linalg.norm(p - wall.start) < 1e-6 else float(np.linalg.norm(q - wall.start))
        direction = (q - p) / length
        if offset > 0:  # the wall runs q -> p
            along = length - along
            direction = -direction
        wall.holes.append((along - width / 2, along + width / 2, 0.0, DOOR_HEIGHT))
        center = wall.start + (wall.end - wall.start) / wall.length * along
        doors.append(Door(f"door_{len(doors)}", center, width, float(np.arctan2(direction[1], direction[0])),
                          (room_ids[a], room_ids[b]), wall.wall_id, DOOR_HEIGHT))
    keep_out = _door_keep_out(doors)
    objects, next_id = [], 1
    for rid, t, r in zip(room_ids, types, rects):
        placed, next_id = _furnish(r, rid, t, keep_out, rng, next_id)
        objects += placed
    scene = Scene(f"procedural_{seed}", rooms, walls, doors, objects,
                  metadata={"generator": "lognav.scenes.procedural", "seed": int(seed), "attempt": attempt,
                            "n_rooms": n_rooms, "target_area": area})
    return scene.validate()


def _same_segment(wall: Wall, p, q, tol=1e-5) -> bool:
    return ((np.allclose(wall.start, p, atol=tol) and np.allclose(wall.end, q, atol=tol))
            or (np.allclose(wall.start, q, atol=tol) and np.allclose(wall.end, p, atol=tol)))
