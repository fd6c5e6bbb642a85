"""Procedural house generators by name.

``rows`` (:func:`lognav.scenes.procedural.generate_house`) is the original generator: rectangular
rooms in rows along one hallway, seven room types. Every table committed before the realistic
homes existed was made with it, and it stays available unchanged so those tables can be
regenerated. ``homes`` (:func:`lognav.scenes.homes.generate_home`) draws houses like real ones:
closets, en-suites, open plan, L-shaped and rotated rooms, branching corridors, exterior doors and
windows, MP3D's region types. Seed ranges (:mod:`lognav.seeds`) are the same for both.
"""

from __future__ import annotations

from typing import Callable

from .model import Scene

GENERATORS: tuple[str, ...] = ("rows", "homes")
"""Names of the generators, the default first."""

SPEC_PREFIX: dict[str, str] = {"rows": "procedural", "homes": "homes"}
"""Scene spec prefix of each generator (``procedural:10000``, ``homes:10000``), as the CLI reads it."""


def generator(name: str) -> Callable[..., Scene]:
    """The generator function ``f(seed, n_rooms=None) -> Scene`` called ``name``.

    Raises
    ------
    ValueError
        If ``name`` is not one of :data:`GENERATORS`.
    """
    if name == "rows":
        from .procedural import generate_house

        return generate_house
    if name == "homes":
        from .homes import generate_home

        return generate_home
    raise ValueError(f"unknown house generator {name!r}; expected one of {', '.join(GENERATORS)}")


def generate(seed: int, name: str = "rows", n_rooms: int | None = None) -> Scene:
    """House ``seed`` of generator ``name`` (see :func:`generator`)."""
    return generator(name)(int(seed), n_rooms=n_rooms)
