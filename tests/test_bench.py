"""The query and field-tuning benchmarks end to end at small parameters (one tuning house, 160x120,
a short field training); the figures themselves come from ``lognav bench query`` / ``field_tuning``."""

import json
from dataclasses import replace

import numpy as np
import pytest

from lognav.memory.field import FieldConfig
from lognav.memory.mapping import MappingConfig

HOUSE = 9001


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("bench_cache")


def test_query_bench_tune_split_chooses_a_threshold(cache, tmp_path):
    from lognav.bench.query import run

    mapping = MappingConfig(field=replace(FieldConfig(), steps=80))
    figures = run(out_dir=tmp_path, houses=[HOUSE], width=160, height=120, n_latency_points=5000, progress=False,
                  cache_dir=cache, split="tune", mapping=mapping)
    written = json.loads((tmp_path / "query_tune.json").read_text())
    assert written["objectnav_goals"] > 0 and written["absent_goals"] == 5
    for task in ("objectnav", "instancenav_text", "instancenav_image"):
        assert 0.0 <= figures[f"{task}_localization_rate"] <= 1.0
    assert np.isfinite(figures["chosen_min_margin"]) and 0.5 <= written["chosen"]["balanced_accuracy"] <= 1.0
    assert written["field_training"][f"procedural_{HOUSE}"]["steps"] == 80
    by_category = written["instancenav_text_by_category"]["procedural"]
    assert sum(v["n"] for v in by_category.values()) == written["instancenav_text_goals"]
    with pytest.raises(ValueError, match="tuning houses only"):
        run(out_dir=tmp_path, houses=[10000], split="tune")


def test_field_tuning_bench_compares_variants(cache, tmp_path):
    from lognav.bench.field_tuning import run

    figures = run(out_dir=tmp_path, houses=(HOUSE,), variants=("tiny",), width=160, height=120, progress=False,
                  cache_dir=cache)
    written = json.loads((tmp_path / "field_tuning.json").read_text())
    assert set(written["provenance"]["config"]["variants"]) == {"tiny"}
    assert 0.0 <= figures["tiny_objectnav_localization_rate"] <= 1.0
    assert written["runs"][0]["steps"] == 60
    with pytest.raises(ValueError, match="tuning houses only"):
        run(out_dir=tmp_path, houses=(10000,))
