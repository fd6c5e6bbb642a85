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


def test_query_bench_reports_the_homes_suite_under_its_prefix(cache, tmp_path):
    from lognav.bench.query import run

    mapping = MappingConfig(field=replace(FieldConfig(), steps=60))
    figures = run(out_dir=tmp_path, houses=[], width=160, height=120, n_latency_points=2000, progress=False,
                  cache_dir=cache, mapping=mapping, n_procthor=0, home_seeds=[10000])
    written = json.loads((tmp_path / "query.json").read_text())
    assert set(written["per_house"]) == {"home_10000"} and written["provenance"]["config"]["home_seeds"] == [10000]
    assert written["homes_objectnav_goals"] > 0 and written["homes_absent_goals"] == 5
    for task in ("objectnav", "instancenav_text", "instancenav_image"):
        assert 0.0 <= figures[f"homes_{task}_localization_rate"] <= 1.0
        assert f"{task}_localization_rate" not in figures  # no procedural house was queried
    assert set(written["instancenav_text_by_category"]) == {"homes"}
    with pytest.raises(ValueError, match="split='eval' only"):
        run(out_dir=tmp_path, houses=[HOUSE], split="tune", home_seeds=[10000])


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


def test_encoders_bench_reports_homes_and_unseen_categories(tmp_path, monkeypatch):
    from lognav.bench import encoders

    monkeypatch.setenv("LOGNAV_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(encoders, "DEFAULT_EVAL_HOUSES", (10000,))  # one rows house is enough here
    tiny = {"train_houses": 1, "tune_houses": 1, "eval_houses": 1, "epochs": 1}
    figures = encoders.run(out_dir=tmp_path, n_houses=1, n_homes=1, latency_repeats=1,
                           withheld=("picture", "towel"), withheld_overrides=tiny, cache_dir=tmp_path / "crops")
    written = json.loads((tmp_path / "encoders.json").read_text())
    assert written["n_houses"] == 1 and written["homes_n_houses"] == 1
    assert 0.0 <= figures["homes_zero_shot_accuracy"] <= 1.0 and figures["homes_n_crops"] > 0
    # pictures and towels hang in every home: the withheld tower is scored on them, beside chance
    assert figures["unseen_n_crops"] > 0
    assert figures["unseen_zero_shot_chance_among_withheld"] == 0.5
    assert figures["unseen_zero_shot_chance_all_captions"] == pytest.approx(1 / 22, abs=1e-4)
    assert 0.0 <= figures["unseen_zero_shot_accuracy_among_withheld"] <= 1.0
    tower = written["provenance"]["config"]["withheld_tower"]
    assert tower["config"]["withheld"] == ["picture", "towel"] and tower["config"]["epochs"] == 1
    # trained once: a second run reuses the cached tower
    cached = list((tmp_path / "cache" / "encoders" / "towers").glob("*.pt"))
    assert len(cached) == 1


def test_mapping_bench_times_both_generators(tmp_path):
    from lognav.bench.mapping import run

    figures = run(out_dir=tmp_path, room_counts=(2,), width=160, height=120, field_seconds=3.0, n_query_points=2000,
                  progress=False)
    written = json.loads((tmp_path / "mapping.json").read_text())
    assert written["provenance"]["config"]["generators"] == ["rows", "homes"]
    assert written["details"]["rooms2"]["scene"].startswith("procedural_")
    assert written["details"]["homes_rooms2"]["scene"].startswith("home_")
    for tag in ("rooms2", "homes_rooms2"):
        assert 0.5 < figures[f"{tag}_coverage"] <= 1.0 and figures[f"{tag}_explore_frames"] > 0
        assert figures[f"{tag}_map_total_s"] >= figures[f"{tag}_field_train_s"] > 0
    with pytest.raises(ValueError, match="'rows' and/or 'homes'"):
        run(out_dir=tmp_path, generators=("procthor",))
