"""One navigation task end to end, with its files: ``lognav navigate`` and notebook 02.

Explore and map the house (cached), run the agent on the instruction from a start pose, and write
the decision log (JSON lines), a top-down PNG of the plans over G and the driven path, and a
self-contained meshcat HTML replay. This module sits above the agent and ``viz``; the core never
imports it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .agent.backends import make_backend
from .agent.loop import Instruction, NavigationAgent
from .encoders import load_encoder
from .io.atomic import atomic_write_text
from .memory.query import GoalQuery
from .memory.topology import TopoGraph
from .pipeline import map_scene
from .planning.local_planner import LocalPlanner
from .provenance import provenance
from .scenes.navigability import NavGrid
from .sim.camera import CameraConfig
from .sim.env import Env
from .sim.robot import Pose2D, start_pose_or_error


def navigate_task(scene, text: str = "", image=None, backend: str = "rules", backend_args: dict | None = None,
                  out_dir="navigate_out", start=None, seed: int = 0, planner: str = "learned", replay: bool = True,
                  exploration=None, mapping=None, prefix: str = "", progress: bool = True) -> dict:
    """Run one task and write its files.

    Parameters
    ----------
    scene : Scene
    text : str
        Text goal (ignored when ``image`` is given).
    image : (h, w, 3) uint8, optional
        A view of the goal object.
    backend : {"rules", "llamacpp", "openai"}
    backend_args : dict
        ``url`` (openai), ``model_path`` (llamacpp).
    out_dir : path
    start : (x, y, yaw) [m, m, rad], optional
        Default: a navigable pose drawn with ``seed``.
    planner : {"learned", "grid"}
    replay : bool
        Also write the meshcat HTML replay (~7 MB).
    exploration, mapping : ExplorationConfig, MappingConfig, optional
        How the house is explored and mapped (defaults: the paper's).
    prefix : str
        Prepended to the file names (a notebook's number).

    Returns
    -------
    dict
        ``result`` (:meth:`TaskResult.to_dict`), ``path`` (n, 2), ``path_length_m``, ``plans``,
        ``files`` (name -> path), and the objects for display: ``graph``, ``occupancy``, ``local_paths``.
    """
    from .planning.executor import ExecutorConfig
    from .viz.meshcat_view import save_static_html
    from .viz.navigation_views import plot_ego_views, plot_plan
    from .viz.topdown import save_figure

    if not text and image is None:
        raise ValueError("give a text goal or an image of the goal")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    encoder = load_encoder()
    mapped = map_scene(scene, exploration, mapping, encoder=encoder, progress=progress)
    graph = TopoGraph.from_dict(mapped.bundle.graph)
    grid = NavGrid(scene)
    if start is None:
        xy = grid.sample_positions(1, np.random.default_rng(seed))[0]
        start_pose = Pose2D(float(xy[0]), float(xy[1]), 0.0)
    else:
        start_pose = start_pose_or_error(grid, *start)
    env = Env(scene, CameraConfig(width=160, height=120), grid=grid)
    log_path = out / f"{prefix}decisions.jsonl"
    log_path.unlink(missing_ok=True)
    agent = NavigationAgent(env, graph, mapped.bundle.occupancy, query=GoalQuery(mapped.bundle, encoder),
                            planner=LocalPlanner.load() if planner == "learned" else None,
                            backend=make_backend(backend, **(backend_args or {})), log_path=log_path,
                            executor=ExecutorConfig(planner=planner))
    instruction = Instruction(text=text or None, image=image)
    result = agent.run(instruction, start_pose)
    path = env.true_path
    prov = provenance(config={"scene": scene.name, "goal": text or "image", "backend": backend, "planner": planner},
                      seeds={"start": seed})
    ax = plot_plan(graph, mapped.bundle.occupancy, result.plans, path=path, p_end=result.p_end,
                   title=f"{text or 'image goal'}: {result.outcome}")
    files = {"decisions": str(log_path), "topdown": str(save_figure(ax, out / f"{prefix}plan_topdown.png", provenance=prov))}
    views = ego_views(scene, agent.last_local_paths)
    if views:
        files["ego_views"] = str(save_figure(plot_ego_views(views), out / f"{prefix}local_plans_ego.png", provenance=prov))
    if replay:
        markers = {"start": path[0]} | ({"p_end": np.asarray(result.p_end)} if result.p_end is not None else {})
        files["replay"] = str(save_static_html(scene, out / f"{prefix}replay.html", paths={"driven": path}, markers=markers,
                                               provenance=prov))
    summary = {"result": result.to_dict(), "path": np.round(path, 3).tolist(),
               "path_length_m": float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0,
               "files": files, "provenance": prov}
    atomic_write_text(out / f"{prefix}task.json", json.dumps(summary, indent=1, default=str))
    summary.update(graph=graph, occupancy=mapped.bundle.occupancy, ego_views=views)
    return summary


def decision_table(log_path):
    """The decision log as a table: decision, status before, action taken, backend, why, status after."""
    import pandas as pd

    rows = []
    for line in Path(log_path).read_text().splitlines():
        r = json.loads(line)
        rows.append({"decision": r["decision"], "status": r["context"]["S"].get("event"), "action": r["action_taken"],
                     "backend": r["answer"]["backend"], "fallback": r["answer"]["fallback"], "why": r["answer"]["reason"],
                     "after": r["status_after"].get("event"), "detail": r["status_after"].get("detail", "")})
    return pd.DataFrame(rows)


def ego_views(scene, local_paths: list, n: int = 4, camera: CameraConfig | None = None) -> list[dict]:
    """Up to ``n`` of a task's learned-planner calls, evenly spread over those planning beyond 1.8 m
    (the floor nearer than about 1.4 m is below the camera's view), each with its depth image
    rendered again at the recorded pose: ``depth`` (h, w) [m], ``keypoints_robot`` (k, 2) [m],
    ``fear``, ``intrinsics`` (3, 3)."""
    from .sim.camera import Camera, camera_pose

    if not local_paths:
        return []
    # the floor is in view from about 1.4 m ahead: prefer calls whose path reaches beyond that
    far = [k for k, rec in enumerate(local_paths) if np.asarray(rec["keypoints_robot"])[:, 0].max() > 1.8] or \
        list(range(len(local_paths)))
    cam = Camera(scene, camera or CameraConfig(width=160, height=120))
    picks = [far[k] for k in np.unique(np.linspace(0, len(far) - 1, min(n, len(far))).round().astype(int))]
    out = []
    for i in picks:
        rec = local_paths[i]
        x, y, yaw = rec["pose"]
        obs = cam.render(camera_pose(x, y, yaw))
        out.append({"depth": obs.depth, "keypoints_robot": np.asarray(rec["keypoints_robot"]), "fear": rec["fear"],
                    "intrinsics": obs.intrinsics, "step": rec["step"]})
    return out
