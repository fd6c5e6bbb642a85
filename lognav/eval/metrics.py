"""Navigation metrics: small pure functions, each citing its source and formula.

All take per-episode arrays and return the mean over episodes (floats in [0, 1] for SR, SPL and
SoftSPL). Invariant: ``0 <= SPL <= SR <= 1`` and ``SPL <= SoftSPL``.
"""

from __future__ import annotations

import numpy as np

SUCCESS_DISTANCE = 1.0
"""An episode succeeds when the agent stops within this geodesic distance of a goal instance [m]."""


def _arrays(*values):
    arrays = [np.asarray(v, dtype=float).reshape(-1) for v in values]
    n = {a.size for a in arrays}
    if len(n) != 1:
        raise ValueError(f"per-episode arrays must have one length, got {[a.size for a in arrays]}")
    if arrays[0].size == 0:
        raise ValueError("no episodes given")
    return arrays


def success(distance_to_goal, stopped=True, threshold: float = SUCCESS_DISTANCE) -> np.ndarray:
    """Per-episode success S_i: the agent called stop within ``threshold`` metres (geodesic) of a goal.

    ``S_i = 1[stopped_i and d_i <= threshold]`` (Anderson et al. 2018, arXiv 1807.06757, Sec. 4;
    habitat ObjectNav uses 0.1 m to view points around the object, we use 1.0 m to the object).
    """
    d = np.asarray(distance_to_goal, float).reshape(-1)
    stopped = np.broadcast_to(np.asarray(stopped, bool), d.shape)
    return (stopped & (d <= threshold)).astype(float)


def success_rate(successes) -> float:
    """SR = (1/N) sum_i S_i."""
    (s,) = _arrays(successes)
    return float(s.mean())


def spl(successes, shortest_lengths, path_lengths) -> float:
    """Success weighted by Path Length (Anderson et al. 2018, arXiv 1807.06757, Eq. 1).

    ``SPL = (1/N) sum_i S_i * l_i / max(p_i, l_i)``, with ``l_i`` the geodesic shortest path length
    from the start to the nearest success position and ``p_i`` the length of the path the agent took.
    An episode with ``l_i = 0`` (started in the success region) scores ``S_i``.
    """
    s, l, p = _arrays(successes, shortest_lengths, path_lengths)
    if np.any(l < 0) or np.any(p < 0):
        raise ValueError("path lengths must be non-negative")
    denom = np.maximum(p, l)
    ratio = np.where(denom > 0, l / np.where(denom > 0, denom, 1.0), 1.0)
    return float(np.mean(s * ratio))


def soft_spl(start_distances, final_distances, shortest_lengths, path_lengths) -> float:
    """SoftSPL (Datta et al. 2021, arXiv 2009.09908; habitat-lab ``SoftSPL``).

    ``SoftSPL = (1/N) sum_i (1 - d_T,i / d_0,i) * l_i / max(p_i, l_i)``, progress towards the goal
    instead of binary success: ``d_0`` and ``d_T`` are the geodesic distances to the goal at the
    start and at the end, clipped so that progress lies in [0, 1].
    """
    d0, dT, l, p = _arrays(start_distances, final_distances, shortest_lengths, path_lengths)
    progress = np.clip(1.0 - dT / np.where(d0 > 0, d0, 1.0), 0.0, 1.0)
    progress = np.where(d0 > 0, progress, 1.0)
    denom = np.maximum(p, l)
    ratio = np.where(denom > 0, l / np.where(denom > 0, denom, 1.0), 1.0)
    return float(np.mean(progress * ratio))


def distance_to_goal(final_distances) -> float:
    """Mean geodesic distance from where the agent stopped to the goal [m] (habitat ``DistanceToGoal``)."""
    (d,) = _arrays(final_distances)
    return float(d.mean())


Z_95 = 1.959963984540054
"""The standard normal's 97.5% quantile: two-sided 95% intervals."""


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of a success rate (Wilson 1927, JASA 22(158); Brown, Cai, DasGupta
    2001, Statist. Sci. 16(2), who recommend it for small ``n`` over the normal interval).

    ``(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`` with ``p = k / n``; ``(0, 1)`` for
    ``n = 0``.
    """
    k, n = int(successes), int(n)
    if n < 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= successes <= n, got {k} of {n}")
    if n == 0:
        return 0.0, 1.0
    p = k / n
    centre = p + z * z / (2 * n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    denom = 1 + z * z / n
    return float(max((centre - half) / denom, 0.0)), float(min((centre + half) / denom, 1.0))


def mean_interval(values, z: float = Z_95, bounds=(0.0, 1.0)) -> tuple[float, float]:
    """The normal (central-limit) interval of a mean, e.g. of per-episode SPL terms
    ``S_i l_i / max(p_i, l_i)``: ``mean -+ z s / sqrt(n)`` (``s`` the sample standard deviation),
    clipped to ``bounds``; the whole of ``bounds`` for fewer than two values."""
    v = np.asarray(values, float).reshape(-1)
    if v.size < 2:
        return float(bounds[0]), float(bounds[1])
    half = z * v.std(ddof=1) / np.sqrt(v.size)
    return float(max(v.mean() - half, bounds[0])), float(min(v.mean() + half, bounds[1]))
