"""Views of a navigation task: the global plan over G with the driven path, and local plans drawn
on the ego depth view (as in the paper's figure).
"""

from __future__ import annotations

import numpy as np

from ..embodiment import EMBODIMENT
from .memory_views import ENTRANCE_COLOR, _axes, plot_graph
from .styles import DRIVEN_COLOR, P_END_COLOR, PLAN_COLOR, START_COLOR, STOP_COLOR


def _xy(point):
    """(2,) float [m] of a position given as (x, y), (x, y, z), (x, y, yaw) or a Pose2D; None stays None."""
    if point is None:
        return None
    if hasattr(point, "x") and hasattr(point, "y"):
        return np.array([float(point.x), float(point.y)])
    p = np.asarray(point, float).reshape(-1)
    if p.size < 2 or not np.all(np.isfinite(p[:2])):
        raise ValueError(f"a position must be (x, y, ...) [m], finite, got {p.tolist()}")
    return p[:2]


def wrap_title(title: str, width: int = 70) -> str:
    """``title`` broken into lines of at most ``width`` characters (words kept whole), for a figure title.

    A long reason ("the bed in the bedroom: not found -- no point of the map ...") otherwise runs
    off the figure's edges.
    """
    import textwrap

    lines = []
    for paragraph in str(title).splitlines() or [""]:
        lines += textwrap.wrap(paragraph, width=width, break_long_words=True, break_on_hyphens=False) or [""]
    return "\n".join(lines)


def plot_plan(graph, occupancy, plans, path=None, p_end=None, start=None, stop=None, ax=None,
              title: str = "global plan over G", legend: bool = True, title_width: int = 70):
    """The graph over the occupancy, each plan's waypoints (the last plan solid), the driven path,
    the start, the goal point p_end and where the robot stopped, with a legend.

    Parameters
    ----------
    graph : TopoGraph
        Regions (filled by room type), their vertices (dark blue) and entrance vertices (grey).
    occupancy : OccupancyMap
    plans : list of dict
        :meth:`GlobalPlan.to_dict` records (``waypoints`` (k, 2) float [m], ``entrances``); may be
        empty (a goal not found: no plan).
    path : (n, 2) float, world frame [m], optional
        The driven path; n may be 0 or 1 (the robot never moved): then only the start is drawn.
    p_end : (2,) or (3,) float, world frame [m], optional
        The goal point the query returned.
    start : (2,) or (3,) float [m, m(, rad)] or Pose2D, optional
        Default: the path's first point.
    stop : (2,) or (3,) float [m], optional
        Where the robot stopped. Default: the path's last point when the path has two or more points.
    ax : matplotlib.axes.Axes, optional
    title : str
        Wrapped at ``title_width`` characters; give the outcome and its reason, e.g.
        ``"the bed in the bedroom: not found -- <reason>"``.
    legend : bool
        A legend of what is drawn, outside the map on the right.
    title_width : int
        Characters per title line.

    Returns
    -------
    matplotlib.axes.Axes
        Artists carry gids: ``plan:<k>``, ``waypoints:<k>``, ``driven``, ``start``, ``stop``, ``p_end``
        (and :func:`plot_graph`'s ``region:``, ``vertex:``, ``edge:``).
    """
    from matplotlib.lines import Line2D

    ax = plot_graph(graph, occupancy, ax=_axes(ax), title="")
    p = np.asarray(path, float).reshape(-1, 2) if path is not None else np.zeros((0, 2))
    start_xy = _xy(start) if start is not None else (p[0] if len(p) else None)
    stop_xy = _xy(stop) if stop is not None else (p[-1] if len(p) > 1 else None)
    p_end_xy = _xy(p_end)
    for k, plan in enumerate(plans):
        wp = np.asarray(plan["waypoints"], float).reshape(-1, 2)
        if not len(wp):
            continue
        line = np.vstack([start_xy, wp]) if start_xy is not None else wp
        last = k == len(plans) - 1
        ax.plot(line[:, 0], line[:, 1], "--" if not last else "-", color=PLAN_COLOR, lw=2.2 if last else 1.0,
                alpha=1.0 if last else 0.5, gid=f"plan:{k}", zorder=4)
        ax.plot(wp[:, 0], wp[:, 1], "s", color=PLAN_COLOR, ms=6, gid=f"waypoints:{k}", zorder=4)
    if len(p) > 1:
        ax.plot(p[:, 0], p[:, 1], "-", color=DRIVEN_COLOR, lw=1.4, gid="driven", zorder=5)
    if start_xy is not None:
        ax.plot(*start_xy, "o", color=START_COLOR, ms=9, mec="k", gid="start", zorder=6)
    if stop_xy is not None:
        ax.plot(*stop_xy, "X", color=STOP_COLOR, ms=10, mec="k", gid="stop", zorder=8)
    if p_end_xy is not None:
        ax.plot(*p_end_xy, "*", color=P_END_COLOR, ms=15, mec="k", gid="p_end", zorder=7)
    ax.set_title(wrap_title(title, title_width), fontsize=10, loc="left")
    if legend:
        entries = [("start", Line2D([], [], ls="", marker="o", color=START_COLOR, mec="k", ms=9), start_xy is not None),
                   ("plan over G (waypoints)", Line2D([], [], ls="-", marker="s", color=PLAN_COLOR, lw=2.2, ms=6),
                    any(len(np.asarray(pl["waypoints"]).reshape(-1, 2)) for pl in plans)),
                   ("earlier plan", Line2D([], [], ls="--", color=PLAN_COLOR, lw=1.0, alpha=0.5), len(plans) > 1),
                   ("region vertex", Line2D([], [], ls="", marker="o", color=(0.15, 0.15, 0.6), ms=7),
                    bool(list(graph.region_ids))),
                   ("entrance", Line2D([], [], ls="", marker="o", color=ENTRANCE_COLOR, mec="k", ms=8),
                    bool(list(graph.entrance_ids))),
                   ("driven path", Line2D([], [], ls="-", color=DRIVEN_COLOR, lw=1.4), len(p) > 1),
                   ("p_end (goal point)", Line2D([], [], ls="", marker="*", color=P_END_COLOR, mec="k", ms=15),
                    p_end_xy is not None),
                   ("stop", Line2D([], [], ls="", marker="X", color=STOP_COLOR, mec="k", ms=10), stop_xy is not None)]
        shown = [(label, handle) for label, handle, drawn in entries if drawn]
        if shown:
            ax.legend([h for _, h in shown], [label for label, _ in shown], loc="upper left", bbox_to_anchor=(1.02, 1.0),
                      fontsize=8, frameon=True, borderaxespad=0.0)
    return ax


def project_robot_path(points_robot, intrinsics, camera_height: float = EMBODIMENT.camera_height) -> np.ndarray:
    """(n, 2) float pixel ``(u, v)`` of robot-frame floor points (n, 2) [m] in the robot's camera
    (looking along the robot's x, level); points behind the camera are dropped."""
    p = np.asarray(points_robot, float).reshape(-1, 2)
    p = p[p[:, 0] > 0.05]
    x_cam, y_cam, z_cam = -p[:, 1], np.full(len(p), camera_height), p[:, 0]
    K = np.asarray(intrinsics, float)
    return np.stack([K[0, 0] * x_cam / z_cam + K[0, 2], K[1, 1] * y_cam / z_cam + K[1, 2]], 1)


def plot_local_plan(depth, keypoints_robot, intrinsics, fear: float | None = None, ax=None, max_depth: float = 5.0):
    """The ego depth image with the local path (origin -> keypoints) projected onto the floor."""
    from ..planning.local_planner import densify

    ax = _axes(ax, size=(4, 3))
    ax.imshow(depth, cmap="viridis", vmin=0, vmax=max_depth, gid="depth")
    uv = project_robot_path(densify(keypoints_robot, 0.05), intrinsics)
    h, w = np.asarray(depth).shape
    keep = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
    ax.plot(uv[keep, 0], uv[keep, 1], "-", color=(1.0, 0.3, 0.1), lw=2, gid="local_path")
    kp = project_robot_path(keypoints_robot, intrinsics)
    ax.plot(kp[:, 0], kp[:, 1], "o", color=(1.0, 1.0, 1.0), ms=4, gid="keypoints")
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)
    ax.set_axis_off()
    if fear is not None:
        ax.set_title(f"fear {fear:.2f}", fontsize=8)
    return ax


def plot_ego_views(views):
    """A row of ego depth views, each with its local plan (:func:`lognav.navigate.ego_views` records)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3.2 * len(views), 2.8))
    for k, v in enumerate(views):
        ax = fig.add_subplot(1, len(views), k + 1)
        plot_local_plan(v["depth"], v["keypoints_robot"], v["intrinsics"], fear=v["fear"], ax=ax)
        ax.set_title(f"step {v['step']}: fear {v['fear']:.2f}", fontsize=8)
    return fig


def plot_navigation_results(tasks, views_per_task: int = 3, path=None, provenance: dict | None = None):
    """The paper's navigation figure: per task a row, its global plan over G (left) and local plans
    on its ego depth views (right).

    Parameters
    ----------
    tasks : list of dict
        :func:`lognav.navigate.navigate_task` results.
    views_per_task : int
        Ego views shown per task (evenly spread over those recorded).
    path : path, optional
        Also saved there (PNG, atomically).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    from .topdown import save_figure

    cols = 1 + views_per_task
    fig = Figure(figsize=(3.3 * cols, 3.2 * len(tasks)))
    for row, task in enumerate(tasks):
        ax = fig.add_subplot(len(tasks), cols, row * cols + 1)
        result = task["result"]
        goal = task["provenance"]["config"]["goal"]
        plot_plan(task["graph"], task["occupancy"], result["plans"], path=np.asarray(task["path"]), p_end=result["p_end"],
                  ax=ax, title=f"{goal}: {result['outcome']}", legend=row == 0, title_width=40)
        views = task["ego_views"]
        picks = np.unique(np.linspace(0, len(views) - 1, views_per_task).round().astype(int)) if views else []
        for k, i in enumerate(picks):
            v = views[i]
            ax = fig.add_subplot(len(tasks), cols, row * cols + 2 + k)
            plot_local_plan(v["depth"], v["keypoints_robot"], v["intrinsics"], fear=v["fear"], ax=ax)
            ax.set_title(f"step {v['step']}: fear {v['fear']:.2f}", fontsize=8)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, provenance=provenance)
    return fig
