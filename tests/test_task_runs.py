"""Table additional_exp's library (lognav.eval.task_runs): chained starts, SPL@n, bad input; and
the peers that keep their maps across tasks."""

import numpy as np
import pytest
from test_baselines import CAMERA, two_rooms

from lognav.baselines import Goal, HouseContext, get_method
from lognav.baselines.esc import EscConfig
from lognav.errors import UsageError
from lognav.eval.episodes import GoalGeometry, make_episodes
from lognav.eval.harness import FrameLimitEnv, run_episode
from lognav.eval.metrics import SUCCESS_DISTANCE
from lognav.eval.task_runs import KEEPS_MAP, chained, spl_at, task_runs_config
from lognav.scenes.navigability import NavGrid
from lognav.sim.robot import Pose2D


def test_a_chained_start_measures_the_shortest_length_from_where_the_robot_stopped():
    scene = two_rooms()
    grid = NavGrid(scene)
    geometry = GoalGeometry(grid)
    ep = make_episodes(scene, "objectnav", 1, 0, grid=grid).episodes[0]
    moved = chained(ep, Pose2D(1.0, 1.0, 0.5), geometry)
    d = geometry.distance((1.0, 1.0), ep.goal_instance_ids)
    assert moved.start == [1.0, 1.0, 0.5] and moved.start_distance == pytest.approx(d, abs=1e-4)
    assert moved.shortest_length == pytest.approx(max(d - SUCCESS_DISTANCE, 0.0), abs=1e-4)
    assert moved.goal == ep.goal and chained(ep, Pose2D(-50.0, -50.0, 0.0), geometry) is None


def test_spl_at_n_is_the_mean_over_the_first_n_tasks_averaged_over_houses():
    records = [{"method": "esc", "house": h, "task_index": k, "spl": s, "success": s > 0}
               for h, spls in ((1, (0.2, 0.4, 0.6)), (2, (0.0, 0.0, 0.9))) for k, s in enumerate(spls)]
    (row,) = spl_at(records, ["esc"], (1, 3))
    assert row["spl@1"] == pytest.approx(0.1) and row["spl@3"] == pytest.approx((0.4 + 0.3) / 2)
    assert row["sr@1"] == pytest.approx(0.5) and row["keeps_map"] and row["houses"] == 2


def test_task_runs_configs_refuse_bad_input():
    with pytest.raises(UsageError, match="must lie in 1..n_tasks"):
        task_runs_config("smoke", checkpoints=(1, 10))
    with pytest.raises(UsageError, match="choose one of smoke, default, full"):
        task_runs_config("two hours")
    with pytest.raises(UsageError, match="registered methods"):
        task_runs_config("smoke", methods=("esc", "zson"))
    assert task_runs_config("default").checkpoints == (1, 10, 20, 30, 60)


@pytest.fixture(scope="module")
def encoder():
    from lognav.encoders import load_encoder

    return load_encoder()


def test_a_peer_that_keeps_its_map_drives_to_a_target_it_saw_in_an_earlier_task(encoder):
    assert set(KEEPS_MAP) == {"l3mvn", "esc"}
    scene = two_rooms()
    grid = NavGrid(scene)
    env = FrameLimitEnv(scene, CAMERA, grid=grid)
    frames = {}
    for keep in (False, True):  # threshold 0.7 (the search's choice): at 0.6 the bed passes for a table
        esc = get_method("esc").factory(HouseContext(scene.name, CAMERA, encoder, config=EscConfig(keep_map=keep, threshold=0.7)))
        first = run_episode(esc, env, Goal("objectnav", "bed", any_instance=True), Pose2D(1.0, 0.8, np.pi))
        assert first.outcome == "arrived"
        # the next task: the table in the first room, from where the robot stopped by the bed
        stop = env._current_pose()
        run_episode(esc, env, Goal("objectnav", "table", any_instance=True), stop)
        frames[keep] = env.frames
        assert GoalGeometry(grid).distance(env.true_path[-1], [2]) <= SUCCESS_DISTANCE
        assert (len(esc.semantic) > 0) and (esc.occ.observed_area() > 0)
    assert frames[True] < frames[False]  # remembered: no second look round the house
