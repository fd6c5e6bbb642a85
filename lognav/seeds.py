"""The one place where seed ranges are written down.

Training (image tower, local planner), tuning (thresholds, hyper-parameters) and evaluation use
disjoint ranges of procedural house seeds, so no evaluation house is ever seen while learning or
tuning. Tests assert the ranges are disjoint; library code asks this module for its seeds.
"""

from __future__ import annotations

TRAIN_HOUSE_SEEDS = range(1_000, 9_000)
"""Houses for training learned components."""
TUNE_HOUSE_SEEDS = range(9_000, 10_000)
"""Houses for choosing thresholds and hyper-parameters."""
EVAL_HOUSE_SEEDS = range(10_000, 11_000)
"""Houses for the paper tables; never trained or tuned on."""

DEFAULT_EVAL_HOUSES = tuple(EVAL_HOUSE_SEEDS[:10])
"""The built-in default procedural evaluation houses."""
EPISODE_SEED = 20_260
"""Base seed of episode sampling (start poses, goal choice)."""


def check_disjoint() -> None:
    """Raise if any two ranges overlap."""
    ranges = {"train": TRAIN_HOUSE_SEEDS, "tune": TUNE_HOUSE_SEEDS, "eval": EVAL_HOUSE_SEEDS}
    names = list(ranges)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            ra, rb = ranges[a], ranges[b]
            if max(ra.start, rb.start) < min(ra.stop, rb.stop):
                raise ValueError(f"seed ranges {a} and {b} overlap")


def split_of(seed: int) -> str:
    """Which split a house seed belongs to: 'train', 'tune', 'eval' or 'other'."""
    for name, r in (("train", TRAIN_HOUSE_SEEDS), ("tune", TUNE_HOUSE_SEEDS), ("eval", EVAL_HOUSE_SEEDS)):
        if seed in r:
            return name
    return "other"
