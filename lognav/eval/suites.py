"""The benchmarks' house suites: procedural ``rows`` houses, shipped ProcTHOR houses, realistic homes."""

from __future__ import annotations

from typing import Callable, NamedTuple

from ..scenes.generators import generate
from ..scenes.procthor import load_procthor, procthor_houses


class House(NamedTuple):
    """One benchmark house, loaded on demand."""

    suite: str
    """``procedural``, ``procthor`` or ``homes`` (the figures' prefix)."""
    name: str
    """The scene's name (``procedural_10000``, ``procthor_house_1``, ``home_10000``)."""
    seed: int
    """Generator seed (0 for a ProcTHOR house): also seeds what a benchmark draws in the house."""
    load: Callable
    """``load() -> Scene``."""


def house_suites(seeds=(), n_procthor: int = 0, home_seeds=(), procthor_split: str = "eval") -> list[House]:
    """The procedural houses of ``seeds``, the first ``n_procthor`` ProcTHOR houses of
    ``procthor_split`` (``eval``: the shipped ten, ``procthor_house_<n>``; ``tune``: the tuning
    houses, ``procthor_tune_house_<seed>``; none when the folder is missing), then the realistic
    homes of ``home_seeds``, in that order."""
    out = [House("procedural", f"procedural_{s}", int(s), lambda s=s: generate(int(s), "rows")) for s in seeds]
    if n_procthor:
        try:
            paths = procthor_houses(procthor_split)[:n_procthor]
        except FileNotFoundError:
            paths = []
        prefix = "procthor_" if procthor_split == "eval" else "procthor_tune_"
        out += [House("procthor", f"{prefix}{p.stem}", 0, lambda p=p: load_procthor(p)) for p in paths]
    out += [House("homes", f"home_{s}", int(s), lambda s=s: generate(int(s), "homes")) for s in home_seeds]
    return out
