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
from .agent.loop import Instruction, NavigationAgent, TaskInterrupted
from .encoders import load_encoder
from .errors import LognavError, UsageError
from .io.atomic import atomic_write_text, deferred_interrupt
from .memory.query import GoalQuery
from .memory.topology import TopoGraph
from .pipeline import map_scene
from .planning.local_planner import LocalPlanner
from .provenance import provenance
from .scenes.navigability import NavGrid
from .sim.camera import CameraConfig
from .sim.env import Env
from .sim.robot import Pose2D, start_pose_or_error


class GoalError(LognavError, ValueError):
    """A navigation goal that cannot be used as given (empty, or none at all)."""


def choose_goal(text: str | None, image=None, point=None) -> tuple[dict, str]:
    """The one goal a task goes for, and a note for the user when more than one was given: an
    image before a 3D point before a text (the most specific first).

    Returns
    -------
    goal : dict
        Exactly one of ``text``, ``image``, ``point`` set, the others None.
    note : str
        Empty, or which goal is used and which are not.

    Raises
    ------
    GoalError
        If no goal is given (a blank text counts as none), or a point is not 2 or 3 finite numbers.
    """
    text = (text or "").strip() or None
    if point is not None:
        point = np.asarray(point, float).reshape(-1)
        if point.size not in (2, 3) or not np.all(np.isfinite(point)):
            raise GoalError(f"a point goal needs 2 or 3 finite coordinates X Y [Z] in metres, got {point.tolist()}")
        point = tuple(float(v) for v in point)
    given = {"image": image, "point": point, "text": text}
    present = [k for k, v in given.items() if v is not None]
    if not present:
        raise GoalError("no goal: give a text goal (e.g. \"the bed in the bedroom\"), an image of the goal "
                        "object (--image FILE, from `lognav goal-image SCENE OBJECT -o FILE`) or a point (--point X Y Z)")
    used = present[0]
    unused = [f"the text {text!r}" if k == "text" else f"the {k}" for k in present[1:]]
    note = f"the {used} is the goal ({' and '.join(unused)} not used)" if unused else ""
    return {k: (v if k == used else None) for k, v in given.items()}, note


def navigate_task(scene, text: str = "", image=None, point=None, backend: str = "rules", backend_args: dict | None = None,
                  out_dir="navigate_out", start=None, seed: int = 0, planner: str = "learned", replay: bool = True,
                  exploration=None, mapping=None, prefix: str = "", progress: bool = True, bundle=None,
                  echo=None) -> dict:
    """Run one task and write its files, whatever its outcome.

    Parameters
    ----------
    scene : Scene
    text : str
        Text goal (not used when an image or a point is given: see :func:`choose_goal`).
    image : (h, w, 3) uint8, optional
        A view of the goal object.
    point : (3,) or (2,) float, world frame [m], optional
        A goal point (snapped by the query to the nearest reachable place within 1 m).
        One goal is used: an image before a point before a text (:func:`choose_goal`).
    backend : {"rules", "llamacpp", "openai"}
    backend_args : dict
        ``url``, ``model``, ``timeout`` (openai), ``model_path`` (llamacpp). The backend is made
        before the house is mapped, so a bad model or URL fails at once.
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
    progress : bool
        Progress bars while mapping.
    bundle : MapBundle, optional
        A map of this house built before (``lognav map``): used instead of mapping it.
    echo : callable, optional
        Gets one line per decision and every note (``print`` to a console).

    Returns
    -------
    dict
        ``result`` (:meth:`TaskResult.to_dict`; outcome ``arrived``, ``error`` or ``interrupted``),
        ``notes``, ``who_decided`` (counts), ``path`` (n, 2), ``path_length_m``, ``files`` (name ->
        path), and the objects for display: ``graph``, ``occupancy``, ``ego_views``.
    """
    from .planning.executor import ExecutorConfig

    chosen, note = choose_goal(text, image, point)
    text, image, point = chosen["text"], chosen["image"], chosen["point"]
    notes = [note] if note else []
    if note and echo is not None:
        echo(f"note: {note}")
    chooser = make_backend(backend, **(backend_args or {}))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    encoder = load_encoder()
    if bundle is None:
        bundle = map_scene(scene, exploration, mapping, encoder=encoder, progress=progress).bundle
    graph = TopoGraph.from_dict(bundle.graph)
    grid = NavGrid(scene)
    if start is None:
        xy = grid.sample_positions(1, np.random.default_rng(seed))[0]
        start_pose = Pose2D(float(xy[0]), float(xy[1]), 0.0)
    else:
        start_pose = start_pose_or_error(grid, *start)
    env = Env(scene, CameraConfig(width=160, height=120), grid=grid)
    log_path = out / f"{prefix}decisions.jsonl"
    log_path.unlink(missing_ok=True)
    agent = NavigationAgent(env, graph, bundle.occupancy, query=GoalQuery(bundle, encoder),
                            planner=LocalPlanner.load() if planner == "learned" else None,
                            backend=chooser, log_path=log_path, executor=ExecutorConfig(planner=planner), echo=echo)
    from .viz import meshcat_view, navigation_views, topdown  # noqa: F401 -- before the task: a Ctrl-C
    # that lands inside a first import of matplotlib leaves it half-imported, and the files could not be drawn
    try:
        result = agent.run(Instruction(text=text, image=image, point=point), start_pose)
    except TaskInterrupted as exc:  # still write what the task did, then say so
        result = exc.result
    goal = text or ("image goal" if image is not None else f"point ({', '.join(f'{v:.2f}' for v in point)}) m")
    path = np.asarray(env.true_path, float).reshape(-1, 2)
    if not len(path):
        path = start_pose.xy[None].copy()
    who = who_decided(agent.last_decisions)
    prov = provenance(config={"scene": scene.name, "goal": goal, "backend": backend, "planner": planner},
                      seeds={"start": seed})
    with deferred_interrupt():  # the task is done: Ctrl-C now must not lose its files
        files = write_task_files(scene, graph, bundle.occupancy, result, path, goal, out, prefix, prov, replay)
        views = ego_views(scene, agent.last_local_paths)
        if views:
            from .viz.navigation_views import plot_ego_views
            from .viz.topdown import save_figure

            files["ego_views"] = str(save_figure(plot_ego_views(views), out / f"{prefix}local_plans_ego.png", provenance=prov))
        summary = {"result": result.to_dict(), "notes": notes, "who_decided": who, "path": np.round(path, 3).tolist(),
                   "path_length_m": float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0,
                   "files": {**files, "task": str(out / f"{prefix}task.json")}, "provenance": prov}
        atomic_write_text(out / f"{prefix}task.json", json.dumps(summary, indent=1, default=str))
    summary.update(graph=graph, occupancy=bundle.occupancy, ego_views=views)
    return summary


def navigation_examples(houses, goals, out_dir="paper_results", width: int = 320, height: int = 240,
                        field_steps: int | None = None, seed: int = 0, prefix: str = "05_", progress: bool = True) -> list:
    """One task per house (the paper's navigation figure): procedural house ``houses[k]`` (``rows``
    seed), text goal ``goals[k]``, the map of a ``width`` x ``height`` exploration (cached), the rules
    backend and the learned planner; each task's files are written with ``prefix`` and its index.

    Raises
    ------
    UsageError
        ``houses`` and ``goals`` of different lengths, or empty.
    """
    from dataclasses import replace

    from .explore.config import ExplorationConfig
    from .memory.mapping import MappingConfig
    from .scenes.generators import generate

    houses, goals = list(houses), list(goals)
    if not houses or len(houses) != len(goals):
        raise UsageError(f"give one goal per house: {len(houses)} houses, {len(goals)} goals")
    mapping = MappingConfig()
    if field_steps is not None:
        mapping = replace(mapping, field=replace(mapping.field, steps=int(field_steps)))
    return [navigate_task(generate(int(h), "rows"), text=g, out_dir=out_dir, seed=seed, replay=False,
                          exploration=ExplorationConfig(width=width, height=height), mapping=mapping,
                          prefix=f"{prefix}{k}_", progress=progress) for k, (h, g) in enumerate(zip(houses, goals))]


def task_title(goal: str, result) -> str:
    """The pictures' title: the goal, the outcome and, unless it arrived, why."""
    if result.outcome == "arrived":
        return f"{goal}: arrived"
    return f"{goal}: {result.outcome if result.outcome != 'error' else 'not arrived'} -- {result.reason}"


def write_task_files(scene, graph, occupancy, result, path, goal: str, out: Path, prefix: str, prov: dict,
                     replay: bool) -> dict:
    """The top-down PNG (the plans over G, the driven path, start, p_end, stop, a legend and the
    outcome in the title) and the meshcat replay, for any outcome (a task that never moved
    included: its start and the reason)."""
    from .viz.meshcat_view import save_static_html
    from .viz.navigation_views import plot_plan
    from .viz.topdown import save_figure

    title = task_title(goal, result)
    p_end = None if result.p_end is None else np.asarray(result.p_end, float)
    ax = plot_plan(graph, occupancy, result.plans, path=path, p_end=p_end, title=title)
    files = {"decisions": str(out / f"{prefix}decisions.jsonl"),
             "topdown": str(save_figure(ax, out / f"{prefix}plan_topdown.png", provenance=prov))}
    if replay:
        markers = {"start": path[0]} | ({"p_end": p_end} if p_end is not None else {}) | \
            ({"stop": path[-1]} if len(path) > 1 else {})
        files["replay"] = str(save_static_html(scene, out / f"{prefix}replay.html", paths={"driven": path},
                                               markers=markers, provenance=prov, title=title))
    return files


def who_decided(decisions) -> dict:
    """Counts over a task's decisions: ``model`` (the backend's own answer), ``forced`` (one valid
    action), ``rules`` (the rules' fallback, or the rules backend itself)."""
    counts = {"model": 0, "forced": 0, "rules": 0}
    for d in decisions:
        key = "forced" if d.forced else "rules" if (d.fallback or d.backend == "rules") else "model"
        counts[key] += 1
    return counts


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
