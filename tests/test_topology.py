"""Topometric graph: regions, entrances, edges, JSON, queries, room types and the benchmark scoring."""

import json
import time

import networkx as nx
import numpy as np
import pytest

from lognav.bench.topology import (
    gt_doors,
    opening_groups,
    oracle_objects,
    scan_occupancy,
    score_house,
)
from lognav.memory.topology import (
    TopoGraph,
    TopologyError,
    build_topology,
    predict_room_type,
)
from lognav.scenes.model import Door, Room, Scene, Wall
from lognav.seeds import TUNE_HOUSE_SEEDS

DOOR_XY = np.array([4.0, 1.5])


def _rot(points, angle, centre=(0.0, 0.0)):
    c, s = np.cos(angle), np.sin(angle)
    p = np.asarray(points, float) - centre
    return p @ np.array([[c, s], [-s, c]]) + centre


def two_room_scene(angle: float = 0.0) -> Scene:
    """Rooms a = [0, 4] x [0, 3] and b = [4, 8] x [0, 3]; a 1 m door at (4, 1.5) in the wall between
    them; the whole layout rotated by ``angle`` [rad] about the origin."""
    outer = [(0, 0), (8, 0), (8, 3), (0, 3)]
    walls = [Wall(f"w{i}", _rot([outer[i]], angle)[0], _rot([outer[(i + 1) % 4]], angle)[0]) for i in range(4)]
    walls.append(Wall("mid", _rot([(4, 0)], angle)[0], _rot([(4, 3)], angle)[0], holes=[(1.0, 2.0, 0.0, 2.1)]))
    rooms = [Room("a", "bedroom", _rot([(0, 0), (4, 0), (4, 3), (0, 3)], angle)),
             Room("b", "office", _rot([(4, 0), (8, 0), (8, 3), (4, 3)], angle))]
    door = Door("d", _rot([DOOR_XY], angle)[0], 1.0, np.pi / 2 + angle, ("a", "b"), "mid")
    return Scene("two_rooms", rooms, walls, [door], [])


@pytest.fixture(scope="module")
def two_rooms():
    scene = two_room_scene()
    occ = scan_occupancy(scene, n_poses=30, seed=0)
    return scene, occ, build_topology(occ)


def test_two_rooms_one_door(two_rooms):
    scene, occ, topo = two_rooms
    assert len(topo.region_ids) == 2
    assert len(topo.entrance_ids) == 1
    e = topo.entrance_ids[0]
    node = topo.graph.nodes[e]
    assert node["entrance_kind"] == "door"
    assert np.linalg.norm(node["position"] - DOOR_XY) < 0.3
    assert 0.7 < node["width"] < 1.3
    # edge lengths: anchor (near the room centre, 2 m from the door) to the door, geodesic
    for rid in topo.region_ids:
        edge = topo.graph.edges[rid, e]
        assert edge["geodesic"]
        straight = np.linalg.norm(topo.graph.nodes[rid]["anchor"] - node["position"])
        assert straight - 0.1 <= edge["length"] <= straight * 1.1 + 0.1  # cell-centre geodesic
        assert abs(edge["length"] - 2.0) < 0.35
    # extents: each region covers its room
    sc = score_house(topo, scene, occ.shape, occ.origin, occ.resolution)
    assert sc["merged_n_matched_rooms"] == 2 and sc["merged_mean_iou"] > 0.8
    assert sc["n_matched_doors"] == 1


def test_graph_attributes(two_rooms):
    _, _, topo = two_rooms
    g = topo.graph
    assert isinstance(g, nx.Graph)
    for rid in topo.region_ids:
        d = g.nodes[rid]
        assert d["kind"] == "region"
        for key in ("centroid", "anchor", "polygon", "bbox", "area", "room_type", "confidence"):
            assert key in d
        assert d["polygon"].shape[1] == 2 and len(d["polygon"]) >= 4
        assert 9.0 < d["area"] < 14.0  # a 4 x 3 m room (+ half walls)
        assert 0.0 <= d["confidence"] <= 1.0
        assert topo.region_of(d["anchor"]) == rid
    e = topo.entrance_ids[0]
    assert set(g.nodes[e]["regions"]) == set(topo.region_ids)
    assert all(g.edges[u, v]["length"] > 0 for u, v in g.edges)


def test_queries(two_rooms):
    _, _, topo = two_rooms
    ra, rb = topo.region_of((1.0, 1.5)), topo.region_of((7.0, 1.5))
    assert ra is not None and rb is not None and ra != rb
    assert topo.region_of((50.0, 50.0)) is None
    assert topo.entrances_between(ra, rb) == topo.entrance_ids
    route = topo.shortest_route((1.0, 1.5), (7.0, 1.5))
    assert [s.kind for s in route] == ["region", "entrance", "region"]
    assert route[0].id == ra and route[-1].id == rb
    assert np.linalg.norm(route[1].position - DOOR_XY) < 0.3
    assert [s.id for s in topo.shortest_route((1.0, 1.0), (2.0, 2.0))] == [ra]
    with pytest.raises(TopologyError):
        topo.shortest_route((1.0, 1.5), (50.0, 50.0))
    with pytest.raises(TopologyError):
        topo.entrances_between(ra, "entrance_0")


def test_json_round_trip(two_rooms, tmp_path):
    _, _, topo = two_rooms
    path = topo.to_json(tmp_path / "g.json")
    back = TopoGraph.from_json(path)
    assert sorted(back.graph.nodes) == sorted(topo.graph.nodes)
    assert sorted(map(sorted, back.graph.edges)) == sorted(map(sorted, topo.graph.edges))
    for n, d in topo.graph.nodes(data=True):
        b = back.graph.nodes[n]
        assert b["kind"] == d["kind"]
        for key in ("centroid", "anchor", "polygon", "position"):
            if key in d:
                np.testing.assert_allclose(b[key], d[key])
    for u, v, d in topo.graph.edges(data=True):
        assert back.graph.edges[u, v]["length"] == pytest.approx(d["length"])
    assert back.labels is None  # the polygons answer region_of after loading
    assert back.region_of((1.0, 1.5)) == topo.region_of((1.0, 1.5))
    assert [s.id for s in back.shortest_route((1.0, 1.5), (7.0, 1.5))] == \
           [s.id for s in topo.shortest_route((1.0, 1.5), (7.0, 1.5))]
    (tmp_path / "bad.json").write_text('{"format": "something else"}')
    with pytest.raises(TopologyError, match="not a lognav topology"):
        TopoGraph.from_json(tmp_path / "bad.json")


def test_rotated_layout():
    """Walls off the grid axes: the dominant direction is found and removed."""
    angle = np.deg2rad(25.0)
    scene = two_room_scene(angle)
    occ = scan_occupancy(scene, n_poses=30, seed=1)
    topo = build_topology(occ)
    assert abs(np.rad2deg(topo.metadata["dominant_wall_angle_rad"]) % 90 - 25.0) < 1.5
    assert len(topo.region_ids) == 2 and len(topo.entrance_ids) == 1
    door = topo.graph.nodes[topo.entrance_ids[0]]["position"]
    assert np.linalg.norm(door - _rot([DOOR_XY], angle)[0]) < 0.3


# -- scoring --------------------------------------------------------------------------------------------
def test_openings_merge_and_door_filter():
    rooms = [Room(r, t, [(x, 0), (x + 1, 0), (x + 1, 1), (x, 1)])
             for r, t, x in (("k", "kitchen", 0), ("l", "living room", 1), ("b", "bedroom", 2))]
    doors = [Door("o", (1, 0.5), 1, 0, ("k", "l"), kind="opening"),
             Door("d", (2, 0.5), 1, 0, ("l", "b")),
             Door("x", (0, 0.5), 1, 0, ("k", None)),
             Door("kd", (1, 0.2), 0.5, 0, ("k", "l"))]  # a door inside the open-plan pair
    scene = Scene("s", rooms, [], doors, [])
    assert sorted(map(sorted, opening_groups(scene))) == [["b"], ["k", "l"]]
    np.testing.assert_allclose(gt_doors(scene), [[2.0, 0.5]])


# -- room types ------------------------------------------------------------------------------------------
SQUARE = [(0, 0), (3.5, 0), (3.5, 3.5), (0, 3.5)]


@pytest.mark.parametrize("cats, expected", [
    (["toilet", "sink"], "bathroom"),
    (["bed", "cabinet"], "bedroom"),
    (["couch", "tv", "potted plant"], "living room"),
    (["table", "chair", "chair", "chair"], "dining room"),
    (["sink", "cabinet", "cabinet"], "kitchen"),
    (["table", "chair", "shelf"], "office"),
    (["table", "chair"], "office"),
])
def test_room_type_rules(cats, expected):
    t, conf, scores = predict_room_type(cats, polygon=SQUARE)
    assert t == expected
    assert 0.0 < conf <= 1.0 and scores[expected] == max(scores.values())


def test_room_type_shape_and_fallback():
    corridor = [(0, 0), (8, 0), (8, 1.4), (0, 1.4)]
    assert predict_room_type(["potted plant"], polygon=corridor)[0] == "hallway"
    t, conf, _ = predict_room_type([], polygon=SQUARE)
    assert t == "bedroom" and conf == pytest.approx(0.3)
    assert predict_room_type([], polygon=[(0, 0), (6, 0), (6, 5), (0, 5)])[0] == "living room"
    # low-confidence detections weigh less
    assert predict_room_type(["bed", "toilet"], confidences=[0.2, 0.9], polygon=SQUARE)[0] == "bathroom"
    # MP3D's small regions, told by size: a closet (a shelf or nothing in it), a separate toilet
    closet = [(0, 0), (1.2, 0), (1.2, 1.0), (0, 1.0)]
    assert predict_room_type(["shelf"], polygon=closet)[0] == "closet"
    assert predict_room_type([], polygon=closet)[0] == "closet"
    assert predict_room_type(["toilet", "sink"], polygon=[(0, 0), (1.6, 0), (1.6, 1.5), (0, 1.5)])[0] == "toilet"
    # a narrow closet is not a hallway
    assert predict_room_type([], polygon=[(0, 0), (1.9, 0), (1.9, 0.6), (0, 0.6)])[0] == "closet"


def test_room_types_told_by_what_a_room_lacks():
    small = [(0, 0), (3.0, 0), (3.0, 2.6), (0, 2.6)]  # 7.8 m^2
    large = [(0, 0), (6.0, 0), (6.0, 4.0), (0, 4.0)]  # 24 m^2
    # a sink and cabinets without counter or stool: a laundry room when small or with towels ...
    assert predict_room_type(["sink", "cabinet"], polygon=small)[0] == "laundry room"
    assert predict_room_type(["cabinet", "shelf", "towel"], polygon=SQUARE)[0] == "laundry room"
    # ... a kitchen when large or with a counter, a bathroom with a bathtub
    assert predict_room_type(["sink", "cabinet"], polygon=SQUARE)[0] == "kitchen"
    assert predict_room_type(["sink", "cabinet", "counter"], polygon=small)[0] == "kitchen"
    assert predict_room_type(["sink", "cabinet", "bathtub", "towel"], polygon=small)[0] == "bathroom"
    # gym equipment in a large room without living furniture: a garage; with a couch it is not
    assert predict_room_type(["gym equipment", "shelf", "shelf"], polygon=large)[0] == "garage"
    assert predict_room_type(["gym equipment", "couch", "tv"], polygon=large)[0] == "living room"
    # decor only, in a small room: an entryway (a shelf alone in a closet stays a closet)
    assert predict_room_type(["potted plant", "picture"], polygon=small)[0] == "entryway"
    assert predict_room_type(["cabinet"], polygon=small)[0] == "entryway"
    assert predict_room_type(["potted plant", "bed"], polygon=small)[0] == "bedroom"


def test_a_second_living_room_is_a_family_room():
    from lognav.scenes.model import Wall

    # two rooms side by side, the larger (8 x 4 m) and the smaller (4 x 4 m) both with a couch and a TV
    walls = [Wall("s", (0, 0), (12, 0)), Wall("e", (12, 0), (12, 4)), Wall("n", (12, 4), (0, 4)),
             Wall("w", (0, 4), (0, 0)), Wall("mid", (8, 0), (8, 4), holes=[(1.5, 2.5, 0.0, 2.1)])]
    rooms = [Room("big", "living room", [(0, 0), (8, 0), (8, 4), (0, 4)]),
             Room("small", "family room", [(8, 0), (12, 0), (12, 4), (8, 4)])]
    scene = Scene("two living rooms", rooms, walls, [Door("d", (8.0, 2.0), 1.0, np.pi / 2, ("big", "small"), "mid")], [])
    graph = build_topology(scan_occupancy(scene, n_poses=60, seed=0))
    assert len(graph.region_ids) == 2
    graph.assign_room_types([(4.0, 1.0, "couch"), (4.0, 3.0, "tv"), (10.0, 1.0, "couch"), (10.0, 3.0, "tv")])
    types = {graph.region_of((4.0, 2.0)): "living room", graph.region_of((10.0, 2.0)): "family room"}
    assert {rid: graph.graph.nodes[rid]["room_type"] for rid in graph.region_ids} == types


# -- a procedural house ----------------------------------------------------------------------------------
def test_small_procedural_house():
    from lognav.scenes.procedural import generate_house

    scene = generate_house(TUNE_HOUSE_SEEDS[0] + 500, n_rooms=5)
    occ = scan_occupancy(scene, n_poses=60, seed=0)
    t0 = time.perf_counter()
    topo = build_topology(occ)
    assert time.perf_counter() - t0 < 10.0
    sc = score_house(topo, scene, occ.shape, occ.origin, occ.resolution)
    assert sc["merged_room_precision"] >= 0.75 and sc["merged_room_recall"] >= 0.75
    assert sc["door_precision"] >= 0.75 and sc["door_recall"] >= 0.75
    # every region is reachable from every other through the graph
    regions = topo.region_ids
    assert nx.is_connected(topo.graph.subgraph(regions + topo.entrance_ids))
    # ORACLE room typing (ground-truth categories of observed objects): the rule table in isolation
    topo.assign_room_types(oracle_objects(scene, occ))
    typed = score_house(topo, scene, occ.shape, occ.origin, occ.resolution)
    assert typed["merged_n_type_correct"] >= 0.6 * typed["merged_n_matched_rooms"]


@pytest.mark.parametrize("door_lo", [0.0, 0.6])
def test_door_flush_with_a_corner(door_lo):
    """A 1.4 m doorway whose one jamb is the outer wall (no stub) still separates the two rooms."""
    outer = [(0, 0), (8, 0), (8, 3), (0, 3)]
    walls = [Wall(f"w{i}", outer[i], outer[(i + 1) % 4]) for i in range(4)]
    walls.append(Wall("mid", (4, 0), (4, 3), holes=[(door_lo, door_lo + 1.4, 0.0, 2.1)]))
    rooms = [Room("a", "bedroom", [(0, 0), (4, 0), (4, 3), (0, 3)]),
             Room("b", "office", [(4, 0), (8, 0), (8, 3), (4, 3)])]
    centre = (4.0, door_lo + 0.7)
    scene = Scene("corner_door", rooms, walls, [Door("d", centre, 1.4, np.pi / 2, ("a", "b"), "mid")], [])
    topo = build_topology(scan_occupancy(scene, n_poses=25, seed=2))
    assert len(topo.region_ids) == 2 and len(topo.entrance_ids) == 1
    assert np.linalg.norm(topo.graph.nodes[topo.entrance_ids[0]]["position"] - centre) < 0.3


def wall_filling_door_scene() -> Scene:
    """Rooms a = [0, 4] x [0, 2] and b = [4, 8] x [0, 2] whose shared wall is all door: a 2 m
    doorway from corner to corner under a lintel (no jamb to find)."""
    outer = [(0, 0), (8, 0), (8, 2), (0, 2)]
    walls = [Wall(f"w{i}", outer[i], outer[(i + 1) % 4]) for i in range(4)]
    walls.append(Wall("mid", (4, 0), (4, 2), holes=[(0.0, 2.0, 0.0, 2.1)]))
    rooms = [Room("a", "bedroom", [(0, 0), (4, 0), (4, 2), (0, 2)]), Room("b", "office", [(4, 0), (8, 0), (8, 2), (4, 2)])]
    return Scene("wall_door", rooms, walls, [Door("d", np.array([4.0, 1.0]), 2.0, np.pi / 2, ("a", "b"), "mid")], [])


def test_a_door_filling_a_whole_wall_is_found_by_its_lintel():
    from dataclasses import replace

    from lognav.memory.rooms import RoomSegConfig

    scene = wall_filling_door_scene()
    occ = scan_occupancy(scene, n_poses=40, seed=0)
    assert (occ.overhead > 0).any()
    topo = build_topology(occ)
    sc = score_house(topo, scene, occ.shape, occ.origin, occ.resolution)
    assert len(topo.region_ids) == 2 and sc["merged_n_matched_rooms"] == 2
    assert sc["n_matched_doors"] == 1 and sc["n_pred_doors"] == 1
    # without the lintel cue the two rooms are one region (what the jamb rule alone gives)
    from lognav.memory.topology import TopologyConfig

    plain = build_topology(occ, config=TopologyConfig(segmentation=replace(RoomSegConfig(), lintels=False)))
    assert len(plain.region_ids) == 1


def test_benchmark_runs_and_writes_its_figures(tmp_path):
    import json

    from lognav.bench.topology import run

    figures = run(out_dir=tmp_path, seeds=[TUNE_HOUSE_SEEDS[0]], n_procthor=0, home_seeds=(), source="scan",
                  n_poses=20, width=160, height=120, progress=False)
    written = json.loads((tmp_path / "topology.json").read_text())
    assert written["procedural_room_precision"] == figures["procedural_room_precision"]
    assert 0.0 <= figures["room_type_accuracy_oracle_objects"] <= 1.0
    assert "room_type_accuracy_no_objects" in figures and written["houses"][0]["house"].startswith("procedural_")
    assert figures["procedural_regions_outside"] == 0 and written["houses"][0]["n_pred_outside"] == 0
    assert "procedural_small_room_recall" not in written  # no rooms under 2 m^2: absent, not NaN
    # the tuning split writes its own file, takes its ProcTHOR houses from the tuning folder (never
    # the shipped evaluation houses) and refuses evaluation seeds
    run(out_dir=tmp_path, seeds=[TUNE_HOUSE_SEEDS[0]], n_procthor=1, home_seeds=(), source="scan", n_poses=20,
        width=160, height=120, progress=False, split="tune")
    tuned = json.loads((tmp_path / "topology_tune.json").read_text())
    assert tuned["provenance"]["config"]["split"] == "tune" and tuned["provenance"]["config"]["n_procthor"] == 1
    assert [h["house"] for h in tuned["houses"]] == [f"procedural_{TUNE_HOUSE_SEEDS[0]}", "procthor_tune_house_1000"]
    assert set(tuned["targets_met"]) == {"rooms (merged) P/R >= 0.9, procedural", "doors P/R >= 0.9, procedural",
                                         "rooms (merged) P/R >= 0.85, procthor", "doors P/R >= 0.9, procthor"}
    with pytest.raises(ValueError, match="tuning seeds only"):
        run(out_dir=tmp_path, seeds=[10000], home_seeds=(), source="scan", split="tune")


def test_benchmark_houses_in_parallel_processes_score_as_one_by_one(tmp_path, monkeypatch):
    from lognav.bench.topology import run

    def rows(workers):
        monkeypatch.setenv("LOGNAV_WORKERS", str(workers))
        run(out_dir=tmp_path / str(workers), seeds=list(TUNE_HOUSE_SEEDS[:2]), n_procthor=0, home_seeds=(),
            source="scan", n_poses=20, width=160, height=120, progress=False)
        houses = json.loads((tmp_path / str(workers) / "topology.json").read_text())["houses"]
        return [{k: v for k, v in h.items() if not k.endswith("_s")} for h in houses]

    parallel, serial = rows(2), rows(1)
    assert [h["house"] for h in parallel] == [f"procedural_{s}" for s in TUNE_HOUSE_SEEDS[:2]]
    assert parallel == serial


def test_region_typing_accuracy_counts_each_type_of_a_merged_room():
    from lognav.bench.topology import type_accuracy_by_region

    acc = type_accuracy_by_region([["closet", "bedroom"], ["bedroom", "bedroom"], ["dining room/kitchen", "kitchen"]])
    assert acc == {"bedroom": [1, 1], "closet": [0, 1], "dining room": [1, 1], "kitchen": [1, 1]}


def partition_scene(height: float) -> Scene:
    """Room [0, 5] x [0, 3] with a straight partition along y = 1.5 from x = 0 to 4.2, ``height``
    high, leaving a 0.8 m gap to the east wall: a wall with a door flush with a corner when it
    reaches the ceiling, a screen (furniture) when it stops below door height."""
    outer = [(0, 0), (5, 0), (5, 3), (0, 3)]
    walls = [Wall(f"w{i}", outer[i], outer[(i + 1) % 4]) for i in range(4)]
    walls.append(Wall("p", (0, 1.5), (4.2, 1.5), height=height))
    rooms = [Room("a", "bedroom", [(0, 0), (5, 0), (5, 1.5), (0, 1.5)]),
             Room("b", "office", [(0, 1.5), (5, 1.5), (5, 3), (0, 3)])]
    return Scene("partition", rooms, walls, [Door("d", np.array([4.6, 1.5]), 0.8, 0.0, ("a", "b"), "p")], [])


@pytest.mark.parametrize("height, n_regions", [(2.6, 2), (1.8, 1)])
def test_a_doorway_needs_jambs_that_reach_above_door_height(height, n_regions):
    """A wall seen from both sides with a gap beside it is a doorway only when it reaches above
    door height (overhead hits along it): a 1.8 m screen, shelf or shower panel is furniture."""
    from dataclasses import replace

    from lognav.memory.rooms import RoomSegConfig
    from lognav.memory.topology import TopologyConfig

    occ = scan_occupancy(partition_scene(height), n_poses=40, seed=1)
    topo = build_topology(occ)
    assert len(topo.region_ids) == n_regions
    doors = [e for e in topo.entrance_ids if topo.graph.nodes[e]["entrance_kind"] == "door"]
    assert len(doors) == n_regions - 1
    if doors:
        assert np.linalg.norm(topo.graph.nodes[doors[0]]["position"] - (4.6, 1.5)) < 0.3
    # without the height cue (or on a map without overhead hits, a 2D scan) the screen is a wall
    no_cue = TopologyConfig(segmentation=replace(RoomSegConfig(), jamb_min_tall=0.0))
    assert len(build_topology(occ, config=no_cue).region_ids) == 2
    occ.overhead[:] = 0
    assert len(build_topology(occ).region_ids) == 2


def closet_in_a_corner_scene() -> Scene:
    """Room [0, 8] x [0, 3] with a closet [4, 6] x [0, 1.4] standing in it against the south wall
    (a 0.7 m door in its north wall): the 1.6 m between the closet's north-west corner and the
    north wall is open floor of the room, not a doorway."""
    outer = [(0, 0), (8, 0), (8, 3), (0, 3)]
    walls = [Wall(f"w{i}", outer[i], outer[(i + 1) % 4]) for i in range(4)]
    walls += [Wall("cw", (4, 0), (4, 1.4)), Wall("cn", (4, 1.4), (6, 1.4), holes=[(1.1, 1.8, 0.0, 2.1)]),
              Wall("ce", (6, 1.4), (6, 0))]
    rooms = [Room("a", "kitchen", [(0, 0), (4, 0), (4, 1.4), (6, 1.4), (6, 0), (8, 0), (8, 3), (0, 3)]),
             Room("c", "closet", [(4, 0), (6, 0), (6, 1.4), (4, 1.4)])]
    return Scene("corner_closet", rooms, walls, [Door("d", np.array([5.45, 1.4]), 0.7, 0.0, ("a", "c"), "cn")], [])


@pytest.mark.parametrize("seed", [0, 1])
def test_the_side_of_a_closet_standing_in_a_corner_is_no_doorway(seed):
    """A gap from a corner (the closet's wall turning) to a crossing wall is no door: a doorway
    found from jambs starts at a free wall end."""
    scene = closet_in_a_corner_scene()
    occ = scan_occupancy(scene, n_poses=60, seed=seed)
    topo = build_topology(occ)
    sc = score_house(topo, scene, occ.shape, occ.origin, occ.resolution)
    assert len(topo.region_ids) == 2 and sc["merged_n_matched_rooms"] == 2
    assert sc["n_pred_doors"] == 1 and sc["n_matched_doors"] == 1
