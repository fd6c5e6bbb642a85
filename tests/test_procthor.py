"""Tests of the ProcTHOR house importer (lognav.scenes.procthor)."""

from __future__ import annotations

import copy
import json
import math
import warnings

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from lognav.errors import SceneFormatError, SceneWarning
from lognav.scenes.navigability import NavGrid
from lognav.scenes.model import Scene
from lognav.scenes.palette import PALETTE
from lognav.scenes.procthor import (
    ASSET_TABLE,
    SEATS,
    asset_category,
    load_procthor,
    procthor_dir,
    procthor_houses,
)

if not (procthor_dir() / "house_0.json").is_file():
    pytest.skip(f"ProcTHOR houses not found in {procthor_dir()} (set LOGNAV_PROCTHOR_DIR)", allow_module_level=True)

THOR_ROOM_TYPES = {"Bedroom": "bedroom", "Bathroom": "bathroom", "Kitchen": "kitchen", "LivingRoom": "living room"}


@pytest.fixture(scope="module")
def houses():
    """name -> (scene, raw JSON dict) for the ten shipped houses."""
    out = {}
    for path in procthor_houses():
        out[path.stem] = (load_procthor(path), json.loads(path.read_text()))
    return out


def _walk(objs):
    for o in objs:
        yield o
        yield from _walk(o.get("children", []))


def _segment(wall):
    return np.array([wall.start, wall.end])


# -- the ten shipped houses ---------------------------------------------------------------------------


def test_ten_houses_import(houses):
    assert len(procthor_houses()) == 10
    assert sorted(houses, key=lambda n: int(n.split("_")[1])) == [f"house_{i}" for i in range(10)]
    for name, (scene, _) in houses.items():
        assert scene.name == name
        assert scene.metadata["format"] == "procthor"
        assert scene.metadata["source"].endswith(f"{name}.json")
        assert scene.objects and scene.doors and scene.walls
        assert scene.metadata["objects_unfitted"] == 0


def test_rooms_match_file(houses):
    for scene, raw in houses.values():
        assert len(scene.rooms) == len(raw["rooms"])
        for room, r in zip(scene.rooms, raw["rooms"]):
            assert room.room_id == r["id"]
            assert room.room_type == THOR_ROOM_TYPES[r["roomType"]]
            thor = Polygon([(p["x"], p["z"]) for p in r["floorPolygon"]])
            assert room.shape.area == pytest.approx(thor.area)
            assert room.shape.symmetric_difference(thor).area < 1e-9
            # counter-clockwise: positive signed area (shoelace)
            x, y = room.polygon[:, 0], room.polygon[:, 1]
            assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0


def test_doors_join_rooms_and_sit_in_wall_holes(houses):
    for scene, raw in houses.values():
        walls = {w.wall_id: w for w in scene.walls}
        raw_walls = {w["id"]: w for w in raw["walls"]}
        real_doors = [d for d in scene.doors if d.kind == "door"]
        assert len(real_doors) == len(raw["doors"])
        for door, d in zip(real_doors, raw["doors"]):
            assert door.door_id == d["id"]
            expected = (d["room0"], None) if d["room0"] == d["room1"] else (d["room0"], d["room1"])
            assert door.rooms == expected
            # independent position: wall0's first point + its direction * the hole centre
            p = raw_walls[d["wall0"]]["polygon"]
            a = np.array([p[0]["x"], p[0]["z"]])
            b = np.array([p[1]["x"], p[1]["z"]])
            u = (b - a) / np.linalg.norm(b - a)
            along = (d["holePolygon"][0]["x"] + d["holePolygon"][1]["x"]) / 2
            assert np.linalg.norm(door.position - (a + u * along)) < 0.05
            # the wall it names has an opening there
            wall = walls[door.wall_id]
            wu = (wall.end - wall.start) / wall.length
            centres = [wall.start + wu * (h[0] + h[1]) / 2 for h in wall.holes]
            assert min(np.linalg.norm(c - door.position) for c in centres) < 0.05
            hole = min(wall.holes, key=lambda h: np.linalg.norm(wall.start + wu * (h[0] + h[1]) / 2 - door.position))
            assert hole[1] - hole[0] == pytest.approx(door.width, abs=1e-6)
            assert hole[2] == pytest.approx(0.0, abs=1e-6) and hole[3] == pytest.approx(door.height)
            assert abs(abs(math.cos(door.yaw - math.atan2(wu[1], wu[0]))) - 1) < 1e-9
            # it lies on the boundary of every room it joins
            for rid in door.rooms:
                if rid is not None:
                    assert scene.room(rid).shape.exterior.distance(Point(door.position)) < 0.01
        # only doors cut walls (windows are metadata)
        assert sum(len(w.holes) for w in scene.walls) == len(raw["doors"])
        assert len(scene.metadata["windows"]) == len(raw.get("windows", []))


def test_no_duplicate_walls(houses):
    for scene, raw in houses.values():
        segs = [_segment(w) for w in scene.walls]
        for i in range(len(segs)):
            for j in range(i + 1, len(segs)):
                same = np.abs(segs[i] - segs[j]).max() < 0.01
                flipped = np.abs(segs[i] - segs[j][::-1]).max() < 0.01
                assert not (same or flipped), (scene.name, scene.walls[i].wall_id, scene.walls[j].wall_id)
        # every raw copy is either kept or an alias of a kept wall; interior walls were merged
        kept = {w.wall_id for w in scene.walls}
        aliases = scene.metadata["wall_aliases"]
        openings = [d for d in scene.doors if d.kind == "opening"]
        for w in raw["walls"]:
            if w.get("empty"):
                # open plan: no geometry, an opening between the two rooms instead
                assert w["id"] not in kept and aliases.get(w["id"], w["id"]) not in kept
                continue
            assert w["id"] in kept or aliases[w["id"]] in kept
        assert len(scene.walls) < len(raw["walls"])
        n_empty_segments = len({aliases.get(w["id"], w["id"]) for w in raw["walls"] if w.get("empty")})
        assert len(openings) == n_empty_segments
        for o in openings:
            assert all(r is not None for r in o.rooms) and o.rooms[0] != o.rooms[1]
        for w in scene.walls:
            assert w.thickness == pytest.approx(0.1)
            assert w.height > 2.0


def test_every_room_is_reachable_by_the_agent(houses):
    from lognav.scenes.navigability import NavGrid
    from lognav.scenes.procedural import unreachable_rooms

    for scene, _ in houses.values():
        assert unreachable_rooms(scene, NavGrid(scene)) == [], scene.name


def test_tuning_houses_are_the_generators_own_and_not_the_shipped_ones(houses):
    """data/procthor_tune: 95 houses of the shipped ones' room spec, in their schema, importing
    without a warning, every room reachable, and no floor plan of the evaluation houses."""
    from lognav.scenes.procedural import unreachable_rooms

    paths = procthor_houses("tune")
    assert [p.stem for p in paths] == [f"house_{seed}" for seed in range(1000, 1096) if seed != 1086]
    shipped_plans = {json.dumps([r["floorPolygon"] for r in raw["rooms"]]) for _, raw in houses.values()}
    for path in paths:
        raw = json.loads(path.read_text())
        assert raw["metadata"]["roomSpecId"] == "4-room" and raw["metadata"]["schema"] == "1.0.0"
        assert sorted(r["roomType"] for r in raw["rooms"]) == ["Bathroom", "Bedroom", "Kitchen", "LivingRoom"]
        assert json.dumps([r["floorPolygon"] for r in raw["rooms"]]) not in shipped_plans
        scene = load_procthor(path)
        assert scene.metadata["warnings"] == [], path.name
        assert len(scene.doors) >= 3 and len(scene.objects) >= 10
        assert unreachable_rooms(scene, NavGrid(scene)) == [], path.name
    with pytest.raises(ValueError, match="split must be"):
        procthor_houses("test")


def test_category_mapping():
    assert asset_category("Chair_221") == "chair"
    assert asset_category("RoboTHOR_chair_mella") == "chair"
    assert asset_category("ArmChair_1") == "chair"
    assert asset_category("Armchair_205_2_1") == "chair"
    assert asset_category("RoboTHOR_armchair_ekenas_v") == "chair"
    assert asset_category("Sofa_201_1") == "couch"
    assert asset_category("HousePlant_3") == "potted plant"
    assert asset_category("Houseplant_11") == "potted plant"
    assert asset_category("RoboTHOR_houseplant_ai2_2_v") == "potted plant"
    assert asset_category("Television_25") == "tv"
    assert asset_category("Bed_18_2") == "bed"
    assert asset_category("RoboTHOR_bed_kritter") == "bed"
    assert asset_category("Toilet_2") == "toilet"
    assert asset_category("Sink_26") == "sink"
    assert asset_category("Dining_Table_27_1") == "table"
    assert asset_category("Desk_305_1") == "table"
    assert asset_category("TV_Stand_220_1") == "cabinet"
    assert asset_category("Fridge_27") == "cabinet"
    assert asset_category("Countertop_L_8x10") == "counter"
    assert asset_category("Dresser_315_1") == "chest of drawers"
    assert asset_category("Shelving_Unit_215_1") == "shelf"
    # the rest of MP3D's categories
    assert asset_category("Wall_Decor_Photo_1V") == "picture"
    assert asset_category("Wall_Decor_Painting_7") == "picture"
    assert asset_category("pillow_16") == "cushion"
    assert asset_category("Stool_2_4") == "stool"
    # skipped
    for skipped in ("Dog_Bed_2_1", "DogBed", "Book_3", "Toilet_Paper", "Desk_Lamp_11", "RoboTHOR_desk_lamp_arstid_v",
                    "Cellphone_4", "Laundry_Hamper_1", "Fertility_Statue_3"):
        assert asset_category(skipped) is None, skipped
    for entry in ASSET_TABLE:
        if entry.category is not None:
            assert len(entry.size) == 3 and all(0 < v < 3 for v in entry.size)


def test_objects_match_file(houses):
    for scene, raw in houses.values():
        top_level = {id(o) for o in raw["objects"]}
        mapped = [o for o in _walk(raw["objects"]) if asset_category(o["assetId"])]
        assert [o.source for o in scene.objects] == [o["assetId"] for o in mapped]
        assert [o.instance_id for o in scene.objects] == list(range(1, len(mapped) + 1))
        skipped = sum(1 for o in _walk(raw["objects"]) if not asset_category(o["assetId"]))
        assert sum(scene.metadata["skipped_assets"].values()) == skipped
        assert "Book" in scene.metadata["skipped_assets"] or "Cellphone" in scene.metadata["skipped_assets"]
        for obj, o in zip(scene.objects, mapped):
            assert obj.category == asset_category(o["assetId"])
            # yaw = -THOR yaw, no offset
            assert math.cos(obj.yaw + math.radians(o["rotation"]["y"])) == pytest.approx(1.0, abs=1e-6)
            if id(o) in top_level and obj.category not in ("tv", "picture"):
                assert obj.position[2] == 0.0  # furniture stands on the floor
            if id(o) not in top_level and obj.parent is None:
                # on a skipped support: keeps THOR's height
                assert obj.position[2] == pytest.approx(max(0.0, o["position"]["y"] - obj.size[2] / 2))


def test_object_footprints_inside_rooms(houses):
    for scene, _ in houses.values():
        for obj in scene.objects:
            room = scene.room_at(obj.position[:2])
            assert room is not None and room.room_id == obj.room_id, (scene.name, obj.source)
            # the whole (fitted) footprint is in the room and clear of the 5 cm wall half-thickness
            inner = room.shape.buffer(-0.05 + 1e-6, join_style="mitre")
            assert inner.buffer(1e-6).covers(Polygon(obj.footprint())), (scene.name, obj.source)
            assert obj.position[2] >= 0


def test_children_stand_on_parents(houses):
    n_tv_on_stand = n_cushions = 0
    for scene, _ in houses.values():
        for obj in scene.objects:
            if obj.parent is None:
                continue
            parent = scene.object(obj.parent)
            if obj.category == "cushion" and parent.category in SEATS:  # on the seat, not the back
                n_cushions += 1
                assert obj.position[2] == pytest.approx(parent.position[2] + parent.size[2] * SEATS[parent.category])
                continue
            assert obj.position[2] == pytest.approx(parent.position[2] + parent.size[2])
            assert Polygon(parent.footprint()).buffer(1e-6).contains(Point(obj.position[:2]))
            if obj.category == "tv" and parent.source.startswith("TV_Stand"):
                n_tv_on_stand += 1
    assert n_tv_on_stand >= 5 and n_cushions >= 5
    # wall-mounted tvs keep their height
    scene, raw = houses["house_1"]
    tv = next(o for o in scene.objects if o.source == "Television_25")
    assert tv.parent is None and tv.position[2] == pytest.approx(2.079 - 0.3, abs=1e-3)


def test_colors_from_palette_and_deterministic(houses):
    path = procthor_houses()[3]
    again = load_procthor(path)
    scene = houses[path.stem][0]
    for a, b in zip(scene.objects, again.objects):
        np.testing.assert_array_equal(a.color, b.color)
        assert a.style_seed == b.style_seed
        assert _is_palette_colour(a.color)
    renamed = load_procthor(path, name="other")
    assert renamed.name == "other"
    assert any(not np.allclose(a.color, b.color) for a, b in zip(scene.objects, renamed.objects))


def _is_palette_colour(color) -> bool:
    """A palette colour times one brightness factor in [0.85, 1.1], clipped at 1."""
    for base in PALETTE:
        free = (color < 1 - 1e-12) & (base > 0.05)
        if not free.any():
            continue
        k = np.argmax(np.where(free, base, -1))
        f = color[k] / base[k]
        if 0.85 - 1e-9 <= f <= 1.1 + 1e-9 and np.allclose(np.clip(base * f, 0, 1), color, atol=1e-9):
            return True
    return False


def _assert_same_scene(a: Scene, b: Scene):
    assert a.name == b.name and a.metadata == b.metadata
    for xs, ys in ((a.rooms, b.rooms), (a.walls, b.walls), (a.doors, b.doors), (a.objects, b.objects)):
        assert len(xs) == len(ys)
        for x, y in zip(xs, ys):
            for key, vx in vars(x).items():
                vy = getattr(y, key)
                if isinstance(vx, np.ndarray):
                    np.testing.assert_allclose(vx, vy)
                elif key == "holes":
                    assert [tuple(h) for h in vx] == [tuple(h) for h in vy]
                else:
                    assert vx == vy, key


def test_round_trip(houses, tmp_path):
    for scene, _ in houses.values():
        _assert_same_scene(scene, Scene.from_dict(json.loads(json.dumps(scene.to_dict()))))
    scene = houses["house_5"][0]
    _assert_same_scene(scene, Scene.load(scene.save(tmp_path / "house_5.scene.json")))


# -- malformed input --------------------------------------------------------------------------------


MALFORMED = {
    "broken_json": ("<file>", None),
    "missing_rooms": ("rooms", lambda d: d.pop("rooms")),
    "rooms_not_list": ("rooms", lambda d: d.__setitem__("rooms", {"a": 1})),
    "no_floor_polygon": ("rooms[1].floorPolygon", lambda d: d["rooms"][1].pop("floorPolygon")),
    "point_without_x": ("rooms[0].floorPolygon[1].x", lambda d: d["rooms"][0]["floorPolygon"][1].pop("x")),
    "unknown_room_type": ("rooms[2].roomType", lambda d: d["rooms"][2].__setitem__("roomType", "Spaceship")),
    "room_type_not_str": ("rooms[3].roomType", lambda d: d["rooms"][3].__setitem__("roomType", 7)),
    "bad_door_wall": ("doors[1].wall0", lambda d: d["doors"][1].__setitem__("wall0", "wall|99|0|0|1|1")),
    "bad_door_wall1": ("doors[0].wall1", lambda d: d["doors"][0].__setitem__("wall1", "wall|nowhere")),
    "hole_point_without_x": ("doors[2].holePolygon[0].x", lambda d: d["doors"][2]["holePolygon"][0].pop("x")),
    "hole_off_wall": ("doors[0].holePolygon", lambda d: d["doors"][0]["holePolygon"][1].__setitem__("x", 99.0)),
    "wall_height_str": ("walls[3].polygon[2].y", lambda d: d["walls"][3]["polygon"][2].__setitem__("y", "high")),
    "object_position_str": ("objects[0].position", lambda d: d["objects"][0].__setitem__("position", "here")),
    "child_without_id": ("objects[0].children[0].id", lambda d: d["objects"][0]["children"][0].pop("id")),
    "rotation_bool": ("objects[1].rotation.y", lambda d: d["objects"][1]["rotation"].__setitem__("y", True)),
    "root_is_list": ("<root>", lambda d: [d]),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_input_names_file_and_field(case, tmp_path):
    field, mutate = MALFORMED[case]
    text = (procthor_dir() / "house_0.json").read_text()
    path = tmp_path / f"bad_{case}.json"
    if mutate is None:
        path.write_text(text[: len(text) // 2])
    else:
        data = json.loads(text)
        out = mutate(data)
        path.write_text(json.dumps(out if case == "root_is_list" else data))
    with pytest.raises(SceneFormatError) as info:
        load_procthor(path)
    message = str(info.value)
    assert path.name in message
    assert repr(field) in message, message
    assert info.value.field == field


# -- a synthetic house in the same format -------------------------------------------------------------


def _wall(room, a, b, h=2.5):
    (x0, z0), (x1, z1) = a, b
    lo, hi = sorted([a, b])
    return {
        "id": f"wall|{room}|{lo[0]:.2f}|{lo[1]:.2f}|{hi[0]:.2f}|{hi[1]:.2f}",
        "polygon": [{"x": x0, "y": 0, "z": z0}, {"x": x1, "y": 0, "z": z1},
                    {"x": x0, "y": h, "z": z0}, {"x": x1, "y": h, "z": z1}],
        "roomId": f"room|{room}",
    }


def _square_walls(room, x0, x1):
    corners = [(x0, 0.0), (x0, 4.0), (x1, 4.0), (x1, 0.0)]
    return [_wall(room, corners[i], corners[(i + 1) % 4]) for i in range(4)]


def _synthetic_house(door_on_room2_copy=False):
    walls = _square_walls(1, 0.0, 4.0) + _square_walls(2, 4.0, 8.0)
    shared1 = next(w for w in walls if w["roomId"] == "room|1" and w["polygon"][0]["x"] == 4.0)
    shared2 = next(w for w in walls if w["roomId"] == "room|2" and w["polygon"][0]["x"] == 4.0 == w["polygon"][1]["x"])
    # exterior back faces of the outer walls, written the other way round like ProcTHOR does
    for w in list(walls):
        if w not in (shared1, shared2):
            p = w["polygon"]
            walls.append({"id": w["id"].replace(w["roomId"].split("|")[1], "exterior", 1), "roomId": w["roomId"],
                          "polygon": [p[3], p[2], p[1], p[0]]})
    wall0, wall1 = (shared2, shared1) if door_on_room2_copy else (shared1, shared2)
    return {
        "rooms": [
            {"id": "room|1", "roomType": "Bedroom",
             "floorPolygon": [{"x": 0, "y": 0, "z": 0}, {"x": 0, "y": 0, "z": 4}, {"x": 4, "y": 0, "z": 4}, {"x": 4, "y": 0, "z": 0}]},
            {"id": "room|2", "roomType": "LivingRoom",
             "floorPolygon": [{"x": 4, "y": 0, "z": 0}, {"x": 4, "y": 0, "z": 4}, {"x": 8, "y": 0, "z": 4}, {"x": 8, "y": 0, "z": 0}]},
        ],
        "walls": walls,
        "doors": [{
            "id": "door|1|2", "assetId": "Doorway_1", "room0": "room|1", "room1": "room|2",
            "wall0": wall0["id"], "wall1": wall1["id"],
            "holePolygon": [{"x": 1.0, "y": 0, "z": 0}, {"x": 2.0, "y": 2.1, "z": 0}],
            "assetPosition": {"x": 1.5, "y": 1.05, "z": 0},
        }],
        "windows": [],
        "objects": [{
            "assetId": "Chair_5", "id": "Chair|1|0",
            "position": {"x": 2.0, "y": 0.45, "z": 1.0}, "rotation": {"x": 0, "y": 90, "z": 0},
            "children": [{"assetId": "Book_1", "id": "Book|1|1",
                          "position": {"x": 2.0, "y": 0.5, "z": 1.0}, "rotation": {"x": 0, "y": 0, "z": 0}}],
        }],
    }


@pytest.mark.parametrize("door_on_room2_copy", [False, True])
def test_synthetic_house(tmp_path, door_on_room2_copy):
    path = tmp_path / "tiny_house.json"
    path.write_text(json.dumps(_synthetic_house(door_on_room2_copy)))
    scene = load_procthor(path)
    assert scene.name == "tiny_house"
    assert [(r.room_id, r.room_type) for r in scene.rooms] == [("room|1", "bedroom"), ("room|2", "living room")]
    assert scene.floor_area == pytest.approx(32.0)
    # 8 room copies + 6 exterior copies -> 7 distinct segments
    assert len(scene.walls) == 7
    (door,) = scene.doors
    assert door.rooms == ("room|1", "room|2")
    assert door.width == pytest.approx(1.0) and door.height == pytest.approx(2.1)
    # the hole is measured from wall0's first point: (4, 4) for the room-1 copy, (4, 0) for room 2's
    expected = np.array([4.0, 1.5]) if door_on_room2_copy else np.array([4.0, 2.5])
    np.testing.assert_allclose(door.position, expected, atol=1e-9)
    wall = next(w for w in scene.walls if w.wall_id == door.wall_id)
    assert wall.wall_id == "wall|1|4.00|0.00|4.00|4.00"  # the kept copy, room 1's, runs (4, 4) -> (4, 0)
    np.testing.assert_allclose(wall.start, [4.0, 4.0])
    (hole,) = wall.holes
    lo = (4.0 - expected[1]) - 0.5
    assert hole == pytest.approx((lo, lo + 1.0, 0.0, 2.1))
    assert sum(len(w.holes) for w in scene.walls) == 1
    (chair,) = scene.objects
    assert chair.category == "chair" and chair.instance_id == 1 and chair.room_id == "room|1"
    np.testing.assert_allclose(chair.position, [2.0, 1.0, 0.0])
    np.testing.assert_allclose(chair.size, [0.45, 0.5, 0.9])
    assert chair.yaw == pytest.approx(-math.pi / 2)
    # THOR's front (sin 90, cos 90) = +x is our object's +y direction
    np.testing.assert_allclose(chair.world_T_obj[:2, 1], [1.0, 0.0], atol=1e-12)
    assert chair.source == "Chair_5" and chair.parent is None
    assert scene.metadata["skipped_assets"] == {"Book": 1}


def test_synthetic_nested_and_unknown_objects(tmp_path):
    house = _synthetic_house()
    house["objects"] += [
        {"assetId": "Dog_Bed_2_1", "id": "DogBed|1|2", "position": {"x": 1.0, "y": 0.15, "z": 3.0},
         "rotation": {"x": 0, "y": 0, "z": 0}},
        # a box (skipped) carrying a plant: the plant is still imported, at its own height
        {"assetId": "Box_2_4", "id": "Box|2|3", "position": {"x": 6.0, "y": 0.3, "z": 2.0},
         "rotation": {"x": 0, "y": 0, "z": 0},
         "children": [{"assetId": "Houseplant_20", "id": "Houseplant|2|4", "position": {"x": 6.0, "y": 0.85, "z": 2.0},
                       "rotation": {"x": 0, "y": 0, "z": 0}}]},
        # a TV stand against the east wall with a TV on it; the stand overlaps the wall a little
        {"assetId": "TV_Stand_204_1", "id": "TV_Stand|2|5", "position": {"x": 7.8, "y": 0.3, "z": 2.0},
         "rotation": {"x": 0, "y": 270, "z": 0},
         "children": [{"assetId": "Television_8", "id": "Television|2|6", "position": {"x": 7.8, "y": 0.95, "z": 2.0},
                       "rotation": {"x": 0, "y": 270, "z": 0}}]},
        # no room in the id: found from the polygon
        {"assetId": "Sofa_201_1", "id": "Sofa", "position": {"x": 6.0, "y": 0.45, "z": 3.5},
         "rotation": {"x": 0, "y": 180, "z": 0}},
    ]
    path = tmp_path / "nested.json"
    path.write_text(json.dumps(house))
    scene = load_procthor(path)
    cats = [(o.instance_id, o.category, o.parent) for o in scene.objects]
    assert cats == [(1, "chair", None), (2, "potted plant", None), (3, "cabinet", None), (4, "tv", 3), (5, "couch", None)]
    plant = scene.object(2)
    assert plant.position[2] == pytest.approx(0.85 - plant.size[2] / 2)
    stand, tv = scene.object(3), scene.object(4)
    assert tv.position[2] == pytest.approx(stand.size[2])
    # the stand was pulled clear of the 0.1 m wall at x = 8
    assert Polygon(stand.footprint()).bounds[2] <= 8.0 - 0.05 + 1e-9
    sofa = scene.object(5)
    assert sofa.room_id == "room|2"
    assert Polygon(sofa.footprint()).bounds[3] <= 4.0 - 0.05 + 1e-9
    assert scene.metadata["skipped_assets"] == {"Book": 1, "Dog_Bed": 1, "Box": 1}


def test_an_id_naming_a_room_far_from_the_object_is_reported_and_the_position_decides(tmp_path):
    house = _synthetic_house()
    # in room 2 (x 4-8) by its position, in room 1 by its id: fitted into room 1 it would land in the doorway
    house["objects"].append({"assetId": "Dining_Table_23_1", "id": "DiningTable|1|7",
                             "position": {"x": 6.5, "y": 0.4, "z": 2.0}, "rotation": {"x": 0, "y": 0, "z": 0}})
    # a picture on the shared wall, half a wall outside room 1: its id decides
    house["objects"].append({"assetId": "Wall_Decor_Painting_3", "id": "Painting|1|8",
                             "position": {"x": 4.02, "y": 1.5, "z": 3.0}, "rotation": {"x": 0, "y": 90, "z": 0}})
    path = tmp_path / "id_elsewhere.json"
    path.write_text(json.dumps(house))
    scene = load_procthor(path)
    table = next(o for o in scene.objects if o.source == "Dining_Table_23_1")
    picture = next(o for o in scene.objects if o.source == "Wall_Decor_Painting_3")
    assert table.room_id == "room|2" and table.position[0] > 5.5
    assert picture.room_id == "room|1"
    (warning,) = scene.metadata["warnings"]
    assert "'DiningTable|1|7'" in warning and "'room|1'" in warning and "by its position" in warning


def test_synthetic_extra_room_types_and_front_door(tmp_path):
    house = _synthetic_house()
    house["rooms"][0]["roomType"] = "Hallway"
    house["rooms"][1]["roomType"] = "DiningRoom"
    outer = next(w for w in house["walls"] if w["id"] == "wall|1|0.00|0.00|0.00|4.00")
    ext = next(w for w in house["walls"] if w["id"] == "wall|exterior|0.00|0.00|0.00|4.00")
    house["doors"].append({"id": "door|0|1", "room0": "room|1", "room1": "room|1", "wall0": outer["id"],
                           "wall1": ext["id"], "holePolygon": [{"x": 0.5, "y": 0, "z": 0}, {"x": 1.5, "y": 2.0, "z": 0}]})
    path = tmp_path / "front_door.json"
    path.write_text(json.dumps(house))
    scene = load_procthor(path)
    assert [r.room_type for r in scene.rooms] == ["hallway", "dining room"]
    front = scene.doors[1]
    assert front.rooms == ("room|1", None)
    np.testing.assert_allclose(front.position, [0.0, 1.0])
    assert front.wall_id == outer["id"]
    # a door to a room that is not in the file also counts as the outside
    broken = copy.deepcopy(house)
    broken["doors"][0]["room1"] = "room|42"
    path.write_text(json.dumps(broken))
    assert load_procthor(path).doors[0].rooms == ("room|1", None)


@pytest.mark.parametrize("thor, expected", [("Closet", "closet"), ("Pantry", "closet"), ("Garage", "garage"),
                                             ("laundryroom/mudroom", "laundry room"), ("Foyer", "entryway"),
                                             ("LivingRoom", "living room"), ("HomeOffice", "office")])
def test_region_types_beyond_thor_are_imported(tmp_path, thor, expected):
    """A real home's floor plan names closets, garages and laundry rooms: they are MP3D region types."""
    house = _synthetic_house()
    house["rooms"][0]["roomType"] = thor
    path = tmp_path / "types.json"
    path.write_text(json.dumps(house))
    assert load_procthor(path).rooms[0].room_type == expected


@pytest.mark.parametrize("gap", [0.1, 0.5])
def test_rooms_drawn_apart_and_an_uncut_hole_are_reported_and_the_floor_is_joined(tmp_path, gap):
    """Room 2 drawn 0.1 m to the right (a wall's thickness between the floor polygons, as some floor
    plans are drawn): the door's hole is cut into both rooms' walls, the rooms are reported as not
    touching, and the navigable floor joins them through the door. 0.5 m apart, the hole in room 2's
    wall cannot be cut: a warning names the door."""
    data = _synthetic_house()
    for room in data["rooms"][1:]:
        for p in room["floorPolygon"]:
            p["x"] += gap
    for w in data["walls"]:
        if w["roomId"] == "room|2":
            for p in w["polygon"]:
                p["x"] += gap
    path = tmp_path / "apart.json"
    path.write_text(json.dumps(data))
    with pytest.warns(SceneWarning) as caught:
        scene = load_procthor(path)
    messages = [str(w.message) for w in caught]
    assert any("do not touch" in m and "room|1" in m and "room|2" in m for m in messages)
    uncut = [m for m in messages if "could not be cut" in m and "door|1|2" in m]
    assert len(uncut) == (gap > 0.3)
    assert len(scene.metadata["warnings"]) == 1 + (gap > 0.3)
    if gap > 0.3:
        return
    (door,) = scene.doors
    assert sum(len(w.holes) for w in scene.walls) == 2  # both rooms' walls
    with warnings.catch_warnings():
        warnings.simplefilter("error", SceneWarning)  # one piece: no warning about the floor
        grid = NavGrid(scene)
    a = grid.to_cell((2.0, 2.0))
    b = grid.to_cell((6.0 + gap, 2.0))
    assert grid.largest_component[a] and grid.largest_component[b]
    # the rendered floor is joined under the door too (the camera sees floor, not a slit into the
    # void, through it), and beside the door the gap stays open
    from shapely.ops import unary_union

    from lognav.categories import STRUCTURE_CLASSES
    from lognav.scenes.geometry import door_floor_patches, scene_mesh

    (patch,) = door_floor_patches(scene)
    assert Polygon(patch).area == pytest.approx(door.width * gap, rel=0.05)
    mesh = scene_mesh(scene, ceiling=False)
    floor = mesh.select(mesh.face_semantic == STRUCTURE_CLASSES["floor"])
    floor_2d = unary_union([Polygon(floor.vertices[f][:, :2]) for f in floor.faces]).buffer(1e-6)
    u = np.array([np.cos(door.yaw), np.sin(door.yaw)])
    mid_gap = door.position + np.array([-u[1], u[0]]) * gap / 2
    assert floor_2d.contains(Point(mid_gap))
    assert not floor_2d.contains(Point(mid_gap + u * door.width))
