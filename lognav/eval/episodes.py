"""ObjectNav and InstanceNav episodes: sampling, success geometry, JSON sets.

Success convention (stated once, used everywhere): the agent succeeds when it stops with its
centre within :data:`~lognav.eval.metrics.SUCCESS_DISTANCE` = 1.0 m *geodesic* distance of a goal
instance. The geodesic distance to an object is measured on the traversable grid to the ring of
cells that touch the object (centre within ``agent radius + 0.1 m`` of its footprint) plus that
ring's radius, i.e. approximately centre-to-surface along a walkable path. Habitat instead
measures 0.1 m to precomputed view points within 1 m of the object; ours is comparable in extent.

The *success positions* of an episode are the traversable cells within 1.0 m of a goal instance;
its *shortest length* ``l`` is the geodesic distance from the start to the nearest of them.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from shapely.geometry import Point, Polygon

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
    """

    def __init__(self, grid: NavGrid):
        self.grid = grid
        self._fields: dict[int, np.ndarray] = {}

    def object_field(self, instance_id: int) -> np.ndarray:
        """(rows, cols) float: geodesic distance from each cell to the object [m] (inf if unreachable)."""
        if instance_id not in self._fields:
            obj = self.grid.scene.object(instance_id)
            xs, ys = self.grid.cell_centers()
            poly = Polygon(obj.footprint())
            # distance of every candidate cell centre to the footprint, only near the object
            lo = obj.footprint().min(0) - 1.5
            hi = obj.footprint().max(0) + 1.5
            near = (xs > lo[0]) & (xs < hi[0]) & (ys > lo[1]) & (ys < hi[1]) & self.grid.traversable
            cells = np.argwhere(near)
            dist = np.array([poly.distance(Point(xs[r, c], ys[r, c])) for r, c in cells]) if len(cells) else np.array([])
            ring_radius = self.grid.agent.radius + TOUCH_MARGIN
            field_ = np.full(self.grid.shape, np.inf)
            while ring_radius <= SUCCESS_DISTANCE + 1e-9:
                ring = cells[dist <= ring_radius]
                if len(ring):
                    field_ = self.grid.distance_field(ring) + ring_radius
                    break
                ring_radius += 0.1
            self._fields[instance_id] = field_
        return self._fields[instance_id]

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
