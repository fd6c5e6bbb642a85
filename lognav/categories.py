"""Vocabulary shared by scenes, encoders and evaluation.

The six ObjectNav goal categories follow habitat's MP3D ObjectNav setting as used by the paper
(chair, couch, potted plant, bed, toilet, tv); the remaining ones are extra vocabulary and
distractors. Structural classes (floor, wall, ...) get their own semantic ids below 10.
"""

from __future__ import annotations

GOAL_CATEGORIES: tuple[str, ...] = ("chair", "couch", "potted plant", "bed", "toilet", "tv")
"""The paper's six ObjectNav goal categories."""

EXTRA_CATEGORIES: tuple[str, ...] = ("sink", "table", "cabinet", "shelf")
"""Further object vocabulary: distractors and InstanceNav targets."""

OBJECT_CATEGORIES: tuple[str, ...] = GOAL_CATEGORIES + EXTRA_CATEGORIES

STRUCTURE_CLASSES: dict[str, int] = {"void": 0, "floor": 1, "wall": 2, "ceiling": 3, "door": 4}
"""Semantic ids of the non-object classes; ``void`` is what a ray that hits nothing returns."""

CATEGORY_OFFSET = 10
"""Semantic id of ``OBJECT_CATEGORIES[k]`` is ``CATEGORY_OFFSET + k``."""

ROOM_TYPES: tuple[str, ...] = (
    "bedroom", "bathroom", "kitchen", "living room", "dining room", "office", "hallway",
)
"""Room types of the procedural houses (MP3D-like); ProcTHOR uses a subset."""


class UnknownCategoryError(ValueError):
    """A category or room type name that is not in the vocabulary."""


def _check(name: str, vocabulary: tuple[str, ...], what: str) -> str:
    if name not in vocabulary:
        raise UnknownCategoryError(
            f"unknown {what} {name!r}; expected one of {', '.join(repr(v) for v in vocabulary)}"
        )
    return name


def check_category(name: str) -> str:
    """Return ``name`` if it is an object category, else raise :class:`UnknownCategoryError`."""
    return _check(name, OBJECT_CATEGORIES, "object category")


def check_goal_category(name: str) -> str:
    """Return ``name`` if it is one of the six ObjectNav goal categories."""
    return _check(name, GOAL_CATEGORIES, "ObjectNav goal category")


def check_room_type(name: str) -> str:
    """Return ``name`` if it is a known room type."""
    return _check(name, ROOM_TYPES, "room type")


def semantic_id(category: str) -> int:
    """Semantic id of an object category (``CATEGORY_OFFSET`` + its index)."""
    return CATEGORY_OFFSET + OBJECT_CATEGORIES.index(check_category(category))


def semantic_name(sem_id: int) -> str:
    """Inverse of :func:`semantic_id`, structure classes included."""
    for name, value in STRUCTURE_CLASSES.items():
        if value == sem_id:
            return name
    k = sem_id - CATEGORY_OFFSET
    if 0 <= k < len(OBJECT_CATEGORIES):
        return OBJECT_CATEGORIES[k]
    raise ValueError(f"semantic id {sem_id} names no class")
