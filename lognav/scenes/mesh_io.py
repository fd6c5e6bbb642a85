"""Scene meshes in and out: labelled PLY / GLB export, and a user's own labelled mesh.

Export
------
``.ply``: one mesh with face colours and two integer face properties, ``semantic`` (class id, see
:mod:`lognav.categories`) and ``instance`` (object instance id, 0 for structure).
``.glb``: one node per object (``obj_<instance>_<category>``) and per structure class (``floor``,
``wall``, ``ceiling``), so any glTF viewer shows the parts by name.

Import
------
:func:`load_user_scene` takes a labelled mesh (either format above, world frame z up, metres) and a
*rooms JSON* describing the floor plan::

    {"format": "lognav-rooms", "version": 1,
     "rooms": [{"room_id": "r0", "room_type": "kitchen", "polygon": [[x, y], ...]}, ...],
     "doors": [{"door_id": "d0", "position": [x, y], "width": 0.9, "yaw": 0.0, "rooms": ["r0", "r1"]}],
     "semantic_names": {"5": "chair"}}

``room_type`` is one of :data:`lognav.categories.REGION_TYPES` (MP3D's home region types) or another
name of one (``"Pantry"``, ``"foyer"``, ``"laundryroom/mudroom"``: :func:`lognav.categories.region_type`).
``doors`` is optional. ``semantic_names`` is optional and maps the mesh's own semantic ids to
lognav category names when they differ from lognav's ids. Objects are recovered from instance
labels: category = the majority semantic label, pose and size = the minimum-area rectangle around
the instance's vertices.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import trimesh

from ..categories import (
    OBJECT_CATEGORIES,
    STRUCTURE_CLASSES,
    region_type,
    semantic_id,
    semantic_name,
)
from ..errors import SceneFormatError
from ..io.atomic import atomic_write_bytes, atomic_write_text
from .geometry import LabelledMesh, scene_mesh
from .model import Door, Room, Scene, SceneObject


def export_mesh(scene_or_mesh, path, ceiling: bool = False) -> Path:
    """Write a scene's labelled mesh as ``.ply`` or ``.glb`` (atomically).

    Parameters
    ----------
    scene_or_mesh : Scene or LabelledMesh
    path : str or Path, ending in .ply or .glb
    ceiling : bool
        Include the ceiling (off by default so viewers see inside from above).
    """
    path = Path(path)
    mesh = scene_mesh(scene_or_mesh, ceiling=ceiling) if isinstance(scene_or_mesh, Scene) else scene_or_mesh
    suffix = path.suffix.lower()
    if suffix == ".ply":
        tm = mesh.to_trimesh()
        tm.face_attributes["semantic"] = mesh.face_semantic.astype(np.int32)
        tm.face_attributes["instance"] = mesh.face_instance.astype(np.int32)
        data = tm.export(file_type="ply", include_attributes=True)
    elif suffix == ".glb":
        scene = trimesh.Scene()
        keys = np.stack([mesh.face_semantic, mesh.face_instance], 1)
        for sem, inst in np.unique(keys, axis=0):
            part = mesh.select((mesh.face_semantic == sem) & (mesh.face_instance == inst))
            name = f"obj_{inst}_{semantic_name(int(sem)).replace(' ', '_')}" if inst > 0 else semantic_name(int(sem))
            tm = part.to_trimesh()
            tm.remove_unreferenced_vertices()
            scene.add_geometry(tm, node_name=name, geom_name=name)
        data = scene.export(file_type="glb")
    else:
        raise ValueError(f"{path}: unsupported mesh format {suffix!r}; use .ply or .glb")
    atomic_write_bytes(path, data)
    return path


def load_labelled_mesh(path, semantic_names: dict | None = None) -> LabelledMesh:
    """Read a labelled ``.ply`` or ``.glb`` written by :func:`export_mesh` or by a user.

    Parameters
    ----------
    path : str or Path
    semantic_names : dict, optional
        ``{mesh semantic id: lognav category or structure name}`` to translate the file's ids.

    Raises
    ------
    SceneFormatError
        If the file lacks the labels or is not a mesh.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"mesh file {path} does not exist")
    remap = _remap(semantic_names or {}, path)
    suffix = path.suffix.lower()
    if suffix == ".ply":
        try:
            tm = trimesh.load(path, process=False, force="mesh")
            face = tm.metadata["_ply_raw"]["face"]["data"]
        except Exception as exc:  # trimesh raises many kinds on a broken file
            raise SceneFormatError(path, "<file>", f"not a readable PLY mesh ({exc})") from exc
        names = face.dtype.names or ()
        for field_name in ("semantic", "instance"):
            if field_name not in names:
                raise SceneFormatError(path, f"face.{field_name}", "missing: every face needs integer 'semantic' and 'instance' properties")
        colors = np.asarray(tm.visual.face_colors, float)[:, :3] / 255.0 if tm.visual.kind == "face" else np.full((len(tm.faces), 3), 0.6)
        mesh = LabelledMesh(np.asarray(tm.vertices, float), np.asarray(tm.faces, np.int64),
                            np.asarray(face["semantic"], np.int32), np.asarray(face["instance"], np.int32), colors.astype(np.float32))
    elif suffix == ".glb":
        try:
            scene = trimesh.load(path, force="scene", process=False)
        except Exception as exc:
            raise SceneFormatError(path, "<file>", f"not a readable glTF binary ({exc})") from exc
        parts = []
        for node in scene.graph.nodes_geometry:
            transform, geom_name = scene.graph[node]
            tm = scene.geometry[geom_name].copy()
            tm.apply_transform(transform)
            sem, inst = _parse_node_name(str(node), path)
            color = np.asarray(tm.visual.face_colors, float)[:, :3].mean(0) / 255.0 if tm.visual.kind == "face" else (0.6, 0.6, 0.6)
            parts.append(LabelledMesh.from_trimesh(tm, sem, inst, color))
        if not parts:
            raise SceneFormatError(path, "nodes", "the file holds no mesh")
        mesh = LabelledMesh.concatenate(parts)
    else:
        raise SceneFormatError(path, "<suffix>", f"unsupported mesh format {suffix!r}; use .ply or .glb")
    if remap:
        mesh.face_semantic = np.array([remap.get(int(s), int(s)) for s in mesh.face_semantic], np.int32)
    return mesh


def _remap(semantic_names: dict, path) -> dict:
    out = {}
    for key, name in semantic_names.items():
        if name in STRUCTURE_CLASSES:
            out[int(key)] = STRUCTURE_CLASSES[name]
        elif name in OBJECT_CATEGORIES:
            out[int(key)] = semantic_id(name)
        else:
            raise SceneFormatError(path, f"semantic_names.{key}", f"{name!r} is neither a lognav category nor a structure class")
    return out


def _parse_node_name(name: str, path) -> tuple[int, int]:
    base = name.split(".")[0]
    if base in STRUCTURE_CLASSES:
        return STRUCTURE_CLASSES[base], 0
    parts = base.split("_", 2)
    if len(parts) == 3 and parts[0] == "obj" and parts[1].isdigit():
        category = parts[2].replace("_", " ")
        if category in OBJECT_CATEGORIES:
            return semantic_id(category), int(parts[1])
    raise SceneFormatError(path, f"node {name!r}", "name must be a structure class (floor, wall, ...) or obj_<instance>_<category>")


def objects_from_instances(mesh: LabelledMesh, rooms: list[Room]) -> list[SceneObject]:
    """Recover objects (category, pose, size) from a mesh's instance labels.

    Returns
    -------
    list of SceneObject, their ``position`` the centre of the bottom of the minimum-area rectangle
    """
    from shapely.geometry import MultiPoint, Point

    objects = []
    for inst in np.unique(mesh.face_instance):
        if inst <= 0:
            continue
        faces = mesh.faces[mesh.face_instance == inst]
        sems = mesh.face_semantic[mesh.face_instance == inst]
        values, counts = np.unique(sems, return_counts=True)
        try:
            category = semantic_name(int(values[np.argmax(counts)]))
        except ValueError:
            continue
        if category not in OBJECT_CATEGORIES:
            continue
        pts = mesh.vertices[np.unique(faces)]
        rect = MultiPoint([tuple(p) for p in pts[:, :2]]).minimum_rotated_rectangle
        corners = np.asarray(rect.exterior.coords)[:4] if rect.geom_type == "Polygon" else np.repeat(pts[:1, :2], 4, 0)
        e0, e1 = corners[1] - corners[0], corners[2] - corners[1]
        width, depth = max(np.linalg.norm(e0), 0.01), max(np.linalg.norm(e1), 0.01)
        yaw = float(np.arctan2(e0[1], e0[0]))
        center = corners.mean(0)
        room = next((r.room_id for r in rooms if r.shape.buffer(1e-6).contains(Point(*center))), None)
        objects.append(SceneObject(int(inst), category, room, [center[0], center[1], pts[:, 2].min()], yaw,
                                   [width, depth, max(float(np.ptp(pts[:, 2])), 0.01)], source="mesh instance"))
    return objects


def load_user_scene(mesh_path, rooms_path, name: str | None = None) -> tuple[Scene, LabelledMesh]:
    """A user's labelled mesh plus a rooms JSON -> (Scene, mesh).

    Use the mesh for rendering and navigability: ``Camera(scene, mesh=mesh)``,
    ``NavGrid(scene, mesh=mesh)``.

    Raises
    ------
    SceneFormatError
        Naming the file and the field that is wrong.
    """
    rooms_path = Path(rooms_path)
    try:
        spec = json.loads(rooms_path.read_text())
    except json.JSONDecodeError as exc:
        raise SceneFormatError(rooms_path, "<file>", f"not valid JSON ({exc})") from exc
    if spec.get("format") != "lognav-rooms":
        raise SceneFormatError(rooms_path, "format", "expected 'lognav-rooms'")
    if not isinstance(spec.get("rooms"), list) or not spec["rooms"]:
        raise SceneFormatError(rooms_path, "rooms", "needs a non-empty list of rooms")
    rooms, doors = [], []
    for i, r in enumerate(spec["rooms"]):
        try:
            rooms.append(Room(str(r["room_id"]), region_type(r["room_type"]), r["polygon"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise SceneFormatError(rooms_path, f"rooms[{i}]", str(exc)) from exc
    for i, d in enumerate(spec.get("doors", [])):
        try:
            doors.append(Door(str(d["door_id"]), d["position"], float(d["width"]), float(d.get("yaw", 0.0)),
                              tuple(d["rooms"])))
        except (KeyError, TypeError, ValueError) as exc:
            raise SceneFormatError(rooms_path, f"doors[{i}]", str(exc)) from exc
    mesh = load_labelled_mesh(mesh_path, spec.get("semantic_names"))
    scene = Scene(name or Path(mesh_path).stem, rooms, [], doors, objects_from_instances(mesh, rooms),
                  metadata={"source": "user mesh", "mesh": str(mesh_path), "rooms": str(rooms_path)})
    return scene.validate(), mesh


def write_rooms_json(scene: Scene, path) -> Path:
    """Write a scene's floor plan in the rooms JSON format above (the companion of an exported mesh)."""

    spec = {
        "format": "lognav-rooms", "version": 1,
        "rooms": [{"room_id": r.room_id, "room_type": r.room_type, "polygon": r.polygon.tolist()} for r in scene.rooms],
        "doors": [{"door_id": d.door_id, "position": d.position.tolist(), "width": d.width, "yaw": d.yaw,
                   "rooms": list(d.rooms)} for d in scene.doors],
    }
    atomic_write_text(Path(path), json.dumps(spec, indent=1))
    return Path(path)
