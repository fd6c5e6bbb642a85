"""A local planner driven in closed loop on live depth, as the executor uses it, without the rest
of the executor (no live map, no fear threshold, no fallback).

Each control step renders a new frame, plans to the goal on it and drives
:attr:`ExecutorConfig.step_m <lognav.planning.executor.ExecutorConfig.step_m>` along the path
(turning to the goal first when it is more than ``view_half_angle_deg`` off the heading, and
driving the last ``straight_within`` in a straight line, as the executor does) until the robot is
within ``goal_tolerance`` of the goal, collides (the driven stretch leaves the free space) or runs
out of steps. ``lognav bench planner`` scores both planners with it (its ``driven_*`` figures), and
the local planner's training collects the states its own network visits with it
(:func:`lognav.planning.train_local.on_policy_samples`).

The free space is anything with ``is_traversable(xy) -> bool``: the scene's true
:class:`~lognav.scenes.navigability.NavGrid` in the benchmark, a map built from the robot's own
depth in the training.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..embodiment import EMBODIMENT
from ..grid import wrap_angle
from ..sim.camera import Camera, camera_pose
from .executor import ExecutorConfig
from .local_planner import robot_to_world, world_to_robot


def path_collision_free(grid, path_world: np.ndarray, start_xy, step: float = 0.02,
                        horizon: float = np.inf) -> bool:
    """Whether the polyline start -> path stays on the free space (checked every ``step`` [m])
    over its first ``horizon`` metres.

    Parameters
    ----------
    grid : object with ``is_traversable(xy) -> bool``, world frame [m]
    path_world : (m, 2) float, world frame [m]
    start_xy : (2,) float, world frame [m]
    """
    pts = np.vstack([np.asarray(start_xy, float)[:2], path_world])
    travelled = 0.0
    for a, b in zip(pts[:-1], pts[1:]):
        seg = float(np.linalg.norm(b - a))
        n = max(1, int(np.ceil(seg / step)))
        for t in np.linspace(0, 1, n + 1)[1:]:
            if travelled + t * seg > horizon:
                return True
            if not grid.is_traversable(a + (b - a) * t):
                return False
        travelled += seg
    return True


def advance(path_world: np.ndarray, start_xy, distance: float) -> np.ndarray:
    """(m, 2) float [m]: the points of the polyline start -> ``path_world`` up to ``distance``
    along it, the last one where it ends (start excluded; empty for an empty path)."""
    out, here, left = [], np.asarray(start_xy, float)[:2], float(distance)
    for p in np.asarray(path_world, float).reshape(-1, 2):
        d = float(np.linalg.norm(p - here))
        if d < 1e-9:
            continue
        if d >= left:
            out.append(here + (p - here) * (left / d))
            break
        out.append(p)
        here, left = p, left - d
    return np.asarray(out, float).reshape(-1, 2)


def drive_closed_loop(planner, camera: Camera, grid, pose, goal_world, config: ExecutorConfig | None = None,
                      max_steps: int = 40, on_state: Callable | None = None) -> dict:
    """Drive a local planner on live depth from ``pose`` (x, y, yaw) to ``goal_world`` (2,) [m]
    (module docstring).

    Parameters
    ----------
    planner : object with ``plan(depth, goal_robot)`` returning a plan with ``path`` (m, 2), robot frame [m]
    camera : the scene's camera at the planner's resolution
    grid : object with ``is_traversable(xy) -> bool``: leaving it is a collision
    pose : (x [m], y [m], yaw [rad]), world frame
    goal_world : (2,) float, world frame [m]
    on_state : callable, optional
        Called as ``on_state(pose, goal_robot, depth)`` at every step the planner is asked:
        ``pose`` (x, y, yaw) world frame, ``goal_robot`` (2,) robot frame [m], ``depth`` (h, w) [m].

    Returns
    -------
    dict: ``collision_free`` and ``reached`` (bool), ``steps`` (int), ``driven_m`` (float [m])
    """
    cfg = config or ExecutorConfig()
    xy, yaw = np.array(pose[:2], float), float(pose[2])
    goal_world = np.asarray(goal_world, float)
    driven, steps = 0.0, max_steps
    for step in range(max_steps):
        if np.linalg.norm(goal_world - xy) <= cfg.goal_tolerance:
            return {"collision_free": True, "reached": True, "steps": step, "driven_m": round(driven, 3)}
        bearing = wrap_angle(float(np.arctan2(*(goal_world - xy)[::-1])) - yaw)
        if abs(bearing) > np.deg2rad(cfg.view_half_angle_deg):
            yaw = wrap_angle(yaw + bearing)
        depth = camera.render(camera_pose(xy[0], xy[1], yaw, EMBODIMENT.camera_height)).depth
        goal_robot = world_to_robot(goal_world, xy, yaw)[0]
        if on_state is not None:
            on_state((float(xy[0]), float(xy[1]), yaw), goal_robot, depth)
        plan = planner.plan(depth, goal_robot)
        path = robot_to_world(plan.path, xy, yaw)
        if np.linalg.norm(goal_world - xy) <= cfg.straight_within:
            # the executor's last stretch: a straight line (the network is trained on goals 1-4 m
            # ahead, not on one under its first keypoint)
            path = goal_world[None]
        stretch = advance(path, xy, cfg.step_m)
        if not len(stretch):  # a path of zero length: the planner stays where it is
            steps = step + 1
            break
        if not path_collision_free(grid, stretch, xy):
            return {"collision_free": False, "reached": False, "steps": step + 1, "driven_m": round(driven, 3)}
        last = stretch[-2] if len(stretch) > 1 else xy
        driven += float(np.linalg.norm(np.diff(np.vstack([xy, stretch]), axis=0), axis=1).sum())
        yaw = float(np.arctan2(*(stretch[-1] - last)[::-1]))
        xy = stretch[-1]
    reached = bool(np.linalg.norm(goal_world - xy) <= cfg.goal_tolerance)
    return {"collision_free": True, "reached": reached, "steps": steps, "driven_m": round(driven, 3)}
