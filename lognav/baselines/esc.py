"""ESC: frontiers scored by soft commonsense rules over the objects and rooms seen near them.

Zhou, Zheng, Yu, Wang, Wang, Jiang, Chen, Li, Liu: "ESC: Exploration with Soft Commonsense
Constraints for Zero-shot Object Navigation", ICML 2023 (arXiv 2301.13166).

Core idea: ground objects and rooms in every view (GLIP), keep them on a semantic map, ask a
language model how often the target co-occurs with each object and lies in each room type, and let
Probabilistic Soft Logic combine those soft rules with distance into a score for each frontier;
go to the best one; stop at the detected target. It keeps its map across tasks in one house
(Table ``additional_exp``).

What differs here
-----------------
* Exploration, detection, stop and approach: CoW's (:mod:`lognav.baselines.cow`); objects on the
  :class:`~lognav.baselines.semantic_frontier.SemanticMap` (our towers as the detector), rooms from
  the same crops (the image tower's room captions, ``"a chair in the kitchen"``) in place of GLIP's
  room grounding.
* The commonsense: co-occurrence counted on TRAIN houses (:mod:`lognav.baselines.commonsense`) in
  place of the LLM's answers.
* The soft rules, one value per frontier: the largest of "the target is often with an object seen
  near it" (``with_object``) and "the target is often in the room type seen near it" (``in_room``,
  the nearby objects' room distributions averaged); for an instance goal naming a room ("the chair
  in the bedroom") the room rule is the nearby share of that room type. PSL's weighted rule
  combination with distance becomes travel minus ``value_weight`` times that value.
* Map kept across tasks (``tab_runs``): not yet; every episode starts afresh.
* Parameters (:class:`EscConfig`) chosen on TUNE houses (:mod:`lognav.baselines.tuning`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import HouseContext, commonsense
from .params import tuned_config
from .semantic_frontier import SemanticFrontierConfig, SemanticFrontierPolicy, goal_room

NAME = "esc"
TASKS = ("objectnav", "instancenav_text")
PRIOR_MAP = False
SUMMARY = "ESC (Zhou et al., ICML 2023): frontiers scored by soft commonsense over the objects and rooms seen near them"


@dataclass(frozen=True)
class EscConfig(SemanticFrontierConfig):
    """ESC's parameters (CoW's detector and approach, the semantic map, the frontier weighting)."""

    radius: float = 2.5
    """Objects (and the rooms they suggest) within this distance of a frontier's target count [m]."""
    room_weight: float = 1.0
    """Weight of the room rule against the object rule (1: equal)."""


class EscPolicy(SemanticFrontierPolicy):
    """ESC as a :class:`~lognav.baselines.NavigationPolicy`."""

    config_class = EscConfig

    def __init__(self, encoder, camera, config=None, knowledge: commonsense.Commonsense | None = None):
        super().__init__(encoder, camera, config)
        self.knowledge = knowledge or commonsense.load()

    def set_goal(self, goal) -> None:
        super().set_goal(goal)
        self.goal_r = None if goal.any_instance else goal_room(goal.text)

    def frontier_value(self, goal) -> float:
        near = self.semantic.near(goal.target_xy, self.cow.radius)
        if not len(near) or self.goal_k is None:
            return 0.0
        by_object = float(self.knowledge.with_object[self.goal_k, self.semantic.category[near]].max())
        rooms = self.semantic.rooms[near].sum(axis=0)
        rooms = rooms / max(rooms.sum(), 1e-9)  # (R,) the room types seen near the frontier
        if self.goal_r is not None:
            by_room = float(rooms[self.goal_r])
        else:
            by_room = float(rooms @ self.knowledge.in_room[self.goal_k])
        return max(by_object, self.cow.room_weight * by_room)


def make(context: HouseContext) -> EscPolicy:
    """The registry's factory (``context.config``: an :class:`EscConfig` or None)."""
    return EscPolicy(context.encoder, context.camera, context.config or tuned_config(NAME, EscConfig))


__all__ = ["EscConfig", "EscPolicy", "make"]
