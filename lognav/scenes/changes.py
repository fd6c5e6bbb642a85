"""Scene changes after mapping: obstacles placed in corridors, doorways and rooms, doors closed.

Each function returns a new :class:`~lognav.scenes.model.Scene` (the original is unchanged), so
a map built in the original house can be tried in the changed one.

Usage::

    changed = close_door(scene, "door_2")
    changed = place_box(scene, (3.0, 1.5), size=(0.6, 0.6, 0.8))
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import SceneError
from .model import Scene, SceneObject, Wall

CHANGE_KINDS = ("corridor", "doorway", "room", "closed_door")
"""Where :func:`block_route` puts its change."""


def close_door(scene: Scene, door_id: str, thickness: float = 0.06) -> Scene:
    """The scene with door ``door_id`` shut: a full-height panel across its opening."""
    door = next((d for d in scene.doors if d.door_id == door_id), None)
    if door is None:
        raise SceneError(f"no door {door_id!r} in {scene.name!r} (doors: {[d.door_id for d in scene.doors]})")
    along = np.array([np.cos(door.yaw), np.sin(door.yaw)])
    a, b = np.asarray(door.position) - along * door.width / 2, np.asarray(door.position) + along * door.width / 2
    panel = Wall(f"closed_{door_id}", a, b, thickness=thickness, height=2.1)
    return replace(scene, walls=list(scene.walls) + [panel], name=f"{scene.name}+closed_{door_id}")


def place_box(scene: Scene, xy, size=(0.6, 0.6, 0.8), yaw: float = 0.0, category: str = "cabinet") -> Scene:
    """The scene with a box-like object (``category``'s mesh) standing at ``xy`` [m]."""
    next_id = max([o.instance_id for o in scene.objects], default=0) + 1
    room = _room_at(scene, xy)
    obj = SceneObject(next_id, category, room, np.array([float(xy[0]), float(xy[1]), 0.0]), float(yaw),
                      np.asarray(size, float), np.array([0.55, 0.45, 0.35]), style_seed=next_id, source="change")
    return replace(scene, objects=list(scene.objects) + [obj], name=f"{scene.name}+box{next_id}")


def block_route(scene: Scene, grid, path_world: np.ndarray, kind: str, rng: np.random.Generator):
    """A change of ``kind`` on the true shortest path ``path_world`` (n, 2) [m].

    ``corridor``: a box on the path inside a hallway; ``doorway``: a box right inside a door the
    path crosses; ``room``: a box on the path in a room that is not a hallway; ``closed_door``: the
    door the path crosses nearest its middle, shut. Returns ``(changed scene, description)`` or
    ``None`` when the path offers no place of that kind.
    """
    if kind not in CHANGE_KINDS:
        raise ValueError(f"unknown change {kind!r}; expected one of {CHANGE_KINDS}")
    path = np.asarray(path_world, float).reshape(-1, 2)
    if len(path) < 8:
        return None
    inner = path[len(path) // 5: -max(1, len(path) // 5)]  # keep clear of the start and the goal
    doors = [d for d in scene.doors if d.kind == "door"]
    near_door = [(d, int(np.argmin(np.linalg.norm(inner - d.position, axis=1)))) for d in doors]
    near_door = [(d, i) for d, i in near_door if np.linalg.norm(inner[i] - d.position) < 0.3]
    if kind in ("doorway", "closed_door"):
        if not near_door:
            return None
        d, i = near_door[int(rng.integers(len(near_door)))]
        if kind == "closed_door":
            return close_door(scene, d.door_id), f"closed door {d.door_id}"
        # 0.5 m past the door along the path
        j = min(len(inner) - 1, i + 10)
        return place_box(scene, inner[j], size=(0.7, 0.7, 0.8)), f"box in doorway {d.door_id}"
    hallway = {r.room_id for r in scene.rooms if r.room_type == "hallway"}
    room_of = [_room_at(scene, p) for p in inner]
    want = [k for k, r in enumerate(room_of) if r is not None and ((r in hallway) == (kind == "corridor"))
            and all(np.linalg.norm(inner[k] - d.position) > 0.8 for d in doors)]
    if not want:
        return None
    k = want[int(rng.integers(len(want)))]
    return place_box(scene, inner[k], size=(0.6, 0.6, 0.8)), f"box in {kind} {room_of[k]}"


def _room_at(scene: Scene, xy):
    from shapely.geometry import Point, Polygon

    p = Point(float(xy[0]), float(xy[1]))
    for r in scene.rooms:
        if Polygon(r.polygon).contains(p):
            return r.room_id
    return None
