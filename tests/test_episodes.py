import numpy as np
import pytest
from conftest import box_room_scene

from lognav.categories import GOAL_CATEGORIES
from lognav.eval.episodes import (
    EpisodeSet,
    GoalGeometry,
    make_episodes,
)
from lognav.eval.metrics import SUCCESS_DISTANCE
from lognav.scenes.model import SceneObject
from lognav.scenes.navigability import NavGrid
from lognav.sim.camera import Camera


@pytest.fixture(scope="module")
def chair_room():
    chair = SceneObject(1, "chair", "r", [5.0, 2.0, 0.0], 0.0, [0.5, 0.5, 0.9])
    scene = box_room_scene(6.0, 4.0, [chair])
    return scene, NavGrid(scene)


def test_object_distance_is_geodesic_to_the_object(chair_room):
    scene, grid = chair_room
    geo = GoalGeometry(grid)
    # straight line to the chair's west face (x = 4.75): no obstacle in between
    assert geo.distance((2.0, 2.0), [1]) == pytest.approx(4.75 - 2.0, abs=0.06)
    assert geo.distance((4.4, 2.0), [1]) <= SUCCESS_DISTANCE


def test_success_positions_and_shortest_length(chair_room):
    scene, grid = chair_room
    eps = make_episodes(scene, "objectnav", 5, seed=1, grid=grid)
    geo = GoalGeometry(grid)
    for e in eps.episodes:
        assert e.goal["category"] == "chair"
        assert e.shortest_length == pytest.approx(e.start_distance - SUCCESS_DISTANCE, abs=1e-3)
        assert e.shortest_length >= 1.5 - 1e-6
        assert grid.is_traversable(e.start[:2])
        for p in e.success_positions:
            assert geo.distance(p, e.goal_instance_ids) <= SUCCESS_DISTANCE + 1e-9


def test_episode_sets_are_seeded_and_round_trip(tmp_path, small_house, small_grid):
    a = make_episodes(small_house, "objectnav", 6, seed=5, grid=small_grid)
    b = make_episodes(small_house, "objectnav", 6, seed=5, grid=small_grid)
    assert [e.start for e in a.episodes] == [e.start for e in b.episodes]
    assert {e.goal["category"] for e in a.episodes} <= set(GOAL_CATEGORIES)
    path = a.save(tmp_path / "eps.json")
    back = EpisodeSet.load(path)
    assert [e.episode_id for e in back.episodes] == [e.episode_id for e in a.episodes]
    assert back.metadata["seed"] == 5


def test_instance_nav_text_goal_is_unique_in_its_house(small_house, small_grid):
    eps = make_episodes(small_house, "instancenav_text", 4, seed=2, grid=small_grid)
    for e in eps.episodes:
        obj = small_house.object(e.goal["instance_id"])
        room_type = small_house.room(obj.room_id).room_type
        assert e.goal["text"] == f"the {obj.category} in the {room_type}"
        same = [o for o in small_house.objects_of(obj.category) if small_house.room(o.room_id).room_type == room_type]
        assert same == [obj]
        assert e.goal_instance_ids == [obj.instance_id]


def test_instance_nav_image_goal_shows_the_instance_from_1_to_2_m(small_house, small_grid):
    eps = make_episodes(small_house, "instancenav_image", 3, seed=3, grid=small_grid)
    cam = Camera(small_house)
    for e in eps.episodes:
        pose = np.array(e.goal["image_world_T_cam"])
        obj = small_house.object(e.goal["instance_id"])
        assert 1.0 - 1e-6 <= np.hypot(*(pose[:2, 3] - obj.position[:2])) <= 2.0 + 1e-6
        obs = cam.render(pose, 160, 120)
        assert (obs.instance == obj.instance_id).sum() >= 40


def test_unknown_task_is_rejected(small_house):
    with pytest.raises(ValueError, match="unknown task"):
        make_episodes(small_house, "pointnav", 1, 0)


def test_a_tv_on_a_cabinet_is_as_far_as_the_robot_stands_in_front_of_it():
    """The view-point rule: a robot 0.5 m in front of a TV standing on a cabinet succeeds; the earlier
    ring rule measured it to the ring of cells beside the cabinet's ends (over 1 m)."""
    cabinet = SceneObject(1, "cabinet", "r", [3.0, 3.7, 0.0], 0.0, [1.28, 0.48, 0.8])
    tv = SceneObject(2, "tv", "r", [3.0, 3.8, 0.8], 0.0, [1.16, 0.2, 0.6])
    grid = NavGrid(box_room_scene(6.0, 4.0, [cabinet, tv]))
    in_front = (3.0, 3.2)  # 0.5 m from the TV's front face, 0.26 m from the cabinet's
    assert grid.is_traversable(in_front)
    assert GoalGeometry(grid).distance(in_front, [2]) == pytest.approx(0.5, abs=0.06)
    assert GoalGeometry(grid, rule="ring").distance(in_front, [2]) > SUCCESS_DISTANCE


def test_an_object_behind_a_wall_is_reached_through_the_door():
    from test_navigation import ring_scene  # rooms a | b split by a wall at x = 4 with a door at y 1-2

    scene = ring_scene()
    scene.objects.append(SceneObject(7, "chair", "a", [3.6, 0.5, 0.0], 0.0, [0.5, 0.5, 0.9]))
    grid = NavGrid(scene)
    behind = (4.3, 0.5)  # 0.45 m from the chair, on the wall's far side
    assert grid.is_traversable(behind)
    geo = GoalGeometry(grid)
    assert geo.distance(behind, [7]) > SUCCESS_DISTANCE  # round through the door (1.3 m), not through the wall
    assert geo.distance((3.0, 0.5), [7]) == pytest.approx(0.35, abs=0.06)
    with pytest.raises(ValueError, match="rule"):
        GoalGeometry(grid, rule="nearest")
