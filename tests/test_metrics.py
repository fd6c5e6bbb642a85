import numpy as np
import pytest

from lognav.eval.metrics import distance_to_goal, soft_spl, spl, success, success_rate


def test_spl_golden_values():
    # Anderson et al. 2018, Eq. 1 by hand: (1*5/5 + 1*4/8 + 0) / 3
    s = [1, 1, 0]
    l = [5.0, 4.0, 3.0]
    p = [5.0, 8.0, 2.0]
    assert spl(s, l, p) == pytest.approx((1.0 + 0.5 + 0.0) / 3)
    assert success_rate(s) == pytest.approx(2 / 3)


def test_spl_path_shorter_than_geodesic_is_capped_at_one():
    assert spl([1], [5.0], [4.0]) == pytest.approx(1.0)


def test_success_threshold_and_stop():
    assert success([0.99, 1.0, 1.01]).tolist() == [1.0, 1.0, 0.0]
    assert success([0.5, 0.5], stopped=[True, False]).tolist() == [1.0, 0.0]


def test_soft_spl_golden_and_distance():
    # progress 1 - 1/4 = 0.75, efficiency 3/6 = 0.5
    assert soft_spl([4.0], [1.0], [3.0], [6.0]) == pytest.approx(0.375)
    assert soft_spl([4.0], [8.0], [3.0], [6.0]) == pytest.approx(0.0)
    assert distance_to_goal([1.0, 3.0]) == pytest.approx(2.0)


def test_invariants_on_random_episodes():
    rng = np.random.default_rng(1)
    for _ in range(200):
        n = int(rng.integers(1, 30))
        l = rng.uniform(0, 10, n)
        p = l * rng.uniform(0.9, 3.0, n)
        d_final = rng.uniform(0, 3, n)
        s = success(d_final)
        value_spl, value_sr = spl(s, l, p), success_rate(s)
        assert 0.0 <= value_spl <= value_sr <= 1.0
        assert value_spl <= soft_spl(l + 1.0, np.where(s > 0, 0.0, d_final), l, p) + 1e-12


def test_bad_input():
    with pytest.raises(ValueError, match="one length"):
        spl([1, 0], [1.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="no episodes"):
        success_rate([])
    with pytest.raises(ValueError, match="non-negative"):
        spl([1], [-1.0], [1.0])
