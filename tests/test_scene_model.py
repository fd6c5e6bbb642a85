import json

import numpy as np
import pytest
from conftest import box_room_scene

from lognav.categories import (
    GOAL_CATEGORIES,
    MP3D_CATEGORIES,
    OBJECT_CATEGORIES,
    REGION_TYPES,
    ROOM_TYPES,
    UnknownCategoryError,
    caption_room_type,
    check_category,
    object_category,
    region_type,
    semantic_id,
    semantic_name,
)
from lognav.errors import SceneError, SceneFormatError
from lognav.scenes.model import Door, Room, Scene, SceneObject, Wall


def test_vocabulary_has_the_six_goals_and_the_extras():
    assert GOAL_CATEGORIES == ("chair", "couch", "potted plant", "bed", "toilet", "tv")
    for extra in ("sink", "table", "cabinet", "shelf"):
        assert extra in OBJECT_CATEGORIES
    ids = [semantic_id(c) for c in OBJECT_CATEGORIES]
    assert len(set(ids)) == len(ids)
    assert all(semantic_name(i) == c for i, c in zip(ids, OBJECT_CATEGORIES))


def test_mp3d_vocabulary_appended_after_the_first_ten():
    # the first ten keep their semantic ids (old recordings and maps stay readable)
    assert [semantic_id(c) for c in ("chair", "tv", "sink", "shelf")] == [10, 15, 16, 19]
    assert semantic_id("picture") == 20 and len(OBJECT_CATEGORIES) == 22
    assert set(MP3D_CATEGORIES.values()) | {"shelf"} == set(OBJECT_CATEGORIES)
    assert len(MP3D_CATEGORIES) == 21
    for name, ours in (("sofa", "couch"), ("tv_monitor", "tv"), ("Chest_of_Drawers", "chest of drawers"),
                       ("plant", "potted plant"), ("Gym-Equipment", "gym equipment"), ("pillow", "cushion"),
                       ("dresser", "chest of drawers"), ("bench", "seating"), ("stool", "stool")):
        assert object_category(name) == ours, name
    with pytest.raises(UnknownCategoryError, match="unknown object category 'piano'.*'sofa'"):
        object_category("piano")


def test_unknown_category_is_a_clear_error():
    with pytest.raises(UnknownCategoryError, match="unknown object category 'piano'.*'chair'"):
        check_category("piano")
    with pytest.raises(UnknownCategoryError):
        SceneObject(1, "piano", None, [0, 0, 0], 0.0, [1, 1, 1])


def test_region_types_are_mp3d_home_regions_and_names_map_to_them():
    for needed in ("bathroom", "toilet", "bedroom", "closet", "dining room", "entryway", "family room", "garage",
                   "hallway", "kitchen", "laundry room", "living room", "office", "utility room", "porch", "stairs"):
        assert needed in REGION_TYPES
    assert REGION_TYPES[:len(ROOM_TYPES)] == ROOM_TYPES and len(set(REGION_TYPES)) == len(REGION_TYPES)
    assert region_type("laundryroom/mudroom") == "laundry room"
    assert region_type("Walk-in_Closet") == "closet"
    assert region_type("LivingRoom") == "living room"
    assert region_type("entryway/foyer/lobby") == "entryway"
    with pytest.raises(UnknownCategoryError, match="unknown room type 'ballroom'.*'closet'.*'pantry'"):
        region_type("ballroom")
    assert Room("c", "closet", [[0, 0], [1, 0], [1, 1], [0, 1]]).room_type == "closet"
    # the tower is trained over every region type: a closet is its own caption room
    assert caption_room_type("closet") == "closet" and caption_room_type("kitchen") == "kitchen"
    with pytest.raises(UnknownCategoryError):
        Room("x", "ballroom", [[0, 0], [1, 0], [1, 1], [0, 1]])


def test_json_round_trip_preserves_everything(tmp_path, small_house):
    path = small_house.save(tmp_path / "house.json")
    back = Scene.load(path)
    assert back.to_dict() == small_house.to_dict()
    assert json.loads(path.read_text())["format"] == "lognav-scene"


def test_scene_without_rooms_is_rejected():
    with pytest.raises(SceneError, match="has no rooms"):
        Scene("empty", [], [], [], []).validate()


def test_door_to_unknown_room_is_rejected():
    scene = box_room_scene()
    scene.doors.append(Door("d", [1, 0], 0.9, 0.0, ("r", "nowhere")))
    with pytest.raises(SceneError, match="unknown room 'nowhere'"):
        scene.validate()


def test_malformed_scene_file_names_file_and_field(tmp_path):
    data = box_room_scene().to_dict()
    data["rooms"][0]["room_type"] = "ballroom"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(SceneFormatError) as err:
        Scene.load(path)
    assert "bad.json" in str(err.value) and "rooms[0]" in str(err.value) and "ballroom" in str(err.value)
    path.write_text("{not json")
    with pytest.raises(SceneFormatError, match="not valid JSON"):
        Scene.load(path)


def test_object_footprint_and_pose():
    obj = SceneObject(1, "bed", None, [2.0, 1.0, 0.0], np.pi / 2, [1.0, 2.0, 0.5])
    fp = obj.footprint()
    # rotated by 90 deg: the 2 m depth now runs along x
    assert np.allclose(np.ptp(fp, axis=0), [2.0, 1.0])
    assert np.allclose(fp.mean(0), [2.0, 1.0])
    assert np.allclose(obj.world_T_obj[:3, 1], [-1, 0, 0], atol=1e-12)


def test_atomic_save_leaves_no_partial_file(tmp_path, small_house):
    small_house.save(tmp_path / "a.json")
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_room_geometry():
    room = Room("r", "kitchen", [(0, 0), (4, 0), (4, 3), (0, 3)])
    assert room.area == pytest.approx(12.0)
    assert np.allclose(room.centroid, [2, 1.5])
    wall = Wall("w", [0, 0], [3, 4])
    assert wall.length == pytest.approx(5.0)
