"""Vocabulary shared by scenes, encoders and evaluation.

The six ObjectNav goal categories follow habitat's MP3D ObjectNav setting as used by the paper
(chair, couch, potted plant, bed, toilet, tv); the remaining ones are extra vocabulary and
distractors, together MP3D's 21 ObjectNav categories plus ``shelf``. Structural classes (floor, wall, ...) get their own semantic ids below 10.
"""

from __future__ import annotations

import re

GOAL_CATEGORIES: tuple[str, ...] = ("chair", "couch", "potted plant", "bed", "toilet", "tv")
"""The paper's six ObjectNav goal categories."""

EXTRA_CATEGORIES: tuple[str, ...] = ("sink", "table", "cabinet", "shelf")
"""Further object vocabulary: distractors and InstanceNav targets (the old procedural houses' four)."""

MP3D_EXTRA_CATEGORIES: tuple[str, ...] = (
    "picture", "cushion", "chest of drawers", "stool", "towel", "shower", "bathtub", "counter",
    "fireplace", "gym equipment", "seating", "clothes",
)
"""The rest of MP3D's 21 ObjectNav categories (habitat's ``mpcat40`` goal set: chair, table, picture,
cabinet, cushion, sofa, bed, chest_of_drawers, plant, sink, toilet, stool, towel, tv_monitor, shower,
bathtub, counter, fireplace, gym_equipment, seating, clothes); appended after the first ten so their
semantic ids keep their values. The old procedural generator (``rows``) never places them."""

OBJECT_CATEGORIES: tuple[str, ...] = GOAL_CATEGORIES + EXTRA_CATEGORIES + MP3D_EXTRA_CATEGORIES
"""Every object category a scene may hold."""

MP3D_CATEGORIES: dict[str, str] = {
    "chair": "chair", "table": "table", "picture": "picture", "cabinet": "cabinet", "cushion": "cushion",
    "sofa": "couch", "bed": "bed", "chest_of_drawers": "chest of drawers", "plant": "potted plant",
    "sink": "sink", "toilet": "toilet", "stool": "stool", "towel": "towel", "tv_monitor": "tv",
    "shower": "shower", "bathtub": "bathtub", "counter": "counter", "fireplace": "fireplace",
    "gym_equipment": "gym equipment", "seating": "seating", "clothes": "clothes",
}
"""MP3D's 21 ObjectNav category names -> ours (``sofa`` is ``couch``, ``plant`` ``potted plant``,
``tv_monitor`` ``tv``); ``shelf`` is ours only."""

CATEGORY_ALIASES: dict[str, str] = {
    **{k.replace("_", " "): v for k, v in MP3D_CATEGORIES.items() if k.replace("_", " ") != v},
    "tv monitor": "tv", "television": "tv", "monitor": "tv", "painting": "picture", "poster": "picture",
    "pillow": "cushion", "dresser": "chest of drawers", "drawers": "chest of drawers", "bath": "bathtub",
    "tub": "bathtub", "countertop": "counter", "worktop": "counter", "bench": "seating", "ottoman": "seating",
    "treadmill": "gym equipment", "bookshelf": "shelf", "shelving unit": "shelf", "houseplant": "potted plant",
}
"""Other names of object categories (:func:`object_category`)."""

STRUCTURE_CLASSES: dict[str, int] = {"void": 0, "floor": 1, "wall": 2, "ceiling": 3, "door": 4}
"""Semantic ids of the non-object classes; ``void`` is what a ray that hits nothing returns."""

CATEGORY_OFFSET = 10
"""Semantic id of ``OBJECT_CATEGORIES[k]`` is ``CATEGORY_OFFSET + k``."""

ROOM_TYPES: tuple[str, ...] = (
    "bedroom", "bathroom", "kitchen", "living room", "dining room", "office", "hallway",
)
"""The old procedural houses' seven room types, the first of :data:`REGION_TYPES`; the graph's
room typing predicts these from objects (and closets and separate toilets by size)."""

REGION_TYPES: tuple[str, ...] = ROOM_TYPES + (
    "toilet", "closet", "entryway", "family room", "garage", "laundry room", "utility room", "porch",
    "balcony", "stairs", "library", "tv room", "gym", "other room",
)
"""Room types a scene may use: Matterport3D's region categories that occur in homes (Chang et al.
2017, the ``region_segmentations`` labels; "entryway/foyer/lobby" is ``entryway``,
"familyroom/lounge" ``family room``, "laundryroom/mudroom" ``laundry room``,
"utilityroom/toolroom" ``utility room``, "porch/terrace/deck" ``porch``, "workout/gym/exercise"
``gym``, "tv" ``tv room``). :data:`ROOM_TYPES` is its first part."""

REGION_ALIASES: dict[str, str] = {
    "bath": "bathroom", "restroom": "bathroom", "wc": "toilet", "powder room": "toilet", "lavatory": "toilet",
    "walk in closet": "closet", "wardrobe": "closet", "pantry": "closet", "storage": "closet",
    "storage room": "closet", "foyer": "entryway", "lobby": "entryway", "entry": "entryway",
    "entrance": "entryway", "mudroom": "laundry room", "laundry": "laundry room", "laundryroom": "laundry room",
    "utility": "utility room", "utilityroom": "utility room", "toolroom": "utility room", "boiler room": "utility room",
    "lounge": "family room", "familyroom": "family room", "den": "family room", "terrace": "porch",
    "deck": "porch", "patio": "porch", "veranda": "porch", "staircase": "stairs", "stairwell": "stairs",
    "study": "office", "workroom": "office", "corridor": "hallway", "hall": "hallway", "passage": "hallway",
    "dining": "dining room", "diningroom": "dining room", "livingroom": "living room", "sitting room": "living room",
    "bed room": "bedroom", "guest room": "bedroom", "nursery": "bedroom", "workout": "gym", "exercise": "gym",
    "game room": "family room", "recreation": "family room", "media room": "tv room", "tv": "tv room",
    "other": "other room", "room": "other room",
}
"""Other names of region types (as floor plans and MP3D's compound labels write them) ->
:data:`REGION_TYPES` (:func:`region_type`)."""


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


def object_category(name: str) -> str:
    """The :data:`OBJECT_CATEGORIES` entry ``name`` means: case, ``_`` and ``-`` are ignored and
    MP3D's names ("sofa", "tv_monitor", "chest_of_drawers") and common others ("pillow",
    "dresser", "bench") are mapped (:data:`CATEGORY_ALIASES`).

    Raises
    ------
    UnknownCategoryError
        If the name is no object category; the message lists the accepted names.
    """
    key = re.sub(r"[\s_\-]+", " ", str(name).strip().lower())
    if key in OBJECT_CATEGORIES:
        return key
    if key in CATEGORY_ALIASES:
        return CATEGORY_ALIASES[key]
    raise UnknownCategoryError(
        f"unknown object category {name!r}; expected one of {', '.join(repr(v) for v in OBJECT_CATEGORIES)} "
        f"or another name of one ({', '.join(repr(v) for v in sorted(CATEGORY_ALIASES))})"
    )


def check_goal_category(name: str) -> str:
    """Return ``name`` if it is one of the six ObjectNav goal categories."""
    return _check(name, GOAL_CATEGORIES, "ObjectNav goal category")


def check_room_type(name: str) -> str:
    """Return ``name`` if it is a region type a scene may use (:data:`REGION_TYPES`)."""
    return _check(name, REGION_TYPES, "room type")


def region_type(name: str) -> str:
    """The :data:`REGION_TYPES` entry a floor plan's room label means.

    Case, ``_``, ``-`` and ``/`` are ignored and MP3D's compound labels ("laundryroom/mudroom")
    and common other names ("pantry", "foyer", "den") are mapped (:data:`REGION_ALIASES`).

    Raises
    ------
    UnknownCategoryError
        If the label names no region type; the message lists the accepted names.
    """
    key = re.sub(r"[\s_\-]+", " ", str(name).strip().lower())
    for part in [key] + key.split("/"):
        part = part.strip()
        if part in REGION_TYPES:
            return part
        if part in REGION_ALIASES:
            return REGION_ALIASES[part]
        squashed = part.replace(" ", "")
        for t in REGION_TYPES:
            if t.replace(" ", "") == squashed:
                return t
    raise UnknownCategoryError(
        f"unknown room type {name!r}; expected one of {', '.join(repr(v) for v in REGION_TYPES)} "
        f"or another name of one ({', '.join(repr(v) for v in sorted(REGION_ALIASES))})"
    )


def caption_room_type(region: str) -> str | None:
    """The room name the image tower's captions ("a towel in the toilet") use for ``region``:
    every :data:`REGION_TYPES` entry is its own (the tower is trained over all of them)."""
    return check_room_type(region)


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
