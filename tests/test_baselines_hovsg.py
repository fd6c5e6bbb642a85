"""HOV-SG, the peer that descends a room -> object graph of a prior scan and follows a static skeleton path.

Each test hands it a prior map made by hand from the true scene (no exploration, no mapping):
the occupancy is the scene's navigable grid (free floor free, obstacles occupied), the rooms are
the scene's rooms, the tracks are given objects with a label and a confidence.
"""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from test_baselines import CAMERA, chair_room, two_rooms

from lognav.baselines import EpisodeRunner, Goal, HouseContext, get_method
from lognav.baselines.hovsg import GoalSplit, HovsgConfig, HovsgRunner, split_goal
from lognav.errors import SceneWarning
from lognav.eval.episodes import GoalGeometry
from lognav.eval.harness import FrameLimitEnv, run_episode
from lognav.eval.metrics import SUCCESS_DISTANCE
from lognav.memory.occupancy import OccupancyConfig, OccupancyMap
from lognav.scenes.changes import close_door
from lognav.scenes.model import SceneObject
from lognav.scenes.navigability import NavGrid
from lognav.sim.robot import Pose2D

START_A = Pose2D(1.0, 0.8, np.pi)
"""In two_rooms' room a, facing away from the door: the other room is out of sight."""


@pytest.fixture(scope="module")
def encoder():
    from lognav.encoders import load_encoder

    return load_encoder()


def track(track_id, label, xy, confidence=0.9):
    return {"track_id": track_id, "label": label, "confidence": confidence, "centroid": [xy[0], xy[1], 0.4],
            "n_views": 5}


def prior_map(scene, grid, tracks):
    """A MappedScene-like stub: ``.bundle`` with the tracks, a graph of the scene's rooms and the
    occupancy of the true navigable grid (what a complete scan would have seen)."""
    free = grid.inside & ~grid.obstacle
    occupancy = OccupancyMap.from_arrays(grid.origin, 2 * grid.obstacle.astype(np.int32), free.astype(np.int32),
                                         OccupancyConfig())
    nodes = [{"id": f"region_{k}", "kind": "region", "room_type": room.room_type,
              "centroid": room.polygon.mean(axis=0).tolist(), "polygon": room.polygon.tolist()}
             for k, room in enumerate(scene.rooms)]
    graph = {"format": "lognav-topology", "version": 1, "metadata": {}, "nodes": nodes, "edges": []}
    return SimpleNamespace(bundle=SimpleNamespace(tracks=list(tracks), graph=graph, occupancy=occupancy))


def make_runner(scene, grid, tracks, encoder, config=None) -> HovsgRunner:
    mapped = prior_map(scene, grid, tracks)
    return get_method("hovsg").factory(HouseContext(scene.name, CAMERA, encoder, prior_map=lambda: mapped,
                                                    config=config))


def run(runner, scene, grid, goal, start):
    env = FrameLimitEnv(scene, CAMERA, grid=grid)
    report = run_episode(runner, env, goal, start)
    return report, env


def two_chairs():
    """two_rooms' layout (a: living room, b: bedroom) with a chair in each room."""
    objects = [SceneObject(1, "chair", "a", [2.0, 2.0, 0.0], 0.0, [0.5, 0.5, 0.9]),
               SceneObject(2, "chair", "b", [6.5, 1.0, 0.0], np.pi, [0.5, 0.5, 0.9])]
    return replace(two_rooms(), name="two_chairs", objects=objects)


def _through_door(path) -> bool:
    """Whether a driven path (n, 2) [m] crosses x = 4 inside two_rooms' door (y 3.0-3.9)."""
    path = np.asarray(path)
    k = np.nonzero(np.diff(np.sign(path[:, 0] - 4.0)) != 0)[0]
    return len(k) > 0 and all(3.0 < path[i, 1] < 3.9 and 3.0 < path[i + 1, 1] < 3.9 for i in k)


# -- (1) registered --------------------------------------------------------------------------------------
def test_hovsg_is_registered_on_the_prior_map_for_text_goals(encoder):
    spec = get_method("hovsg")
    assert spec.prior_map and not spec.oracle
    assert spec.tasks == ("objectnav", "instancenav_text")
    scene = chair_room()
    runner = make_runner(scene, NavGrid(scene), [], encoder)
    assert isinstance(runner, EpisodeRunner) and runner.config == HovsgConfig()
    with pytest.raises(ValueError, match="prior_map"):
        spec.factory(HouseContext(scene.name, CAMERA, encoder))
    with pytest.raises(ValueError, match="takes text goals"):
        runner.run_episode(FrameLimitEnv(scene, CAMERA), Goal("instancenav_image", image=np.zeros((8, 8, 3), np.uint8)),
                           Pose2D(1.0, 2.0, 0.0))


def test_the_goal_text_is_split_into_room_and_object_without_an_llm(encoder):
    assert split_goal("the chair in the bedroom", encoder) == GoalSplit("chair", "bedroom", "parsed")
    assert split_goal("the sofa in the den", encoder) == GoalSplit("couch", "family room", "parsed")  # aliases
    assert split_goal("chair", encoder) == GoalSplit("chair", None, "parsed")
    assert split_goal("the chair in the bedroom", encoder, any_instance=True).room is None  # ObjectNav: no room
    # words the vocabulary does not know: the text tower decides
    assert split_goal("a comfy armchair in the sleeping room", encoder) == GoalSplit("chair", "bedroom", "tower")


# -- (2) a goal in plain view ---------------------------------------------------------------------------
def test_hovsg_reaches_a_goal_in_plain_view(encoder):
    scene = chair_room()
    grid = NavGrid(scene)
    runner = make_runner(scene, grid, [track(1, "chair", (5.0, 2.0))], encoder)
    report, env = run(runner, scene, grid, Goal("objectnav", "chair", any_instance=True), Pose2D(1.0, 2.0, 0.0))
    assert report.outcome == "arrived" and report.failure is None, report.reason
    assert GoalGeometry(grid).distance(env.true_path[-1], [1]) <= SUCCESS_DISTANCE
    assert report.p_end[:2] == [5.0, 2.0] and report.goal_confidence == 0.9
    assert report.execution["steps"] == env.frames > 0 and env.collisions == 0
    length = float(np.linalg.norm(np.diff(env.true_path, axis=0), axis=1).sum())
    assert env.frames == int(length / HovsgConfig().look_spacing + 1e-6)  # one frame per 0.25 m of driving


# -- (3) a goal out of sight, through the door ------------------------------------------------------------
def test_hovsg_reaches_a_goal_in_another_room_along_the_skeleton_through_the_door(encoder):
    scene = two_rooms()
    grid = NavGrid(scene)
    tracks = [track(1, "bed", (6.9, 1.1)), track(2, "table", (1.0, 3.2))]
    runner = make_runner(scene, grid, tracks, encoder)
    report, env = run(runner, scene, grid, Goal("objectnav", "bed", any_instance=True), START_A)
    assert report.outcome == "arrived", report.reason
    assert GoalGeometry(grid).distance(env.true_path[-1], [1]) <= SUCCESS_DISTANCE
    assert _through_door(env.true_path)
    # the route is the skeleton's: between the joining segments it keeps to the skeleton within the
    # simplification's tolerance (a taut path would cut the corners by far more)
    route, skeleton = runner.last["route"], runner.skeleton
    on = skeleton.occupancy.to_world(skeleton.pixels)
    inner = np.vstack([a + (b - a) * t for a, b in zip(route[1:-2], route[2:-1]) for t in np.linspace(0, 1, 20)[:, None]])
    gaps = np.array([np.linalg.norm(on - p, axis=1).min() for p in inner])
    assert len(route) > 4 and gaps.max() <= 0.15 + 0.05  # the default tolerance and a cell
    assert np.allclose(env.true_path[-1], route[-1], atol=1e-6)  # driven to its end, nothing replanned
    assert report.execution["local_replans"] == report.execution["global_replans"] == 0
    # a room that holds no bed: the best bed anywhere
    report, env = run(runner, scene, grid, Goal("instancenav_text", "the bed in the living room"), START_A)
    assert runner.last["split"].room == "living room" and runner.last["region"] == "region_1"
    assert report.outcome == "arrived" and GoalGeometry(grid).distance(env.true_path[-1], [1]) <= SUCCESS_DISTANCE


# -- (4) the room qualifier ---------------------------------------------------------------------------------
def test_the_room_in_the_goal_picks_the_chair_in_that_room(encoder):
    scene = two_chairs()
    grid = NavGrid(scene)
    # the living room's chair is the more confident one: only the room tells them apart
    tracks = [track(1, "chair", (2.0, 2.0), 0.95), track(2, "chair", (6.5, 1.0), 0.7)]
    runner = make_runner(scene, grid, tracks, encoder)
    geometry = GoalGeometry(grid)
    report, env = run(runner, scene, grid, Goal("instancenav_text", "the chair in the bedroom"), START_A)
    assert report.outcome == "arrived", report.reason
    assert runner.last["split"] == GoalSplit("chair", "bedroom", "parsed") and runner.last["region"] == "region_1"
    assert geometry.distance(env.true_path[-1], [2]) <= SUCCESS_DISTANCE < geometry.distance(env.true_path[-1], [1])
    assert report.p_end[:2] == [6.5, 1.0]
    # without a room (ObjectNav) the most confident chair; the skeleton graph is the house's, built once
    report, env = run(runner, scene, grid, Goal("objectnav", "chair", any_instance=True), START_A)
    assert geometry.distance(env.true_path[-1], [1]) <= SUCCESS_DISTANCE and report.p_end[:2] == [2.0, 2.0]
    assert runner.skeleton_builds == 1


# -- (5) nothing of the category on the map ------------------------------------------------------------------
def test_a_category_with_no_track_is_not_found_at_once(encoder):
    scene = chair_room()
    grid = NavGrid(scene)
    runner = make_runner(scene, grid, [track(1, "chair", (5.0, 2.0))], encoder)
    report, env = run(runner, scene, grid, Goal("objectnav", "toilet", any_instance=True), Pose2D(1.0, 2.0, 0.0))
    assert report.outcome == "error" and report.failure == "not_found", report.reason
    assert report.p_end is None and report.goal_confidence is None
    assert env.frames == 0 and len(env.true_path) == 1  # it never moved


# -- (6) the world changed after the scan ------------------------------------------------------------------------
def test_a_path_blocked_after_mapping_ends_stuck_without_replanning(encoder):
    scene = two_rooms()
    grid = NavGrid(scene)
    runner = make_runner(scene, grid, [track(1, "bed", (6.9, 1.1))], encoder)  # the scan saw the door open
    changed = close_door(scene, "ab")
    with pytest.warns(SceneWarning, match="falls apart"):  # the bed is out of reach now
        changed_grid = NavGrid(changed)
    report, env = run(runner, changed, changed_grid, Goal("objectnav", "bed", any_instance=True), START_A)
    assert report.outcome == "error" and report.failure == "stuck", report.reason
    assert _through_door(runner.last["route"])  # the static plan still goes through the shut door
    assert env.collisions == 1 and report.execution["troubles"] == {"collision": 1}  # one bump, then it gave up
    stop = env.true_path[-1]
    assert stop[0] < 4.0 and np.linalg.norm(stop - (4.0, 3.45)) < 0.5  # stopped at the door, on this side
    # the same map in the unchanged house: the same plan gets there (the door, not the plan, was the trouble)
    report, env = run(runner, scene, grid, Goal("objectnav", "bed", any_instance=True), START_A)
    assert report.outcome == "arrived" and env.collisions == 0
