"""Goals -> destinations: text, image or 3D-point queries against the map bundle.

Following the paper, a goal is encoded into the field's embedding space and a uniform sample of
observed points P* is scored by cosine similarity with the field's heads; the best point is
``p_end``. Scores are averaged over each point's neighbours within ``smooth_radius`` so a single
noisy point cannot win. The confidence is the best smoothed score.

"Not found" (a concept absent from the house, "a piano", must not return a random point): cosine
scores have no absolute scale -- a correct "potted plant" may score lower than an absent "a
guitar" scores on a shelf -- so a text goal is judged against a reference vocabulary (the
captions "a {category}" of the encoder's categories, plus wall and floor): the ``margin`` is the
goal's smoothed score at ``p_end`` minus the best competing caption's score there (captions that
paraphrase the goal, text cosine >= ``paraphrase_similarity``, do not compete). A goal that explains
its best point worse than some caption does by more than ``min_margin`` is not found; so is one
whose confidence is below ``min_confidence``. Both thresholds were chosen on tuning houses
(:data:`lognav.seeds.TUNE_HOUSE_SEEDS`). A 3D point goal is snapped to the nearest observed
traversable cell, or rejected.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..categories import OBJECT_CATEGORIES
from ..errors import LognavError


class QueryError(LognavError, ValueError):
    """A goal that cannot be turned into a destination (outside the map, nothing reachable near it)."""


@dataclass(frozen=True)
class QueryConfig:
    """Scoring of P* (weights of the heads, smoothing, the not-found threshold)."""

    text_weights: tuple = (("semantic", 0.5), ("vision", 0.5))
    """Heads and weights for text goals."""
    image_weights: tuple = (("vision", 0.4), ("instance", 0.6))
    """Heads and weights for image goals (instance falls back to vision when absent)."""
    smooth_radius: float = 0.25
    """Scores are averaged over neighbours within this radius [m]."""
    min_confidence: float = 0.0
    """Text goals whose best smoothed score is below this are 'not found'."""
    min_margin: float = 0.083
    """Text goals whose margin over the best competing caption at ``p_end`` is below this are
    'not found'. Chosen by ``lognav bench query --split tune`` on tuning houses 9000-9005
    (``paper_results/bench/query_tune.json``: the middle of the gap between absent concepts,
    margin <= -0.06, and correctly localised goals, >= 0.22; balanced accuracy 1.0)."""
    reference_captions: tuple = ()
    """The reference vocabulary; empty = "a {c}" for the package's object categories, a wall, a floor."""
    paraphrase_similarity: float = 0.7
    """Captions this close (text cosine) to the goal are paraphrases of it, not competitors."""
    min_confidence_image: float = 0.3
    """Image goals whose best smoothed score is below this are 'not found'. Not tuned (no absent
    image goals are benchmarked); ``lognav bench query`` reports how many correct image answers it
    rejects (``image_correct_but_not_found_rate``)."""
    snap_radius: float = 1.0
    """A 3D point goal is snapped to a traversable cell at most this far away [m]."""


@dataclass
class QueryResult:
    """The destination of a goal.

    Attributes
    ----------
    found : bool
    p_end : (3,) float, world frame [m], the best point (even when not found, for inspection)
    confidence : float
    scores : (n,) float, smoothed score of every point of P*
    message : str
    margin : float
        Text goals: the goal's score at ``p_end`` minus the best reference caption's (NaN otherwise).
    """

    found: bool
    p_end: np.ndarray
    confidence: float
    scores: np.ndarray
    message: str = ""
    margin: float = float("nan")


class GoalQuery:
    """Answers goals against one map bundle.

    Parameters
    ----------
    bundle : lognav.memory.bundle.MapBundle
    encoder : lognav.encoders.protocol.Encoder
        Must be the encoder whose space the bundle's field was trained in.
    config : QueryConfig
    """

    def __init__(self, bundle, encoder, config: QueryConfig | None = None):
        from scipy.spatial import cKDTree

        self.bundle, self.encoder = bundle, encoder
        self.config = config or QueryConfig()
        self.points = np.asarray(bundle.points, np.float32)
        self.embeddings = bundle.field.embed(self.points)
        self._tree = cKDTree(self.points)
        # neighbour averaging as one sparse matrix (built once, applied per query)
        pairs = self._tree.query_pairs(self.config.smooth_radius, output_type="ndarray")
        n = len(self.points)
        from scipy.sparse import coo_matrix

        rows = np.concatenate([pairs[:, 0], pairs[:, 1], np.arange(n)])
        cols = np.concatenate([pairs[:, 1], pairs[:, 0], np.arange(n)])
        adjacency = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsr()
        self._smoother = adjacency.multiply(1.0 / np.asarray(adjacency.sum(1))).tocsr()
        captions = self.config.reference_captions or _default_captions()
        self.reference_captions = tuple(captions)
        self._reference = np.asarray(encoder.encode_text(list(captions)), np.float32)

    def _smooth(self, raw: np.ndarray) -> np.ndarray:
        return self._smoother @ raw

    def _score(self, vectors: dict, weights) -> np.ndarray:
        total, norm = np.zeros(len(self.points)), 0.0
        for head, w in weights:
            if head not in self.embeddings or head not in vectors:
                head = "vision"
            total += w * (self.embeddings[head] @ vectors[head])
            norm += w
        return total / max(norm, 1e-9)

    def _result(self, raw: np.ndarray, threshold: float, what: str) -> QueryResult:
        scores = self._smooth(raw)
        best = int(np.argmax(scores))
        confidence = float(scores[best])
        found = confidence >= threshold
        msg = "" if found else f"{what}: not found (confidence {confidence:.2f} < {threshold:.2f})"
        return QueryResult(found, self.points[best].astype(float), confidence, scores, msg)

    def reference_scores(self, index: int) -> np.ndarray:
        """(k,) float: the smoothed text score of each reference caption at point ``index`` of P*."""
        row = self._smoother[index]  # the point's neighbours and their averaging weights
        total, norm = np.zeros(len(self._reference)), 0.0
        for head, w in self.config.text_weights:
            head = head if head in self.embeddings else "vision"
            total += w * (row.data @ (self.embeddings[head][row.indices] @ self._reference.T))
            norm += w
        return total / max(norm, 1e-9)

    def best_competitor(self, index: int, goal_vector: np.ndarray) -> tuple[int | None, float]:
        """(caption index, smoothed score) of the best reference caption at point ``index`` of P* that
        is not a paraphrase of the goal (text embedding ``goal_vector``); (None, -inf) if all are.
        A text goal's margin there is its own score minus this one (the not-found rule)."""
        reference = self.reference_scores(index)
        reference[self._reference @ goal_vector >= self.config.paraphrase_similarity] = -np.inf
        k = int(np.argmax(reference))
        return (k, float(reference[k])) if np.isfinite(reference[k]) else (None, float("-inf"))

    def text(self, goal: str) -> QueryResult:
        """A text goal ("chair", "the chair in the dining room")."""
        if not goal or not goal.strip():
            raise QueryError("empty text goal; give an object, optionally with its room ('the chair in the kitchen')")
        e = self.encoder.encode_text([goal])[0]
        vectors = {"semantic": e, "vision": e, "region": e}
        result = self._result(self._score(vectors, self.config.text_weights), self.config.min_confidence, repr(goal))
        k, competitor = self.best_competitor(int(np.argmax(result.scores)), e)
        if k is None:  # every caption paraphrases the goal
            result.margin = float("inf")
            return result
        result.margin = float(result.confidence - competitor)
        if result.found and result.margin < self.config.min_margin:
            result.found = False
            result.message = (f"{goal!r}: not found (its best point is better explained by "
                              f"{self.reference_captions[k]!r}: margin {result.margin:.2f} < {self.config.min_margin:.2f})")
        return result

    def image(self, rgb: np.ndarray) -> QueryResult:
        """An image goal: an (h, w, 3) uint8 view of the target."""
        rgb = np.asarray(rgb)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise QueryError(f"an image goal must be an (h, w, 3) uint8 RGB array, got {rgb.shape} {rgb.dtype}")
        vectors = {"vision": self.encoder.encode_image([rgb])[0]}
        inst_fn = getattr(self.encoder, "encode_image_instance", None)
        if inst_fn is not None and "instance" in self.embeddings:
            vectors["instance"] = inst_fn([rgb])[0]
        return self._result(self._score(vectors, self.config.image_weights), self.config.min_confidence_image, "image goal")

    def point(self, xyz) -> QueryResult:
        """A 3D point goal, snapped to the nearest observed traversable cell.

        Raises
        ------
        QueryError
            If the point lies outside the map or no traversable cell is within ``snap_radius``.
        """
        xyz = np.asarray(xyz, float).reshape(-1)
        if xyz.size not in (2, 3) or not np.all(np.isfinite(xyz)):
            raise QueryError(f"a point goal needs 2 or 3 finite coordinates [m], got {xyz.tolist()}")
        occ = self.bundle.occupancy
        cell = occ.to_cells(xyz[None, :2])[0]
        rows, cols = occ.shape
        if not (0 <= cell[0] < rows and 0 <= cell[1] < cols):
            lo = occ.origin
            hi = occ.origin + np.array([cols, rows]) * occ.resolution
            raise QueryError(f"point ({xyz[0]:.2f}, {xyz[1]:.2f}) m is outside the map "
                             f"(x {lo[0]:.2f}..{hi[0]:.2f}, y {lo[1]:.2f}..{hi[1]:.2f}); give a point inside the explored house")
        traversable = occ.traversable()
        free = np.argwhere(traversable)
        if len(free) == 0:
            raise QueryError("the map has no traversable cell")
        d = np.linalg.norm(free - cell, axis=1) * occ.resolution
        k = int(np.argmin(d))
        if d[k] > self.config.snap_radius:
            raise QueryError(f"point ({xyz[0]:.2f}, {xyz[1]:.2f}) m is {d[k]:.2f} m from the nearest reachable place "
                             f"(more than {self.config.snap_radius} m); it may be inside a wall or an unexplored area")
        xy = occ.to_world(free[k:k + 1])[0]
        z = xyz[2] if xyz.size == 3 else 0.0
        msg = "" if d[k] == 0 else f"snapped {d[k]:.2f} m to the nearest traversable point"
        return QueryResult(True, np.array([xy[0], xy[1], z]), 1.0, np.zeros(0), msg)


def _default_captions() -> tuple:

    return tuple(f"a {c}" for c in OBJECT_CATEGORIES) + ("a wall", "a floor")
