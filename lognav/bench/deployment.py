"""``lognav bench deployment``: the agent on the Husky in pybullet, with obstacles placed after mapping.

The stand-in for the paper's real-robot table: per EVAL house, the map is built in the house as it
was, a box is then put on the true shortest path of each task (in a room or a corridor, where a
way round still exists), and the agent drives the simulated Husky (:class:`~lognav.sim.physics.PhysicsEnv`)
to a 3D point goal. Two local planners side by side on the same tasks: the learned planner, and
point navigation (straight at each global waypoint, turning aside from obstacles on the live
map: the paper's local-planning ablation). Per task: success (stop within 1.0 m geodesic of the
goal), path length, simulated time, local and global retries, stalled moves.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..agent.loop import Instruction, NavigationAgent
from ..encoders import load_encoder
from ..planning.executor import ExecutorConfig
from ..planning.local_planner import LocalPlanner
from ..provenance import provenance, write_json
from ..seeds import DEFAULT_EVAL_HOUSES
from ..sim.camera import CameraConfig
from ..sim.physics import PhysicsEnv
from ..sim.robot import Pose2D
from ..eval.changed_houses import mapped_house, route_changes


def run(out_dir="paper_results/bench", seeds=DEFAULT_EVAL_HOUSES[:3], tasks_per_house: int = 4,
        planners=("learned", "point"), seed: int = 0, progress: bool = True) -> dict:
    """Run the physics deployment and write ``deployment.json``."""
    t_start = time.perf_counter()
    encoder = load_encoder()
    learned = LocalPlanner.load()
    records = []
    for house in tqdm(seeds, desc="deployment", disable=not progress):
        scene, mapped, graph, grid = mapped_house(house, encoder)
        rng = np.random.default_rng([seed, int(house)])
        for a, b, changed, what, cgrid, _ in route_changes(scene, grid, rng, lambda k: ("room", "corridor")[k % 2],
                                                           tasks_per_house, 8 * tasks_per_house, need_route=True):
            start = Pose2D(float(a[0]), float(a[1]), float(rng.uniform(-np.pi, np.pi)))
            rec = {"house": int(house), "change": what, "start": np.round(a, 2).tolist(), "goal": np.round(b, 2).tolist(),
                   "shortest_m": round(float(cgrid.geodesic_distance(a, b)), 2)}
            for name in planners:
                env = PhysicsEnv(changed, CameraConfig(width=160, height=120), grid=cgrid)
                try:
                    agent = NavigationAgent(env, graph, mapped.bundle.occupancy, planner=learned if name == "learned" else None,
                                            executor=ExecutorConfig(planner=name))
                    t0 = time.perf_counter()
                    r = agent.run(Instruction(p_end=(float(b[0]), float(b[1]), 0.3)), start)
                    stop = env.true_path[-1]
                    dist = cgrid.geodesic_distance(stop, b) if cgrid.is_traversable(stop) else np.inf
                    rec[name] = {"success": bool(dist <= 1.0), "outcome": r.outcome, "reason": r.reason,
                                 "path_length_m": round(float(np.linalg.norm(np.diff(env.true_path, axis=0), axis=1).sum()), 2),
                                 "sim_time_s": round(env.sim_time, 1), "local_replans": r.execution["local_replans"],
                                 "global_replans": r.execution["global_replans"], "stalled_moves": env.collisions,
                                 "contact_ticks": env.contacts, "wall_s": round(time.perf_counter() - t0, 1)}
                finally:
                    env.close()
            records.append(rec)
    figures = {"n_tasks": len(records)}
    for name in planners:
        rs = [r[name] for r in records]
        if not rs:
            continue
        figures[f"{name}_success"] = float(np.mean([r["success"] for r in rs]))
        for k in ("path_length_m", "sim_time_s", "local_replans", "global_replans", "stalled_moves"):
            figures[f"{name}_{k}_mean"] = float(np.mean([r[k] for r in rs]))
    figures = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in figures.items()}
    write_json(Path(out_dir) / "deployment.json", {**figures, "records": records, "provenance": provenance(
        config={"tasks_per_house": tasks_per_house, "planners": list(planners), "planner": learned.metadata,
                "physics": "pybullet, Husky (pybullet_data) scaled to the 0.18 m embodiment, base velocity control"},
        seeds={"houses": [int(s) for s in seeds], "tasks": seed}, durations={"total": round(time.perf_counter() - t_start, 1)})})
    return figures
