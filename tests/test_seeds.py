import pytest

from lognav import seeds


def test_ranges_are_disjoint_and_defaults_are_evaluation_houses():
    seeds.check_disjoint()
    assert all(seeds.split_of(s) == "eval" for s in seeds.DEFAULT_EVAL_HOUSES)
    assert seeds.split_of(seeds.TRAIN_HOUSE_SEEDS.start) == "train"
    assert seeds.split_of(seeds.TUNE_HOUSE_SEEDS.stop - 1) == "tune"
    assert seeds.split_of(-5) == "other"


def test_overlap_is_detected(monkeypatch):
    monkeypatch.setattr(seeds, "TUNE_HOUSE_SEEDS", range(8_000, 9_500))
    with pytest.raises(ValueError, match="train and tune overlap"):
        seeds.check_disjoint()
