import numpy as np
import pytest
from shapely.geometry import Polygon
from shapely.ops import unary_union

from lognav.scenes.geometry import wall_boxes
from lognav.scenes.navigability import NavGrid
from lognav.scenes.procedural import generate_house, unreachable_rooms

SEEDS = [(10_000, 4), (10_001, 8), (10_002, 15), (10_003, None)]


@pytest.fixture(scope="module", params=SEEDS, ids=[f"seed{s}-rooms{n}" for s, n in SEEDS])
def house(request):
    seed, n = request.param
    scene = generate_house(seed, n_rooms=n)
    return scene, NavGrid(scene), n


def test_size_and_room_types(house):
    scene, _, n = house
    if n is not None:
        assert len(scene.rooms) == n
    assert 4 <= len(scene.rooms) <= 15
    assert 50 - 1e-6 <= scene.floor_area <= 250 + 1e-6
    types = {r.room_type for r in scene.rooms}
    assert {"living room", "kitchen", "bedroom", "bathroom"} <= types
    if len(scene.rooms) >= 6:
        assert "hallway" in types


def test_every_room_reachable(house):
    scene, grid, _ = house
    assert unreachable_rooms(scene, grid) == []
    # the doors' centres are on the agent's component (or within a cell of it)
    for door in scene.doors:
        r, c = grid.to_cell(door.position)
        assert grid.largest_component[r - 2:r + 3, c - 2:c + 3].any(), door.door_id


def test_no_object_intersects_a_wall_or_another_object(house):
    scene, _, _ = house
    wall_shapes = []
    for wall in scene.walls:
        d = (wall.end - wall.start) / wall.length
        n = np.array([-d[1], d[0]]) * wall.thickness / 2
        for a, b, lo, hi in wall_boxes(wall):
            if lo > 0.0:  # a lintel over a door: nothing on the floor can hit it
                continue
            p, q = wall.start + d * a, wall.start + d * b
            wall_shapes.append(Polygon([p - n, q - n, q + n, p + n]))
    walls = unary_union(wall_shapes)
    floor_objects = [o for o in scene.objects if o.parent is None]
    shapes = {o.instance_id: Polygon(o.footprint()) for o in floor_objects}
    for o in floor_objects:
        assert shapes[o.instance_id].intersection(walls).area < 1e-6, (o.instance_id, o.category)
    ids = list(shapes)
    for i, a in enumerate(ids):
        for b in ids[i + 1:]:
            assert shapes[a].intersection(shapes[b]).area < 1e-6, (scene.object(a).category, scene.object(b).category)


def test_every_object_on_the_floor_or_a_support(house):
    scene, _, _ = house
    for o in scene.objects:
        if o.parent is None:
            assert o.position[2] == pytest.approx(0.0)
        else:
            support = scene.object(o.parent)
            assert o.position[2] == pytest.approx(support.position[2] + support.size[2])
            assert Polygon(support.footprint()).buffer(1e-6).contains(Polygon(o.footprint()).centroid)


def test_several_instances_of_a_category_in_different_rooms():
    # across the default-sized houses, chairs appear in more than one room type
    room_types = set()
    for seed in (10_001, 10_002):
        scene = generate_house(seed, n_rooms=10)
        room_types |= {scene.room(o.room_id).room_type for o in scene.objects_of("chair")}
        assert len(scene.objects_of("chair")) >= 2
    assert len(room_types) >= 2


def test_same_seed_same_house_and_colours_not_tied_to_category():
    a, b = generate_house(10_005), generate_house(10_005)
    assert a.to_dict() == b.to_dict()
    assert generate_house(10_006).to_dict() != a.to_dict()
    # a colour seen on one category also appears on others (one shared palette)
    from lognav.scenes.palette import PALETTE

    seen = {}
    for seed in range(10_000, 10_006):
        for o in generate_house(seed).objects:
            k = int(np.argmin(np.linalg.norm(PALETTE - o.color / max(o.color.max(), 1e-6) * PALETTE.max(1).max(), axis=1)))
            seen.setdefault(k, set()).add(o.category)
    assert sum(len(cats) >= 3 for cats in seen.values()) >= 5


def test_larger_houses_than_the_default_range_still_generate():
    scene = generate_house(10_022, n_rooms=16)
    assert len(scene.rooms) == 16
    assert unreachable_rooms(scene, NavGrid(scene)) == []
