"""``lognav bench planner``: the learned local planner beside A* on the same depth frames.

Problems on EVAL houses: a robot pose on the true navigable grid with ``start_clearance`` of free
space around its centre (every obstacle is then at least the camera's 0.5 m minimum depth away:
one frame cannot show what is nearer, and the executor's live map, not the frame, covers that),
a goal 1-4 m ahead within +-40 deg that a path of at most 1.6 x the straight line reaches on the
true grid (a local problem: what the executor hands the planner). Both planners get the same depth image at the
learned planner's resolution and the same goal in the robot frame. Scored against ground truth:

* ``collision_free``: every point of the dense path (checked every 2 cm) is navigable for the
  robot's footprint (:class:`~lognav.scenes.navigability.NavGrid`); the path reaches into space
  the frame does not show (behind furniture, round corners), where neither planner can know;
* ``collision_free_1m``: the same over the path's first metre, what the executor drives (four
  control steps of 0.25 m) before it has replanned on four newer frames;
* ``accepted`` / ``collision_free_accepted``: the share of paths whose fear is at most 0.5 (the
  executor's threshold: above it, it replans) and how many of those are collision-free (A* has no
  fear: it accepts every path it finds);
* ``reached``: the path ends within ``reach_tolerance`` of the goal (iPlanner's 0.25 m);
* ``ms_per_call``: median wall time of one call on one thread (depth in, dense path out);
* ``driven_*`` (closed loop, how the executor uses a local planner): from the same start, each
  control step renders a new frame, plans to the goal on it and drives :attr:`ExecutorConfig.step_m
  <lognav.planning.executor.ExecutorConfig.step_m>` along the path (turning to the goal first when
  it is more than ``view_half_angle_deg`` off the heading and driving the last ``straight_within``
  in a straight line, as the executor does), until the robot is
  within ``goal_tolerance`` of the goal, collides (the driven segment leaves the true navigable
  grid) or runs out of steps: ``driven_collision_free`` (no collision on the way), ``driven_reached``
  (the goal reached without one), ``driven_steps`` (mean steps of the reached). Nothing else of the
  executor (no live map, no fear threshold, no fallback) takes part.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..determinism import torch_threads
from ..embodiment import EMBODIMENT
from ..grid import wrap_angle
from ..planning.classical import ClassicalPlanner
from ..planning.executor import ExecutorConfig
from ..planning.local_planner import LocalPlanner, robot_to_world, world_to_robot
from ..provenance import provenance, write_json
from ..scenes.navigability import NavGrid
from ..scenes.procedural import generate_house
from ..seeds import DEFAULT_EVAL_HOUSES
from ..sim.camera import Camera, CameraConfig, camera_pose


def local_problems(scene, grid: NavGrid, n: int, rng, goal_range=(1.0, 4.0), bearing_deg: float = 40.0,
                   detour: float = 1.6, start_clearance: float = 0.32) -> list[tuple]:
    """``n`` (pose (x, y, yaw), goal (2,) robot frame) pairs: see the module docstring.

    ``start_clearance`` [m]: distance from the start to the nearest cell the robot's centre cannot
    occupy (the robot radius 0.18 m on top makes 0.5 m to the nearest surface)."""
    from scipy import ndimage

    clearance = ndimage.distance_transform_edt(grid.traversable) * grid.resolution
    out, tries = [], 0
    while len(out) < n and tries < 50 * n:
        tries += 1
        xy = grid.sample_positions(1, rng)[0]
        if clearance[grid.to_cell(xy)] < start_clearance:
            continue
        yaw = float(rng.uniform(-np.pi, np.pi))
        dist, bearing = rng.uniform(*goal_range), np.deg2rad(rng.uniform(-bearing_deg, bearing_deg))
        goal = np.array([dist * np.cos(bearing), dist * np.sin(bearing)])
        goal_world = robot_to_world(goal, xy, yaw)[0]
        if not grid.is_traversable(goal_world):
            continue
        if grid.geodesic_distance(xy, goal_world) > detour * dist + 0.2:
            continue
        out.append(((float(xy[0]), float(xy[1]), yaw), goal))
    return out


def path_collision_free(grid: NavGrid, path_world: np.ndarray, start_xy, step: float = 0.02,
                        horizon: float = np.inf) -> bool:
    """Whether the polyline start -> path stays on the navigable grid (checked every ``step`` [m])
    over its first ``horizon`` metres."""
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


def drive_closed_loop(planner, camera: Camera, grid: NavGrid, pose, goal_world, config: ExecutorConfig | None = None,
                      max_steps: int = 40) -> dict:
    """Drive a local planner on live depth from ``pose`` (x, y, yaw) to ``goal_world`` (2,) [m]:
    see ``driven_*`` in the module docstring.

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
        plan = planner.plan(depth, world_to_robot(goal_world, xy, yaw)[0])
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


def run(out_dir="paper_results/bench", seeds=DEFAULT_EVAL_HOUSES, n_per_house: int = 50, reach_tolerance: float = 0.25,
        seed: int = 0, closed_loop: bool = True) -> dict:
    """Score both planners on local problems of ``seeds`` houses and write ``planner.json``
    (``closed_loop``: also drive each problem on live depth, the ``driven_*`` figures)."""
    t_start = time.perf_counter()
    learned = LocalPlanner.load()
    cfg = learned.config
    records = []
    with torch_threads(1):
        for house in tqdm(seeds, desc="planner bench houses"):
            scene = generate_house(int(house))
            grid = NavGrid(scene)
            camera = Camera(scene, CameraConfig(width=cfg.depth_width, height=cfg.depth_height))
            classical = ClassicalPlanner(camera.config.intrinsics)
            rng = np.random.default_rng([seed, int(house)])
            for pose, goal in local_problems(scene, grid, n_per_house, rng):
                depth = camera.render(camera_pose(pose[0], pose[1], pose[2], EMBODIMENT.camera_height)).depth
                rec = {"house": int(house), "pose": np.round(pose, 3).tolist(), "goal": np.round(goal, 3).tolist()}
                for name, planner in (("learned", learned), ("astar", classical)):
                    plan = planner.plan(depth, goal)
                    path_world = robot_to_world(plan.path, pose[:2], pose[2])
                    rec[name] = {"collision_free": path_collision_free(grid, path_world, pose[:2]),
                                 "collision_free_1m": path_collision_free(grid, path_world, pose[:2], horizon=1.0),
                                 "reached": bool(np.linalg.norm(plan.path[-1] - goal) <= reach_tolerance),
                                 "fear": round(plan.fear, 3), "ms": plan.seconds * 1e3,
                                 "length_m": float(np.linalg.norm(np.diff(np.vstack([[0, 0], plan.path]), axis=0), axis=1).sum())}
                    if closed_loop:
                        rec[name]["driven"] = drive_closed_loop(planner, camera, grid, pose,
                                                                robot_to_world(goal, pose[:2], pose[2])[0])
                records.append(rec)
    figures = {"n_problems": len(records)}
    for name in ("learned", "astar"):
        rs = [r[name] for r in records]
        figures[f"{name}_collision_free"] = float(np.mean([r["collision_free"] for r in rs]))
        figures[f"{name}_reached"] = float(np.mean([r["reached"] for r in rs]))
        figures[f"{name}_success"] = float(np.mean([r["collision_free"] and r["reached"] for r in rs]))
        figures[f"{name}_collision_free_1m"] = float(np.mean([r["collision_free_1m"] for r in rs]))
        accepted = [r for r in rs if r["fear"] <= 0.5]
        figures[f"{name}_accepted"] = len(accepted) / max(len(rs), 1)
        figures[f"{name}_collision_free_accepted"] = (float(np.mean([r["collision_free"] for r in accepted]))
                                                     if accepted else float("nan"))
        figures[f"{name}_ms_per_call"] = float(np.median([r["ms"] for r in rs]))
        if closed_loop and rs:
            driven = [r["driven"] for r in rs]
            figures[f"{name}_driven_collision_free"] = float(np.mean([d["collision_free"] for d in driven]))
            figures[f"{name}_driven_reached"] = float(np.mean([d["reached"] for d in driven]))
            reached = [d["steps"] for d in driven if d["reached"]]
            figures[f"{name}_driven_steps"] = float(np.mean(reached)) if reached else float("nan")
    collided = [r["learned"]["fear"] for r in records if not r["learned"]["collision_free"]]
    clean = [r["learned"]["fear"] for r in records if r["learned"]["collision_free"]]
    figures["learned_fear_mean_colliding"] = float(np.mean(collided)) if collided else float("nan")
    figures["learned_fear_mean_free"] = float(np.mean(clean)) if clean else float("nan")
    figures = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in figures.items()}
    payload = {**figures, "records": records,
               "provenance": provenance(config={"n_per_house": n_per_house, "reach_tolerance_m": reach_tolerance,
                                                "planner": learned.metadata, "threads": 1,
                                                "closed_loop": closed_loop},
                                        seeds={"houses": [int(s) for s in seeds], "problems": seed},
                                        durations={"total": round(time.perf_counter() - t_start, 2)})}
    write_json(Path(out_dir) / "planner.json", payload)
    return figures
