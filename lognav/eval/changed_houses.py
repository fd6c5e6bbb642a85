"""Houses changed after mapping: the map of the house as it was, and tasks whose true shortest path a
change (a box, a closed door: :mod:`lognav.scenes.changes`) now lies on.

Shared by the benchmarks of navigation after changes (``changes``, ``deployment``, ``agent``) and
the paper's robot tables (:mod:`lognav.eval.robot_tables`).

Usage::

    from lognav.eval.changed_houses import mapped_house, route_changes
    scene, mapped, graph, grid = mapped_house(10000, encoder)
    for a, b, changed, what, changed_grid, route in route_changes(scene, grid, rng, lambda k: "room", 4, 32):
        ...
"""

from __future__ import annotations

import numpy as np

from ..explore.config import ExplorationConfig
from ..memory.topology import TopoGraph
from ..pipeline import map_scene
from ..scenes.changes import block_route
from ..scenes.navigability import NavGrid
from ..scenes.procedural import generate_house


def pairs(grid: NavGrid, n: int, rng, min_distance: float = 5.0) -> list:
    """Up to ``n`` start/goal positions ``(a, b)`` (2,) [m], drawn with ``rng`` on the traversable
    floor, at least ``min_distance`` apart by the geodesic."""
    out, tries = [], 0
    while len(out) < n and tries < 100 * n:
        tries += 1
        a, b = grid.sample_positions(2, rng)
        d = grid.geodesic_distance(a, b)
        if np.isfinite(d) and d >= min_distance:
            out.append((a, b))
    return out


def mapped_house(house: int, encoder, exploration: ExplorationConfig | None = None, mapping=None):
    """A procedural EVAL house with its map (by default the query bench's: 320x240, exploration seed
    0; ``exploration`` and ``mapping`` configs otherwise), G and the true grid: ``(scene, mapped,
    graph, grid)``."""
    scene = generate_house(int(house))
    mapped = map_scene(scene, exploration or ExplorationConfig(width=320, height=240), mapping, encoder=encoder, seed=0,
                       progress=False)
    return scene, mapped, TopoGraph.from_dict(mapped.bundle.graph), NavGrid(scene)


def route_changes(scene, grid: NavGrid, rng, kind_of, n: int, n_pairs: int, need_route: bool = False):
    """Up to ``n`` tasks in the house changed on their way: ``(a, b, changed, what, changed_grid, route_exists)``.

    Start/goal pairs (:func:`pairs`, ``n_pairs`` drawn) get a change of kind ``kind_of(k)`` (k = tasks
    so far) on their true shortest path (:func:`~lognav.scenes.changes.block_route`); pairs with no
    place for it, with an end the change covers, or (``need_route``) with no way left, are skipped.
    """
    done = 0
    for a, b in pairs(grid, n_pairs, rng):
        if done >= n:
            return
        change = block_route(scene, grid, grid.shortest_path(a, b), kind_of(done), rng)
        if change is None:
            continue
        changed, what = change
        cgrid = NavGrid(changed)
        if not (cgrid.is_traversable(a) and cgrid.is_traversable(b)):
            continue
        route = bool(np.isfinite(cgrid.geodesic_distance(a, b)))
        if need_route and not route:
            continue
        done += 1
        yield a, b, changed, what, cgrid, route


__all__ = ["mapped_house", "pairs", "route_changes"]
