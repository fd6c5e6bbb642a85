import json

import numpy as np
import pytest

from lognav.errors import SceneFormatError
from lognav.scenes.geometry import scene_mesh
from lognav.scenes.mesh_io import (
    export_mesh,
    load_labelled_mesh,
    load_user_scene,
    write_rooms_json,
)
from lognav.scenes.navigability import NavGrid
from lognav.sim.camera import Camera, camera_pose


@pytest.mark.parametrize("suffix", [".ply", ".glb"])
def test_export_keeps_face_labels(tmp_path, small_house, suffix):
    path = export_mesh(small_house, tmp_path / f"house{suffix}")
    original = scene_mesh(small_house, ceiling=False)
    back = load_labelled_mesh(path)
    assert len(back.faces) == len(original.faces)
    # same multiset of (semantic, instance) labels per face
    key = lambda m: np.unique(np.stack([m.face_semantic, m.face_instance], 1), axis=0, return_counts=True)
    (ka, ca), (kb, cb) = key(original), key(back)
    assert np.array_equal(ka, kb) and np.array_equal(ca, cb)


def test_user_mesh_plus_rooms_json_maps_like_the_scene(tmp_path, small_house, small_grid):
    mesh_path = export_mesh(small_house, tmp_path / "mine.ply", ceiling=True)
    rooms_path = write_rooms_json(small_house, tmp_path / "rooms.json")
    scene, mesh = load_user_scene(mesh_path, rooms_path)
    assert [r.room_id for r in scene.rooms] == [r.room_id for r in small_house.rooms]
    assert sorted(o.instance_id for o in scene.objects) == sorted(o.instance_id for o in small_house.objects)
    for o in scene.objects:
        truth = small_house.object(o.instance_id)
        assert o.category == truth.category
        assert np.linalg.norm(o.position[:2] - truth.position[:2]) < 0.15
    grid = NavGrid(scene, mesh=mesh)
    agree = (grid.traversable == small_grid.traversable).mean()
    assert agree > 0.98
    x, y = small_grid.sample_positions(1, np.random.default_rng(0))[0]
    ours = Camera(scene, mesh=mesh).render(camera_pose(x, y, 0.0), 160, 120)
    truth = Camera(small_house).render(camera_pose(x, y, 0.0), 160, 120)
    assert np.abs(ours.depth - truth.depth).max() < 1e-3
    assert np.array_equal(ours.instance, truth.instance) or (ours.instance != truth.instance).mean() < 0.01


def test_bad_user_files_name_the_field(tmp_path, small_house):
    mesh_path = export_mesh(small_house, tmp_path / "mine.ply")
    bad = tmp_path / "rooms.json"
    bad.write_text(json.dumps({"format": "lognav-rooms", "rooms": [{"room_id": "a", "room_type": "moon base", "polygon": [[0, 0], [1, 0], [1, 1]]}]}))
    with pytest.raises(SceneFormatError, match=r"rooms\.json.*rooms\[0\].*moon base"):
        load_user_scene(mesh_path, bad)
    bad.write_text(json.dumps({"format": "lognav-rooms", "rooms": []}))
    with pytest.raises(SceneFormatError, match="non-empty list"):
        load_user_scene(mesh_path, bad)
    import trimesh

    plain = tmp_path / "plain.ply"
    trimesh.creation.box().export(plain)
    with pytest.raises(SceneFormatError, match="face.semantic"):
        load_labelled_mesh(plain)
    with pytest.raises(SceneFormatError, match="piano.*neither a lognav category"):
        load_labelled_mesh(mesh_path, {"10": "piano"})


def test_user_rooms_may_name_mp3d_region_types(tmp_path, small_house):
    mesh_path = export_mesh(small_house, tmp_path / "mine.ply")
    rooms_path = write_rooms_json(small_house, tmp_path / "rooms.json")
    spec = json.loads(rooms_path.read_text())
    spec["rooms"][0]["room_type"] = "Foyer"
    spec["rooms"][1]["room_type"] = "laundryroom/mudroom"
    rooms_path.write_text(json.dumps(spec))
    scene, _ = load_user_scene(mesh_path, rooms_path)
    assert [r.room_type for r in scene.rooms[:2]] == ["entryway", "laundry room"]
