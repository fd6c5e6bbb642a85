"""Table exp_sim's library (lognav.eval.tables): configs, the summary and its intervals, the
markdown beside the paper's, resuming an interrupted run, and bad input."""

import json

import numpy as np
import pytest
from test_baselines import chair_room

from lognav.baselines import METHODS, EpisodeReport, execution_counts, register_method
from lognav.errors import UsageError
from lognav.eval.metrics import mean_interval, wilson_interval
from lognav.eval.tables import (PROFILES, SimTableConfig, cited_rows, records_key, run_sim_table, sim_table_config,
                                summary_rows, table_markdown)
from lognav.eval.harness import HarnessConfig
from lognav.sim.env import Stop


class StopAtOnce:
    """A method that stops where it starts (every episode fails unless it starts at the goal)."""

    calls = 0
    interrupt_at = None

    def __init__(self, context):
        pass

    def set_goal(self, goal):
        type(self).calls += 1
        if type(self).calls == type(self).interrupt_at:
            raise KeyboardInterrupt

    def reset(self, first):
        pass

    def act(self, last):
        return Stop("here")

    def report(self, log):
        return EpisodeReport("arrived", "stopped at once", None, None, execution_counts(0), 0.0)


@pytest.fixture
def stop_at_once():
    register_method("stop_at_once", StopAtOnce, tasks=("objectnav",), overwrite=True)
    StopAtOnce.calls, StopAtOnce.interrupt_at = 0, None
    yield StopAtOnce
    METHODS.pop("stop_at_once", None)


def test_wilson_and_normal_intervals_match_their_formulas():
    lo, hi = wilson_interval(8, 10)  # 8 of 10: the textbook 95% Wilson interval
    assert (lo, hi) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == pytest.approx(1.0) and wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)
    v = np.array([0.2, 0.4, 0.6, 0.8])
    lo, hi = mean_interval(v)
    assert (lo + hi) / 2 == pytest.approx(0.5) and hi - lo == pytest.approx(2 * 1.96 * v.std(ddof=1) / 2, rel=1e-3)
    assert mean_interval([0.3]) == (0.0, 1.0)


def test_configs_refuse_bad_input_with_what_to_give():
    with pytest.raises(UsageError, match="registered methods"):
        SimTableConfig(methods=("cow", "vlfmm"))
    with pytest.raises(UsageError, match="list of str"):
        SimTableConfig(methods="cow")
    with pytest.raises(UsageError, match="non-negative integer"):
        sim_table_config("smoke", episodes_per_task="4")
    with pytest.raises(UsageError, match="unknown table profile .fast.; choose one of smoke, default, full"):
        sim_table_config("fast")
    with pytest.raises(UsageError, match="unknown table settings"):
        sim_table_config("smoke", episodes=3)
    with pytest.raises(UsageError, match="has no houses"):
        SimTableConfig(procedural_seeds=(), n_procthor=0, home_seeds=())
    assert sim_table_config("smoke", methods=None, episodes_per_task=2).episodes_per_task == 2
    assert PROFILES["full"].episodes_per_task == 20 and PROFILES["default"].methods[-1] == "lognav"


def test_the_summary_pools_suites_and_the_markdown_sets_ours_beside_the_paper():
    records = [{"method": "cow", "task": "objectnav", "suite": s, "success": ok, "spl": spl}
               for s, ok, spl in (("procedural", True, 0.5), ("procedural", False, 0.0), ("homes", True, 0.9))]
    rows = summary_rows(records, ["cow"], ["objectnav"])
    pooled = next(r for r in rows if r["suite"] == "all")
    assert pooled["n"] == 3 and pooled["sr"] == pytest.approx(2 / 3, abs=1e-4)
    assert pooled["spl"] == pytest.approx(1.4 / 3, abs=1e-4) and pooled["spl"] <= pooled["sr"]
    assert {r["suite"] for r in rows} == {"procedural", "homes", "all"}
    md = table_markdown(rows + cited_rows(), ["cow"], ["objectnav"])
    assert "| CoW (`cow`) | 0.667 [0.21, 0.94] / 0.467" in md and "| 0.061 / 0.039 |" in md
    assert "| PSL (`psl`) | - | 0.424 / 0.192 |" in md  # a peer not run: the paper's row only
    assert all(r["cited"] and r["n"] is None for r in cited_rows())


def test_a_table_whose_methods_take_none_of_its_tasks_says_so(tmp_path):
    config = SimTableConfig(methods=("cow",), tasks=("instancenav_image",), episodes_per_task=1, workers=1)
    with pytest.raises(UsageError, match=r"none of the methods \['cow'\] takes any of the tasks"):
        run_sim_table(config, out_dir=tmp_path, cache_dir=tmp_path, progress=False, houses=[("mine", chair_room())])


def test_records_keys_differ_by_method_and_harness_and_are_stable():
    h = HarnessConfig(tasks=("objectnav",))
    assert records_key("cow", h) == records_key("cow", h) != records_key("esc", h)
    assert records_key("cow", h) != records_key("cow", HarnessConfig(tasks=("objectnav",), episodes_per_task=3))


def test_an_interrupted_table_resumes_without_rerunning_a_finished_episode(stop_at_once, tmp_path):
    config = SimTableConfig(methods=("stop_at_once",), tasks=("objectnav",), episodes_per_task=3, workers=1)
    houses = [("mine", chair_room())]
    stop_at_once.interrupt_at = 3
    with pytest.raises(KeyboardInterrupt):
        run_sim_table(config, out_dir=tmp_path / "out", cache_dir=tmp_path / "cache", progress=False, houses=houses)
    assert stop_at_once.calls == 3  # two finished before the interrupt
    stop_at_once.interrupt_at = None
    table = run_sim_table(config, out_dir=tmp_path / "out", cache_dir=tmp_path / "cache", progress=False, houses=houses)
    assert stop_at_once.calls == 4 and table["records"] == 3  # only the interrupted one ran again
    again = run_sim_table(config, out_dir=tmp_path / "out", cache_dir=tmp_path / "cache", progress=False, houses=houses)
    assert stop_at_once.calls == 4 and again["markdown"] == table["markdown"]  # nothing reran, the same table
    saved = json.loads((tmp_path / "out" / "tab_sim.json").read_text())
    assert saved["figures"]["stop_at_once_objectnav_n"] == 3 and saved["provenance"]["git_commit"]
    assert "1 mine" in table["caption"] and "ZSON and PSL" in table["caption"]
    episodes = (tmp_path / "out" / "tab_sim_episodes.csv").read_text().splitlines()
    assert len(episodes) == 4 and episodes[0].startswith("method,suite,scene,task,episode_id")


def test_distance_bins_split_episodes_by_their_shortest_length():
    from lognav.eval.tables import distance_rows, global_ablation_config

    records = [{"method": m, "shortest_length_m": d, "success": ok, "spl": spl}
               for m, d, ok, spl in (("a", 1.0, True, 0.9), ("a", 2.9, False, 0.0), ("a", 7.5, True, 0.5),
                                     ("a", 30.0, True, 0.4), ("b", 3.0, True, 1.0))]
    rows = distance_rows(records, ["a", "b"])
    got = {(r["method"], r["bin"]): (r["n"], r["sr"], r["spl"]) for r in rows}
    assert got == {("a", "0-3 m"): (2, 0.5, 0.45), ("a", "6-9 m"): (1, 1.0, 0.5), ("a", ">= 12 m"): (1, 1.0, 0.4),
                   ("b", "3-6 m"): (1, 1.0, 1.0)}
    assert global_ablation_config("smoke").methods == ("lognav", "lognav_no_global")
    with pytest.raises(UsageError, match="choose one of smoke, default, full"):
        global_ablation_config(3)
