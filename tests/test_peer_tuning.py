"""The peers' parameters: the search on TUNE houses (lognav.eval.peer_tuning) and applying its
choice (lognav.baselines.params)."""

import json

import pytest

from lognav.baselines.cow import CowConfig
from lognav.baselines.params import tuned_config, with_params
from lognav.baselines.pixnav import PixNavConfig
from lognav.errors import UsageError
from lognav.baselines.params import config_class
from lognav.eval.peer_tuning import SEARCH, SHARED_THRESHOLD, TUNE_HOUSES, score
from lognav.seeds import split_of


def test_parameters_are_set_by_name_nested_ones_by_dotted_name():
    assert with_params(CowConfig(), {"threshold": 0.7}).threshold == 0.7
    nested = with_params(PixNavConfig(), {"detector.threshold": 0.5, "give_up_frames": 20})
    assert nested.detector.threshold == 0.5 and nested.give_up_frames == 20 and PixNavConfig().detector.threshold == 0.6
    with pytest.raises(UsageError, match="no parameter 'thresold'"):
        with_params(CowConfig(), {"thresold": 0.7})


def test_a_peer_starts_from_the_chosen_parameters_and_defaults_without_a_choice(tmp_path):
    path = tmp_path / "peer_params.json"
    path.write_text(json.dumps({"methods": {"cow": {"chosen": {"threshold": 0.5}}}}))
    assert tuned_config("cow", CowConfig, path).threshold == 0.5
    assert tuned_config("esc", CowConfig, path) == CowConfig()
    assert tuned_config("cow", CowConfig, tmp_path / "missing.json") == CowConfig()


def test_the_search_runs_on_tune_houses_only_and_every_searched_name_exists():
    assert all(split_of(s) == "tune" for s in TUNE_HOUSES["procedural_seeds"] + TUNE_HOUSES["home_seeds"])
    for method, grid in SEARCH.items():
        config = config_class(method)()
        for name, values in grid.items():
            assert with_params(config, {name: values[0]}) == config  # the default is tried first
        if method in SHARED_THRESHOLD:
            with_params(config, {SHARED_THRESHOLD[method]: 0.5})


def test_the_score_weighs_every_task_the_same():
    records = [{"task": "objectnav", "spl": 1.0}] * 3 + [{"task": "instancenav_text", "spl": 0.0}]
    assert score(records) == pytest.approx(0.5) and score([]) == 0.0
