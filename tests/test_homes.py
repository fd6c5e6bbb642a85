"""The realistic home generator (lognav.scenes.homes): determinism, what the homes contain across
seeds, geometry (no overlaps, doors in shared walls, no walls over openings), reachability, and
that the old generator is untouched."""

import hashlib
import json
import warnings

import numpy as np
import pytest
from shapely.geometry import LineString, Polygon
from shapely.ops import unary_union

from lognav.categories import OBJECT_CATEGORIES, REGION_TYPES
from lognav.errors import SceneError, SceneWarning
from lognav.scenes.geometry import wall_boxes
from lognav.scenes.homes import HomeConfig, cut_off_rooms, generate_home
from lognav.scenes.navigability import NavGrid
from lognav.scenes.procedural import generate_house, unreachable_rooms

SEEDS = range(30)

GOLDEN_HOUSE_10000 = "5a6b63983ac09fb399dacad1b939fd8bf64d04d856bb99d462264d8acc01971f"
"""sha256 of ``json.dumps(generate_house(10000).to_dict(), sort_keys=True)`` before homes.py existed."""


@pytest.fixture(scope="module")
def homes():
    return [generate_home(seed) for seed in SEEDS]


def _other(door, room_id):
    return next(r for r in door.rooms if r != room_id) if door.rooms[0] != door.rooms[1] else room_id


def _doors_of(scene):
    out = {r.room_id: [] for r in scene.rooms}
    for d in scene.doors:
        for rid in d.rooms:
            if rid is not None:
                out[rid].append(d)
    return out


def test_same_seed_same_home():
    a, b = generate_home(3), generate_home(3)
    assert a.to_dict() == b.to_dict()
    assert generate_home(4).to_dict() != a.to_dict()
    assert generate_home(5, n_rooms=9).to_dict() == generate_home(5, n_rooms=9).to_dict()


def test_sizes_types_and_metadata(homes):
    for scene in homes:
        assert 2 <= len(scene.rooms) <= 20
        assert 30.0 - 1e-6 <= scene.floor_area <= 300.0 + 1e-6
        assert {r.room_type for r in scene.rooms} <= set(REGION_TYPES)
        assert {o.category for o in scene.objects} <= set(OBJECT_CATEGORIES)
        m = scene.metadata
        assert scene.name == f"home_{m['seed']}" and m["generator"] == "lognav.scenes.homes"
        assert m["n_rooms"] == len(scene.rooms)
        assert {"attempt", "target_area", "rotation_deg"} <= set(m)
    # the whole room-count range occurs, and more than the old seven room types
    counts = [len(s.rooms) for s in homes]
    assert min(counts) <= 5 and max(counts) >= 16
    assert len({r.room_type for s in homes for r in s.rooms}) >= 12


@pytest.mark.parametrize("n", [2, 3, 6, 20])
def test_n_rooms_is_respected(n):
    scene = generate_home(40 + n, n_rooms=n)
    assert len(scene.rooms) == n
    assert 30.0 - 1e-6 <= scene.floor_area <= 300.0 + 1e-6


def test_closets_and_their_doors(homes):
    with_closets, sliding = 0, 0
    for scene in homes:
        closets = [r for r in scene.rooms if r.room_type == "closet"]
        with_closets += bool(closets)
        doors = _doors_of(scene)
        for room in closets:
            assert 0.5 - 1e-6 <= room.area <= 2.0 + 1e-6, room.area
            assert len(doors[room.room_id]) == 1
            door = doors[room.room_id][0]
            assert door.kind == "door"
            assert 0.6 - 1e-6 <= door.width <= 0.8 + 1e-6 or 1.2 - 1e-6 <= door.width <= 1.9 + 1e-6, door.width
            sliding += door.width >= 1.2
            host = scene.room(_other(door, room.room_id)).room_type
            assert host in ("bedroom", "hallway", "kitchen", "bathroom", "office"), host
    assert with_closets >= len(homes) // 3
    assert sliding >= 1
    kinds = {scene.room(_other(_doors_of(s)[r.room_id][0], r.room_id)).room_type
             for s in homes for r in s.rooms if r.room_type == "closet"}
    assert {"bedroom", "hallway", "kitchen"} <= kinds  # walk-in, linen closet, pantry


def test_en_suites_toilets_service_rooms(homes):
    ensuite = 0
    types = set()
    for scene in homes:
        doors = _doors_of(scene)
        types |= {r.room_type for r in scene.rooms}
        for room in scene.rooms:
            if room.room_type == "bathroom" and doors[room.room_id] and all(
                    (o := _other(d, room.room_id)) is not None and scene.room(o).room_type == "bedroom"
                    for d in doors[room.room_id]):
                ensuite += 1
        for room in scene.rooms:
            if room.room_type == "garage":
                outside = [d for d in doors[room.room_id] if None in d.rooms]
                inside = [d for d in doors[room.room_id] if None not in d.rooms]
                assert outside and inside
                assert any(1.6 - 1e-6 <= d.width <= 2.0 + 1e-6 for d in outside)
                assert all(0.8 - 1e-6 <= d.width <= 0.9 + 1e-6 for d in inside)
            if room.room_type in ("bathroom", "toilet"):
                assert all(d.kind == "door" and 0.6 - 1e-6 <= d.width <= 0.8 + 1e-6 for d in doors[room.room_id])
    assert ensuite >= 1
    assert {"toilet", "laundry room", "garage", "entryway", "hallway", "porch"} <= types


def test_openings_have_no_wall_over_them(homes):
    n_open = 0
    for scene in homes:
        walls = [LineString([w.start, w.end]) for w in scene.walls]
        for door in scene.doors:
            if door.kind != "opening":
                continue
            n_open += 1
            assert door.wall_id is None and door.width >= 1.5 - 1e-6
            joined = {scene.room(r).room_type for r in door.rooms}
            assert joined <= {"kitchen", "dining room", "living room", "entryway", "hallway"}
            u = np.array([np.cos(door.yaw), np.sin(door.yaw)]) * door.width / 2
            edge = LineString([door.position - u, door.position + u])
            assert sum(edge.intersection(w).length for w in walls) < 1e-6
            # the two rooms really meet along it
            for rid in door.rooms:
                assert scene.room(rid).shape.boundary.buffer(1e-6).intersection(edge).length >= door.width - 1e-5
    assert n_open >= 1


def test_doors_sit_in_shared_walls(homes):
    for scene in homes:
        walls = {w.wall_id: w for w in scene.walls}
        for door in scene.doors:
            if door.kind == "opening":
                continue
            assert 0.6 - 1e-6 <= door.width <= 2.0 + 1e-6, door.width
            wall = walls[door.wall_id]
            along = float(np.dot(door.position - wall.start, (wall.end - wall.start) / wall.length))
            assert any(a - 1e-6 <= along - door.width / 2 and along + door.width / 2 <= b + 1e-6 and lo == 0.0
                       for a, b, lo, hi in wall.holes), door.door_id
            line = LineString([wall.start, wall.end])
            for rid in door.rooms:
                if rid is not None:  # the wall runs along each room's outline
                    on = scene.room(rid).shape.boundary.buffer(1e-6).intersection(line).length
                    assert on >= door.width - 1e-5, (door.door_id, rid)


def test_exterior_doors_and_windows(homes):
    windows = 0
    for scene in homes:
        assert any(d.rooms[1] is None and d.kind == "door" for d in scene.doors)
        doors_by_wall = {}
        for d in scene.doors:
            doors_by_wall.setdefault(d.wall_id, []).append(d)
        for wall in scene.walls:
            for a, b, lo, hi in wall.holes:
                if lo > 0:  # a window: no Door, in an exterior wall
                    windows += 1
                    assert 0.9 - 1e-6 <= lo <= 1.0 + 1e-6 and 2.0 - 1e-6 <= hi <= 2.1 + 1e-6
                    mid = wall.start + (wall.end - wall.start) / wall.length * (a + b) / 2
                    assert all(np.linalg.norm(d.position - mid) > 1e-3 for d in doors_by_wall.get(wall.wall_id, []))
                    n = np.array([-(wall.end - wall.start)[1], (wall.end - wall.start)[0]]) / wall.length
                    sides = [scene.room_at(mid + s * 0.1 * n) for s in (-1, 1)]
                    assert sum(r is None for r in sides) == 1
    assert windows >= len(homes)


def test_rooms_do_not_overlap_and_shapes_vary(homes):
    non_rect = branched = 0
    for scene in homes:
        shapes = [r.shape for r in scene.rooms]
        for room, shape in zip(scene.rooms, shapes):
            assert shape.is_valid and shape.exterior.is_ccw, room.room_id
        for i, a in enumerate(shapes):
            for b in shapes[i + 1:]:
                assert a.intersection(b).area < 1e-6
        house = unary_union([s.buffer(1e-6) for s in shapes])  # (rotated homes meet to rounding error)
        assert house.geom_type == "Polygon" and not house.interiors  # one house, rooms edge to edge
        non_rect += any(len(r.polygon) > 4 for r in scene.rooms)
        branched += any(r.room_type == "hallway" and len(r.polygon) > 4 for r in scene.rooms)
    assert non_rect >= len(homes) // 2
    assert branched >= 1
    rotations = [s.metadata["rotation_deg"] for s in homes]
    assert any(r % 90 > 1e-6 for r in rotations) and any(r == 0.0 for r in rotations)
    # a cut (45 degree) corner in an unrotated house: a diagonal wall
    assert any(abs(abs(w.end[0] - w.start[0]) - abs(w.end[1] - w.start[1])) < 1e-6 and abs(w.end[0] - w.start[0]) > 0.5
               for s in homes if s.metadata["rotation_deg"] == 0.0 for w in s.walls)


def test_every_room_reachable(homes):
    for scene in homes:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            grid = NavGrid(scene)
        assert unreachable_rooms(scene, grid) == [], scene.name
        assert cut_off_rooms(grid) == [], scene.name


@pytest.mark.parametrize("seed", [10006, 9017])
def test_a_room_cut_off_by_furniture_is_redrawn(seed):
    """These seeds' first layouts had a room whose floor only touched the rest at a border cell
    (the looser check passed them; NavGrid warned that the floor falls apart) before the rest of
    MP3D's categories were furnished; they stay whole."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", SceneWarning)  # no "falls apart" warning
        scene = generate_home(seed)
        grid = NavGrid(scene)
    assert cut_off_rooms(grid) == []


def test_cut_off_rooms_finds_a_room_behind_a_blocked_door():
    from lognav.scenes.model import SceneObject

    scene = generate_home(3)
    doors = _doors_of(scene)
    room = next(r for r in scene.rooms if len(doors[r.room_id]) == 1 and doors[r.room_id][0].kind == "door"
                and r.room_type != "porch")
    door = doors[room.room_id][0]
    # a cabinet standing in the doorway (both sides): nothing else joins the room to the house
    scene.objects.append(SceneObject(10_000, "cabinet", room.room_id, [*door.position[:2], 0.0], door.yaw,
                                     [door.width + 0.2, 0.8, 1.5]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SceneWarning)
        grid = NavGrid(scene)
    assert room.room_id in cut_off_rooms(grid)


def test_furniture_clear_of_walls_and_each_other(homes):
    for scene in homes[:10]:
        pieces = []
        for wall in scene.walls:
            d = (wall.end - wall.start) / wall.length
            n = np.array([-d[1], d[0]]) * wall.thickness / 2
            for a, b, lo, hi in wall_boxes(wall):
                if lo > 0.0:
                    continue
                p, q = wall.start + d * a, wall.start + d * b
                pieces.append(Polygon([p - n, q - n, q + n, p + n]))
        walls = unary_union(pieces)
        floor = [o for o in scene.objects if o.parent is None and o.position[2] == 0.0]
        shapes = [Polygon(o.footprint()) for o in floor]
        for o, s in zip(floor, shapes):
            assert s.intersection(walls).area < 1e-6, (scene.name, o.category)
            assert scene.room(o.room_id).shape.buffer(1e-6).contains(s), (scene.name, o.category)
        for i, a in enumerate(shapes):
            for b in shapes[i + 1:]:
                assert a.intersection(b).area < 1e-6


def test_mp3d_categories_in_homes(homes):
    counts = {}
    for scene in homes:
        for o in scene.objects:
            counts[o.category] = counts.get(o.category, 0) + 1
    # every one of MP3D's 21 categories (and shelf) occurs in seeds 0-29
    assert set(counts) == set(OBJECT_CATEGORIES), set(OBJECT_CATEGORIES) - set(counts)
    assert counts["picture"] >= 30 and counts["towel"] >= 10 and counts["cushion"] >= 10


def _window_strips(scene):
    strips = []
    for wall in scene.walls:
        d = (wall.end - wall.start) / wall.length
        for s0, s1, z0, _ in wall.holes:
            if z0 > 0.3:
                strips.append(LineString([wall.start + d * s0, wall.start + d * s1]))
    return strips


def test_hung_things_sit_on_walls_above_what_stands(homes):
    n_flat_tv = 0
    for scene in homes:
        walls = unary_union([LineString([w.start, w.end]) for w in scene.walls])
        windows = _window_strips(scene)
        standing = [o for o in scene.objects if o.position[2] == 0.0 or o.parent is not None]
        for o in scene.objects:
            if o.parent is not None or o.position[2] == 0.0:
                continue
            assert o.category in ("picture", "towel", "tv"), (scene.name, o.category)
            n_flat_tv += o.category == "tv"
            assert o.size[1] < 0.1 and o.position[2] + o.size[2] <= 2.6 - 0.15 + 1e-9
            back = Polygon(o.footprint())
            # the back is within half a wall thickness (+ 1 cm) of a wall, never over a window
            assert back.distance(walls) <= 0.06, (scene.name, o.category)
            assert not any(back.distance(w) < 0.05 for w in windows), (scene.name, o.category)
            for other in standing:
                if Polygon(other.footprint()).intersects(back):
                    assert other.position[2] + other.size[2] <= o.position[2] + 1e-9, (scene.name, o.category)
    assert n_flat_tv >= 3


def test_cushions_lie_on_couch_seats(homes):
    n = 0
    for scene in homes:
        for o in scene.objects:
            if o.category != "cushion":
                continue
            couch = scene.object(o.parent)
            assert couch.category == "couch"
            assert o.position[2] == pytest.approx(couch.position[2] + couch.size[2] * 0.5)
            assert Polygon(couch.footprint()).contains(Polygon(o.footprint()))
            n += 1
    assert n >= 10


def test_bad_arguments_raise_clear_errors():
    for bad in (1, 21, -3):
        with pytest.raises(ValueError, match=r"n_rooms must be between 2 and 20"):
            generate_home(0, n_rooms=bad)
    with pytest.raises(ValueError, match="n_rooms must be an integer"):
        generate_home(0, n_rooms=4.5)
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        generate_home(-1)
    with pytest.raises(ValueError, match="min_rooms <= max_rooms"):
        generate_home(0, config=HomeConfig(min_rooms=8, max_rooms=4))
    # a config no layout can meet: twenty rooms in at most 40 m^2
    with pytest.raises(SceneError, match="no valid, reachable home for seed 0"):
        generate_home(0, n_rooms=20, config=HomeConfig(max_area=40.0, max_attempts=2))


def test_old_generator_unchanged():
    scene = generate_house(10000)
    digest = hashlib.sha256(json.dumps(scene.to_dict(), sort_keys=True).encode()).hexdigest()
    assert digest == GOLDEN_HOUSE_10000
