"""Local planners: frames, the dense path, the shipped network, its training, the A* baseline."""

from dataclasses import replace

import numpy as np
import pytest
import torch
from conftest import box_room_scene

from lognav.embodiment import EMBODIMENT
from lognav.errors import UsageError
from lognav.planning.classical import ClassicalPlanner
from lognav.planning.local_planner import (
    LocalPlanner,
    LocalPlannerConfig,
    PlannerWeightsError,
    clamp_goal,
    densify,
    path_samples,
    robot_to_world,
    world_to_robot,
)
from lognav.planning.train_local import (
    LocalTrainConfig,
    imperative_loss,
    make_samples,
    on_policy_samples,
    train_local_planner,
)
from lognav.sim.camera import Camera, CameraConfig, camera_pose


def test_frames_round_trip_and_forward_is_the_heading():
    pose, yaw = np.array([2.0, 1.0]), np.pi / 2
    assert np.allclose(robot_to_world([[1.0, 0.0]], pose, yaw), [[2.0, 2.0]])
    assert np.allclose(robot_to_world([[0.0, 1.0]], pose, yaw), [[1.0, 1.0]])  # left of a robot facing +y is -x
    pts = np.random.default_rng(0).normal(size=(5, 2))
    assert np.allclose(world_to_robot(robot_to_world(pts, pose, yaw), pose, yaw), pts)


def test_dense_path_spacing_and_ends():
    path = densify([[1.0, 0.0], [1.0, 1.0]], 0.1)
    assert np.allclose(path[-1], [1.0, 1.0])
    steps = np.linalg.norm(np.diff(np.vstack([[0, 0], path]), axis=0), axis=1)
    assert np.all(steps <= 0.1 + 1e-9) and len(path) == 20
    assert np.allclose(clamp_goal([8.0, 6.0], 4.0), [3.2, 2.4])


def test_path_samples_follow_the_polyline():
    kp = torch.tensor([[[1.0, 0.0], [1.0, 1.0]]])
    s = path_samples(kp, per_segment=4)[0].numpy()
    assert np.allclose(s[:4], [[0.25, 0], [0.5, 0], [0.75, 0], [1, 0]])
    assert np.allclose(s[-1], [1.0, 1.0])


def test_shipped_weights_plan_fast_and_fear_a_wall():
    planner = LocalPlanner.load()
    scene = box_room_scene(width=6.0, depth=4.0)
    cam = Camera(scene, CameraConfig(width=160, height=120))
    # facing a wall 1.2 m ahead with the goal behind it; then across an open room
    wall = planner.plan(cam.render(camera_pose(4.8, 2.0, 0.0)).depth, [3.0, 0.0])
    open_room = planner.plan(cam.render(camera_pose(1.0, 2.0, 0.0)).depth, [3.0, 0.0])
    assert wall.fear > 0.5 > open_room.fear
    assert np.linalg.norm(open_room.path[-1] - [3.0, 0.0]) < 0.25
    assert open_room.keypoints.shape == (planner.config.n_keypoints, 2)


def test_the_shipped_weights_are_the_ones_their_log_describes_with_todays_defaults():
    import json
    from dataclasses import asdict
    from pathlib import Path

    from lognav.planning.train_local import DEFAULT_LOG, weights_digest

    log = json.loads(Path(DEFAULT_LOG).read_text())
    assert weights_digest(LocalPlanner.load().net) == log["weights_sha256"]
    # retraining with the defaults must mean retraining these weights
    assert log["config"] == json.loads(json.dumps(asdict(LocalTrainConfig())))
    assert len(log["dagger"]) == LocalTrainConfig().dagger_rounds >= 1
    assert log["n_train"] == log["dagger"][-1]["n_train"] > log["dagger"][-1]["n_added"]


def test_a_goal_nearer_than_training_is_planned_as_a_farther_one_and_cut_there():
    planner = LocalPlanner.load()
    assert planner.config.min_goal_distance == 0.0  # off by default (as iPlanner)
    scene = box_room_scene(width=6.0, depth=4.0)
    depth = Camera(scene, CameraConfig(width=160, height=120)).render(camera_pose(1.0, 2.0, 0.0)).depth
    goal = np.array([0.5, 0.2])
    as_given = planner.plan(depth, goal)
    near = planner.with_inference(min_goal_distance=1.0).plan(depth, goal)
    assert planner.config.min_goal_distance == 0.0  # the loaded planner is left as it was
    assert np.allclose(near.path[-1], goal) and np.allclose(near.goal, goal)
    assert np.linalg.norm(near.path, axis=1).max() <= 1.0 + 1e-6  # never past the farther goal it asked for
    assert not np.allclose(near.keypoints, as_given.keypoints)  # the network was asked another goal


def test_with_inference_refuses_fields_that_fix_the_weights_shape():
    planner = LocalPlanner.load()
    with pytest.raises(UsageError, match="n_keypoints.*lognav train planner"):
        planner.with_inference(n_keypoints=8)
    assert planner.with_inference(spacing=0.05).net.keypoints is planner.net.keypoints  # same weights


def test_missing_or_foreign_weights_say_what_to_do(tmp_path):
    with pytest.raises(PlannerWeightsError, match="lognav train planner"):
        LocalPlanner.load(tmp_path / "nope.pt")
    torch.save({"config": {"depth_height": 60}, "state_dict": {}}, tmp_path / "bad.pt")
    with pytest.raises(PlannerWeightsError, match="retrain"):
        LocalPlanner.load(tmp_path / "bad.pt")


def test_imperative_loss_prefers_a_path_round_the_obstacle():
    cfg = LocalTrainConfig()
    # robot-frame patch: free everywhere (sd 1 m) except a 0.6 m block straight ahead at x 1.2..1.8
    x0, x1, y0, y1 = cfg.patch_extent
    xs = np.arange(x0 + cfg.patch_resolution / 2, x1, cfg.patch_resolution)
    ys = np.arange(y0 + cfg.patch_resolution / 2, y1, cfg.patch_resolution)
    px, py = np.meshgrid(xs, ys)
    inside = (px > 1.2) & (px < 1.8) & (np.abs(py) < 0.3)
    sd = torch.tensor(np.where(inside, -0.2, 1.0), dtype=torch.float32)[None]
    goal = torch.tensor([[3.0, 0.0]])
    straight = torch.tensor([[[0.6, 0.0], [1.2, 0.0], [1.8, 0.0], [2.4, 0.0], [3.0, 0.0]]])
    around = torch.tensor([[[0.6, 0.3], [1.2, 0.8], [1.8, 0.8], [2.4, 0.3], [3.0, 0.0]]])
    fear = torch.zeros(1)
    l_straight, t_straight = imperative_loss(straight, fear, goal, sd, cfg)
    l_around, t_around = imperative_loss(around, fear, goal, sd, cfg)
    assert t_straight["collision_share"] == 1.0 and t_around["collision_share"] == 0.0
    assert l_around < l_straight


def test_clearance_term_charges_the_worst_brush_with_an_obstacle():
    cfg = LocalTrainConfig()
    # signed distance of a wall along y = 1 (the robot's left): d = 1 - y
    x0, x1, y0, y1 = cfg.patch_extent
    ys = np.arange(y0 + cfg.patch_resolution / 2, y1, cfg.patch_resolution)
    xs = np.arange(x0 + cfg.patch_resolution / 2, x1, cfg.patch_resolution)
    sd = torch.tensor(np.tile((1.0 - ys)[:, None], (1, len(xs))), dtype=torch.float32)[None]
    goal = torch.tensor([[3.0, 0.0]])
    fear = torch.zeros(1)
    far = torch.tensor([[[0.6, 0.0], [1.2, 0.0], [1.8, 0.0], [2.4, 0.0], [3.0, 0.0]]])
    # the same path, but one keypoint swings to 0.1 m from the wall: the mean cost barely moves
    brush = torch.tensor([[[0.6, 0.0], [1.2, 0.0], [1.8, 0.9], [2.4, 0.0], [3.0, 0.0]]])
    _, t_far = imperative_loss(far, fear, goal, sd, cfg)
    _, t_brush = imperative_loss(brush, fear, goal, sd, cfg)
    assert t_far["clearance"] == 0.0  # 1 m from the wall, farther than safe_distance
    assert t_brush["clearance"] == pytest.approx((cfg.safe_distance - 0.1) / cfg.safe_distance, abs=0.02)
    off = replace(cfg, clearance_weight=0.0)
    gap_with = imperative_loss(brush, fear, goal, sd, cfg)[0] - imperative_loss(far, fear, goal, sd, cfg)[0]
    gap_without = imperative_loss(brush, fear, goal, sd, off)[0] - imperative_loss(far, fear, goal, sd, off)[0]
    assert gap_with - gap_without == pytest.approx(cfg.clearance_weight * t_brush["clearance"], rel=1e-4)


def test_training_is_seeded_and_reproduces_the_weights():
    cfg = replace(LocalTrainConfig(), train_houses=1, tune_houses=1, samples_per_house=12, survey_places=4, epochs=2,
                  batch_size=8, dagger_rounds=0)
    small = replace(LocalPlannerConfig(), channels=(4, 4, 4, 4))
    a = train_local_planner(cfg, small, weights_path=None, log_path=None, progress=False)
    b = train_local_planner(cfg, small, weights_path=None, log_path=None, progress=False)
    assert a["weights_sha256"] == b["weights_sha256"]
    assert a["n_train"] == 12 and len(a["history"]) == 2 and a["dagger"] == []


def test_on_policy_samples_are_the_states_the_network_drives_through():
    from lognav.scenes.navigability import NavGrid
    from lognav.scenes.procedural import generate_house
    from lognav.seeds import TRAIN_HOUSE_SEEDS

    cfg = replace(LocalTrainConfig(), survey_places=6, dagger_problems_per_house=3, dagger_max_steps=6)
    planner = LocalPlanner.load()
    seed = TRAIN_HOUSE_SEEDS[0]
    samples, drives = on_policy_samples(seed, planner, cfg)
    n = len(samples["goal"])
    assert drives["problems"] == 3 and 0 <= drives["reached"] + drives["collisions"] <= 3
    assert 3 <= n <= 3 * 6  # the first state of every drive, at most one per step
    pcfg = planner.config
    assert samples["depth"].shape == (n, pcfg.depth_height, pcfg.depth_width)
    assert samples["sd"].shape[1:] == make_samples(seed, replace(cfg, samples_per_house=1), pcfg, 1)["sd"].shape[1:]
    assert np.all(np.linalg.norm(samples["goal"], axis=1) > 0.5)  # the straight last stretch is not planned
    grid = NavGrid(generate_house(seed))
    assert all(grid.is_traversable(p[:2]) for p in samples["pose"])  # drives stop where they would collide
    again, _ = on_policy_samples(seed, planner, cfg)
    assert np.array_equal(again["pose"], samples["pose"])
    other, _ = on_policy_samples(seed, planner, cfg, round_index=1)  # each round draws its own problems
    assert not np.array_equal(other["pose"][:1], samples["pose"][:1])


def test_a_dagger_round_adds_the_driven_states_and_retrains_reproducibly():
    cfg = replace(LocalTrainConfig(), train_houses=1, tune_houses=1, samples_per_house=12, survey_places=4, epochs=2,
                  batch_size=8, dagger_rounds=1, dagger_problems_per_house=2, dagger_max_steps=4)
    small = replace(LocalPlannerConfig(), channels=(4, 4, 4, 4))
    a = train_local_planner(cfg, small, weights_path=None, log_path=None, progress=False)
    b = train_local_planner(cfg, small, weights_path=None, log_path=None, progress=False)
    assert a["weights_sha256"] == b["weights_sha256"]
    (round_1,) = a["dagger"]
    assert round_1["drives"]["problems"] == 2 and 2 <= round_1["n_added"] <= 8
    assert a["n_train"] == 12 + round_1["n_added"] == round_1["n_train"]
    without = train_local_planner(replace(cfg, dagger_rounds=0), small, weights_path=None, log_path=None, progress=False)
    assert without["weights_sha256"] != a["weights_sha256"]
    # the round starts from exactly the network that zero rounds ship
    assert round_1["start_weights_sha256"] == without["weights_sha256"]


def test_astar_goes_round_a_box_it_sees():
    from lognav.scenes.model import SceneObject

    box = SceneObject(1, "cabinet", "r", np.array([3.0, 2.0, 0.0]), 0.0, np.array([0.6, 1.0, 0.9]))
    scene = box_room_scene(width=6.0, depth=4.0, objects=[box])
    cam = Camera(scene, CameraConfig(width=160, height=120))
    planner = ClassicalPlanner(cam.config.intrinsics)
    plan = planner.plan(cam.render(camera_pose(1.0, 2.0, 0.0)).depth, [4.0, 0.0])
    world = robot_to_world(plan.path, (1.0, 2.0), 0.0)
    assert np.linalg.norm(plan.path[-1] - [4.0, 0.0]) < 0.25
    # it steps aside of the face it sees (the box's back is occluded, unknown to one frame) and keeps
    # the robot's radius from the box's whole footprint, back corners included (with the old 0.02 m
    # margin over the radius the path passed 0.06 m from a back corner)
    at_face = np.abs(world[:, 0] - 2.7) < 0.18
    assert at_face.any() and np.all(np.abs(world[at_face, 1] - 2.0) > 0.5 + 0.15)
    outside_x = np.maximum(np.maximum(2.7 - world[:, 0], world[:, 0] - 3.3), 0.0)
    outside_y = np.maximum(np.maximum(1.5 - world[:, 1], world[:, 1] - 2.5), 0.0)
    assert np.hypot(outside_x, outside_y).min() > EMBODIMENT.radius
