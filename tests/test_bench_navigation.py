"""The navigation benchmark's house suites and per-suite figures (the episodes themselves are run by
``lognav bench navigation``; ``notebooks/02_navigation_episode.ipynb`` runs one in the tests)."""

import numpy as np
import pytest

from lognav.bench.navigation import _houses, suite_figures


def _record(house, task, success, spl, scene=None):
    return {"house": house, "scene": scene or house, "task": task, "success": success, "spl": spl, "path_length_m": 3.0, "local_replans": 0,
            "global_replans": 0, "collisions": 0, "failure_cause": None if success else "stuck"}


def test_suites_are_told_apart_by_house_name():
    records = [_record("procedural_10000", "objectnav", True, 0.8), _record("procthor_house_1", "objectnav", False, 0.0, scene="house_1"),
               _record("home_10000", "objectnav", True, 0.6), _record("home_10001", "objectnav", True, 0.4)]
    f = suite_figures("lognav", records)
    assert f["lognav_objectnav_sr"] == 0.75 and f["lognav_objectnav_n"] == 4
    assert f["lognav_procedural_objectnav_sr"] == 1.0 and f["lognav_procthor_objectnav_sr"] == 0.0
    assert f["lognav_homes_objectnav_sr"] == 1.0 and f["lognav_homes_objectnav_spl"] == pytest.approx(0.5)
    # a suite with no episodes has no figures (not zeros)
    assert not any(k.startswith("lognav_homes") for k in suite_figures("lognav", records[:2]))


def test_house_list_holds_each_suite():
    procthor = _houses((), 1)
    if procthor:  # the shipped houses' scenes are named by their files (house_0), not by the suite
        assert procthor[0][0] == "procthor_house_0" and procthor[0][1]().name == "house_0"
    names = [name for name, _ in _houses((10000,), 0, (10001,))]
    assert names == ["procedural_10000", "home_10001"]
    scene = dict(_houses((), 0, (10001,)))["home_10001"]()
    assert scene.name == "home_10001"


def test_episode_records_are_keyed_by_scene_content_and_tower_weights(tmp_path):
    from lognav.bench.navigation import _encoder_identity, scene_digest
    from lognav.encoders import load_encoder
    from lognav.scenes.generators import generate

    a = generate(10001, "homes")
    assert scene_digest(a) == scene_digest(generate(10001, "homes"))
    b = generate(10001, "homes")
    b.objects = b.objects[:-1]  # the same name, other content: other records
    assert b.name == a.name and scene_digest(b) != scene_digest(a)
    enc = load_encoder()
    ident = _encoder_identity(enc)
    assert ident["name"] == "lit-sbert" and len(ident["weights_sha256"]) == 64
    assert enc.weights_path is not None and enc.weights_path.exists()


def test_ring_spl_uses_the_ring_rules_own_shortest_length(small_house, small_grid):
    from types import SimpleNamespace

    from lognav.eval.episodes import GoalGeometry, make_episodes
    from lognav.eval.metrics import SUCCESS_DISTANCE
    from lognav.eval.runner import score_episode

    episode = make_episodes(small_house, "objectnav", 1, 0, grid=small_grid).episodes[0]
    ring = GoalGeometry(small_grid, rule="ring")
    shortest = ring.distance(episode.start[:2], episode.goal_instance_ids) - SUCCESS_DISTANCE
    execution = {"local_replans": 0, "global_replans": 0, "steps": 0, "troubles": {}, "planner_calls": {}, "step_ms_median": None}
    result = SimpleNamespace(p_end=None, failure=None, outcome="arrived", reason="", execution=execution, seconds=0.0)
    # a stop at a success position under both rules, after a 2 m out-and-back detour
    stop = next(p for p in episode.success_positions if ring.distance(p, episode.goal_instance_ids) <= SUCCESS_DISTANCE)
    start = np.asarray(episode.start[:2])
    env = SimpleNamespace(true_path=np.array([start, start + [1.0, 0.0], start, stop]), collisions=0)
    length = float(np.linalg.norm(np.diff(env.true_path, axis=0), axis=1).sum())
    assert length > shortest  # the ratio below is not trivially 1
    record = score_episode(episode, result, env, small_house, GoalGeometry(small_grid), ring)
    assert record["success_ring"]
    assert record["spl_ring"] == pytest.approx(shortest / max(length, shortest), abs=1e-3)
    assert "spl_ring" not in score_episode(episode, result, env, small_house, GoalGeometry(small_grid))
    f = suite_figures("v", [dict(record, house="procedural_1"), dict(record, house="procedural_2", spl_ring=0.0)])
    assert f["v_objectnav_spl_ring"] == pytest.approx(record["spl_ring"] / 2, abs=1e-4)
