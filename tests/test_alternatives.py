"""Alternatives of a text goal: the other instances an ObjectNav goal may be reached at."""

import numpy as np
import pytest

from lognav.encoders.text import text_tower
from lognav.memory.alternatives import AlternativesConfig, text_alternatives
from lognav.memory.query import GoalQuery
from test_query import Bundle, FixedField  # a field that returns given embeddings per point


@pytest.fixture(scope="module")
def two_chairs_and_a_bed():
    """Chairs around (0, 0) and (4, 0), a bed around (8, 0)."""
    text = text_tower()
    rng = np.random.default_rng(0)
    centres = ([0, 0, 0.5], [4, 0, 0.5], [8, 0, 0.5])
    points = np.concatenate([rng.normal(c, 0.1, (150, 3)) for c in centres]).astype(np.float32)
    e = text.encode_text(["a chair", "a chair", "a bed"])
    emb = np.repeat(e, 150, axis=0).astype(np.float32)
    return GoalQuery(Bundle(points, FixedField({"semantic": emb, "vision": emb})), text)


def test_the_other_chair_is_an_alternative_and_the_bed_is_not(two_chairs_and_a_bed):
    query = two_chairs_and_a_bed
    result = query.text("chair")
    assert result.found
    alternatives = text_alternatives(query, result, "chair")
    assert alternatives.shape == (1, 3)
    best_x, other_x = result.p_end[0], alternatives[0, 0]
    assert {round(best_x / 4), round(other_x / 4)} == {0, 1}  # one point per chair, not the bed's


def test_no_alternatives_when_disabled_or_not_found(two_chairs_and_a_bed):
    query = two_chairs_and_a_bed
    result = query.text("chair")
    assert text_alternatives(query, result, "chair", AlternativesConfig(max_alternatives=0)).shape == (0, 3)
    absent = query.text("a piano")
    assert not absent.found and text_alternatives(query, absent, "a piano").shape == (0, 3)


def test_points_of_one_object_are_one_place(two_chairs_and_a_bed):
    query = two_chairs_and_a_bed
    result = query.text("bed")
    # every other bed point lies within the separation of the best one: no alternative
    assert text_alternatives(query, result, "bed").shape == (0, 3)
