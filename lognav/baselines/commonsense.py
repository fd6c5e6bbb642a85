"""Object-room and object-object co-occurrence learned from TRAIN houses: ESC's commonsense.

ESC (Zhou et al., ICML 2023) asks a language model how likely a target is near each object and in
each room type, and turns the answers into soft rules. Here the same two tables are counted on the
ground truth of TRAIN houses (:data:`lognav.seeds.TRAIN_HOUSE_SEEDS`, never an evaluation or tuning
house), a stand-in for the LLM's knowledge of homes:

* ``in_room[g, r]``: the share of rooms of type ``r`` that hold at least one ``g``;
* ``with_object[g, o]``: the share of rooms holding an ``o`` that also hold a ``g`` (``g != o``).

Both are Laplace-smoothed (``(count + 1) / (total + 2)``) so that a pair never seen is unlikely,
not impossible.

Rebuild the shipped table (``data/commonsense.json``, about 2.5 min on 2 cores)::

    python -m lognav.baselines.commonsense
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..categories import OBJECT_CATEGORIES, REGION_TYPES
from ..errors import UsageError
from ..io.atomic import atomic_write_text
from ..seeds import TRAIN_HOUSE_SEEDS

DATA_PATH = Path(__file__).resolve().parents[2] / "data" / "commonsense.json"
"""The shipped table."""

DEFAULT_HOUSES = {"rows": tuple(TRAIN_HOUSE_SEEDS[:100]), "homes": tuple(TRAIN_HOUSE_SEEDS[:100])}
"""Generator -> TRAIN seeds counted for the shipped table."""


@dataclass(frozen=True)
class Commonsense:
    """The two co-occurrence tables.

    Attributes
    ----------
    in_room : (K, R) float in (0, 1)
        Over :data:`~lognav.categories.OBJECT_CATEGORIES` x :data:`~lognav.categories.REGION_TYPES`.
    with_object : (K, K) float in (0, 1)
        ``with_object[g, o]``; the diagonal is 0 (an object is no evidence for itself here: seeing
        the target is detection, not commonsense).
    """

    in_room: np.ndarray
    with_object: np.ndarray


def count_cooccurrence(scenes) -> dict:
    """Room and object counts over ``scenes`` (iterable of :class:`lognav.scenes.model.Scene`).

    Returns
    -------
    dict
        ``rooms_of_type`` (R,), ``rooms_with`` (K,), ``in_room`` (K, R) counts, ``with_object`` (K, K)
        counts (rooms holding both), ``houses`` int; lists of ints.
    """
    K, R = len(OBJECT_CATEGORIES), len(REGION_TYPES)
    rooms_of_type, rooms_with = np.zeros(R, int), np.zeros(K, int)
    in_room, with_object = np.zeros((K, R), int), np.zeros((K, K), int)
    houses = 0
    for scene in scenes:
        houses += 1
        held = {room.room_id: set() for room in scene.rooms}
        for obj in scene.objects:
            if obj.room_id in held:
                held[obj.room_id].add(OBJECT_CATEGORIES.index(obj.category))
        for room in scene.rooms:
            r = REGION_TYPES.index(room.room_type)
            cats = sorted(held[room.room_id])
            rooms_of_type[r] += 1
            for g in cats:
                rooms_with[g] += 1
                in_room[g, r] += 1
                for o in cats:
                    with_object[g, o] += 1
    return {"rooms_of_type": rooms_of_type.tolist(), "rooms_with": rooms_with.tolist(), "in_room": in_room.tolist(),
            "with_object": with_object.tolist(), "houses": houses}


def tables(counts: dict) -> Commonsense:
    """The smoothed :class:`Commonsense` of :func:`count_cooccurrence`'s counts."""
    rooms_of_type = np.asarray(counts["rooms_of_type"], float)
    rooms_with = np.asarray(counts["rooms_with"], float)
    in_room = (np.asarray(counts["in_room"], float) + 1) / (rooms_of_type[None, :] + 2)
    with_object = (np.asarray(counts["with_object"], float) + 1) / (rooms_with[None, :] + 2)
    np.fill_diagonal(with_object, 0.0)
    return Commonsense(in_room, with_object)


def learn(houses: dict | None = None, progress: bool = True) -> dict:
    """Count the TRAIN houses ``houses`` (generator -> seeds; default :data:`DEFAULT_HOUSES`).

    Raises
    ------
    UsageError
        A seed outside the TRAIN range.
    """
    from ..scenes.generators import generate

    houses = houses or DEFAULT_HOUSES
    for gen, seeds in houses.items():
        bad = [s for s in seeds if s not in TRAIN_HOUSE_SEEDS]
        if bad:
            raise UsageError(f"commonsense is learned on TRAIN houses only; {gen} seeds {bad[:5]} are not in "
                             f"{TRAIN_HOUSE_SEEDS}")
    jobs = [(gen, s) for gen, seeds in houses.items() for s in seeds]
    t0 = time.perf_counter()
    counts = count_cooccurrence(generate(s, gen) for gen, s in tqdm(jobs, desc="commonsense", disable=not progress))
    return {"format": "lognav-commonsense", "version": 1, "categories": list(OBJECT_CATEGORIES),
            "room_types": list(REGION_TYPES), "houses": {g: [min(s), max(s), len(s)] for g, s in houses.items()},
            "seconds": round(time.perf_counter() - t0, 1), "counts": counts}


@lru_cache(maxsize=1)
def load(path: str | None = None) -> Commonsense:
    """The shipped table (``data/commonsense.json``), or the one at ``path``.

    Raises
    ------
    UsageError
        Missing file, or one made for another vocabulary.
    """
    p = Path(path) if path else DATA_PATH
    if not p.is_file():
        raise UsageError(f"no commonsense table at {p}; build it with `python -m lognav.baselines.commonsense`")
    data = json.loads(p.read_text())
    if data.get("categories") != list(OBJECT_CATEGORIES) or data.get("room_types") != list(REGION_TYPES):
        raise UsageError(f"{p} was counted for another vocabulary; rebuild it with "
                         "`python -m lognav.baselines.commonsense`")
    return tables(data["counts"])


def main(argv=None) -> int:
    out = Path(argv[0]) if argv else DATA_PATH
    atomic_write_text(out, json.dumps(learn(), indent=1) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))


__all__ = ["Commonsense", "DATA_PATH", "DEFAULT_HOUSES", "count_cooccurrence", "learn", "load", "tables"]
