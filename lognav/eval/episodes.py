"""ObjectNav and InstanceNav episodes: sampling, success geometry, JSON sets.

Success convention (stated once, used everywhere): the agent succeeds when it stops with its
centre within :data:`~lognav.eval.metrics.SUCCESS_DISTANCE` = 1.0 m *geodesic* distance of a goal
instance. The distance of a place ``x`` to an object is

    d(x) = min over view points c of  geodesic(x, c) + |c - footprint|

where the *view points* are the traversable cells whose centre lies within 1.0 m (planar) of the
object's footprint with no wall between it and the footprint's nearest point or centre (a doorway
does not block; furniture does not either), the way habitat's ObjectNav
measures to view points within 1 m of the object. In open floor this is the centre-to-surface
distance along a walkable path; a robot in front of a TV on a cabinet is as far as it stands, not as
far as the cabinet's ends. Up to commit 31741cf the distance went to the *nearest* ring of
traversable cells round the footprint instead (``rule="ring"``, kept to compare): it scored a robot
standing 0.4-0.8 m from an object on or behind furniture 1.05-4.8 m away.

The *success positions* of an episode are the traversable cells within 1.0 m of a goal instance;
its *shortest length* ``l`` is the geodesic distance from the start to the nearest of them
(``d(start) - 1.0``: ``d`` falls by 1 m per metre walked along a shortest path).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import shapely
from scipy.sparse import bmat, coo_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import LineString, Polygon
from shapely.ops import unary_union

from ..categories import GOAL_CATEGORIES, check_goal_category
from ..errors import SceneError
from ..io.atomic import atomic_write_text
from ..scenes.model import Scene
from ..scenes.navigability import NavGrid
from ..sim.views import goal_view_pose
from .metrics import SUCCESS_DISTANCE

TASKS = ("objectnav", "instancenav_text", "instancenav_image")
TOUCH_MARGIN = 0.1
"""Extra margin beyond the agent radius that counts as touching an object [m]."""
MIN_START_DISTANCE = 1.5
"""Starts lie at least this far (geodesic) outside the success region [m]."""


class GoalGeometry:
    """Geodesic distance fields to objects of one scene, cached per instance.

    Parameters
    ----------
    grid : NavGrid
    rule : {"viewpoint", "ring"}
        ``"viewpoint"`` (the success convention of this module) or ``"ring"`` (the rule before it,
        kept to compare tables).
    """

    def __init__(self, grid: NavGrid, rule: str = "viewpoint"):
        if rule not in ("viewpoint", "ring"):
            raise ValueError(f"unknown success distance rule {rule!r}; expected 'viewpoint' or 'ring'")
        self.grid, self.rule = grid, rule
        self._fields: dict[int, np.ndarray] = {}
        self._walls = None

    def _candidates(self, obj):
        """The traversable cells within 1.5 m of the object's bounding box: (cells (k, 2) int, their
        planar distance to the footprint (k,) [m], their centres as shapely points (k,), the footprint
        polygon)."""
        xs, ys = self.grid.cell_centers()
        lo = obj.footprint().min(0) - 1.5
        hi = obj.footprint().max(0) + 1.5
        near = (xs > lo[0]) & (xs < hi[0]) & (ys > lo[1]) & (ys < hi[1]) & self.grid.traversable
        cells = np.argwhere(near)
        points = shapely.points(xs[near], ys[near])
        poly = Polygon(obj.footprint())
        dist = shapely.distance(poly, points) if len(cells) else np.zeros(0)
        return cells, np.asarray(dist, float), points, poly

    def _wall_lines(self):
        """The walls' solid stretches (door holes cut out) as one geometry: what blocks a view point."""
        if self._walls is None:
            pieces = []
            for wall in self.grid.scene.walls:
                d = wall.end - wall.start
                length = float(np.linalg.norm(d))
                if length < 1e-9:
                    continue
                u = d / length
                cuts = sorted((a, b) for a, b, bottom, _ in wall.holes if bottom <= 0.05)  # doorways, not windows
                at = 0.0
                for a, b in cuts + [(length, length)]:
                    if a > at + 1e-6:
                        pieces.append(LineString([wall.start + u * at, wall.start + u * a]))
                    at = max(at, b)
            self._walls = unary_union(pieces) if pieces else None
        return self._walls

    def object_field(self, instance_id: int) -> np.ndarray:
        """(rows, cols) float: distance from each cell to the object [m] (inf if unreachable)."""
        if instance_id not in self._fields:
            obj = self.grid.scene.object(instance_id)
            cells, dist, points, poly = self._candidates(obj)
            if self.rule == "ring":
                field_ = self._ring_field(cells, dist)
            else:
                keep = dist <= SUCCESS_DISTANCE
                walls = self._wall_lines()
                if walls is not None and keep.any():
                    # in sight: the nearest surface point and the centre (an object through a wall is
                    # seen from its own side only)
                    near_line = shapely.shortest_line(points[keep], poly)
                    centre_line = shapely.shortest_line(points[keep], poly.centroid)
                    hidden = shapely.intersects(near_line, walls) | shapely.intersects(centre_line, walls)
                    keep[np.flatnonzero(keep)[hidden]] = False
                field_ = self._weighted_field(cells[keep], dist[keep])
            self._fields[instance_id] = field_
        return self._fields[instance_id]

    def _ring_field(self, cells, dist) -> np.ndarray:
        ring_radius = self.grid.agent.radius + TOUCH_MARGIN
        while ring_radius <= SUCCESS_DISTANCE + 1e-9:
            ring = cells[dist <= ring_radius]
            if len(ring):
                return self.grid.distance_field(ring) + ring_radius
            ring_radius += 0.1
        return np.full(self.grid.shape, np.inf)

    def _weighted_field(self, cells, offsets) -> np.ndarray:
        """min over seeds c of geodesic(x, c) + offsets[c], every cell x: one Dijkstra from a virtual
        node joined to each seed by an edge of its offset."""
        if not len(cells):
            return np.full(self.grid.shape, np.inf)
        graph = self.grid._graph  # the grid's own 16-connected traversability graph
        n = graph.shape[0]
        seeds = cells[:, 0] * self.grid.shape[1] + cells[:, 1]
        link = coo_matrix((np.maximum(offsets, 1e-9), (np.full(len(seeds), n), seeds)), shape=(n + 1, n + 1))
        augmented = (bmat([[graph, None], [None, coo_matrix((1, 1))]], format="csr") + link.tocsr())
        dist = dijkstra(augmented, directed=False, indices=n)[:n]
        return dist.reshape(self.grid.shape)

    def goal_field(self, instance_ids) -> np.ndarray:
        """Distance to the nearest of several instances [m]."""
        return np.min([self.object_field(i) for i in instance_ids], axis=0)

    def distance(self, xy, instance_ids) -> float:
        """Geodesic distance from the 2D point ``xy`` to the nearest goal instance [m]."""
        cell = self.grid.to_cell(xy)
        if not self.grid.in_grid(cell):
            return float("inf")
        return float(min(self.object_field(i)[cell] for i in instance_ids))


@dataclass
class Episode:
    """One navigation task.

    Attributes
    ----------
    episode_id : str
    scene : str
        Scene name (procedural ``procedural_<seed>`` or a ProcTHOR house name).
    task : str
        One of :data:`TASKS`.
    start : (3,) float
        ``(x [m], y [m], yaw [rad])`` in the world frame.
    goal : dict
        ``category``; for InstanceNav also ``instance_id`` and ``room_type``; the text goal in
        ``text``; for image goals ``image_world_T_cam`` (4x4) of the rendered goal view.
    goal_instance_ids : list of int
        Instances whose vicinity counts as success.
    shortest_length : float
        Geodesic distance from the start to the nearest success position [m].
    start_distance : float
        Geodesic distance from the start to the nearest goal instance [m].
    success_positions : (n, 2) float
        Traversable points within 1.0 m of a goal instance, thinned to a 0.25 m lattice [m].
    """

    episode_id: str
    scene: str
    task: str
    start: list
    goal: dict
    goal_instance_ids: list
    shortest_length: float
    start_distance: float
    success_positions: list = field(default_factory=list)


@dataclass
class EpisodeSet:
    """A seeded list of episodes with provenance; saved as one JSON file."""

    episodes: list[Episode]
    metadata: dict = field(default_factory=dict)

    def save(self, path) -> Path:
        """Write atomically as JSON."""
        path = Path(path)
        payload = {"format": "lognav-episodes", "version": 1, "metadata": self.metadata,
                   "episodes": [asdict(e) for e in self.episodes]}
        atomic_write_text(path, json.dumps(payload, indent=1))
        return path

    @classmethod
    def load(cls, path) -> "EpisodeSet":
        """Read a set written by :meth:`save`."""
        path = Path(path)
        data = json.loads(path.read_text())
        if data.get("format") != "lognav-episodes":
            raise SceneError(f"{path}: not a lognav episode file (field 'format')")
        return cls([Episode(**e) for e in data["episodes"]], data.get("metadata", {}))

    def __len__(self):
        return len(self.episodes)


def _success_positions(grid: NavGrid, field_: np.ndarray, spacing: float = 0.25) -> list:
    step = max(1, int(round(spacing / grid.resolution)))
    mask = np.zeros(grid.shape, bool)
    mask[::step, ::step] = True
    cells = np.argwhere(mask & (field_ <= SUCCESS_DISTANCE))
    return np.round(grid.to_world(cells), 3).tolist()


def _sample_start(grid: NavGrid, field_: np.ndarray, rng, min_distance: float):
    ok = grid.largest_component & np.isfinite(field_) & (field_ >= SUCCESS_DISTANCE + min_distance)
    cells = np.argwhere(ok)
    if len(cells) == 0:
        return None
    cell = cells[rng.integers(len(cells))]
    xy = grid.to_world(cell)[0]
    return [float(xy[0]), float(xy[1]), float(rng.uniform(-np.pi, np.pi))], float(field_[tuple(cell)])


def unique_instances(scene: Scene, grid: NavGrid, geometry: GoalGeometry) -> list:
    """Goal-category objects whose (category, room type) pair is unique in the house and reachable."""
    pairs: dict = {}
    for obj in scene.objects:
        if obj.category in GOAL_CATEGORIES and obj.room_id is not None:
            pairs.setdefault((obj.category, scene.room(obj.room_id).room_type), []).append(obj)
    out = []
    for (cat, rtype), objs in sorted(pairs.items()):
        if len(objs) == 1 and np.isfinite(geometry.object_field(objs[0].instance_id)).any():
            out.append(objs[0])
    return out


def make_episodes(scene: Scene, task: str, n: int, seed: int, grid: NavGrid | None = None,
                  min_start_distance: float = MIN_START_DISTANCE) -> EpisodeSet:
    """Sample ``n`` episodes of one task in one scene.

    Parameters
    ----------
    scene : Scene
    task : {"objectnav", "instancenav_text", "instancenav_image"}
    n : int
    seed : int
        The same arguments give the same episodes.
    grid : NavGrid, optional
        Reused if given.
    min_start_distance : float
        Minimum geodesic distance from the start to the success region [m].

    Raises
    ------
    SceneError
        If the scene has no reachable goal for the task.
    """
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {TASKS}")
    grid = grid or NavGrid(scene)
    geometry = GoalGeometry(grid)
    rng = np.random.default_rng([int(seed), TASKS.index(task)])
    if task == "objectnav":
        by_cat = {c: [o.instance_id for o in scene.objects_of(c)] for c in GOAL_CATEGORIES}
        goals = [(c, ids) for c, ids in by_cat.items() if ids and np.isfinite(geometry.goal_field(ids)).any()]
    else:
        goals = [(o.category, [o.instance_id]) for o in unique_instances(scene, grid, geometry)]
    if not goals:
        raise SceneError(f"scene {scene.name!r} has no reachable goal for {task}")
    episodes, tries = [], 0
    while len(episodes) < n and tries < 20 * n:
        tries += 1
        category, ids = goals[rng.integers(len(goals))]
        field_ = geometry.goal_field(ids)
        sampled = _sample_start(grid, field_, rng, min_start_distance)
        if sampled is None:
            continue
        start, start_distance = sampled
        goal = {"category": category, "text": category}
        if task != "objectnav":
            obj = scene.object(ids[0])
            room_type = scene.room(obj.room_id).room_type
            goal.update(instance_id=obj.instance_id, room_type=room_type, text=f"the {category} in the {room_type}")
            if task == "instancenav_image":
                pose = goal_view_pose(scene, grid, obj.instance_id, rng)
                if pose is None:
                    continue
                goal["image_world_T_cam"] = np.round(pose, 6).tolist()
        episodes.append(Episode(
            episode_id=f"{scene.name}:{task}:{len(episodes)}", scene=scene.name, task=task, start=start,
            goal=goal, goal_instance_ids=[int(i) for i in ids],
            shortest_length=round(start_distance - SUCCESS_DISTANCE, 4), start_distance=round(start_distance, 4),
            success_positions=_success_positions(grid, field_),
        ))
    return EpisodeSet(episodes, {"scene": scene.name, "task": task, "seed": int(seed), "n_requested": n,
                                 "success_distance_m": SUCCESS_DISTANCE, "min_start_distance_m": min_start_distance})


def check_goal(category: str) -> str:
    """Validate an ObjectNav goal category name."""
    return check_goal_category(category)
