"""Other places that answer a text goal almost as well as the best one (ObjectNav: any instance).

A text query (:meth:`lognav.memory.query.GoalQuery.text`) answers with its single best point. For
an ObjectNav goal ("a bed") every instance of the category counts, and the best-scoring one need
not be the nearest: the agent plans to each of the alternatives found here and goes to the
nearest. An alternative is a peak of the query's smoothed scores within ``gap`` of the best, at
least ``separation`` from the best and from each other (points closer are the same object), that
passes the query's own not-found rule (its margin over the best competing reference caption).
Nothing here changes which goals are found or not found.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AlternativesConfig:
    """Which peaks of a text query's scores are kept as alternatives."""

    gap: float = 0.2
    """A peak whose smoothed score is within this of the best one's may be an alternative. Chosen on
    tuning houses (rows 9000-9003, homes 9000-9002, 137 ObjectNav goals): every peak that passed
    the not-found rule lay on a goal instance for gaps up to 0.5, so the margin rule, not the gap,
    keeps wrong objects out; the gap bounds the work. Going to the nearest candidate raised the
    share of the shortest path kept (shortest / geodesic to the chosen place) from 0.81 to 0.87
    (rows) and 0.79 to 0.81 (homes) between gaps 0.05 and 0.2, and nothing beyond."""
    separation: float = 1.0
    """Peaks closer than this to a kept one are the same object [m]."""
    max_alternatives: int = 8
    """At most this many alternatives (besides the best point); each costs one global plan."""


def text_alternatives(query, result, goal: str, config: AlternativesConfig | None = None) -> np.ndarray:
    """Alternatives to ``result.p_end`` for the text goal ``goal``.

    Parameters
    ----------
    query : lognav.memory.query.GoalQuery
    result : lognav.memory.query.QueryResult
        ``query.text(goal)``; nothing is returned for a goal that was not found.
    goal : str
    config : AlternativesConfig

    Returns
    -------
    (k, 3) float, world frame [m]
        Best first; ``k <= config.max_alternatives``, 0 when the goal was not found.
    """
    cfg = config or AlternativesConfig()
    if not result.found or cfg.max_alternatives <= 0 or len(result.scores) == 0:
        return np.zeros((0, 3))
    scores = np.asarray(result.scores)
    goal_vector = np.asarray(query.encoder.encode_text([goal])[0], np.float32)
    best = int(np.argmax(scores))  # the query's own p_end (ties broken as it breaks them)
    order = np.argsort(-scores, kind="stable")
    order = order[(scores[order] >= scores[best] - cfg.gap) & (order != best)]
    points = query.points
    kept, out = [best], []
    for i in order:
        if np.min(np.linalg.norm(points[kept] - points[i], axis=1)) < cfg.separation:
            continue
        kept.append(int(i))  # a peak of its own, whatever its margin: its neighbours are its object
        _, competitor = query.best_competitor(int(i), goal_vector)
        if scores[i] - competitor >= query.config.min_margin:  # the query's own not-found rule
            out.append(points[i].astype(float))
            if len(out) >= cfg.max_alternatives:
                break
    return np.asarray(out, float).reshape(-1, 3)


__all__ = ["AlternativesConfig", "text_alternatives"]
