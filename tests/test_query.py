"""Goal queries: scoring P*, smoothing, the not-found rule (margin over a reference vocabulary)."""

import numpy as np
import pytest

from lognav.encoders.text import text_tower
from lognav.memory.query import GoalQuery, QueryConfig, QueryError


class FixedField:
    """A field whose heads return given unit embeddings per point."""

    def __init__(self, embeddings):
        self.embeddings = embeddings

    def embed(self, points):
        return {k: v[: len(points)] for k, v in self.embeddings.items()}


class Bundle:
    def __init__(self, points, field):
        self.points, self.field, self.occupancy = points, field, None


@pytest.fixture(scope="module")
def two_objects():
    """A chair blob around (0, 0) and a bed blob around (5, 0): the field holds their captions."""
    text = text_tower()
    rng = np.random.default_rng(0)
    chair = rng.normal([0, 0, 0.5], 0.1, (200, 3))
    bed = rng.normal([5, 0, 0.5], 0.1, (200, 3))
    points = np.concatenate([chair, bed]).astype(np.float32)
    e = text.encode_text(["a chair", "a bed"])
    emb = np.repeat(e, 200, axis=0).astype(np.float32)
    return GoalQuery(Bundle(points, FixedField({"semantic": emb, "vision": emb})), text), text


def test_present_goals_are_found_at_their_object(two_objects):
    query, _ = two_objects
    for goal, x in (("chair", 0.0), ("a bed", 5.0)):
        r = query.text(goal)
        assert r.found, r.message
        assert abs(r.p_end[0] - x) < 0.5
        assert r.margin > -0.05
        assert r.scores.shape == (400,)


def test_absent_concept_is_not_found_and_says_why(two_objects):
    query, _ = two_objects
    r = query.text("a piano")
    assert not r.found
    assert r.margin < -0.1  # the best point is a chair or a bed: its caption explains it better
    assert "not found" in r.message and "margin" in r.message


def test_thresholds_are_configurable(two_objects):
    query, text = two_objects
    lenient = GoalQuery(query.bundle, text, QueryConfig(min_margin=-2.0))
    assert lenient.text("a piano").found
    strict = GoalQuery(query.bundle, text, QueryConfig(min_confidence=0.99))
    assert not strict.text("chair").found


def test_smoothing_averages_neighbours(two_objects):
    query, _ = two_objects
    raw = np.zeros(len(query.points))
    raw[0] = 1.0
    smooth = query._smooth(raw)
    assert smooth[0] < 1.0 and smooth.sum() == pytest.approx(raw.sum(), rel=0.5)
    assert np.all(smooth[200:] == 0)  # the bed blob is 5 m away


def test_empty_and_malformed_goals_are_rejected(two_objects):
    query, _ = two_objects
    with pytest.raises(QueryError, match="empty text goal"):
        query.text("  ")
    with pytest.raises(QueryError, match="uint8"):
        query.image(np.zeros((4, 4), np.float32))


def test_reference_scores_are_the_smoothed_caption_scores(two_objects):
    query, _ = two_objects
    dense = sum(w * query._smooth(query.embeddings[h] @ query._reference.T) for h, w in query.config.text_weights)
    dense /= sum(w for _, w in query.config.text_weights)
    for index in (0, 150, 399):
        assert np.allclose(query.reference_scores(index), dense[index], atol=1e-5)
