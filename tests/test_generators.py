"""Generators by name: the original ``rows`` stays the default and unchanged; ``homes`` is the realistic one."""

import pytest

from lognav.scenes.generators import GENERATORS, SPEC_PREFIX, generate, generator
from lognav.scenes.homes import generate_home
from lognav.scenes.procedural import generate_house


def test_generators_by_name():
    assert GENERATORS[0] == "rows" and set(SPEC_PREFIX) == set(GENERATORS)
    assert generator("rows") is generate_house and generator("homes") is generate_home
    assert generate(10001).to_dict() == generate_house(10001).to_dict()
    assert generate(10001, "homes", n_rooms=4).to_dict() == generate_home(10001, n_rooms=4).to_dict()
    with pytest.raises(ValueError, match="unknown house generator 'mansions'.*rows, homes"):
        generator("mansions")
