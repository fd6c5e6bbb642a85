"""The benchmarks' house suites."""

from lognav.eval.suites import house_suites


def test_suites_in_order_with_names_and_seeds():
    houses = house_suites((10000,), 1, (10001,))
    assert [(h.suite, h.seed) for h in houses] == [("procedural", 10000), ("procthor", 0), ("homes", 10001)]
    assert houses[0].name == "procedural_10000" and houses[2].name == "home_10001"
    assert all(h.load().name == h.name for h in (houses[0], houses[2]))
    assert house_suites() == []
