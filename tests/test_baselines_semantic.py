"""The semantic-frontier peers: L3MVN, ESC and VLFM (their shared semantic map, their frontier
values, ESC's commonsense table) and each one's episodes in plain view and behind a door."""

from types import SimpleNamespace

import numpy as np
import pytest
from test_baselines import CAMERA, chair_room, two_rooms

from lognav.baselines import Goal, HouseContext, get_method
from lognav.baselines import commonsense
from lognav.baselines.esc import EscConfig, EscPolicy
from lognav.baselines.l3mvn import L3mvnConfig, L3mvnPolicy
from lognav.baselines.semantic_frontier import goal_room
from lognav.baselines.vlfm import VlfmConfig, VlfmPolicy
from lognav.categories import OBJECT_CATEGORIES, REGION_TYPES
from lognav.errors import UsageError
from lognav.eval.episodes import GoalGeometry
from lognav.eval.harness import FrameLimitEnv, run_episode
from lognav.eval.metrics import SUCCESS_DISTANCE
from lognav.scenes.model import Scene
from lognav.scenes.navigability import NavGrid
from lognav.sim.env import Look
from lognav.sim.robot import Pose2D

PEERS = ("l3mvn", "esc", "vlfm")
DEFAULTS = {"l3mvn": L3mvnConfig, "esc": EscConfig, "vlfm": VlfmConfig}


@pytest.fixture(scope="module")
def encoder():
    from lognav.encoders import load_encoder

    return load_encoder()


def _run(name, scene, start, text, encoder, instance=1):
    """One episode with the peer's default config (the shipped TUNE choice, threshold 0.7, is
    stricter than these toy rooms' bed passes: its crops score 0.6-0.7)."""
    grid = NavGrid(scene)
    env = FrameLimitEnv(scene, CAMERA, grid=grid)
    policy = get_method(name).factory(HouseContext(scene.name, CAMERA, encoder, config=DEFAULTS[name]()))
    report = run_episode(policy, env, Goal("objectnav", text, any_instance=True), start)
    return policy, report, GoalGeometry(grid).distance(env.true_path[-1], [instance]), env


def test_the_peers_are_registered_as_map_less_text_methods():
    for name in PEERS:
        spec = get_method(name)
        assert spec.tasks == ("objectnav", "instancenav_text") and not spec.prior_map and spec.summary


@pytest.mark.parametrize("name", PEERS)
def test_a_goal_in_plain_view_is_reached(name, encoder):
    policy, report, distance, env = _run(name, chair_room(), Pose2D(1.0, 2.0, 0.0), "chair", encoder)
    assert report.outcome == "arrived", report.reason
    assert distance <= SUCCESS_DISTANCE and policy.found_at_frame <= 2 and env.frames < 40


@pytest.mark.parametrize("name", PEERS)
def test_a_goal_behind_a_door_is_found_by_exploring(name, encoder):
    policy, report, distance, env = _run(name, two_rooms(), Pose2D(1.0, 0.8, np.pi), "bed", encoder)
    assert report.outcome == "arrived", report.reason
    assert distance <= SUCCESS_DISTANCE and report.p_end[0] > 4.0
    assert policy.found_at_frame > 13 and env.frames < 250
    # the table in the first room was recognised on the way: the semantic map is not empty
    assert "table" in [OBJECT_CATEGORIES[k] for k in policy.semantic.category]


def test_the_semantic_map_recognises_what_is_in_view_and_starts_empty_every_episode(encoder):
    scene = chair_room()
    env = FrameLimitEnv(scene, CAMERA)
    first = env.reset(Pose2D(1.0, 2.0, 0.0))
    policy = L3mvnPolicy(encoder, CAMERA)
    policy.set_goal(Goal("objectnav", "bed", any_instance=True))
    policy.detect(env.step(Look()).observation)
    assert [OBJECT_CATEGORIES[k] for k in policy.semantic.category] == ["chair"]
    assert np.linalg.norm(policy.semantic.xy[0] - (5.0, 2.0)) < 0.5
    policy.detect(env.step(Look()).observation)  # the same chair again: merged, not added
    assert len(policy.semantic) == 1 and policy.semantic.rooms[0].sum() == pytest.approx(2.0)
    policy.reset(first)
    assert len(policy.semantic) == 0


def test_l3mvn_prefers_the_frontier_near_related_objects(encoder):
    policy = L3mvnPolicy(encoder, CAMERA)
    policy.set_goal(Goal("objectnav", "toilet", any_instance=True))
    policy.semantic._merge(np.array([5.0, 0.0]), OBJECT_CATEGORIES.index("sink"), 0.9, np.ones(len(REGION_TYPES)))
    policy.semantic._merge(np.array([-5.0, 0.0]), OBJECT_CATEGORIES.index("gym equipment"), 0.9, np.ones(len(REGION_TYPES)))
    near_sink, near_gym, empty = (SimpleNamespace(target_xy=np.array(xy), cost=3.0) for xy in ([5, 1], [-5, 1], [0, 9]))
    assert policy.frontier_value(near_sink) > policy.frontier_value(empty) > policy.frontier_value(near_gym)
    assert policy._policy_cost(near_sink) < policy._policy_cost(near_gym)


def test_the_commonsense_table_is_counted_on_train_houses_and_knows_where_toilets_are(tmp_path):
    knowledge = commonsense.load()
    g, r = OBJECT_CATEGORIES.index, REGION_TYPES.index
    assert knowledge.in_room[g("toilet"), r("bathroom")] > 0.5 > knowledge.in_room[g("toilet"), r("kitchen")]
    assert knowledge.in_room[g("bed"), r("bedroom")] > 0.5 > knowledge.in_room[g("bed"), r("bathroom")]
    assert knowledge.with_object[g("toilet"), g("sink")] > knowledge.with_object[g("toilet"), g("couch")]
    assert np.all(np.diag(knowledge.with_object) == 0) and np.all((knowledge.in_room > 0) & (knowledge.in_room < 1))
    with pytest.raises(UsageError, match="TRAIN houses only"):
        commonsense.learn({"rows": [10_000]}, progress=False)
    # counting is what the table says: one house by hand
    small = commonsense.learn({"rows": [1_000]}, progress=False)["counts"]
    assert small["houses"] == 1 and sum(small["rooms_of_type"]) > 0
    assert np.all(np.asarray(small["in_room"]) <= np.asarray(small["rooms_of_type"])[None, :])


def test_esc_scores_frontiers_by_commonsense_and_by_the_room_the_goal_names(encoder):
    policy = EscPolicy(encoder, CAMERA)
    bath, bed = np.eye(len(REGION_TYPES))[REGION_TYPES.index("bathroom")], np.eye(len(REGION_TYPES))[0]
    policy.set_goal(Goal("objectnav", "toilet", any_instance=True))
    policy.semantic._merge(np.array([5.0, 0.0]), OBJECT_CATEGORIES.index("sink"), 0.9, bath)
    policy.semantic._merge(np.array([-5.0, 0.0]), OBJECT_CATEGORIES.index("bed"), 0.9, bed)
    east, west = SimpleNamespace(target_xy=np.array([5.0, 1.0])), SimpleNamespace(target_xy=np.array([-5.0, 1.0]))
    assert policy.frontier_value(east) > policy.frontier_value(west)
    policy.set_goal(Goal("instancenav_text", "the chair in the bedroom"))
    assert policy.goal_r == REGION_TYPES.index("bedroom")
    assert policy.frontier_value(west) > policy.frontier_value(east)
    assert goal_room("the tv in the living room") == REGION_TYPES.index("living room") and goal_room("tv") is None


def test_vlfm_paints_the_view_cone_with_falling_confidence_and_keeps_it_as_the_map_grows(encoder):
    scene = chair_room()
    env = FrameLimitEnv(scene, CAMERA)
    first = env.reset(Pose2D(1.0, 2.0, 0.0))
    policy = VlfmPolicy(encoder, CAMERA)
    policy.set_goal(Goal("objectnav", "chair", any_instance=True))
    policy.reset(first)
    obs = env.step(Look()).observation
    policy.occ.integrate(obs.depth, obs.intrinsics, obs.world_T_cam)
    conf_before = policy.detect(obs)[0]
    assert conf_before > 0.5
    policy._flush()
    occ = policy.occ
    ahead, behind, aside = (tuple(occ.to_cells(np.array([xy]))[0]) for xy in ([3.0, 2.0], [0.5, 2.0], [2.5, 3.4]))
    assert policy.confidence[ahead] > policy.confidence[aside] >= 0.0 and policy.confidence[behind] == 0.0
    assert policy.value[ahead] > 0.1  # the chair's cosine, painted where the camera looked
    value_ahead = policy.value[ahead]
    # the occupancy map grows west and south: the value stays on the same world cell
    occ._ensure(np.array([-4.0, -4.0]), np.array([1.0, 1.0]))
    policy._aligned()
    assert policy.value[tuple(occ.to_cells(np.array([[3.0, 2.0]]))[0])] == pytest.approx(value_ahead)
    assert policy.frontier_value(SimpleNamespace(target_xy=np.array([3.0, 2.0]))) >= value_ahead
