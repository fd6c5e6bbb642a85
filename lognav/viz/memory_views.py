"""Views of the scene memory: occupancy and exploration path, the topometric graph over it,
query heat maps, and the neural field's semantic point cloud in meshcat.
"""

from __future__ import annotations

import numpy as np

from ..categories import OBJECT_CATEGORIES
from ..memory.occupancy import FREE, OCCUPIED
from .meshcat_view import SceneViewer
from .topdown import CATEGORY_COLORS, ROOM_COLORS

ENTRANCE_COLOR = (0.5, 0.5, 0.5)
"""Entrance vertices are grey, as in the paper's figure."""


def _axes(ax, size=(7, 6)):
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    return fig.add_subplot(1, 1, 1)


def _extent(occupancy):
    rows, cols = occupancy.shape
    x0, y0 = occupancy.origin
    return [x0, x0 + cols * occupancy.resolution, y0, y0 + rows * occupancy.resolution]


def occupancy_image(occupancy) -> np.ndarray:
    """(rows, cols, 3) float: unknown grey, free white, occupied black."""
    g = occupancy.grid
    img = np.full(g.shape + (3,), 0.75)
    img[g == FREE] = 1.0
    img[g == OCCUPIED] = 0.1
    return img


def plot_occupancy(occupancy, path=None, ax=None, title: str = "observed occupancy"):
    """The observed occupancy with an optional robot path ((n, 2) float [m]); returns the Axes."""
    ax = _axes(ax)
    ax.imshow(occupancy_image(occupancy), origin="lower", extent=_extent(occupancy), interpolation="nearest", gid="occupancy")
    if path is not None and len(path) > 1:
        p = np.asarray(path)
        ax.plot(p[:, 0], p[:, 1], "-", color=(0.1, 0.3, 0.9), lw=1.2, gid="path")
        ax.plot(*p[0], "o", color=(0.1, 0.6, 0.1), gid="start")
    ax.set_aspect("equal")
    ax.set_title(title)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def plot_graph(graph, occupancy=None, ax=None, title: str = "topometric graph G"):
    """Regions (filled by predicted room type), entrance vertices (grey) and edges over the occupancy.

    Parameters
    ----------
    graph : lognav.memory.topology.TopoGraph
    occupancy : OccupancyMap, optional
    """
    from matplotlib.patches import Polygon as MplPolygon

    ax = _axes(ax)
    if occupancy is not None:
        ax.imshow(occupancy_image(occupancy), origin="lower", extent=_extent(occupancy), interpolation="nearest", alpha=0.6)
    g = graph.graph
    for rid in graph.region_ids:
        node = g.nodes[rid]
        poly = np.asarray(node["polygon"])
        if len(poly) >= 3:
            ax.add_patch(MplPolygon(poly, closed=True, facecolor=ROOM_COLORS.get(node.get("room_type"), (0.9, 0.9, 0.9)),
                                    edgecolor=(0.3, 0.3, 0.3), alpha=0.6, gid=f"region:{rid}"))
        a = graph.position(rid)
        ax.plot(*a, "o", color=(0.15, 0.15, 0.6), ms=7, gid=f"vertex:{rid}")
        ax.text(a[0], a[1] + 0.2, node.get("room_type", ""), fontsize=7, ha="center")
    for u, v in g.edges():
        pu, pv = graph.position(u), graph.position(v)
        ax.plot([pu[0], pv[0]], [pu[1], pv[1]], "-", color=(0.3, 0.3, 0.3), lw=1, gid=f"edge:{u}-{v}")
    for eid in graph.entrance_ids:
        p = graph.position(eid)
        ax.plot(*p, "o", color=ENTRANCE_COLOR, ms=8, mec="k", gid=f"vertex:{eid}")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_title(title)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def plot_query(points, scores, p_end=None, occupancy=None, ax=None, title: str = "query similarity"):
    """Top-down heat map of a query's scores over P*, with ``p_end`` starred.

    Parameters
    ----------
    points : (n, 3) float [m]
    scores : (n,) float
    p_end : (3,) float [m], optional
    """
    ax = _axes(ax)
    if occupancy is not None:
        ax.imshow(occupancy_image(occupancy), origin="lower", extent=_extent(occupancy), interpolation="nearest", alpha=0.5)
    order = np.argsort(scores)
    sc = ax.scatter(points[order, 0], points[order, 1], c=scores[order], s=3, cmap="inferno", gid="scores")
    ax.figure.colorbar(sc, ax=ax, label="cosine similarity")
    if p_end is not None:
        ax.plot(p_end[0], p_end[1], "*", color=(0.1, 0.8, 0.1), ms=18, mec="k", gid="p_end")
    ax.set_aspect("equal")
    ax.set_title(title)
    return ax


def semantic_colors(bundle, encoder, categories=OBJECT_CATEGORIES) -> tuple[np.ndarray, np.ndarray]:
    """Per point of P*: the best-matching category of the field's semantic head and its colour.

    Returns
    -------
    labels : (n,) int, index into ``categories`` (-1: closer to "a wall" / "the floor")
    colors : (n, 3) float in [0, 1]
    """
    sem = bundle.field.embed(np.asarray(bundle.points, np.float32))["semantic"]
    texts = [f"a {c}" for c in categories] + ["a wall", "the floor"]
    sim = sem @ encoder.encode_text(texts).T
    best = sim.argmax(1)
    labels = np.where(best < len(categories), best, -1)
    colors = np.tile([0.8, 0.8, 0.8], (len(labels), 1))
    for k, c in enumerate(categories):
        colors[labels == k] = CATEGORY_COLORS.get(c, (0.5, 0.5, 0.5))
    return labels, colors


def field_point_cloud_html(bundle, encoder, path, provenance: dict | None = None):
    """A self-contained meshcat page of P* coloured by the field's semantic head; returns the path."""

    _, colors = semantic_colors(bundle, encoder)
    with SceneViewer() as viewer:
        viewer.draw_points(bundle.points, colors, name="semantic")
        viewer.look_at_points(bundle.points)
        return viewer.save_static_html(path, provenance=provenance)
