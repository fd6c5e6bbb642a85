"""Matplotlib views: a top-down map of a scene and the four images of one camera frame.

Everything here draws on :class:`matplotlib.figure.Figure` objects created directly (no pyplot, no
backend or rcParams changes), so it works under Agg, in notebooks and in tests alike.

Artist ids
----------
Artists carry a ``gid`` naming what they show, so callers and tests can find them:
``room:<room_id>`` (floor polygon), ``object:<instance_id>`` (footprint), ``goal:<instance_id>``
(highlight of a goal instance), ``walls`` (one line collection), ``doors`` (one marker set),
``navgrid`` (the traversable shading), ``start`` (the start-pose arrow), ``path`` (the agent path).
"""

from __future__ import annotations

import numpy as np

from ..categories import (
    CATEGORY_OFFSET,
    OBJECT_CATEGORIES,
    REGION_TYPES,
    STRUCTURE_CLASSES,
)
from ..io.atomic import atomic_write_bytes
from ..scenes.geometry import wall_boxes
from ..scenes.model import Scene

ROOM_COLORS: dict[str, tuple] = {
    "bedroom": (0.80, 0.87, 0.97),
    "bathroom": (0.80, 0.95, 0.95),
    "kitchen": (0.99, 0.92, 0.78),
    "living room": (0.88, 0.96, 0.82),
    "dining room": (0.98, 0.85, 0.85),
    "office": (0.90, 0.86, 0.97),
    "hallway": (0.92, 0.92, 0.92),
    "toilet": (0.72, 0.90, 0.92),
    "closet": (0.86, 0.80, 0.72),
    "entryway": (0.96, 0.96, 0.80),
    "family room": (0.80, 0.93, 0.78),
    "garage": (0.80, 0.80, 0.80),
    "laundry room": (0.78, 0.88, 0.98),
    "utility room": (0.85, 0.82, 0.78),
    "porch": (0.90, 0.97, 0.90),
    "balcony": (0.88, 0.97, 0.93),
    "stairs": (0.85, 0.85, 0.90),
    "library": (0.93, 0.88, 0.80),
    "tv room": (0.86, 0.92, 0.84),
    "gym": (0.95, 0.88, 0.93),
    "other room": (0.90, 0.90, 0.90),
}
"""Light fill colour per region type (RGB in [0, 1]); every :data:`lognav.categories.REGION_TYPES` entry."""

WALL_COLOR = (0.15, 0.15, 0.15)
DOOR_COLOR = (0.55, 0.33, 0.12)


def _category_color(k: int) -> tuple:
    """tab10 for the first ten categories (as always), tab20b's stronger half for the rest."""
    from matplotlib import colormaps

    if k < 10:
        return tuple(colormaps["tab10"](k)[:3])
    return tuple(colormaps["tab20b"](((k - 10) * 2) % 20)[:3])


CATEGORY_COLORS: dict[str, tuple] = {c: _category_color(k) for k, c in enumerate(OBJECT_CATEGORIES)}
"""Display colour per object category (RGB in [0, 1]); the same in maps and semantic images.

Display only: the rendered scene colours come from the shared palette and carry no category.
"""


def _new_axes(scene: Scene):
    from matplotlib.figure import Figure

    (x0, y0), (x1, y1) = scene.bounds()
    w, h = max(x1 - x0, 1.0), max(y1 - y0, 1.0)
    scale = 9.0 / max(w, h)
    fig = Figure(figsize=(max(w * scale, 4.0) + 2.5, max(h * scale, 4.0)))
    return fig.add_subplot()


def _wall_segments(scene: Scene) -> np.ndarray:
    """(n, 2, 2) float [m]: floor-level solid pieces of every wall (door holes left open)."""
    segments = []
    for wall in scene.walls:
        length = wall.length
        if length <= 1e-9:
            continue
        direction = (wall.end - wall.start) / length
        for a, b, bottom, _top in wall_boxes(wall):
            if bottom > 1e-6:  # a lintel above a door: the hole stays open in a top view
                continue
            segments.append([wall.start + direction * a, wall.start + direction * b])
    return np.asarray(segments, dtype=float).reshape(-1, 2, 2)


def _start_xy_yaw(start):
    if hasattr(start, "x") and hasattr(start, "yaw"):
        return float(start.x), float(start.y), float(start.yaw)
    s = np.asarray(start, dtype=float).reshape(-1)
    if s.size < 2:
        raise ValueError(f"start must be (x, y) or (x, y, yaw) [m, m, rad], got {s.tolist()}")
    return float(s[0]), float(s[1]), float(s[2]) if s.size > 2 else None


def plot_topdown(scene: Scene, grid=None, ax=None, path=None, start=None, goal_ids=None,
                 show_labels: bool = True):
    """Draw a top-down map of a scene.

    Parameters
    ----------
    scene : Scene
    grid : lognav.scenes.navigability.NavGrid, optional
        Shade its traversable cells (light green).
    ax : matplotlib.axes.Axes, optional
        Draw into it; a new :class:`~matplotlib.figure.Figure` is made otherwise.
    path : (n, 2) or (n, 3) float, world frame [m], optional
        Agent path drawn as a polyline (only ``x, y`` are used).
    start : (2,) or (3,) float or Pose2D, optional
        Start pose ``(x [m], y [m], yaw [rad])``: a marker and a heading arrow.
    goal_ids : iterable of int, optional
        Instance ids of goal objects, outlined in red with a star.
    show_labels : bool
        Write room types and object categories on the map and add a room-type legend.

    Returns
    -------
    matplotlib.axes.Axes
        World frame, x right, y up, equal aspect, metres; see the module docstring for the artist gids.
    """
    from matplotlib.collections import LineCollection
    from matplotlib.patches import FancyArrow, Patch
    from matplotlib.patches import Polygon as PolygonPatch

    if ax is None:
        ax = _new_axes(scene)
    goal_ids = {int(i) for i in (goal_ids or [])}

    for room in scene.rooms:
        ax.add_patch(PolygonPatch(room.polygon, closed=True, facecolor=ROOM_COLORS.get(room.room_type, (0.9, 0.9, 0.9)),
                                  edgecolor="none", zorder=1, gid=f"room:{room.room_id}"))
        if show_labels:
            c = room.centroid
            ax.text(c[0], c[1], room.room_type, ha="center", va="center", fontsize=9, color=(0.3, 0.3, 0.3),
                    style="italic", zorder=2, alpha=0.8)

    if grid is not None:
        rows, cols = grid.shape
        shade = np.zeros((rows, cols, 4))
        shade[grid.traversable] = (0.2, 0.7, 0.3, 0.28)
        extent = (grid.origin[0], grid.origin[0] + cols * grid.resolution,
                  grid.origin[1], grid.origin[1] + rows * grid.resolution)
        ax.imshow(shade, origin="lower", extent=extent, interpolation="nearest", zorder=1.5, gid="navgrid")

    segments = _wall_segments(scene)
    if len(segments):
        ax.add_collection(LineCollection(segments, colors=[WALL_COLOR], linewidths=3.0, capstyle="projecting",
                                         zorder=5, gid="walls"))

    if scene.doors:
        door_xy = np.array([d.position for d in scene.doors])
        ax.scatter(door_xy[:, 0], door_xy[:, 1], marker="s", s=30, color=DOOR_COLOR, edgecolors="white",
                   linewidths=0.8, zorder=6, gid="doors", label="door")

    # lower objects first, so that a tv on a table stays visible
    for obj in sorted(scene.objects, key=lambda o: (o.position[2], o.instance_id)):
        color = CATEGORY_COLORS[obj.category]
        fp = obj.footprint()
        z = 3 + min(obj.position[2], 1.5) * 0.1
        ax.add_patch(PolygonPatch(fp, closed=True, facecolor=(*color, 0.75), edgecolor=color, linewidth=0.8,
                                  zorder=z, gid=f"object:{obj.instance_id}"))
        if show_labels:
            c = fp.mean(0)
            ax.text(c[0], c[1], obj.category, ha="center", va="center", fontsize=6, zorder=7,
                    bbox=dict(boxstyle="round,pad=0.1", facecolor="white", edgecolor="none", alpha=0.6))
        if obj.instance_id in goal_ids:
            ax.add_patch(PolygonPatch(fp, closed=True, facecolor="none", edgecolor="red", linewidth=2.5,
                                      zorder=8, gid=f"goal:{obj.instance_id}"))
            c = fp.mean(0)
            ax.plot([c[0]], [c[1]], marker="*", markersize=14, color="red", markeredgecolor="white", zorder=9)

    if path is not None:
        p = np.asarray(path, dtype=float)
        if p.ndim != 2 or p.shape[1] < 2:
            raise ValueError(f"path must be (n, 2) or (n, 3) [m], got shape {p.shape}")
        ax.plot(p[:, 0], p[:, 1], "-", color=(0.1, 0.3, 0.9), linewidth=2.0, zorder=10, gid="path", label="path")

    if start is not None:
        x, y, yaw = _start_xy_yaw(start)
        ax.plot([x], [y], "o", color=(0.1, 0.3, 0.9), markersize=8, markeredgecolor="white", zorder=11)
        if yaw is not None:
            ax.add_patch(FancyArrow(x, y, 0.6 * np.cos(yaw), 0.6 * np.sin(yaw), width=0.06, head_width=0.25,
                                    head_length=0.2, length_includes_head=True, color=(0.1, 0.3, 0.9), zorder=11,
                                    gid="start"))

    (x0, y0), (x1, y1) = scene.bounds()
    ax.set_xlim(x0 - 0.5, x1 + 0.5)
    ax.set_ylim(y0 - 0.5, y1 + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(scene.name)
    if show_labels:
        present = [t for t in REGION_TYPES if any(r.room_type == t for r in scene.rooms)]
        handles = [Patch(facecolor=ROOM_COLORS[t], edgecolor="grey", label=t) for t in present]
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, title="rooms",
                  title_fontsize=8, frameon=False)
    return ax


def _semantic_rgb(semantic: np.ndarray) -> np.ndarray:
    """(h, w, 3) float: display colours of semantic ids (category colours, greys for structure)."""
    n = CATEGORY_OFFSET + len(OBJECT_CATEGORIES)
    lut = np.zeros((n + 1, 3))
    greys = {"void": 0.0, "floor": 0.55, "wall": 0.8, "ceiling": 0.95, "door": 0.4}
    for name, sid in STRUCTURE_CLASSES.items():
        lut[sid] = greys.get(name, 0.5)
    for k, cat in enumerate(OBJECT_CATEGORIES):
        lut[CATEGORY_OFFSET + k] = CATEGORY_COLORS[cat]
    return lut[np.clip(semantic, 0, n)]


def _instance_rgb(instance: np.ndarray) -> np.ndarray:
    """(h, w, 3) float: a fixed pseudo-random colour per instance id, black for 0."""
    ids = np.asarray(instance, dtype=np.int64)
    h = (ids * 2654435761) % (2**32)
    rgb = np.stack([(h >> s) & 0xFF for s in (0, 8, 16)], -1) / 255.0
    rgb = 0.25 + 0.75 * rgb
    rgb[ids == 0] = 0.0
    return rgb


def plot_observation(obs, max_depth: float | None = None):
    """Show one camera frame: RGB, depth, semantic and instance images side by side.

    Parameters
    ----------
    obs : lognav.sim.camera.Observation
        ``rgb`` (h, w, 3) uint8, ``depth`` (h, w) float [m] (0 = invalid), ``semantic`` and
        ``instance`` (h, w) int.
    max_depth : float, optional
        Top of the depth colour scale [m]; the largest valid depth by default.

    Returns
    -------
    matplotlib.figure.Figure
        Four image axes (one :class:`~matplotlib.image.AxesImage` each) and a depth colourbar in metres.
    """
    from matplotlib.figure import Figure

    h, w = obs.depth.shape
    fig = Figure(figsize=(4 * 3.4, 3.4 * h / w + 0.8), layout="constrained")
    axes = fig.subplots(1, 4)
    axes[0].imshow(obs.rgb)
    axes[0].set_title("RGB")
    depth = np.ma.masked_equal(np.asarray(obs.depth, dtype=float), 0.0)
    vmax = max_depth if max_depth is not None else (float(depth.max()) if depth.count() else 1.0)
    im = axes[1].imshow(depth, cmap="viridis", vmin=0.0, vmax=vmax)
    axes[1].set_title("depth")
    fig.colorbar(im, ax=axes[1], shrink=0.8, label="depth [m]")
    axes[2].imshow(_semantic_rgb(obs.semantic))
    present = [c for k, c in enumerate(OBJECT_CATEGORIES) if np.any(obs.semantic == CATEGORY_OFFSET + k)]
    axes[2].set_title("semantic" + (f"\n{', '.join(present)}" if present else ""), fontsize=9)
    axes[3].imshow(_instance_rgb(obs.instance))
    n_inst = len(np.setdiff1d(np.unique(obs.instance), [0]))
    axes[3].set_title(f"instance ({n_inst} objects)", fontsize=9)
    for a in axes:
        a.set_xticks([])
        a.set_yticks([])
    return fig


def save_figure(fig, path, dpi: int = 120, provenance: dict | None = None):
    """Write a figure (or the figure of an Axes) as an image file, atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure or matplotlib.axes.Axes
    path : str or Path
        The format follows the suffix (``.png``, ``.pdf``, ``.svg``).
    dpi : int
    provenance : dict, optional
        A record from :func:`lognav.provenance.provenance`; stored as JSON in the PNG text chunk
        ``lognav-provenance`` (PNG only; other formats ignore it).

    Returns
    -------
    pathlib.Path
    """
    import io
    import json
    from pathlib import Path

    figure = fig if hasattr(fig, "savefig") else fig.figure
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    metadata = None
    if provenance is not None and fmt == "png":
        metadata = {"lognav-provenance": json.dumps(provenance, default=str)}
    buf = io.BytesIO()
    figure.savefig(buf, format=fmt, dpi=dpi, bbox_inches="tight", metadata=metadata)
    atomic_write_bytes(path, buf.getvalue())
    return path
