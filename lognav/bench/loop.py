"""``lognav bench loop``: time per control step of the navigation loop, on one core.

The process is pinned to one CPU core (``os.sched_setaffinity``) and torch to one thread. Parts,
each a median over the frames of real episodes in one EVAL house: rendering the live depth frame
(the executor's camera), folding it into the live occupancy map, one learned-planner call, and
the whole executor step (turn, render, map, plan, check, drive), measured inside the executor.
The paper's camera runs at 15 Hz (67 ms); the target is <= 50 ms per step.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from ..agent.loop import Instruction, NavigationAgent
from ..determinism import torch_threads
from ..encoders import load_encoder
from ..eval.episodes import make_episodes
from ..explore.config import ExplorationConfig
from ..memory.topology import TopoGraph
from ..pipeline import map_scene
from ..planning.executor import live_map
from ..planning.local_planner import LocalPlanner
from ..provenance import provenance, write_json
from ..scenes.navigability import NavGrid
from ..scenes.procedural import generate_house
from ..seeds import DEFAULT_EVAL_HOUSES, EPISODE_SEED
from ..sim.camera import Camera, CameraConfig, camera_pose
from ..sim.env import Env
from ..sim.robot import Pose2D


def _median_ms(fn, items) -> float:
    times = []
    for item in items:
        t0 = time.perf_counter()
        fn(item)
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e3)


def run(out_dir="paper_results/bench", seed: int = DEFAULT_EVAL_HOUSES[0], n_episodes: int = 4, width: int = 160,
        height: int = 120) -> dict:
    """Measure and write ``loop.json``."""
    t_start = time.perf_counter()
    affinity = os.sched_getaffinity(0)
    scene = generate_house(seed)
    encoder = load_encoder()
    mapped = map_scene(scene, ExplorationConfig(width=320, height=240), encoder=encoder, seed=0, progress=False)
    graph = TopoGraph.from_dict(mapped.bundle.graph)
    planner = LocalPlanner.load()
    grid = NavGrid(scene)
    episodes = make_episodes(scene, "objectnav", n_episodes, EPISODE_SEED, grid=grid)
    os.sched_setaffinity(0, {min(affinity)})
    try:
        with torch_threads(1):
            env = Env(scene, CameraConfig(width=width, height=height), grid=grid)
            agent = NavigationAgent(env, graph, mapped.bundle.occupancy, planner=planner)
            step_s, poses = [], []
            for ep in episodes.episodes:
                obj = min(ep.goal_instance_ids, key=lambda i: np.linalg.norm(scene.object(i).position[:2] - ep.start[:2]))
                agent.run(Instruction(p_end=tuple(scene.object(obj).position)), Pose2D(*ep.start))
                step_s += agent.last_step_seconds
                poses += [tuple(p["pose"]) for p in agent.last_local_paths]
            camera = Camera(scene, CameraConfig(width=width, height=height))
            frames = [camera.render(camera_pose(*p)) for p in poses[:100]]
            occ = live_map(mapped.bundle.occupancy)
            goal = np.array([2.0, 0.5])
            figures = {
                "render_ms": _median_ms(lambda p: camera.render(camera_pose(*p)), poses[:100]),
                "map_update_ms": _median_ms(lambda f: occ.integrate(f.depth, f.intrinsics, f.world_T_cam), frames),
                "learned_planner_ms": _median_ms(lambda f: planner.plan(f.depth, goal), frames),
                "executor_step_ms": float(np.median(step_s) * 1e3) if step_s else float("nan"),
                "executor_step_p90_ms": float(np.percentile(step_s, 90) * 1e3) if step_s else float("nan"),
                "n_steps": len(step_s),
            }
    finally:
        os.sched_setaffinity(0, affinity)
    figures["within_50ms"] = bool(figures["executor_step_ms"] <= 50.0)
    figures = {k: (round(v, 3) if isinstance(v, float) else v) for k, v in figures.items()}
    write_json(Path(out_dir) / "loop.json", {**figures, "provenance": provenance(
        config={"house": scene.name, "camera": [height, width], "cores": 1, "threads": 1, "planner": planner.metadata},
        seeds={"house": seed, "episodes": EPISODE_SEED}, durations={"total": round(time.perf_counter() - t_start, 1)})})
    return figures


__all__ = ["run"]
