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
* ``driven_*`` (closed loop, how the executor uses a local planner:
  :func:`lognav.planning.closed_loop.drive_closed_loop`): from the same start, each control step
  renders a new frame, plans to the goal on it and drives one step along the path until the robot
  is within ``goal_tolerance`` of the goal, collides (the driven segment leaves the true navigable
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
from ..planning.classical import ClassicalPlanner
from ..planning.closed_loop import drive_closed_loop, path_collision_free
from ..planning.local_planner import LocalPlanner, robot_to_world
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


def run(out_dir="paper_results/bench", seeds=DEFAULT_EVAL_HOUSES, n_per_house: int = 50, reach_tolerance: float = 0.25,
        seed: int = 0, closed_loop: bool = True, weights=None) -> dict:
    """Score both planners on local problems of ``seeds`` houses and write ``planner.json``
    (``closed_loop``: also drive each problem on live depth, the ``driven_*`` figures; ``weights``:
    another weights file of the learned planner than the shipped one, e.g. a training experiment's,
    scored on TUNE houses)."""
    t_start = time.perf_counter()
    learned = LocalPlanner.load(weights)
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
                                                "weights": str(weights) if weights else "shipped",
                                                "closed_loop": closed_loop},
                                        seeds={"houses": [int(s) for s in seeds], "problems": seed},
                                        durations={"total": round(time.perf_counter() - t_start, 2)})}
    write_json(Path(out_dir) / "planner.json", payload)
    return figures
