"""What the map-as-you-go peers share beyond CoW: a semantic map of recognised objects and a
frontier choice that weighs travel against a semantic value.

L3MVN, ESC and VLFM all explore frontiers, as CoW does, and stop the same way (CoW's detector and
approach, :class:`lognav.baselines.cow.CowPolicy`); they differ in which frontier they go to next.
Here each is a :class:`SemanticFrontierPolicy` whose :meth:`~SemanticFrontierPolicy.frontier_value`
says how promising a frontier is, in [0, 1]; the frontier chosen minimises

    travel [m] - value_weight [m] * value

(the explorer's own travel cost; ``value_weight = 0`` is CoW's nearest frontier, a large one is
"the most promising frontier whatever the distance"). ESC combines the two in soft logic; L3MVN
and VLFM take the best-scored frontier and use distance only to break near-ties; the weight
covers all three and is chosen on TUNE houses.

The semantic map (:class:`SemanticMap`) is what the robot has recognised so far: every scored
segment of every frame whose best category caption explains it clearly enough (the towers as an
open-vocabulary detector: the same crops CoW scores, embedded once), kept as a world point, a
category and, from the image tower's room captions (``"a chair in the kitchen"``), a distribution
over room types. It starts empty every episode, like the occupancy map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..categories import OBJECT_CATEGORIES, REGION_TYPES
from ..encoders.crops import caption
from .cow import CowConfig, CowPolicy


@dataclass(frozen=True)
class SemanticFrontierConfig(CowConfig):
    """CoW's detector and approach, plus the semantic map and the frontier weighting."""

    value_weight: float = 4.0
    """Travel [m] a frontier's full value (1.0) is worth."""
    recognition_threshold: float = 0.5
    """A segment joins the semantic map when its best category caption's softmax share (at
    ``temperature``) reaches this."""
    merge_radius: float = 0.75
    """A recognition this close (planar) [m] to one of the same category already in the map is the
    same object."""
    keep_map: bool = False
    """Keep the occupancy and semantic maps from one episode to the next (Table ``additional_exp``:
    L3MVN and ESC keep theirs across the tasks in a house); a target recognised before is driven to
    without exploring first. False: every episode starts with no map (Table ``exp_sim``)."""


def _softmax(z: np.ndarray, temperature: float) -> np.ndarray:
    z = z / temperature
    z = z - z.max(axis=-1, keepdims=True)
    p = np.exp(z)
    return p / p.sum(axis=-1, keepdims=True)


class SemanticMap:
    """Objects recognised so far in one episode, with the room types their crops suggest.

    Parameters
    ----------
    encoder : lognav.encoders.Encoder
    config : SemanticFrontierConfig

    Attributes
    ----------
    xy : (n, 2) float, world frame [m]
        Each object's position (the running mean of its recognitions' point centroids).
    category : (n,) int
        Index into :data:`~lognav.categories.OBJECT_CATEGORIES`.
    confidence : (n,) float
        The best softmax share it was recognised with.
    rooms : (n, R) float
        Summed room-type distributions over :data:`~lognav.categories.REGION_TYPES` (rows sum to
        its number of recognitions).
    """

    def __init__(self, encoder, config: SemanticFrontierConfig, texts: "SemanticTexts | None" = None):
        self.config = config
        self.texts = texts or SemanticTexts(encoder)
        self.xy = np.zeros((0, 2))
        self.category = np.zeros(0, int)
        self.confidence = np.zeros(0)
        self.rooms = np.zeros((0, len(REGION_TYPES)))

    def __len__(self) -> int:
        return len(self.category)

    def add(self, segments: list, embeddings: np.ndarray, p_world, valid) -> None:
        """Fold one frame's scored segments in (the arguments of :meth:`CowPolicy.observe`)."""
        if not segments:
            return
        cat_p = _softmax(embeddings @ self.texts.categories.T, self.config.temperature)  # (n, K)
        best = cat_p.argmax(axis=1)
        for i, (mask, k) in enumerate(zip(segments, best)):
            share = float(cat_p[i, k])
            points = p_world[mask & valid]
            if share < self.config.recognition_threshold or not len(points):
                continue
            room_p = _softmax(self.texts.rooms[k] @ embeddings[i], self.config.temperature)  # (R,)
            self._merge(points[:, :2].mean(axis=0), int(k), share, room_p)

    def _merge(self, xy: np.ndarray, k: int, share: float, room_p: np.ndarray) -> None:
        same = np.flatnonzero(self.category == k)
        if len(same):
            d = np.linalg.norm(self.xy[same] - xy, axis=1)
            j = same[int(np.argmin(d))]
            if d.min() <= self.config.merge_radius:
                n = self.rooms[j].sum()
                self.xy[j] = (self.xy[j] * n + xy) / (n + 1)
                self.confidence[j] = max(self.confidence[j], share)
                self.rooms[j] += room_p
                return
        self.xy = np.vstack([self.xy, xy])
        self.category = np.r_[self.category, k]
        self.confidence = np.r_[self.confidence, share]
        self.rooms = np.vstack([self.rooms, room_p])

    def near(self, xy, radius: float) -> np.ndarray:
        """Indices of the objects within ``radius`` [m] (planar) of ``xy`` (2,) world frame [m]."""
        if not len(self):
            return np.zeros(0, int)
        return np.flatnonzero(np.linalg.norm(self.xy - np.asarray(xy, float), axis=1) <= radius)


class SemanticTexts:
    """The text-tower embeddings a semantic map compares crops with (computed once per house).

    Attributes
    ----------
    categories : (K, d) float32
        ``"a {category}"`` for each of :data:`~lognav.categories.OBJECT_CATEGORIES`.
    rooms : (K, R, d) float32
        ``"a {category} in the {room}"`` for each category and each of :data:`~lognav.categories.REGION_TYPES`.
    """

    def __init__(self, encoder):
        key = getattr(encoder, "name", None)
        cached = _TEXTS.get(key) if key is not None else None
        if cached is None:
            categories = encoder.encode_text([caption(c) for c in OBJECT_CATEGORIES]).astype(np.float32)
            rooms = encoder.encode_text([caption(c, r) for c in OBJECT_CATEGORIES for r in REGION_TYPES])
            cached = (categories, rooms.reshape(len(OBJECT_CATEGORIES), len(REGION_TYPES), -1).astype(np.float32))
            if key is not None:  # 506 captions: 7 s a house otherwise, the same every time
                _TEXTS[key] = cached
        self.categories, self.rooms = cached


_TEXTS: dict = {}
"""Encoder name -> (categories, rooms) embeddings, once per process."""


def goal_category(encoder, text: str, categories: np.ndarray, min_cos: float) -> int | None:
    """The object category a goal text names: the index of the category caption nearest it, when
    their text cosine reaches ``min_cos`` (``"the chair in the bedroom"`` names ``chair``)."""
    cos = categories @ encoder.encode_text([text])[0]
    k = int(np.argmax(cos))
    return k if cos[k] >= min_cos else None


def goal_room(text: str) -> int | None:
    """The room type a goal text names (the longest of :data:`~lognav.categories.REGION_TYPES` it
    contains after "in the"), or None."""
    text = text.lower()
    if " in the " not in text:
        return None
    tail = text.split(" in the ", 1)[1]
    found = [(len(r), i) for i, r in enumerate(REGION_TYPES) if r in tail]
    return max(found)[1] if found else None


class SemanticFrontierPolicy(CowPolicy):
    """CoW with a semantic map and a frontier value: the base of L3MVN, ESC and VLFM.

    Parameters
    ----------
    encoder : lognav.encoders.Encoder
    camera : CameraConfig
    config : SemanticFrontierConfig (or a subclass), optional
    """

    config_class = SemanticFrontierConfig

    def __init__(self, encoder, camera, config=None):
        config = config or self.config_class()
        self.texts = SemanticTexts(encoder)
        self.semantic = SemanticMap(encoder, config, self.texts)
        super().__init__(encoder, camera, config)

    def _new_episode(self) -> None:
        super()._new_episode()
        self.semantic = SemanticMap(self.encoder, self.cow, self.texts)
        self.frontier_values: list[float] = []  # the value of every frontier chosen, in order
        self.remembered = False  # the episode's target came from the kept semantic map

    def set_goal(self, goal) -> None:
        super().set_goal(goal)
        self.goal_k = goal_category(self.encoder, goal.text, self.texts.categories, self.cow.same_text_cos)

    _KEPT = ("occ", "semantic", "dead", "bumped", "bad_goals", "failed_targets")
    """What ``keep_map`` carries from one episode to the next (the explorer's map and its memory of
    frontiers given up on, the semantic map)."""

    def reset(self, first) -> None:
        kept = {k: getattr(self, k) for k in self._KEPT} if self.cow.keep_map and self.pose is not None else None
        super().reset(first)
        if kept is None:
            return
        for k, v in kept.items():
            setattr(self, k, v)
        # a target of the goal's category already on the semantic map, recognised as surely as the
        # stop rule asks of a detection (a weaker recognition would never have stopped the robot)
        if self.goal_k is not None and len(self.semantic):
            known = np.flatnonzero((self.semantic.category == self.goal_k) & (self.semantic.confidence >= self.cow.threshold))
            if len(known):
                j = known[np.argmin(np.linalg.norm(self.semantic.xy[known] - first.pose.xy, axis=1))]
                self.target = np.array([[self.semantic.xy[j, 0], self.semantic.xy[j, 1], 0.4]])
                self.target_confidence = float(self.semantic.confidence[j])
                self.remembered = True

    def detect(self, obs):
        conf, points = super().detect(obs)
        if self.remembered and conf < self.target_confidence:
            return 0.0, None  # a weaker detection does not replace what the kept map knows
        return conf, points

    def observe(self, obs, segments, embeddings, p_world, valid) -> None:
        self.semantic.add(segments, embeddings, p_world, valid)

    def frontier_value(self, goal) -> float:
        """How promising the frontier ``goal`` (a frontier candidate with ``target_xy``) is, in [0, 1]."""
        raise NotImplementedError

    def _policy_cost(self, goal) -> float:
        return goal.cost - self.cow.value_weight * float(self.frontier_value(goal))


__all__ = ["SemanticFrontierConfig", "SemanticFrontierPolicy", "SemanticMap", "SemanticTexts", "goal_category",
           "goal_room"]
