"""Room segmentation (``lognav.memory.rooms``): walls hidden in furniture, false doorways at corners."""

from dataclasses import replace

import numpy as np
import pytest

from lognav.bench.topology import scan_occupancy, score_house
from lognav.memory.rooms import RoomSegConfig
from lognav.memory.topology import TopologyConfig, build_topology
from lognav.scenes.model import Door, Room, SceneObject, Scene, Wall


def _segmented(scene: Scene, seed: int):
    """Scan ``scene`` (60 poses), segment it: ``(occupancy, graph, score)``."""
    occ = scan_occupancy(scene, n_poses=60, seed=seed)
    topo = build_topology(occ)
    return occ, topo, score_house(topo, scene, occ.shape, occ.origin, occ.resolution)


def _outer(w: float, h: float) -> list[Wall]:
    corners = [(0, 0), (w, 0), (w, h), (0, h)]
    return [Wall(f"o{i}", corners[i], corners[(i + 1) % 4]) for i in range(4)]


def jog_with_cabinet_scene(cabinet: bool = True) -> Scene:
    """An L-shaped bedroom a = [0, 8] x [0, 2.5] + [0, 2.5] x [2.5, 4] below an L-shaped living
    room b; the boundary between them jogs (y = 2.5 from x = 2.5 to 8, a 1 m door at x = 5; x = 2.5
    from y = 2.5 to 4; y = 4 from x = 0 to 2.5). A low cabinet (0.5 m: its top is seen, a solid
    block) stands in a, flush against the jog's whole length: wall and cabinet are one occupied
    block, too thick for a wall piece (ProcTHOR tuning house 1045, a bed there)."""
    walls = _outer(8, 6) + [Wall("s", (2.5, 2.5), (8, 2.5), holes=[(2.0, 3.0, 0.0, 2.1)]),
                            Wall("j", (2.5, 2.5), (2.5, 4)), Wall("n", (0, 4), (2.5, 4))]
    rooms = [Room("a", "bedroom", [(0, 0), (8, 0), (8, 2.5), (2.5, 2.5), (2.5, 4), (0, 4)]),
             Room("b", "living room", [(2.5, 2.5), (8, 2.5), (8, 6), (0, 6), (0, 4), (2.5, 4)])]
    objects = [SceneObject(1, "cabinet", "a", [2.05, 3.25, 0.0], 0.0, [0.8, 1.4, 0.5])] if cabinet else []
    return Scene("jog_cabinet", rooms, walls, [Door("d", np.array([5.0, 2.5]), 1.0, 0.0, ("a", "b"), "s")], objects)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_wall_behind_furniture_flush_against_it_still_parts_two_rooms(seed):
    occ, topo, sc = _segmented(jog_with_cabinet_scene(), seed)
    assert len(topo.region_ids) == 2 and sc["merged_n_matched_rooms"] == 2
    assert sc["n_pred_doors"] == 1 and sc["n_matched_doors"] == 1
    # without the hidden-wall step the cabinet joins the two rooms (what 1045 showed)
    off = TopologyConfig(segmentation=replace(RoomSegConfig(), hidden_wall_max_length=0.0))
    assert len(build_topology(occ, config=off).region_ids) == 1


def test_hidden_walls_leave_a_room_without_such_furniture_as_it_was():
    occ = scan_occupancy(jog_with_cabinet_scene(cabinet=False), n_poses=60, seed=0)
    off = TopologyConfig(segmentation=replace(RoomSegConfig(), hidden_wall_max_length=0.0))
    on, plain = build_topology(occ), build_topology(occ, config=off)
    assert len(on.region_ids) == len(plain.region_ids) == 2
    assert len(on.entrance_ids) == len(plain.entrance_ids) == 1


def jog_to_outer_wall_scene() -> Scene:
    """An L-shaped bedroom a = [0, 8] x [0, 2.5] + [0, 2.5] x [2.5, 5] beside a living room
    b = [2.5, 8] x [2.5, 5]; the boundary between them jogs (y = 2.5 from x = 2.5 to 8, a 1 m door
    at x = 5; x = 2.5 from y = 2.5 up to the outer wall y = 5). A bed (0.6 m: its top is seen)
    stands in a, flush against the jog's wall, which ends at the house's outer wall, seen from one
    side only (ProcTHOR tuning house 1063)."""
    walls = _outer(8, 5) + [Wall("s", (2.5, 2.5), (8, 2.5), holes=[(2.0, 3.0, 0.0, 2.1)]),
                            Wall("j", (2.5, 2.5), (2.5, 5))]
    rooms = [Room("a", "bedroom", [(0, 0), (8, 0), (8, 2.5), (2.5, 2.5), (2.5, 5), (0, 5)]),
             Room("b", "living room", [(2.5, 2.5), (8, 2.5), (8, 5), (2.5, 5)])]
    objects = [SceneObject(1, "bed", "a", [1.5, 3.7, 0.0], 0.0, [1.9, 2.0, 0.6])]
    return Scene("jog_outer", rooms, walls, [Door("d", np.array([5.0, 2.5]), 1.0, 0.0, ("a", "b"), "s")], objects)


# seed 1's scan parts the two rooms even without the step, so it would not test it
@pytest.mark.parametrize("seed", [0, 2, 3])
def test_a_wall_behind_furniture_that_ends_at_the_outer_wall_still_parts_two_rooms(seed):
    occ, topo, sc = _segmented(jog_to_outer_wall_scene(), seed)
    assert len(topo.region_ids) == 2 and sc["merged_n_matched_rooms"] == 2
    assert sc["n_pred_doors"] == 1 and sc["n_matched_doors"] == 1
    off = TopologyConfig(segmentation=replace(RoomSegConfig(), hidden_wall_max_length=0.0))
    assert len(build_topology(occ, config=off).region_ids) == 1


def l_bedroom_scene() -> Scene:
    """A bathroom [0, 2] x [0, 3], an L-shaped bedroom [0, 4] x [3, 6] + [2, 4] x [0, 3] and a
    living room [4, 7] x [0, 6]. The bathroom's door (1.95 m) fills most of its wall to the
    bedroom's nook, so the wall y = 3 between bathroom and bedroom turns into a doorway at its
    end; from there to the wall x = 4 the line y = 3 crosses the bedroom's inside corner: open
    floor, not a doorway (ProcTHOR tuning house 1030)."""
    walls = _outer(7, 6) + [Wall("bb", (0, 3), (2, 3)), Wall("bn", (2, 0), (2, 3), holes=[(0.9, 2.85, 0.0, 2.1)]),
                            Wall("bl", (4, 0), (4, 6), holes=[(4.5, 5.5, 0.0, 2.1)])]
    rooms = [Room("t", "bathroom", [(0, 0), (2, 0), (2, 3), (0, 3)]),
             Room("a", "bedroom", [(2, 0), (4, 0), (4, 6), (0, 6), (0, 3), (2, 3)]),
             Room("l", "living room", [(4, 0), (7, 0), (7, 6), (4, 6)])]
    doors = [Door("d1", np.array([2.0, 1.875]), 1.95, np.pi / 2, ("t", "a"), "bn"),
             Door("d2", np.array([4.0, 5.0]), 1.0, np.pi / 2, ("a", "l"), "bl")]
    return Scene("l_bedroom", rooms, walls, doors, [])


@pytest.mark.parametrize("seed", [0, 1])
def test_an_l_shaped_rooms_inside_corner_beside_a_wide_door_is_no_doorway(seed):
    _, topo, sc = _segmented(l_bedroom_scene(), seed)
    assert len(topo.region_ids) == 3 and sc["merged_n_matched_rooms"] == 3
    assert sc["n_pred_doors"] == 2 and sc["n_matched_doors"] == 2
