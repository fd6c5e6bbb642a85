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
