"""L3MVN: frontiers scored by a language model's view of the objects seen near each.

Yu, Kasaei, Cao: "L3MVN: Leveraging Large Language Models for Visual Target Navigation", IROS
2023 (arXiv 2304.05501).

Core idea: build a semantic map from detections while exploring; for every frontier, collect the
categories detected near it and let a language model judge how likely the target lies that way
(its zero-shot variant scores a sentence naming them and the target by masked-LM likelihood); go to
the best frontier; once the target is detected, go to it. It keeps its semantic map across tasks in
one house (Table ``additional_exp``).

What differs here
-----------------
* Exploration, detection, stop and approach: CoW's (:mod:`lognav.baselines.cow`), on a live
  occupancy map that starts empty every episode; the semantic map is
  :class:`lognav.baselines.semantic_frontier.SemanticMap` (our towers as the detector).
* The language model: Sentence-BERT (our text tower, all-MiniLM-L6-v2) similarity of the goal text
  and each nearby category's caption, the highest of them; a frontier with nothing recognised near
  it gets the median similarity over all categories (neither promising nor not).
* The frontier chosen minimises travel minus ``value_weight`` times that score
  (:class:`~lognav.baselines.semantic_frontier.SemanticFrontierPolicy`), not the score alone.
* Fast-marching local planning: the explorer's own grid paths.
* Map kept across tasks (``tab_runs``): not yet; every episode starts afresh.
* Parameters (:class:`L3mvnConfig`) chosen on TUNE houses (:mod:`lognav.baselines.tuning`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import HouseContext
from .params import tuned_config
from .semantic_frontier import SemanticFrontierConfig, SemanticFrontierPolicy

NAME = "l3mvn"
TASKS = ("objectnav", "instancenav_text")
PRIOR_MAP = False
SUMMARY = "L3MVN (Yu et al., IROS 2023): frontiers scored by language-model relatedness of the objects seen near them"


@dataclass(frozen=True)
class L3mvnConfig(SemanticFrontierConfig):
    """L3MVN's parameters (CoW's detector and approach, the semantic map, the frontier weighting)."""

    radius: float = 2.5
    """Objects within this distance (planar) of a frontier's target point count as near it [m]."""


class L3mvnPolicy(SemanticFrontierPolicy):
    """L3MVN as a :class:`~lognav.baselines.NavigationPolicy`."""

    config_class = L3mvnConfig

    def set_goal(self, goal) -> None:
        super().set_goal(goal)
        # the "language model": each category's relatedness to the goal, once per episode
        self.relatedness = self.texts.categories @ self.encoder.encode_text([goal.text])[0]  # (K,)
        self.neutral = float(np.median(self.relatedness))

    def frontier_value(self, goal) -> float:
        near = self.semantic.near(goal.target_xy, self.cow.radius)
        if not len(near):
            return self.neutral
        return float(self.relatedness[self.semantic.category[near]].max())


def make(context: HouseContext) -> L3mvnPolicy:
    """The registry's factory (``context.config``: an :class:`L3mvnConfig` or None)."""
    return L3mvnPolicy(context.encoder, context.camera, context.config or tuned_config(NAME, L3mvnConfig))


__all__ = ["L3mvnConfig", "L3mvnPolicy", "make"]
