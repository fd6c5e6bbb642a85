"""One colour palette shared by every object category.

Colour must not give the category away (DESIGN.md): a chair, a bed, a toilet or a couch all draw
their colour from the same list, so a recogniser has to learn shape and context.
"""

from __future__ import annotations

import numpy as np

PALETTE: np.ndarray = np.array(
    [
        [0.80, 0.15, 0.15],  # red
        [0.55, 0.55, 0.58],  # grey
        [0.92, 0.92, 0.90],  # white
        [0.15, 0.15, 0.17],  # black
        [0.45, 0.30, 0.18],  # brown
        [0.20, 0.35, 0.70],  # blue
        [0.25, 0.55, 0.30],  # green
        [0.85, 0.70, 0.35],  # beige
        [0.55, 0.25, 0.55],  # purple
        [0.90, 0.55, 0.20],  # orange
    ]
)
"""(k, 3) float in [0, 1]: RGB colours any object may have."""


def draw_color(rng: np.random.Generator) -> np.ndarray:
    """A palette colour with a small brightness jitter; (3,) float in [0, 1]."""
    base = PALETTE[rng.integers(len(PALETTE))]
    return np.clip(base * rng.uniform(0.85, 1.1), 0.0, 1.0)
