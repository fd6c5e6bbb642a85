"""The robot tables' library (lognav.eval.robot_tables): drawing trials with obstacles on the
route, the rows as the paper prints them, and bad input."""

import numpy as np
import pytest

from lognav.errors import UsageError
from lognav.eval.robot_tables import REAL_ROWS, draw_trial, local_rows, real_rows, robot_table_config
from lognav.scenes.navigability import NavGrid
from lognav.scenes.procedural import generate_house


@pytest.fixture(scope="module")
def house():
    scene = generate_house(10000)
    return scene, NavGrid(scene)


@pytest.mark.parametrize("n_obstacles", [0, 1, 3])
def test_a_trial_puts_its_obstacles_on_the_route_and_leaves_a_way_round(house, n_obstacles):
    scene, grid = house
    trial = draw_trial(scene, grid, "chair", n_obstacles, np.random.default_rng([0, n_obstacles]), one_instance=False)
    assert trial is not None and len(trial.obstacles) == n_obstacles
    assert len(trial.changed.objects) == len(scene.objects) + n_obstacles
    a, b = trial.start.xy, trial.goal_xy
    assert np.isfinite(trial.changed_grid.geodesic_distance(a, b))
    # each box lies on the route it was placed on: the way round is never shorter
    before, after = grid.geodesic_distance(a, b), trial.changed_grid.geodesic_distance(a, b)
    assert after >= before - 1e-6
    assert grid.geodesic_distance(a, b) >= 5.0 - 1.0  # the start 5 m from the success region, b inside it
    again = draw_trial(scene, grid, "chair", n_obstacles, np.random.default_rng([0, n_obstacles]), one_instance=False)
    assert np.allclose(again.start.xy, a) and again.obstacles == trial.obstacles  # the same seed, the same trial


def test_a_category_the_house_lacks_draws_no_trial(house):
    scene, grid = house
    assert draw_trial(scene, grid, "gym equipment", 0, np.random.default_rng(0), one_instance=False) is None


def test_the_rows_count_successes_and_retries_as_the_paper_prints_them():
    records = [{"row": 0, "planner": "learned", "success": ok, "local_replans": lr, "global_replans": 0,
                "path_length_m": 10.0, "sim_time_s": t} for ok, lr, t in ((True, 0, 80.0), (False, 2, 120.0))]
    (row,) = real_rows(records)
    assert (row["target"], row["goal"], row["obstacles"]) == REAL_ROWS[0]
    assert row["sr"] == "1/2" and row["local_retries"] == "1/2" and row["global_retries"] == "0/2"
    assert row["sim_time_s"] == 100.0 and row["sr_lo"] < 0.5 < row["sr_hi"]
    ablation = [{"obstacles": 1, "planner": p, "success": ok, "sim_time_s": t}
                for p, ok, t in (("point", True, 50.0), ("point", False, 200.0), ("learned", True, 40.0))]
    one = local_rows(ablation)[1]
    assert one["without_local_planning_sr"] == "1/2" and one["without_local_planning_time_s"] == 50.0  # successes only
    assert one["lognav_sr"] == "1/1" and local_rows(ablation)[0]["lognav_sr"] is None


def test_robot_table_configs_refuse_bad_input():
    with pytest.raises(UsageError, match="choose one of smoke, default, full"):
        robot_table_config("robot")
    with pytest.raises(UsageError, match="positive integer"):
        robot_table_config("smoke", trials=0)
    with pytest.raises(UsageError, match="house seeds"):
        robot_table_config("smoke", houses="10000")
    with pytest.raises(UsageError, match="unknown robot table settings"):
        robot_table_config("smoke", obstacles=2)
    assert robot_table_config("default").trials == 10
