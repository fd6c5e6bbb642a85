"""Views of a navigation task: the global plan over G with the driven path, and local plans drawn
on the ego depth view (as in the paper's figure).
"""

from __future__ import annotations

import numpy as np

from ..embodiment import EMBODIMENT
from .memory_views import _axes, plot_graph


def plot_plan(graph, occupancy, plans, path=None, p_end=None, ax=None, title: str = "global plan over G"):
    """The graph over the occupancy, each plan's waypoints (the last plan solid), the driven path.

    Parameters
    ----------
    graph : TopoGraph
    occupancy : OccupancyMap
    plans : list of dict, :meth:`GlobalPlan.to_dict` records (``waypoints``, ``entrances``)
    path : (n, 2) float, world frame [m], optional
    p_end : (3,) float [m], optional
    """
    ax = plot_graph(graph, occupancy, ax=_axes(ax), title=title)
    for k, plan in enumerate(plans):
        wp = np.asarray(plan["waypoints"], float).reshape(-1, 2)
        start = np.asarray(path[0], float) if path is not None and len(path) else wp[:1]
        line = np.vstack([start, wp])
        last = k == len(plans) - 1
        ax.plot(line[:, 0], line[:, 1], "--" if not last else "-", color=(0.85, 0.4, 0.0), lw=2.2 if last else 1.0,
                alpha=1.0 if last else 0.5, gid=f"plan:{k}")
        ax.plot(wp[:, 0], wp[:, 1], "s", color=(0.85, 0.4, 0.0), ms=6, gid=f"waypoints:{k}")
    if path is not None and len(path) > 1:
        p = np.asarray(path, float)
        ax.plot(p[:, 0], p[:, 1], "-", color=(0.1, 0.3, 0.9), lw=1.4, gid="driven")
        ax.plot(*p[0], "o", color=(0.1, 0.6, 0.1), ms=8, gid="start")
        ax.plot(*p[-1], "X", color=(0.1, 0.3, 0.9), ms=9, gid="stop")
    if p_end is not None:
        ax.plot(p_end[0], p_end[1], "*", color=(0.9, 0.1, 0.1), ms=14, gid="p_end")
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
