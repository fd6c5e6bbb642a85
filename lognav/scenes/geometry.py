"""Triangle geometry of a scene with per-face semantic and instance labels.

:func:`scene_mesh` turns a :class:`~lognav.scenes.model.Scene` into one :class:`LabelledMesh` (world
frame, z up, metres): floors, ceilings, walls cut around their holes, and the objects' part meshes.
Renderers, navigability and mesh export all start from it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from ..categories import STRUCTURE_CLASSES, semantic_id
from .furniture import object_parts
from .model import Scene, SceneObject, Wall

FLOOR_COLOR = np.array([0.72, 0.62, 0.50])
WALL_COLOR = np.array([0.85, 0.84, 0.80])
CEILING_COLOR = np.array([0.95, 0.95, 0.95])


@dataclass
class LabelledMesh:
    """A triangle mesh with labels per face.

    Attributes
    ----------
    vertices : (n, 3) float64, world frame [m]
    faces : (m, 3) int64
    face_semantic : (m,) int32
        Semantic class id per face (:func:`lognav.categories.semantic_id` or a structure id).
    face_instance : (m,) int32
        Object instance id per face; 0 for structure (floor, walls, ceiling).
    face_color : (m, 3) float32 in [0, 1]
        Albedo per face.
    """

    vertices: np.ndarray
    faces: np.ndarray
    face_semantic: np.ndarray
    face_instance: np.ndarray
    face_color: np.ndarray

    @classmethod
    def concatenate(cls, meshes: list["LabelledMesh"]) -> "LabelledMesh":
        """Join several labelled meshes into one."""
        offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
        return cls(
            vertices=np.concatenate([m.vertices for m in meshes]),
            faces=np.concatenate([m.faces + o for m, o in zip(meshes, offsets)]),
            face_semantic=np.concatenate([m.face_semantic for m in meshes]),
            face_instance=np.concatenate([m.face_instance for m in meshes]),
            face_color=np.concatenate([m.face_color for m in meshes]),
        )

    @classmethod
    def from_trimesh(cls, mesh: trimesh.Trimesh, semantic: int, instance: int, color) -> "LabelledMesh":
        """Label every face of ``mesh`` alike."""
        m = len(mesh.faces)
        return cls(
            vertices=np.asarray(mesh.vertices, dtype=np.float64),
            faces=np.asarray(mesh.faces, dtype=np.int64),
            face_semantic=np.full(m, semantic, np.int32),
            face_instance=np.full(m, instance, np.int32),
            face_color=np.tile(np.asarray(color, np.float32), (m, 1)),
        )

    def select(self, mask: np.ndarray) -> "LabelledMesh":
        """The faces where ``mask`` is true (vertices are kept whole)."""
        return LabelledMesh(self.vertices, self.faces[mask], self.face_semantic[mask],
                            self.face_instance[mask], self.face_color[mask])

    def to_trimesh(self) -> trimesh.Trimesh:
        """A :class:`trimesh.Trimesh` with face colours (labels dropped)."""
        colors = np.concatenate([self.face_color, np.ones((len(self.faces), 1), np.float32)], axis=1)
        return trimesh.Trimesh(self.vertices, self.faces, face_colors=(colors * 255).astype(np.uint8), process=False)


def _polygon_slab(polygon: np.ndarray, z: float, facing_up: bool) -> trimesh.Trimesh:
    from shapely.geometry import Polygon

    verts2d, faces = trimesh.creation.triangulate_polygon(Polygon(polygon), engine="earcut")
    verts = np.column_stack([verts2d, np.full(len(verts2d), z)])
    mesh = trimesh.Trimesh(verts, faces, process=False)
    if (mesh.face_normals[:, 2].mean() > 0) != facing_up:
        mesh.invert()
    return mesh


def wall_boxes(wall: Wall) -> list[tuple[float, float, float, float]]:
    """Solid pieces of a wall as ``(along_start, along_end, bottom, top)`` boxes around its holes.

    Returns
    -------
    list of (4,) float [m]
        Distances along the wall from ``wall.start`` and heights.
    """
    length = wall.length
    holes = sorted((max(0.0, a), min(length, b), lo, hi) for a, b, lo, hi in wall.holes if b > a)
    pieces, cursor = [], 0.0
    for a, b, lo, hi in holes:
        if a > cursor:
            pieces.append((cursor, a, 0.0, wall.height))
        if lo > 0:
            pieces.append((a, b, 0.0, lo))
        if hi < wall.height:
            pieces.append((a, b, hi, wall.height))
        cursor = max(cursor, b)
    if cursor < length:
        pieces.append((cursor, length, 0.0, wall.height))
    return pieces


def wall_mesh(wall: Wall) -> trimesh.Trimesh:
    """The wall's solid pieces as boxes, ends extended by half the thickness to close corners."""
    direction = (wall.end - wall.start) / max(wall.length, 1e-9)
    yaw = np.arctan2(direction[1], direction[0])
    boxes = []
    half_t = wall.thickness / 2
    for a, b, lo, hi in wall_boxes(wall):
        a_ext = a - half_t if a <= 1e-6 else a
        b_ext = b + half_t if b >= wall.length - 1e-6 else b
        center_xy = wall.start + direction * (a_ext + b_ext) / 2
        pose = trimesh.transformations.rotation_matrix(yaw, (0, 0, 1))
        pose[:3, 3] = (center_xy[0], center_xy[1], (lo + hi) / 2)
        boxes.append(trimesh.creation.box(extents=(b_ext - a_ext, wall.thickness, hi - lo), transform=pose))
    return trimesh.util.concatenate(boxes) if boxes else trimesh.Trimesh()


def object_mesh(obj: SceneObject) -> LabelledMesh:
    """The object's parts in the world frame, labelled with its category and instance id."""
    pieces = []
    sem = semantic_id(obj.category)
    for part, shade in object_parts(obj.category, obj.size, obj.style_seed):
        part = part.copy()
        part.apply_transform(obj.world_T_obj)
        pieces.append(LabelledMesh.from_trimesh(part, sem, obj.instance_id, np.clip(obj.color * shade, 0, 1)))
    return LabelledMesh.concatenate(pieces)


DOOR_PASSAGE_DEPTH = 0.5
"""Depth of the floor through each door between two rooms, across its wall line [m]: rooms drawn
with a gap between them (a wall's thickness, as some floor plans are) are joined where their
doors are (:func:`door_floor_patches`, :meth:`lognav.scenes.navigability.NavGrid._door_passages`)."""


def door_passage_corners(door) -> np.ndarray:
    """(4, 2) float, world frame [m]: the ``width x DOOR_PASSAGE_DEPTH`` rectangle across a door's
    wall line, counter-clockwise."""
    u = np.array([np.cos(door.yaw), np.sin(door.yaw)])
    n = np.array([-u[1], u[0]])
    half_w, half_d = door.width / 2, DOOR_PASSAGE_DEPTH / 2
    return np.array([door.position[:2] + su * half_w * u + sn * half_d * n
                     for su, sn in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


def door_floor_patches(scene: Scene, min_area: float = 1e-4) -> list:
    """Floor the rooms' polygons leave open under doors between two rooms.

    Each door between two rooms gets a ``width x DOOR_PASSAGE_DEPTH`` rectangle across its wall
    line; what of it lies outside every room polygon is floor too, so that the camera sees floor,
    not a slit into the void, through a door between rooms drawn apart. Rooms that touch leave
    nothing (their meshes are unchanged).

    Returns
    -------
    list of (n, 2) float, world frame [m]
        Outline of each patch (counter-clockwise, not closed).
    """
    from shapely.geometry import Polygon
    from shapely.ops import unary_union

    rooms = unary_union([r.shape.buffer(0) for r in scene.rooms]) if scene.rooms else None
    out = []
    for door in scene.doors:
        if sum(r is not None for r in door.rooms) < 2:
            continue  # a door to the outside adds no floor
        rect = Polygon(door_passage_corners(door))
        rest = rect.difference(rooms) if rooms is not None else rect
        for piece in getattr(rest, "geoms", [rest]):
            if piece.geom_type == "Polygon" and piece.area > min_area:
                out.append(np.asarray(piece.exterior.coords)[:-1])
    return out


def scene_mesh(scene: Scene, ceiling: bool = True) -> LabelledMesh:
    """Build the whole scene's labelled triangle mesh.

    Parameters
    ----------
    scene : Scene
    ceiling : bool
        Add a ceiling over every room at the tallest wall's height.

    Returns
    -------
    LabelledMesh, world frame [m]
    """
    parts = []
    height = max((w.height for w in scene.walls), default=2.6)
    for room in scene.rooms:
        parts.append(LabelledMesh.from_trimesh(_polygon_slab(room.polygon, 0.0, True), STRUCTURE_CLASSES["floor"], 0, FLOOR_COLOR))
        if ceiling:
            parts.append(LabelledMesh.from_trimesh(_polygon_slab(room.polygon, height, False), STRUCTURE_CLASSES["ceiling"], 0, CEILING_COLOR))
    for patch in door_floor_patches(scene):
        parts.append(LabelledMesh.from_trimesh(_polygon_slab(patch, 0.0, True), STRUCTURE_CLASSES["floor"], 0, FLOOR_COLOR))
    for wall in scene.walls:
        mesh = wall_mesh(wall)
        if len(mesh.faces):
            parts.append(LabelledMesh.from_trimesh(mesh, STRUCTURE_CLASSES["wall"], 0, WALL_COLOR))
    for obj in scene.objects:
        parts.append(object_mesh(obj))
    return LabelledMesh.concatenate(parts)
