"""The method registry, the one-harness episode loop and the first peer, CoW."""

from dataclasses import replace

import numpy as np
import pytest
from conftest import box_room_scene

from lognav.baselines import METHODS, Goal, HouseContext, available_methods, get_method, register_method
from lognav.baselines.cow import CowConfig, CowPolicy
from lognav.errors import UsageError
from lognav.eval.episodes import GoalGeometry
from lognav.eval.harness import FrameLimitEnv, HarnessConfig, method_tasks, run_episode, run_method
from lognav.eval.metrics import SUCCESS_DISTANCE
from lognav.eval.runner import read_records
from lognav.scenes.model import Door, Room, Scene, SceneObject, Wall
from lognav.scenes.navigability import NavGrid
from lognav.sim.camera import CameraConfig
from lognav.sim.env import Look, MoveTo
from lognav.sim.robot import Pose2D

CAMERA = CameraConfig(width=160, height=120)


def chair_room() -> Scene:
    """A 6 x 4 m box room with one chair facing the room's west half."""
    return box_room_scene(6.0, 4.0, [SceneObject(1, "chair", "r", [5.0, 2.0, 0.0], np.pi, [0.5, 0.5, 0.9])])


def two_rooms() -> Scene:
    """Rooms a = [0, 4] x [0, 4] and b = [4, 8] x [0, 4], one 0.9 m door at the north end of the wall
    between them (y 3.0-3.9); a bed in b's south-east corner, a table in a. From a's south half the
    bed is out of sight: the robot must find the door first."""
    outer = [(0, 0), (8, 0), (8, 4), (0, 4)]
    walls = [Wall(f"w{i}", outer[i], outer[(i + 1) % 4]) for i in range(4)]
    walls.append(Wall("mid", (4, 0), (4, 4), holes=[(3.0, 3.9, 0.0, 2.1)]))
    rooms = [Room("a", "living room", [(0, 0), (4, 0), (4, 4), (0, 4)]),
             Room("b", "bedroom", [(4, 0), (8, 0), (8, 4), (4, 4)])]
    doors = [Door("ab", (4.0, 3.45), 0.9, np.pi / 2, ("a", "b"), "mid")]
    objects = [SceneObject(1, "bed", "b", [6.9, 1.1, 0.0], np.pi / 2, [1.4, 1.9, 0.55]),
               SceneObject(2, "table", "a", [1.0, 3.2, 0.0], 0.0, [0.8, 0.5, 0.75])]
    return Scene("two_rooms", rooms, walls, doors, objects)


@pytest.fixture(scope="module")
def encoder():
    from lognav.encoders import load_encoder

    return load_encoder()


def _run_cow(scene, start, text, encoder, config=None):
    """One CoW episode, by default with CoW's default config (the shipped TUNE choice, threshold
    0.7, is stricter than these toy rooms' bed passes)."""
    grid = NavGrid(scene)
    env = FrameLimitEnv(scene, CAMERA, grid=grid)
    cow = get_method("cow").factory(HouseContext(scene.name, CAMERA, encoder, config=config or CowConfig()))
    report = run_episode(cow, env, Goal("objectnav", text, any_instance=True), start)
    distance = GoalGeometry(grid).distance(env.true_path[-1], [1])
    return cow, report, distance, env


# -- the registry -------------------------------------------------------------------------------------
def test_the_registry_names_its_methods_and_refuses_bad_names():
    assert {"cow", "lognav"} <= set(available_methods())
    assert get_method("cow").tasks == ("objectnav", "instancenav_text") and not get_method("cow").prior_map
    assert get_method("lognav").prior_map
    with pytest.raises(UsageError, match=r"unknown navigation method 'coww'.*registered methods: .*cow.*lognav"):
        get_method("coww")
    with pytest.raises(UsageError, match="already registered"):
        register_method("cow", lambda context: None)
    with pytest.raises(UsageError, match="unknown tasks"):
        register_method("some_peer", lambda context: None, tasks=("pointnav",))
    assert "some_peer" not in METHODS
    with pytest.raises(UsageError, match=r"'cow' does not take \['instancenav_image'\]"):
        method_tasks("cow", ["instancenav_image"])
    assert method_tasks("cow") == ("objectnav", "instancenav_text")


def test_the_harness_refuses_an_unknown_method_before_touching_anything(tmp_path):
    with pytest.raises(UsageError, match="registered methods: "):
        run_method("vlfm-typo", chair_room(), tmp_path / "r.jsonl")
    with pytest.raises(UsageError, match="does not take"):
        run_method("cow", chair_room(), tmp_path / "r.jsonl", HarnessConfig(tasks=("instancenav_image",)))
    assert not (tmp_path / "r.jsonl").exists()


def test_the_step_limit_counts_frames_and_ends_where_the_robot_stands():
    env = FrameLimitEnv(chair_room(), CAMERA, max_frames=2)
    env.reset(Pose2D(1.0, 2.0, 0.0))
    assert env.step(MoveTo((1.5, 2.0))).done is False  # moving is no frame
    assert env.step(Look()).observation is not None and env.step(Look()).observation is not None
    over = env.step(Look())
    assert over.done and over.why == "max_steps" and over.observation is None and env.frames == 2


# -- CoW ------------------------------------------------------------------------------------------------
def test_cow_reaches_a_goal_in_plain_view(encoder):
    cow, report, distance, env = _run_cow(chair_room(), Pose2D(1.0, 2.0, 0.0), "chair", encoder)
    assert report.outcome == "arrived" and report.failure is None, report.reason
    assert distance <= SUCCESS_DISTANCE
    assert cow.found_at_frame <= 2  # seen in the first frames, no exploring needed
    assert np.linalg.norm(np.asarray(report.p_end[:2]) - (5.0, 2.0)) < 0.5  # localised on the chair
    assert report.execution["steps"] == env.frames < 40


def test_cow_explores_to_a_goal_out_of_sight(encoder):
    cow, report, distance, env = _run_cow(two_rooms(), Pose2D(1.0, 0.8, np.pi), "bed", encoder)
    assert report.outcome == "arrived", report.reason
    assert distance <= SUCCESS_DISTANCE
    assert cow.found_at_frame > 13  # not during the first look round: it had to find the door
    assert report.p_end[0] > 4.0  # localised in the other room, not on the table
    assert env.frames < 200


def test_cow_gives_up_when_nothing_matches_and_starts_every_episode_without_a_map(encoder):
    scene = box_room_scene(4.0, 3.0, [SceneObject(1, "table", "r", [3.0, 1.5, 0.0], 0.0, [0.8, 0.5, 0.75])])
    cow, report, _, env = _run_cow(scene, Pose2D(1.0, 1.5, 0.0), "toilet", encoder)
    assert report.failure == "not_found" and report.p_end is None and env.frames < 100
    assert cow.occ.observed_area() > 5.0
    cow.set_goal(Goal("objectnav", "toilet"))
    cow.reset(env.reset(Pose2D(1.0, 1.5, 0.0)))
    assert cow.occ.observed_area() == 0.0 and cow.target is None and cow.n_frames == 0


def test_cow_reads_no_ground_truth_category(encoder):
    scene = chair_room()
    env = FrameLimitEnv(scene, CAMERA)
    env.reset(Pose2D(1.0, 2.0, 0.0))
    obs = env.step(Look()).observation
    cow = CowPolicy(encoder, CAMERA)
    cow.set_goal(Goal("objectnav", "chair"))
    conf, points = cow.detect(obs)
    blind = replace(obs, semantic=np.full_like(obs.semantic, -7), instance=np.where(obs.instance > 0, 99, 0))
    assert cow.detect(blind)[0] == pytest.approx(conf) and conf >= CowConfig().threshold
    with pytest.raises(ValueError, match="CoW takes text goals"):
        cow.set_goal(Goal("instancenav_image", image=np.zeros((64, 64, 3), np.uint8)))


# -- the harness --------------------------------------------------------------------------------------
def test_the_harness_writes_runner_records_and_resumes_without_rerunning(encoder, tmp_path, monkeypatch):
    scene = chair_room()
    path = tmp_path / "records.jsonl"
    cfg = HarnessConfig(tasks=("objectnav",), episodes_per_task=2)
    made = []
    spec = get_method("cow")
    monkeypatch.setitem(METHODS, "cow", replace(spec, factory=lambda context: made.append(1) or spec.factory(context)))
    first = run_method("cow", scene, path, cfg, encoder=encoder, progress=False)
    assert len(first) == 2 and len(made) == 1
    for r in first:
        assert r["method"] == "cow" and r["task"] == "objectnav" and 0 <= r["spl"] <= float(r["success"])
        assert {"distance_to_goal_m", "shortest_length_m", "path_length_m", "failure_cause", "spl_ring", "frames"} <= set(r)
    again = run_method("cow", scene, path, cfg, encoder=encoder, progress=False)
    assert again == first and len(made) == 1  # nothing run twice, the method not even made
    assert len(read_records(path)) == 2
    # one more episode per task: only the new one runs
    more = run_method("cow", scene, path, replace(cfg, episodes_per_task=3), encoder=encoder, progress=False)
    assert len(more) == 3 and more[:2] == first and len(made) == 2


def test_the_harness_step_limit_ends_a_peer_as_a_timeout(encoder, tmp_path):
    cfg = HarnessConfig(tasks=("objectnav",), episodes_per_task=1, max_steps=5)
    (record,) = run_method("cow", two_rooms(), tmp_path / "r.jsonl", cfg, encoder=encoder, progress=False)
    assert record["frames"] == 5 and record["control_steps"] == 5
    assert not record["success"] and record["failure_cause"] == "timeout" and record["spl"] == 0.0



@pytest.fixture(scope="module")
def tiny_bundle():
    from conftest import build_tiny_map

    return build_tiny_map()  # a chair at (6, 1.5) in a free 8 x 3 m map


def test_lognav_through_the_harness_writes_what_run_house_writes(encoder, tiny_bundle, tmp_path, monkeypatch):
    """LOG-Nav, registered as an episode runner, on a hand-made map (the exploration map stubbed):
    the harness hands it the prior map, the agent drives, and the record is ``run_house``'s."""
    from types import SimpleNamespace

    import lognav.eval.runner
    import lognav.pipeline
    from lognav.baselines.lognav_agent import LogNavConfig
    from lognav.eval.runner import RunnerConfig, run_house

    asked = []

    def stub_map_scene(scene, *args, **kwargs):
        asked.append(scene.name)
        return SimpleNamespace(bundle=tiny_bundle)

    monkeypatch.setattr(lognav.pipeline, "map_scene", stub_map_scene)
    monkeypatch.setattr(lognav.eval.runner, "map_scene", stub_map_scene)
    scene = box_room_scene(8.0, 3.0, [SceneObject(1, "chair", "r", [6.0, 1.5, 0.0], np.pi, [0.5, 0.5, 0.9])])
    cfg = HarnessConfig(tasks=("objectnav",), episodes_per_task=1)
    (record,) = run_method("lognav", scene, tmp_path / "h.jsonl", cfg, encoder=encoder,
                           method_config=LogNavConfig(planner="grid"), progress=False)
    assert asked == ["box"]
    assert record["method"] == "lognav" and record["outcome"] == "arrived", record["reason"]
    assert np.linalg.norm(np.asarray(record["p_end"][:2]) - (6.0, 1.5)) < 0.5  # the query found the chair
    assert record["frames"] == record["control_steps"] > 0 and record["planner_calls"]["grid"] > 0
    (theirs,) = run_house(scene, tmp_path / "r.jsonl", RunnerConfig(tasks=("objectnav",), episodes_per_task=1,
                                                                     planner="grid"), encoder=encoder, progress=False)
    timing = {"seconds", "step_ms_median"}
    assert set(record) - set(theirs) == {"method", "frames", "spl_grid", "shortest_length_grid_m"}
    # the harness scores SPL on the taut shortest length and keeps the runner's grid-based one
    assert record["spl_grid"] == theirs["spl"] and record["shortest_length_grid_m"] == theirs["shortest_length_m"]
    assert record["shortest_length_m"] <= theirs["shortest_length_m"] and record["spl"] <= theirs["spl"]
    taut = {"seconds", "step_ms_median", "spl", "shortest_length_m"}
    assert {k: v for k, v in record.items() if k in set(theirs) - taut} == {k: v for k, v in theirs.items()
                                                                            if k not in taut}


# -- LOG-Nav's ablations --------------------------------------------------------------------------------
def _with_entrance(bundle):
    """``bundle`` with G's two regions joined by an entrance at x = 4 (a doorway in a wall line):
    the full method routes through it, the no-global ablation must not."""
    import copy

    out = copy.copy(bundle)
    graph = copy.deepcopy(bundle.graph)
    for node, x0 in zip(graph["nodes"], (0.0, 4.0)):
        node["anchor"] = [x0 + 2.0, 1.5]
    graph["nodes"].append({"id": "entrance_0", "kind": "entrance", "entrance_kind": "door", "position": [4.0, 1.5],
                           "width": 1.0, "yaw": np.pi / 2, "regions": ["region_0", "region_1"]})
    graph["edges"] = [{"source": r, "target": "entrance_0", "kind": "region-entrance", "length": 2.0}
                      for r in ("region_0", "region_1")]
    out.graph = graph
    return out


@pytest.fixture
def stubbed_map(tiny_bundle, monkeypatch):
    """The exploration map stubbed by the hand-made one (with an entrance): no exploration runs."""
    from types import SimpleNamespace

    import lognav.pipeline

    bundle = _with_entrance(tiny_bundle)
    monkeypatch.setattr(lognav.pipeline, "map_scene", lambda scene, *a, **k: SimpleNamespace(bundle=bundle))
    return bundle


def _chair_box():
    return box_room_scene(8.0, 3.0, [SceneObject(1, "chair", "r", [6.0, 1.5, 0.0], np.pi, [0.5, 0.5, 0.9])])


def _run_variant(name, encoder, tmp_path, monkeypatch, method_config=None, task="objectnav"):
    """One episode of a registered LOG-Nav variant through the harness: (record, the runner made)."""
    made = []
    spec = get_method(name)
    monkeypatch.setitem(METHODS, name, replace(spec, factory=lambda context: made.append(spec.factory(context))
                                               or made[-1]))
    cfg = HarnessConfig(tasks=(task,), episodes_per_task=1)
    (record,) = run_method(name, _chair_box(), tmp_path / f"{name}.jsonl", cfg, encoder=encoder,
                           method_config=method_config, progress=False)
    return record, made[0]


def test_the_ablations_are_registered_as_replace_entries_of_one_config():
    from lognav import configs
    from lognav.baselines.lognav_agent import VARIANTS, LogNavConfig

    assert {"lognav", "lognav_no_global", "lognav_point_nav", "lognav_oracle", "lognav_llamacpp"} <= set(available_methods())
    assert configs.LOGNAV_METHOD_CONFIGS is VARIANTS and VARIANTS["lognav"] == LogNavConfig()
    assert VARIANTS["lognav_no_global"].plan.route == "direct" and VARIANTS["lognav_point_nav"].planner == "point"
    assert get_method("lognav_oracle").oracle and not get_method("lognav").oracle
    assert all(get_method(n).prior_map for n in VARIANTS)


def test_the_backend_is_a_name(tiny_bundle):
    from lognav.agent.backends import BackendError, RulesBackend
    from lognav.baselines.lognav_agent import VARIANTS, backend_for

    assert isinstance(backend_for(VARIANTS["lognav"]), RulesBackend)
    with pytest.raises(BackendError, match="unknown backend 'gpt9'"):
        backend_for(replace(VARIANTS["lognav"], backend="gpt9"))
    with pytest.raises(BackendError, match="needs a server URL"):
        backend_for(replace(VARIANTS["lognav"], backend="openai"))


def test_no_global_planning_plans_no_entrance(encoder, stubbed_map, tmp_path, monkeypatch):
    from lognav.baselines.lognav_agent import VARIANTS

    full, runner = _run_variant("lognav", encoder, tmp_path, monkeypatch, replace(VARIANTS["lognav"], planner="grid"))
    assert full["start"][0] < 4.0, "the episode must start in the other region for the test to mean anything"
    assert runner.last_result.plans[0]["entrances"] == ["entrance_0"] and runner.last_result.plans[0]["via"] == "graph"
    ablated, runner = _run_variant("lognav_no_global", encoder, tmp_path, monkeypatch)  # the learned planner
    assert ablated["method"] == "lognav_no_global" and ablated["start"] == full["start"]
    for plan in runner.last_result.plans:
        assert plan["entrances"] == [] and plan["via"] == "direct" and len(plan["waypoints"]) == 1
        assert plan["waypoints"][0] == plan["approach"]
    assert ablated["outcome"] == "arrived" and ablated["success"], ablated["reason"]  # open floor: no wall between
    assert ablated["planner_calls"].get("learned", 0) > 0


def test_point_navigation_and_the_oracle_goal_run_an_episode(encoder, stubbed_map, tmp_path, monkeypatch):
    point, runner = _run_variant("lognav_point_nav", encoder, tmp_path, monkeypatch)
    assert point["outcome"] == "arrived" and point["success"], point["reason"]
    assert set(point["planner_calls"]) == {"point"}
    oracle, runner = _run_variant("lognav_oracle", encoder, tmp_path, monkeypatch, task="instancenav_text")
    assert oracle["outcome"] == "arrived" and oracle["success"], oracle["reason"]
    assert np.allclose(oracle["p_end"][:2], (6.0, 1.5), atol=1e-6)  # the true goal point, no query
    assert runner._agent.query is None and 0 < oracle["spl"] <= oracle["spl_grid"] + 1e-4


def test_the_harness_shortest_length_is_the_straight_line_to_the_success_region_in_open_floor():
    import shapely

    from lognav.eval.episodes import make_episodes
    from lognav.eval.harness import taut_shortest_length

    scene = chair_room()
    grid = NavGrid(scene)
    geometry = GoalGeometry(grid)
    footprint = shapely.Polygon(scene.object(1).footprint())
    for ep in make_episodes(scene, "objectnav", 6, 0, grid=grid).episodes:
        taut = taut_shortest_length(ep, grid, geometry)
        straight = footprint.distance(shapely.Point(*ep.start[:2])) - SUCCESS_DISTANCE  # nothing in the way
        assert taut == pytest.approx(straight, abs=grid.resolution) and taut <= ep.shortest_length


def test_records_of_the_grid_spl_harness_are_rescored_not_rerun_and_a_torn_line_loses_nothing(encoder, tmp_path):
    import json

    path = tmp_path / "records.jsonl"
    cfg = HarnessConfig(tasks=("objectnav",), episodes_per_task=1)
    (first,) = run_method("cow", chair_room(), path, cfg, encoder=encoder, progress=False)
    old = {k: v for k, v in first.items() if k not in ("spl_grid", "shortest_length_grid_m")}
    old.update(spl=first["spl_grid"], shortest_length_m=first["shortest_length_grid_m"])  # as the first slice wrote it
    path.write_text(json.dumps(old) + "\n" + '{"method": "cow", "episode_id": "box:obj')  # and a torn write
    again = run_method("cow", chair_room(), path, replace(cfg, episodes_per_task=2), encoder=encoder, progress=False)
    assert again[0] == first  # rescored in place to what the harness writes now, not rerun
    assert len(again) == 2 and again[1]["episode_id"].endswith(":1") and "spl_grid" in again[1]
    assert len(read_records(path)) == 2
