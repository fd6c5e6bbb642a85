"""Topometric graph G: region vertices, entrance vertices and metric edges, from observed occupancy.

The graph is built from what the robot observed only: an
:class:`~lognav.memory.occupancy.OccupancyMap` and, for room types, a list of object
observations ``(x, y, category[, confidence])`` whose categories come from the image tower.

Vertices
    ``region_<k>`` (``kind="region"``): ``centroid`` (2,) [m], ``anchor`` (2,) [m] (the observed
    traversable point nearest the centroid: where a planner goes to "enter" the region),
    ``polygon`` (n, 2) [m] extent outline, ``bbox`` ``[xmin, ymin, xmax, ymax]`` [m], ``area``
    [m^2], ``room_type``, ``confidence`` in [0, 1], ``type_scores``, ``objects`` (category counts).

    ``entrance_<k>`` (``kind="entrance"``): ``entrance_kind`` ``"door"`` (a gap in a wall line) or
    ``"passage"`` (two regions touching through free space without a doorway), ``position`` (2,)
    [m], ``width`` [m], ``yaw`` [rad] (direction of the wall), ``regions`` (the two region ids).
Edges
    region -- entrance (``kind="region-entrance"``), ``length`` [m] = geodesic distance over the
    observed traversable space from the region's anchor to the entrance; entrance -- entrance
    (``kind="through"``, ``region``), ``length`` [m] = geodesic distance between two entrances of
    one region across it. ``geodesic`` is False where no traversable path was observed and the
    straight-line distance stands in.

Room types (:func:`predict_room_type`) come from a documented evidence table over the observed
object categories (:data:`CATEGORY_EVIDENCE`), a few co-occurrence rules
(:data:`COMBINATION_RULES`: table with chairs -> dining room, sink with cabinets and no toilet ->
kitchen, a table with at most one chair or with a shelf -> office) and the region's shape and size
(long and narrow -> hallway; under 2 m^2 -> closet; a toilet in up to 3 m^2 -> a separate toilet).
MP3D's region types beyond the tower's seven (:data:`PREDICTED_ROOM_TYPES`) are told by what a room
lacks: a sink and cabinets without a counter, stool or bathroom items is a laundry room when small
or holding towels or clothes; gym equipment in a large room without living furniture a garage;
decor alone in a small room an entryway; and a second living room is a family room. With no
evidence at all a size prior decides. Its accuracy is measured by
``lognav bench topology``.

JSON: :meth:`TopoGraph.to_json` / :meth:`TopoGraph.from_json` (atomic writes), format
``"lognav-topology"`` version 1, world frame z up, metres.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx
import numpy as np
from scipy import ndimage

from ..categories import ROOM_TYPES
from ..errors import LognavError
from ..io.atomic import atomic_write_text
from .occupancy import FREE, OccupancyMap
from .rooms import RoomSegConfig, segment_regions

TOPOLOGY_FORMAT = "lognav-topology"
TOPOLOGY_VERSION = 1


class TopologyError(LognavError, ValueError):
    """A topology file or query that cannot be served; the message says why."""


# -- room typing -----------------------------------------------------------------------------------
CATEGORY_EVIDENCE: dict[str, dict[str, float]] = {
    "toilet": {"bathroom": 4.0},
    "sink": {"bathroom": 1.5, "kitchen": 1.5},
    "bed": {"bedroom": 4.0},
    "couch": {"living room": 3.0},
    "tv": {"living room": 1.5, "bedroom": 0.7},
    "table": {"dining room": 1.0, "kitchen": 0.5, "office": 0.6, "living room": 0.3},
    "chair": {"dining room": 0.5, "office": 0.4, "living room": 0.3},
    "cabinet": {"kitchen": 1.0, "bedroom": 0.4, "bathroom": 0.2},
    "shelf": {"office": 1.0, "living room": 0.4},
    "potted plant": {},
    # the rest of MP3D's categories (realistic homes only)
    "bathtub": {"bathroom": 4.0},
    "shower": {"bathroom": 4.0},
    "towel": {"bathroom": 1.0},
    "counter": {"kitchen": 3.0},
    "stool": {"kitchen": 1.0},
    "chest of drawers": {"bedroom": 1.5, "dining room": 0.3},
    "fireplace": {"living room": 2.0},
    "cushion": {"living room": 1.0, "bedroom": 0.3},
    "seating": {"hallway": 0.5, "living room": 0.3, "bedroom": 0.3},
    "clothes": {"closet": 2.0, "bedroom": 0.5},
    "picture": {},
    "gym equipment": {},
}
"""Category -> room type -> score added per observed instance (weighted by its confidence)."""

COMBINATION_RULES = (
    ("table + >=2 chairs, no bed/couch -> dining room", "dining room", 2.5),
    ("sink + cabinet, no toilet -> kitchen", "kitchen", 5.0),
    ("table + shelf, no bed/couch -> office", "office", 3.0),
    ("table with <=1 chair, no shelf, no bed/couch -> office (a desk)", "office", 1.5),
    ("long and narrow (short side <= 1.9 m, aspect >= 2.5) -> hallway", "hallway", 4.0),
    ("smaller than 2 m^2, no toilet -> closet (walk-in closet, pantry)", "closet", 6.0),
    ("a toilet in a room up to 3 m^2 -> toilet (a WC; MP3D's 'toilet' region)", "toilet", 6.0),
    ("sink and cabinet (or either with towels or clothes), no counter/stool, no bathroom items, no "
     "bed/couch/table, towels or clothes or under 10 m^2 -> laundry room (instead of the kitchen rule)",
     "laundry room", 7.0),
    ("gym equipment in 15 m^2 or more, no bed/couch/table/sink/bathroom items -> garage", "garage", 6.0),
    ("2-10 m^2 holding decor only (plant, picture, seating, cabinet, shelf) -> entryway", "entryway", 3.0),
)
"""Rules over a region's evidence: (description, room type, score added)."""

PREDICTED_ROOM_TYPES = ROOM_TYPES + ("closet", "toilet", "laundry room", "garage", "entryway", "family room")
"""Region types :func:`predict_room_type` can answer: the image tower's seven, two told by size,
three told by what their objects lack (:data:`COMBINATION_RULES`) and the family room, a second
living room (:meth:`TopoGraph.assign_room_types`)."""

BATH_ITEMS = ("toilet", "bathtub", "shower")
"""Categories only a bathroom (or WC) holds."""
KITCHEN_ITEMS = ("counter", "stool")
"""Categories that make a room with a sink and cabinets a kitchen rather than a laundry room."""
DECOR_ITEMS = ("potted plant", "picture", "seating", "cabinet", "shelf")
"""What an entryway holds (a bench, a cabinet, a plant, pictures); nothing else is seen in one."""
LAUNDRY_MAX_AREA = 10.0
"""A room with a sink or cabinets, no kitchen and no bathroom items, smaller than this [m^2] is a
laundry room (kitchens of the TUNE houses are 11.9-14.1 m^2, laundry rooms 7.3-13.6); towels or
clothes make one at any size."""
GARAGE_MIN_AREA = 15.0
"""A region at least this large [m^2] with gym equipment and no furniture of a living space is a garage."""
ENTRYWAY_MAX_AREA = 10.0
"""A region under this [m^2] (not a closet) holding decor only (:data:`DECOR_ITEMS`) is an entryway."""

CLOSET_MAX_AREA = 2.0
"""Regions smaller than this [m^2] without a toilet are closets (MP3D's 'closet': walk-in and
reach-in closets, pantries)."""
TOILET_ROOM_MAX_AREA = 3.0
"""A region with a toilet up to this area [m^2] is a separate WC (MP3D's 'toilet'), larger ones bathrooms."""
HALLWAY_MAX_WIDTH = 1.9
"""Short side of the minimum rotated rectangle below which a long region is a hallway [m]."""
HALLWAY_MIN_ASPECT = 2.5
"""Long side / short side from which a narrow region is a hallway."""


def _shape_stats(polygon) -> tuple[float, float, float]:
    """(area [m^2], short side [m], long side [m]) of the minimum rotated rectangle."""
    from shapely.geometry import Polygon

    poly = Polygon(polygon)
    if poly.is_empty or poly.area <= 0:
        return 0.0, 0.0, 0.0
    rect = poly.minimum_rotated_rectangle
    xy = np.asarray(rect.exterior.coords)[:4]
    sides = np.linalg.norm(np.diff(np.vstack([xy, xy[:1]]), axis=0), axis=1)[:2]
    return float(poly.area), float(sides.min()), float(sides.max())


def predict_room_type(categories, confidences=None, polygon=None) -> tuple[str, float, dict]:
    """Room type of a region from the object categories observed in it and its shape.

    Parameters
    ----------
    categories : sequence of str
        Observed object categories in the region (predicted by the image tower).
    confidences : sequence of float, optional
        Per observation weight in [0, 1] (default 1).
    polygon : (n, 2) float [m], optional
        The region's outline (for the hallway rule and the size fallback).

    Returns
    -------
    room_type : str
    confidence : float in [0, 1]
        The winning score's share of all scores (0.3 for the size fallback).
    scores : dict room type -> float
    """
    categories = list(categories)
    conf = np.ones(len(categories)) if confidences is None else np.asarray(confidences, float)
    scores = {t: 0.0 for t in PREDICTED_ROOM_TYPES}
    count: dict[str, float] = {}
    for cat, w in zip(categories, conf):
        count[cat] = count.get(cat, 0.0) + float(w)
        for t, s in CATEGORY_EVIDENCE.get(cat, {}).items():
            scores[t] += s * float(w)
    n = lambda c: count.get(c, 0.0)  # noqa: E731
    living_or_bed = n("bed") + n("couch") >= 0.5
    if n("table") >= 0.5 and n("chair") >= 1.5 and not living_or_bed:
        scores["dining room"] += 2.5
    bath = sum(n(c) for c in BATH_ITEMS) >= 0.5
    living = living_or_bed or n("table") >= 0.5
    washing = n("towel") + n("clothes") >= 0.5
    laundry = (not bath and not living and sum(n(c) for c in KITCHEN_ITEMS) < 0.5
               and ((n("sink") >= 0.5 and n("cabinet") >= 0.5) or (n("sink") + n("cabinet") >= 0.5 and washing)))
    if n("sink") >= 0.5 and n("cabinet") >= 0.5 and not bath and not laundry:
        scores["kitchen"] += 5.0
    if n("table") >= 0.5 and not living_or_bed:
        if n("shelf") >= 0.5:
            scores["office"] += 3.0
        elif n("chair") < 1.5:
            scores["office"] += 1.5
    area = short = long = 0.0
    if polygon is not None and len(polygon) >= 3:
        area, short, long = _shape_stats(polygon)
        if 0 < short <= HALLWAY_MAX_WIDTH and long >= HALLWAY_MIN_ASPECT * short and area >= CLOSET_MAX_AREA:
            scores["hallway"] += 4.0
        if 0 < area < CLOSET_MAX_AREA and n("toilet") < 0.5:
            scores["closet"] += 6.0
        if 0 < area <= TOILET_ROOM_MAX_AREA and n("toilet") >= 0.5:
            scores["toilet"] += 6.0
    if laundry and (washing or 0 < area < LAUNDRY_MAX_AREA):
        scores["laundry room"] += 7.0
    elif laundry and n("sink") >= 0.5 and n("cabinet") >= 0.5:
        scores["kitchen"] += 5.0  # a large room with a sink and cabinets is a kitchen after all
    if n("gym equipment") >= 0.5 and area >= GARAGE_MIN_AREA and not living and not bath and n("sink") < 0.5:
        scores["garage"] += 6.0
    seen = [c for c, w in count.items() if w >= 0.5]
    if seen and all(c in DECOR_ITEMS for c in seen) and CLOSET_MAX_AREA <= area < ENTRYWAY_MAX_AREA:
        scores["entryway"] += 3.0
    total = sum(max(v, 0.0) for v in scores.values())
    if total <= 0:
        # size prior: no object evidence and not corridor-shaped
        guess = "living room" if area >= 20 else ("bathroom" if 0 < area < 6 else "bedroom")
        return guess, 0.3, scores
    best = max(scores, key=scores.get)
    return best, float(scores[best] / total), scores


# -- the graph ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TopologyConfig:
    """Parameters of :func:`build_topology`."""

    segmentation: RoomSegConfig = field(default_factory=RoomSegConfig)
    """Region and doorway segmentation."""
    agent_radius: float | None = None
    """Radius for the traversable space of the edge lengths [m]; default the occupancy map's."""
    extent_growth: float = 0.1
    """Region extents grow this far into wall cells (their outline then lies on wall centres) [m]."""
    object_snap: float = 0.3
    """Objects up to this far outside every region count for the nearest one [m]."""


@dataclass
class RouteStep:
    """One vertex of a route: ``id``, ``kind`` ("region" or "entrance"), ``position`` (2,) [m]."""

    id: str
    kind: str
    position: np.ndarray


def _jsonable(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


_ARRAY_ATTRS = ("centroid", "anchor", "polygon", "position", "bbox")


class TopoGraph:
    """The topometric graph: a :class:`networkx.Graph` plus the queries the planner needs.

    Attributes
    ----------
    graph : networkx.Graph
        Vertices and edges as described in the module docstring.
    labels : (rows, cols) int or None
        Region label grid (``region_<k>`` is label ``k + 1``) when built from an occupancy map;
        not stored in JSON (the polygons are).
    origin : (2,) float [m], resolution : float [m], shape : (int, int)
        The grid the graph was extracted on.
    """

    def __init__(self, graph: nx.Graph | None = None, origin=None, resolution: float = 0.05, shape=(0, 0),
                 labels: np.ndarray | None = None, metadata: dict | None = None):
        self.graph = graph if graph is not None else nx.Graph()
        self.origin = np.zeros(2) if origin is None else np.asarray(origin, float)
        self.resolution = float(resolution)
        self.shape = tuple(int(v) for v in shape)
        self.labels = labels
        self.metadata = metadata or {}
        self._shapes = None

    # -- listing -------------------------------------------------------------------------------
    @property
    def region_ids(self) -> list[str]:
        return [n for n, d in self.graph.nodes(data=True) if d["kind"] == "region"]

    @property
    def entrance_ids(self) -> list[str]:
        return [n for n, d in self.graph.nodes(data=True) if d["kind"] == "entrance"]

    def position(self, vertex: str) -> np.ndarray:
        """(2,) float [m]: an entrance's position or a region's anchor."""
        d = self.graph.nodes[vertex]
        return np.asarray(d["position"] if d["kind"] == "entrance" else d["anchor"], float)

    def __repr__(self) -> str:
        return f"TopoGraph({len(self.region_ids)} regions, {len(self.entrance_ids)} entrances)"

    # -- queries ---------------------------------------------------------------------------------
    def _region_shapes(self):
        if self._shapes is None:
            from shapely.geometry import Polygon
            from shapely.prepared import prep

            self._shapes = {}
            for rid in self.region_ids:
                poly = Polygon(self.graph.nodes[rid]["polygon"]).buffer(0)
                self._shapes[rid] = (poly, prep(poly))
        return self._shapes

    def region_of(self, xy, max_distance: float = 0.5) -> str | None:
        """The region containing the 2D point ``xy`` [m] (the nearest one within ``max_distance``), or None."""
        from shapely.geometry import Point

        xy = np.asarray(xy, float).reshape(-1)[:2]
        if self.labels is not None and self.labels.size:
            rc = np.floor((xy - self.origin) / self.resolution).astype(int)[::-1]
            if 0 <= rc[0] < self.labels.shape[0] and 0 <= rc[1] < self.labels.shape[1] and self.labels[tuple(rc)] > 0:
                rid = f"region_{int(self.labels[tuple(rc)]) - 1}"
                if rid in self.graph:
                    return rid
        p = Point(*xy)
        best, best_d = None, np.inf
        for rid, (poly, prepared) in self._region_shapes().items():
            if prepared.contains(p):
                return rid
            d = poly.distance(p)
            if d < best_d:
                best, best_d = rid, d
        return best if best_d <= max_distance else None

    def entrances_between(self, a: str, b: str) -> list[str]:
        """Entrance vertex ids joining regions ``a`` and ``b``."""
        for r in (a, b):
            if r not in self.graph or self.graph.nodes[r]["kind"] != "region":
                raise TopologyError(f"{r!r} is not a region vertex of this graph (regions: {self.region_ids})")
        return sorted(e for e in self.graph.neighbors(a)
                      if self.graph.nodes[e]["kind"] == "entrance" and self.graph.has_edge(e, b))

    def shortest_route(self, xy_start, xy_goal, avoid_entrances=(), avoid_edges=()) -> list[RouteStep]:
        """Region and entrance vertices from ``xy_start`` to ``xy_goal`` [m], shortest by edge length.

        The route starts with the start's region and ends with the goal's region; between them it
        alternates entrances and the regions crossed. Straight-line distances join the two points
        to the entrances of their regions.

        Parameters
        ----------
        xy_start, xy_goal : (2,) float, world frame [m]
        avoid_entrances : iterable of str
            Entrance ids the route may not use (found blocked).
        avoid_edges : iterable of (str, str)
            Through edges (entrance pairs) the route may not use (their passage was found blocked).

        Raises
        ------
        TopologyError
            If a point lies in no region or the regions are not connected.
        """
        xy_start = np.asarray(xy_start, float).reshape(-1)[:2]
        xy_goal = np.asarray(xy_goal, float).reshape(-1)[:2]
        ra, rb = self.region_of(xy_start), self.region_of(xy_goal)
        for r, xy, what in ((ra, xy_start, "start"), (rb, xy_goal, "goal")):
            if r is None:
                raise TopologyError(f"{what} ({xy[0]:.2f}, {xy[1]:.2f}) m lies in no region of the graph")
        step = lambda v: RouteStep(v, self.graph.nodes[v]["kind"], self.position(v))  # noqa: E731
        if ra == rb:
            return [step(ra)]
        avoid = set(avoid_entrances)
        avoid_pairs = {frozenset(e) for e in avoid_edges}
        g = nx.Graph()
        for u, v, d in self.graph.edges(data=True):
            if d["kind"] == "through" and u not in avoid and v not in avoid and frozenset((u, v)) not in avoid_pairs:
                g.add_edge(u, v, length=d["length"], region=d["region"])
        for rid, xy, node in ((ra, xy_start, "__start__"), (rb, xy_goal, "__goal__")):
            for e in self.graph.neighbors(rid):
                if self.graph.nodes[e]["kind"] == "entrance" and e not in avoid:
                    g.add_edge(node, e, length=float(np.linalg.norm(self.position(e) - xy)), region=rid)
        try:
            path = nx.shortest_path(g, "__start__", "__goal__", weight="length")
        except (nx.NetworkXNoPath, nx.NodeNotFound) as exc:
            raise TopologyError(f"regions {ra} and {rb} are not connected in the graph") from exc
        route = [step(ra)]
        for u, v in zip(path[1:-1], path[2:-1]):
            route.append(step(u))
            route.append(step(g.edges[u, v]["region"]))
        route.append(step(path[-2]))
        route.append(step(rb))
        return route

    def route_length(self, route: list[RouteStep]) -> float:
        """Polyline length through the route's entrance positions [m]."""
        pts = [s.position for s in route if s.kind == "entrance"]
        return float(sum(np.linalg.norm(b - a) for a, b in zip(pts[:-1], pts[1:])))

    def region_mask(self, region: str, origin, resolution: float, shape) -> np.ndarray:
        """(rows, cols) bool: cells of a grid whose centre lies in the region's polygon."""
        from skimage.draw import polygon as fill_polygon

        mask = np.zeros(shape, bool)
        poly = np.asarray(self.graph.nodes[region]["polygon"], float)
        if len(poly) < 3:
            return mask
        rc = (poly - np.asarray(origin)) / resolution - 0.5
        rr, cc = fill_polygon(rc[:, 1], rc[:, 0], shape)
        mask[rr, cc] = True
        return mask

    # -- room types ----------------------------------------------------------------------------------
    def assign_room_types(self, objects=None, snap: float = 0.3) -> "TopoGraph":
        """(Re)predict every region's room type from object observations (see :func:`predict_room_type`).

        Parameters
        ----------
        objects : sequence of (x, y, category[, confidence]), optional
            Object observations in the world frame [m]; categories from the image tower.
        snap : float [m]
            Observations up to this far outside every region count for the nearest one.
        """
        per_region: dict[str, list] = {rid: [] for rid in self.region_ids}
        for obs in objects or []:
            x, y, cat = float(obs[0]), float(obs[1]), str(obs[2])
            w = float(obs[3]) if len(obs) > 3 else 1.0
            rid = self.region_of((x, y), max_distance=snap)
            if rid is not None:
                per_region[rid].append((cat, w))
        for rid, items in per_region.items():
            node = self.graph.nodes[rid]
            cats = [c for c, _ in items]
            t, conf, scores = predict_room_type(cats, [w for _, w in items], node["polygon"])
            node["room_type"], node["confidence"] = t, conf
            node["type_scores"] = {k: round(float(v), 4) for k, v in scores.items()}
            counts: dict[str, int] = {}
            for c in cats:
                counts[c] = counts.get(c, 0) + 1
            node["objects"] = counts
        # a second living room is a family room (MP3D's 'family room/lounge'): the largest keeps the
        # name, and one with more living-room evidence than the largest is left alone (on the TUNE
        # houses homes 0.941 -> 0.946, rows 0.955 unchanged; without that exception 0.957 but rows
        # 0.945: a living room lost its name to a larger dining room typed living room)
        living = [rid for rid in self.region_ids if self.graph.nodes[rid]["room_type"] == "living room"]
        if len(living) > 1:
            areas = {rid: _shape_stats(self.graph.nodes[rid]["polygon"])[0] for rid in living}
            keep = max(living, key=areas.get)
            score = {rid: self.graph.nodes[rid]["type_scores"]["living room"] for rid in living}
            for rid in living:
                if rid != keep and score[rid] <= score[keep]:
                    self.graph.nodes[rid]["room_type"] = "family room"
        return self

    # -- JSON ------------------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """A JSON-serialisable dict (see :meth:`from_dict`)."""
        return {
            "format": TOPOLOGY_FORMAT,
            "version": TOPOLOGY_VERSION,
            "frame": "world, z up, metres; positions (x, y) on the floor plane",
            "grid": {"origin": self.origin.tolist(), "resolution": self.resolution, "shape": list(self.shape)},
            "metadata": _jsonable(self.metadata),
            "nodes": [dict(id=n, **_jsonable(d)) for n, d in self.graph.nodes(data=True)],
            "edges": [dict(source=u, target=v, **_jsonable(d)) for u, v, d in self.graph.edges(data=True)],
        }

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>") -> "TopoGraph":
        """Rebuild a graph from :meth:`to_dict` output."""
        if not isinstance(data, dict) or data.get("format") != TOPOLOGY_FORMAT:
            raise TopologyError(f"{source}: not a lognav topology file (expected format {TOPOLOGY_FORMAT!r})")
        if data.get("version") != TOPOLOGY_VERSION:
            raise TopologyError(f"{source}: topology version {data.get('version')!r} is not supported "
                                f"(expected {TOPOLOGY_VERSION})")
        g = nx.Graph()
        for node in data.get("nodes", []):
            attrs = {k: v for k, v in node.items() if k != "id"}
            for k in _ARRAY_ATTRS:
                if k in attrs:
                    attrs[k] = np.asarray(attrs[k], float)
            if "regions" in attrs:
                attrs["regions"] = tuple(attrs["regions"])
            g.add_node(node["id"], **attrs)
        for edge in data.get("edges", []):
            attrs = {k: v for k, v in edge.items() if k not in ("source", "target")}
            g.add_edge(edge["source"], edge["target"], **attrs)
        grid = data.get("grid", {})
        return cls(g, grid.get("origin"), grid.get("resolution", 0.05), grid.get("shape", (0, 0)),
                   metadata=data.get("metadata", {}))

    def to_json(self, path) -> Path:
        """Write the graph as JSON, atomically."""
        path = Path(path)
        atomic_write_text(path, json.dumps(self.to_dict(), indent=1))
        return path

    @classmethod
    def from_json(cls, path) -> "TopoGraph":
        """Read a graph written by :meth:`to_json`."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise TopologyError(f"{path}: not valid JSON ({exc})") from exc
        return cls.from_dict(data, source=str(path))


# -- extraction ----------------------------------------------------------------------------------------
def _mask_polygon(mask: np.ndarray, origin, res: float) -> np.ndarray:
    """(n, 2) float [m]: outline of the largest connected part of ``mask`` (cell edges)."""
    from shapely.geometry import Polygon
    from skimage.measure import find_contours

    lab, n = ndimage.label(mask)
    if n == 0:
        return np.zeros((0, 2))
    if n > 1:
        sizes = np.bincount(lab.ravel())
        sizes[0] = 0
        mask = lab == int(np.argmax(sizes))
    contours = find_contours(np.pad(mask, 1).astype(float), 0.5)
    if not contours:
        return np.zeros((0, 2))
    c = max(contours, key=len) - 1.0  # (row, col) in cell units of the unpadded grid
    xy = np.asarray(origin) + (c[:, ::-1] + 0.5) * res
    poly = Polygon(xy).buffer(0)
    if poly.geom_type != "Polygon":
        poly = max(poly.geoms, key=lambda p: p.area)
    poly = poly.simplify(0.5 * res, preserve_topology=True)
    from shapely.geometry.polygon import orient

    out = np.asarray(orient(poly, 1.0).exterior.coords)[:-1]
    return out


def _geodesic_from(cost_ok: np.ndarray, start_rc, res: float) -> np.ndarray:
    from skimage.graph import MCP_Geometric

    costs = np.where(cost_ok, 1.0, np.inf)
    mcp = MCP_Geometric(costs, fully_connected=True)
    dist, _ = mcp.find_costs([tuple(int(v) for v in start_rc)])
    return dist * res


def _nearest_true(mask: np.ndarray, rc, max_cells: int):
    """The True cell of ``mask`` nearest ``rc`` within ``max_cells``, or None."""
    r, c = int(rc[0]), int(rc[1])
    r0, c0 = max(0, r - max_cells), max(0, c - max_cells)
    win = mask[r0:r + max_cells + 1, c0:c + max_cells + 1]
    cells = np.argwhere(win)
    if len(cells) == 0:
        return None
    cells = cells + [r0, c0]
    return cells[np.argmin(np.linalg.norm(cells - [r, c], axis=1))]


def build_topology(occupancy: OccupancyMap, objects=None, config: TopologyConfig | None = None) -> TopoGraph:
    """Extract the topometric graph from an observed occupancy map.

    Parameters
    ----------
    occupancy : OccupancyMap
        Observed occupancy (free / occupied / unknown cells); no ground truth.
    objects : sequence of (x, y, category[, confidence]), optional
        Object observations for the room types (categories from the image tower).
    config : TopologyConfig

    Returns
    -------
    TopoGraph
    """
    from skimage.segmentation import expand_labels

    cfg = config or TopologyConfig()
    res = occupancy.resolution
    seg = segment_regions(occupancy, cfg.segmentation)
    labels = expand_labels(seg.labels, max(0, int(round(cfg.extent_growth / res))))
    grid = occupancy.grid
    radius = occupancy.config.agent_radius if cfg.agent_radius is None else cfg.agent_radius
    traversable = occupancy.traversable(radius) if grid.size else np.zeros((0, 0), bool)
    free = grid == FREE
    g = nx.Graph()
    origin = seg.origin
    ids = seg.region_ids
    name = {k: f"region_{i}" for i, k in enumerate(ids)}
    relabel = np.zeros(int(labels.max()) + 1 if labels.size else 1, np.int32)
    for i, k in enumerate(ids):
        relabel[k] = i + 1
    labels = relabel[labels]
    anchors_rc = {}
    for i, k in enumerate(ids):
        m = labels == i + 1
        poly = _mask_polygon(m, origin, res)
        cells = np.argwhere(m)
        centroid = origin + (cells.mean(0)[::-1] + 0.5) * res
        trav = np.argwhere(m & traversable)
        pool = trav if len(trav) else np.argwhere(m & free) if (m & free).any() else cells
        c_rc = (centroid - origin) / res - 0.5
        a_rc = pool[np.argmin(np.linalg.norm(pool - c_rc[::-1], axis=1))]
        anchors_rc[name[k]] = a_rc
        g.add_node(name[k], kind="region", centroid=centroid, anchor=origin + (a_rc[::-1] + 0.5) * res,
                   polygon=poly, bbox=np.concatenate([poly.min(0), poly.max(0)]) if len(poly) else np.zeros(4),
                   area=float(m.sum() * res * res), room_type="bedroom", confidence=0.0, type_scores={}, objects={})
    ent_rc = {}
    for j, d in enumerate(seg.doorways):
        a, b = d.regions
        if a not in name or b not in name:
            continue
        eid = f"entrance_{j}"
        g.add_node(eid, kind="entrance", entrance_kind=d.kind, position=np.asarray(d.position, float),
                   width=float(d.width), yaw=float(d.yaw), regions=(name[a], name[b]))
        ent_rc[eid] = seg.to_cells(d.position)[0]
    # edge lengths: geodesic over observed traversable space, per region
    snap = max(1, int(round(0.4 / res)))
    for rid in g.nodes:
        if g.nodes[rid]["kind"] != "region":
            continue
        ents = [e for e in ent_rc if rid in g.nodes[e]["regions"]]
        if not ents:
            continue
        k = int(rid.split("_")[1]) + 1
        # the region and its entrances' surroundings, on observed traversable cells (a crop)
        rr, cc = np.nonzero(labels == k)
        r0, c0 = max(0, rr.min() - snap - 1), max(0, cc.min() - snap - 1)
        r1, c1 = rr.max() + snap + 2, cc.max() + snap + 2
        zone = ndimage.binary_dilation(labels[r0:r1, c0:c1] == k, iterations=snap) & traversable[r0:r1, c0:c1]
        shift = np.array([r0, c0])
        points = {rid: anchors_rc[rid] - shift}
        for e in ents:
            points[e] = _nearest_true(zone, ent_rc[e] - shift, snap)
        dist_maps = {}
        for v, pt in points.items():
            if pt is not None and 0 <= pt[0] < zone.shape[0] and 0 <= pt[1] < zone.shape[1] and zone[tuple(pt)]:
                dist_maps[v] = _geodesic_from(zone, pt, res)
        for e in ents:
            straight = float(np.linalg.norm(g.nodes[e]["position"] - g.nodes[rid]["anchor"]))
            dm = dist_maps.get(rid)
            length = dm[tuple(points[e])] if dm is not None and points[e] is not None else np.inf
            g.add_edge(rid, e, kind="region-entrance", length=float(length) if np.isfinite(length) else straight,
                       geodesic=bool(np.isfinite(length)))
        for i1, e1 in enumerate(ents):
            for e2 in ents[i1 + 1:]:
                straight = float(np.linalg.norm(g.nodes[e1]["position"] - g.nodes[e2]["position"]))
                dm = dist_maps.get(e1)
                length = dm[tuple(points[e2])] if dm is not None and points[e2] is not None else np.inf
                if g.has_edge(e1, e2):  # two entrances joining the same two regions: keep the shorter
                    if g.edges[e1, e2]["length"] <= (length if np.isfinite(length) else straight):
                        continue
                g.add_edge(e1, e2, kind="through", region=rid,
                           length=float(length) if np.isfinite(length) else straight, geodesic=bool(np.isfinite(length)))
    topo = TopoGraph(g, origin, res, labels.shape, labels=labels,
                     metadata={"source": "lognav.memory.topology.build_topology",
                               "dominant_wall_angle_rad": float(seg.angle)})
    topo.assign_room_types(objects, snap=cfg.object_snap)
    return topo
