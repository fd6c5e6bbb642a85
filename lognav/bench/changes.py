"""``lognav bench changes``: navigation after the house changed, with and without folding changes back.

Per EVAL house, the map is built in the house as it was; then, for each kind of change
(:data:`lognav.scenes.changes.CHANGE_KINDS`: a box in a corridor, a box in a doorway, a box in a
room, a closed door) and a few start/goal pairs, the change is put on the true shortest path
between them and the robot is sent to the goal point (a 3D point goal, so the query plays no
part). Ground truth says whether a route still exists (the changed house's navigable grid).

* where a route exists: the share of tasks that arrive (stop within 1.0 m geodesic of the goal);
* where none does: the share that end in an error report within the step limit (never a loop);
* beyond the paper: the same task again. Without folding changes back the robot repeats the
  first try exactly (the paper's behaviour: its map does not change); with folding
  (``AgentLoopConfig.fold_changes``) it starts from what it saw, and its global replans and path
  length on the second try are reported beside the first's.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..agent.loop import AgentLoopConfig, Instruction, NavigationAgent
from ..encoders import load_encoder
from ..eval.changed_houses import mapped_house, route_changes
from ..planning.local_planner import LocalPlanner
from ..provenance import provenance, write_json
from ..scenes.changes import CHANGE_KINDS
from ..seeds import DEFAULT_EVAL_HOUSES
from ..sim.camera import CameraConfig
from ..sim.env import Env
from ..sim.robot import Pose2D


def run(out_dir="paper_results/bench", seeds=DEFAULT_EVAL_HOUSES[:5], tasks_per_kind: int = 3, seed: int = 0,
        progress: bool = True) -> dict:
    """Run the scene-change tasks and write ``changes.json``."""
    t_start = time.perf_counter()
    encoder = load_encoder()
    planner = LocalPlanner.load()
    records = []
    for house in tqdm(seeds, desc="scene changes", disable=not progress):
        scene, mapped, graph, grid = mapped_house(house, encoder)
        rng = np.random.default_rng([seed, int(house)])
        for kind in CHANGE_KINDS:
            for a, b, changed, what, cgrid, route in route_changes(scene, grid, rng, lambda k, kind=kind: kind,
                                                                   tasks_per_kind, 6 * tasks_per_kind):
                env = Env(changed, CameraConfig(width=160, height=120), grid=cgrid)
                agent = NavigationAgent(env, graph, mapped.bundle.occupancy, planner=planner,
                                        config=AgentLoopConfig(fold_changes=True))
                start = Pose2D(float(a[0]), float(a[1]), float(rng.uniform(-np.pi, np.pi)))
                tries = []
                for _ in range(2):
                    r = agent.run(Instruction(p_end=(float(b[0]), float(b[1]), 0.3)), start)
                    stop = env.true_path[-1]
                    dist = cgrid.geodesic_distance(stop, b) if cgrid.is_traversable(stop) else np.inf
                    length = float(np.linalg.norm(np.diff(env.true_path, axis=0), axis=1).sum())
                    tries.append({"outcome": r.outcome, "failure": r.failure, "arrived": bool(dist <= 1.0),
                                  "global_replans": r.execution["global_replans"], "local_replans": r.execution["local_replans"],
                                  "steps": r.execution["steps"], "path_length_m": round(length, 2),
                                  "collisions": env.collisions})
                records.append({"house": int(house), "kind": kind, "change": what, "route_exists": route,
                                "start": np.round(a, 2).tolist(), "goal": np.round(b, 2).tolist(),
                                "first": tries[0], "second_folded": tries[1]})
    figures = {"n_tasks": len(records)}
    for kind in CHANGE_KINDS + ("all",):
        rs = [r for r in records if kind == "all" or r["kind"] == kind]
        ok = [r for r in rs if r["route_exists"]]
        blocked = [r for r in rs if not r["route_exists"]]
        figures[f"{kind}_n_route"] = len(ok)
        figures[f"{kind}_n_no_route"] = len(blocked)
        if ok:
            figures[f"{kind}_arrived"] = float(np.mean([r["first"]["arrived"] for r in ok]))
        if blocked:
            figures[f"{kind}_error_reported"] = float(np.mean([r["first"]["outcome"] == "error"
                                                                and r["first"]["steps"] <= AgentLoopConfig().max_control_steps
                                                                for r in blocked]))
    ok = [r for r in records if r["route_exists"] and r["first"]["global_replans"] > 0]
    if ok:
        figures["replanned_first_global_replans_mean"] = float(np.mean([r["first"]["global_replans"] for r in ok]))
        figures["replanned_second_folded_global_replans_mean"] = float(np.mean([r["second_folded"]["global_replans"] for r in ok]))
        figures["replanned_first_path_m_mean"] = float(np.mean([r["first"]["path_length_m"] for r in ok]))
        figures["replanned_second_folded_path_m_mean"] = float(np.mean([r["second_folded"]["path_length_m"] for r in ok]))
        figures["replanned_second_folded_arrived"] = float(np.mean([r["second_folded"]["arrived"] for r in ok]))
    figures = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in figures.items()}
    write_json(Path(out_dir) / "changes.json", {**figures, "records": records, "provenance": provenance(
        config={"tasks_per_kind": tasks_per_kind, "kinds": list(CHANGE_KINDS), "planner": planner.metadata},
        seeds={"houses": [int(s) for s in seeds], "tasks": seed}, durations={"total": round(time.perf_counter() - t_start, 1)})})
    return figures
