"""The scene model: rooms, doors, walls and objects of one house.

Frames and units
----------------
World frame: right-handed, ``z`` up, the floor at ``z = 0``; metres and radians throughout.
A 2D point ``(x, y)`` is a position on the floor plane. ``yaw`` is the rotation about ``+z``
measured from ``+x`` counter-clockwise.

An object's local frame has its origin at the centre of its footprint on its support, ``+x``
along its width, ``+y`` pointing to its *front* (where one sits on a chair, the screen of a tv
faces), ``+z`` up; ``size = (width, depth, height)`` is its bounding box in that frame.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..categories import check_category, check_room_type
from ..errors import SceneError, SceneFormatError
from ..io.atomic import atomic_write_text

SCENE_FORMAT_VERSION = 1


@dataclass
class Room:
    """A room: a floor polygon with a type.

    Attributes
    ----------
    room_id : str
        Unique id within the scene.
    room_type : str
        One of :data:`lognav.categories.REGION_TYPES` (MP3D's home region types).
    polygon : (n, 2) float, world frame [m]
        Floor outline, counter-clockwise, not closed (first vertex not repeated).
    """

    room_id: str
    room_type: str
    polygon: np.ndarray

    def __post_init__(self):
        check_room_type(self.room_type)
        self.polygon = np.asarray(self.polygon, dtype=float).reshape(-1, 2)

    @property
    def shape(self):
        """The floor outline as a :class:`shapely.geometry.Polygon`."""
        from shapely.geometry import Polygon

        return Polygon(self.polygon)

    @property
    def area(self) -> float:
        """Floor area [m^2]."""
        return float(self.shape.area)

    @property
    def centroid(self) -> np.ndarray:
        """(2,) float, world frame [m]."""
        c = self.shape.centroid
        return np.array([c.x, c.y])


@dataclass
class Wall:
    """A straight wall segment with optional holes (door openings).

    Attributes
    ----------
    wall_id : str
    start, end : (2,) float, world frame [m]
        End points of the wall's centre line.
    thickness : float [m]
    height : float [m]
    holes : list of (4,) float
        ``(along_start, along_end, bottom, top)``: an opening between those distances from ``start``
        along the wall [m] and those heights [m].
    """

    wall_id: str
    start: np.ndarray
    end: np.ndarray
    thickness: float = 0.1
    height: float = 2.6
    holes: list = field(default_factory=list)

    def __post_init__(self):
        self.start = np.asarray(self.start, dtype=float).reshape(2)
        self.end = np.asarray(self.end, dtype=float).reshape(2)
        self.holes = [tuple(float(v) for v in h) for h in self.holes]

    @property
    def length(self) -> float:
        """Centre-line length [m]."""
        return float(np.linalg.norm(self.end - self.start))


@dataclass
class Door:
    """A doorway (an entrance) joining two rooms, or a room and the outside.

    Attributes
    ----------
    door_id : str
    position : (2,) float, world frame [m]
        Centre of the opening on the floor.
    width : float [m]
        Clear width of the opening.
    yaw : float [rad]
        Direction of the wall the door sits in.
    rooms : tuple of (str, str or None)
        The two rooms it joins; ``None`` for the outside.
    wall_id : str or None
        The wall the opening is cut into.
    height : float [m]
    kind : {"door", "opening"}
        ``"door"``: a doorway cut into a wall; ``"opening"``: two rooms joined with no wall between
        them over the opening's width (open-plan kitchen and living room).
    """

    door_id: str
    position: np.ndarray
    width: float
    yaw: float
    rooms: tuple
    wall_id: str | None = None
    height: float = 2.1
    kind: str = "door"

    def __post_init__(self):
        self.position = np.asarray(self.position, dtype=float).reshape(2)
        self.rooms = tuple(self.rooms)
        if self.kind not in ("door", "opening"):
            raise ValueError(f"door kind must be 'door' or 'opening', got {self.kind!r}")


@dataclass
class SceneObject:
    """A piece of furniture or a small object.

    Attributes
    ----------
    instance_id : int
        Unique positive id within the scene; the camera's instance image uses it.
    category : str
        One of :data:`lognav.categories.OBJECT_CATEGORIES`.
    room_id : str or None
        The room it stands in.
    position : (3,) float, world frame [m]
        Centre of the bottom face of its bounding box.
    yaw : float [rad]
    size : (3,) float [m]
        ``(width, depth, height)`` in the object's frame.
    color : (3,) float in [0, 1]
        Base colour (drawn from one palette for all categories).
    style_seed : int
        Seed of the shape variation (leg style, cushion count...).
    parent : int or None
        Instance id of the object it stands on.
    source : str
        Where it came from (e.g. a ProcTHOR asset id); informative only.
    """

    instance_id: int
    category: str
    room_id: str | None
    position: np.ndarray
    yaw: float
    size: np.ndarray
    color: np.ndarray = field(default_factory=lambda: np.array([0.6, 0.6, 0.6]))
    style_seed: int = 0
    parent: int | None = None
    source: str = ""

    def __post_init__(self):
        check_category(self.category)
        self.position = np.asarray(self.position, dtype=float).reshape(3)
        self.size = np.asarray(self.size, dtype=float).reshape(3)
        self.color = np.asarray(self.color, dtype=float).reshape(3)
        if self.instance_id <= 0:
            raise SceneError(f"object instance ids must be positive, got {self.instance_id}")
        if np.any(self.size <= 0):
            raise SceneError(f"object {self.instance_id} ({self.category}) has a non-positive size {self.size}")

    def footprint(self) -> np.ndarray:
        """(4, 2) float, world frame [m]: corners of the bounding box on the floor plane."""
        w, d, _ = self.size
        local = np.array([[-w / 2, -d / 2], [w / 2, -d / 2], [w / 2, d / 2], [-w / 2, d / 2]])
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return local @ np.array([[c, s], [-s, c]]) + self.position[:2]

    @property
    def world_T_obj(self) -> np.ndarray:
        """(4, 4) float: pose of the object frame in the world."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        pose = np.eye(4)
        pose[:2, :2] = [[c, -s], [s, c]]
        pose[:3, 3] = self.position
        return pose


def _to_jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_to_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {k: _to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


@dataclass
class Scene:
    """One house.

    Attributes
    ----------
    name : str
    rooms, walls, doors, objects : lists of the dataclasses above
    metadata : dict
        Provenance (generator seed, source file...), JSON-serialisable.
    """

    name: str
    rooms: list[Room]
    walls: list[Wall]
    doors: list[Door]
    objects: list[SceneObject]
    metadata: dict = field(default_factory=dict)

    def validate(self) -> "Scene":
        """Check the scene is usable; raise :class:`SceneError` naming the problem."""
        if not self.rooms:
            raise SceneError(f"scene {self.name!r} has no rooms: a scene needs at least one room polygon")
        room_ids = [r.room_id for r in self.rooms]
        if len(set(room_ids)) != len(room_ids):
            raise SceneError(f"scene {self.name!r} has duplicate room ids")
        for room in self.rooms:
            if len(room.polygon) < 3 or room.area <= 1e-6:
                raise SceneError(f"scene {self.name!r}: room {room.room_id!r} has a degenerate floor polygon")
        ids = [o.instance_id for o in self.objects]
        if len(set(ids)) != len(ids):
            raise SceneError(f"scene {self.name!r} has duplicate object instance ids")
        known = set(room_ids)
        for door in self.doors:
            for rid in door.rooms:
                if rid is not None and rid not in known:
                    raise SceneError(f"scene {self.name!r}: door {door.door_id!r} names unknown room {rid!r}")
        return self

    # -- lookups -------------------------------------------------------------------------------
    def room(self, room_id: str) -> Room:
        """The room with this id."""
        for r in self.rooms:
            if r.room_id == room_id:
                return r
        raise KeyError(f"scene {self.name!r} has no room {room_id!r}")

    def object(self, instance_id: int) -> SceneObject:
        """The object with this instance id."""
        for o in self.objects:
            if o.instance_id == instance_id:
                return o
        raise KeyError(f"scene {self.name!r} has no object with instance id {instance_id}")

    def objects_of(self, category: str) -> list[SceneObject]:
        """All instances of a category."""
        check_category(category)
        return [o for o in self.objects if o.category == category]

    def room_at(self, xy) -> Room | None:
        """The room whose polygon contains the 2D point ``xy`` [m], or None."""
        from shapely.geometry import Point

        p = Point(float(xy[0]), float(xy[1]))
        for r in self.rooms:
            if r.shape.buffer(1e-6).contains(p):
                return r
        return None

    @property
    def floor_area(self) -> float:
        """Total floor area of the rooms [m^2]."""
        return float(sum(r.area for r in self.rooms))

    def bounds(self) -> np.ndarray:
        """(2, 2) float [m]: ``[[xmin, ymin], [xmax, ymax]]`` of the room polygons."""
        pts = np.concatenate([r.polygon for r in self.rooms])
        return np.array([pts.min(0), pts.max(0)])

    # -- JSON ----------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """A JSON-serialisable dict (see :meth:`from_dict`)."""
        return {
            "format": "lognav-scene",
            "version": SCENE_FORMAT_VERSION,
            "name": self.name,
            "metadata": _to_jsonable(self.metadata),
            "rooms": [_to_jsonable(asdict(r)) for r in self.rooms],
            "walls": [_to_jsonable(asdict(w)) for w in self.walls],
            "doors": [_to_jsonable(asdict(d)) for d in self.doors],
            "objects": [_to_jsonable(asdict(o)) for o in self.objects],
        }

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>") -> "Scene":
        """Build a scene from :meth:`to_dict` output; errors name ``source`` and the field."""
        if not isinstance(data, dict) or data.get("format") != "lognav-scene":
            raise SceneFormatError(source, "format", "not a lognav scene file (expected format 'lognav-scene')")
        if data.get("version") != SCENE_FORMAT_VERSION:
            raise SceneFormatError(
                source, "version", f"version {data.get('version')!r} is not supported (expected {SCENE_FORMAT_VERSION})"
            )
        parts = {}
        for key, klass in (("rooms", Room), ("walls", Wall), ("doors", Door), ("objects", SceneObject)):
            items = data.get(key, [])
            if not isinstance(items, list):
                raise SceneFormatError(source, key, "must be a list")
            built = []
            for i, item in enumerate(items):
                try:
                    built.append(klass(**item))
                except (TypeError, ValueError) as exc:
                    raise SceneFormatError(source, f"{key}[{i}]", str(exc)) from exc
            parts[key] = built
        scene = cls(name=data.get("name", Path(source).stem), metadata=data.get("metadata", {}), **parts)
        return scene.validate()

    def save(self, path) -> Path:
        """Write the scene as JSON, atomically."""
        path = Path(path)
        atomic_write_text(path, json.dumps(self.to_dict(), indent=1))
        return path

    @classmethod
    def load(cls, path) -> "Scene":
        """Read a scene written by :meth:`save`."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise SceneFormatError(path, "<file>", f"not valid JSON ({exc})") from exc
        return cls.from_dict(data, source=str(path))
