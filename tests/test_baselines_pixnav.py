"""The PixNav peer: registered, reaches a goal in sight and one behind a door, gives up on a goal
that is not there, and never reads a ground-truth category."""

from dataclasses import replace

import numpy as np
import pytest
from conftest import box_room_scene
from test_baselines import CAMERA, chair_room, two_rooms

from lognav.baselines import PEER_MODULES, Goal, HouseContext, NavigationPolicy, available_methods, get_method
from lognav.baselines.pixnav import PixNavConfig, PixNavPolicy, _obstacles
from lognav.errors import UsageError
from lognav.eval.episodes import GoalGeometry
from lognav.eval.harness import MAX_STEPS, FrameLimitEnv, HarnessConfig, method_tasks, run_episode, run_method
from lognav.eval.metrics import SUCCESS_DISTANCE
from lognav.scenes.model import SceneObject
from lognav.scenes.navigability import NavGrid
from lognav.sim.env import Look, SetHeading
from lognav.sim.robot import Pose2D


@pytest.fixture(scope="module")
def encoder():
    from lognav.encoders import load_encoder

    return load_encoder()


class BlindEnv(FrameLimitEnv):
    """Every frame's semantic image wiped and its instance ids relabelled (a bijection, 0 kept):
    masks stay masks, but no id means a category any more."""

    def step(self, action):
        result = super().step(action)
        if result.observation is not None:
            obs = result.observation
            ids = np.where(obs.instance > 0, (obs.instance * 7919 + 13) % 100_003, 0)
            result.observation = replace(obs, semantic=np.full_like(obs.semantic, -7),
                                         instance=ids.astype(obs.instance.dtype))
        return result


def _run(scene, start, text, encoder, config=None, env_class=FrameLimitEnv):
    grid = NavGrid(scene)
    env = env_class(scene, CAMERA, grid=grid)
    policy = get_method("pixnav").factory(HouseContext(scene.name, CAMERA, encoder, config=config))
    report = run_episode(policy, env, Goal("objectnav", text, any_instance=True), start)
    distance = GoalGeometry(grid).distance(env.true_path[-1], [1])
    return policy, report, distance, env


@pytest.fixture(scope="module")
def behind_the_door(encoder):
    """The bed of ``two_rooms`` from the south-west of the other room, facing away from the door."""
    return _run(two_rooms(), Pose2D(1.0, 0.8, np.pi), "bed", encoder)


def test_pixnav_is_registered_as_a_text_peer_without_a_prior_map(encoder, tmp_path):
    assert "pixnav" in PEER_MODULES and "pixnav" in available_methods()
    spec = get_method("pixnav")
    assert spec.tasks == ("objectnav", "instancenav_text") and not spec.prior_map and not spec.oracle
    assert "PixNav" in spec.summary
    with pytest.raises(UsageError, match=r"'pixnav' does not take \['instancenav_image'\]"):
        method_tasks("pixnav", ["instancenav_image"])
    policy = spec.factory(HouseContext("box", CAMERA, encoder))
    assert isinstance(policy, PixNavPolicy) and isinstance(policy, NavigationPolicy)
    with pytest.raises(ValueError, match="PixNav takes text goals"):
        policy.set_goal(Goal("instancenav_image", image=np.zeros((64, 64, 3), np.uint8)))
    # through the harness: a record like every method's
    cfg = HarnessConfig(tasks=("objectnav",), episodes_per_task=1)
    (record,) = run_method("pixnav", chair_room(), tmp_path / "r.jsonl", cfg, encoder=encoder, progress=False)
    assert record["method"] == "pixnav" and record["success"] and record["outcome"] == "arrived", record["reason"]
    assert record["frames"] == record["control_steps"] and record["planner_calls"]["pixel"] >= 1


def test_pixnav_reaches_a_goal_in_plain_view(encoder):
    policy, report, distance, env = _run(chair_room(), Pose2D(1.0, 2.0, 0.0), "chair", encoder)
    assert report.outcome == "arrived" and report.failure is None, report.reason
    assert distance <= SUCCESS_DISTANCE
    assert policy.found_at_frame == 1  # the first frame: no look round needed
    assert [p.kind for p in policy.plans] == ["target"]  # one pixel, the chair's
    assert np.linalg.norm(np.asarray(report.p_end[:2]) - (5.0, 2.0)) < 0.5  # localised on the chair
    assert report.execution["steps"] == env.frames <= 16  # 3 m at 0.25 m a frame, and the first look


def test_pixnav_finds_a_goal_out_of_sight_through_the_door(behind_the_door):
    policy, report, distance, env = behind_the_door
    assert report.outcome == "arrived", report.reason
    assert distance <= SUCCESS_DISTANCE
    first = policy.plans[0]
    assert first.kind == "explore" and first.frame <= PixNavConfig().panorama_frames
    assert first.p_world[0] > 4.0  # the planner sent it through the door, the far open floor
    assert policy.found_at_frame > PixNavConfig().panorama_frames  # not in the first look round
    assert report.p_end[0] > 4.0  # localised in the other room, not on the table
    assert env.frames < 120


def test_pixnav_gives_up_when_nothing_matches_and_reset_starts_afresh(encoder):
    scene = box_room_scene(4.0, 3.0, [SceneObject(1, "table", "r", [3.0, 1.5, 0.0], 0.0, [0.8, 0.5, 0.75])])
    start = Pose2D(1.0, 1.5, 0.0)
    policy, report, _, env = _run(scene, start, "toilet", encoder)
    assert report.outcome == "error" and report.failure in ("not_found", "timeout"), report.reason
    assert report.p_end is None and policy.target is None and env.frames <= MAX_STEPS
    assert len(policy.plans) >= 3 and all(p.kind == "explore" for p in policy.plans)
    goals = np.array([p.p_world for p in policy.plans])
    assert np.ptp(goals[:, 0]) > 1.5 and np.ptp(goals[:, 1]) > 1.0  # it went about the room, not back and forth
    # the next episode knows nothing of this one
    policy.set_goal(Goal("objectnav", "table", any_instance=True))
    first = env.reset(start)
    policy.reset(first)
    assert policy.plans == [] and policy.n_frames == 0 and policy.target is None and policy.found_at_frame is None
    assert len(policy.history) == 1 and policy.troubles == dict.fromkeys(policy.troubles, 0)
    action = policy.act(first)
    assert isinstance(action, Look)  # a fresh look round, not the last episode's skill


def test_pixnav_reads_no_ground_truth_category(encoder, behind_the_door):
    seen, seen_report, _, seen_env = behind_the_door
    blind, blind_report, distance, blind_env = _run(two_rooms(), Pose2D(1.0, 0.8, np.pi), "bed", encoder,
                                                    env_class=BlindEnv)
    assert blind_report.outcome == "arrived" and distance <= SUCCESS_DISTANCE
    # the same episode, frame for frame: ids are only masks to it
    assert blind_env.frames == seen_env.frames and np.array_equal(blind_env.true_path, seen_env.true_path)
    assert blind.found_at_frame == seen.found_at_frame and blind_report.p_end == seen_report.p_end


def test_the_look_ahead_sees_a_wall_nearer_than_the_depth_range():
    scene = box_room_scene(6.0, 4.0)
    env = FrameLimitEnv(scene, CAMERA)
    env.reset(Pose2D(0.45, 2.0, np.pi))  # the wall's face 0.4 m ahead: below the 0.5 m minimum depth
    obs = env.step(Look()).observation
    assert not (obs.depth[-20:] > 0).any()  # the sensor itself shows nothing down there
    d = _obstacles(obs, CAMERA) - (0.45, 2.0)
    ahead, side = -d[:, 0], d[:, 1]
    assert np.any((ahead > 0) & (ahead < 0.6) & (np.abs(side) < 0.23))  # the corridor is shut
    env.step(SetHeading(0.0))  # towards 5.5 m of open floor
    d = _obstacles(env.step(Look()).observation, CAMERA) - (0.45, 2.0)
    assert not np.any((d[:, 0] > 0) & (d[:, 0] < 2.0) & (np.abs(d[:, 1]) < 0.23))
