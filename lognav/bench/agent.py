"""``lognav bench agent``: each backend drives the same tasks, and is asked at the rules' decision points.

Tasks: point goals in EVAL houses changed after mapping (closed doors and boxes on the route,
:mod:`lognav.scenes.changes`, so that trouble and replanning occur). Each backend runs every task
in closed loop, deciding every step at which more than one action is valid (the context's O holds
only the actions valid in the current status, :func:`lognav.agent.actions.valid_actions`; where
one is valid nobody is asked). Figures per backend:

* ``<b>_arrived_share``: tasks that arrived, beside the rules' on the same tasks;
* ``<b>_model_share``: of the decisions with a choice, the share the model made itself (the rest
  the rules made: a failed or invalid answer, the circuit breaker, a repeat that changed nothing);
* ``<b>_seconds_per_decision``: median seconds of the decisions the model was asked;
* ``<b>_agreement``: at the rules' own decision points with a choice (logged contexts of the rules'
  runs), how often the backend picks the rules' action (``<b>_model_agreement`` counts only its
  own valid answers); beside them, chance: a uniform pick among the valid actions (seeded).

Backends tried: ``rules`` (the reference); ``llamacpp`` with the bundled Gemma 3 270M GGUF
(:mod:`lognav.agent.llm`; ``LOGNAV_GGUF`` names another); ``openai`` against llama-cpp-python's own
server started on loopback with the same model (``LOGNAV_LLM_URL`` names another running server).
The model is a 270M base model standing in for the paper's GPT-class agent: its figures say what
it does, not what a large model would. Backends that cannot be started are listed with the reason.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..agent.backends import BackendError, LlamaCppBackend, OpenAIBackend, RulesBackend
from ..agent.llm import LlamaServer, default_gguf
from ..agent.loop import Instruction, NavigationAgent
from ..encoders import load_encoder
from ..io.cache import cache_root
from ..planning.local_planner import LocalPlanner
from ..provenance import provenance, write_json
from ..seeds import DEFAULT_EVAL_HOUSES
from ..sim.camera import CameraConfig
from ..sim.env import Env
from ..sim.robot import Pose2D
from ..eval.changed_houses import mapped_house, route_changes


def agent_tasks(seeds, tasks_per_house: int, seed: int) -> list[dict]:
    """Point-goal tasks in houses changed on their way: ``house``, ``scene`` (changed), ``grid``,
    ``graph``, ``occupancy`` (the map as built before the change), ``start`` (x, y) and ``goal``
    (x, y) [m]."""
    encoder = load_encoder()
    tasks = []
    for house in tqdm(seeds, desc="agent bench: houses"):
        scene, mapped, graph, grid = mapped_house(house, encoder)
        rng = np.random.default_rng([seed, int(house)])
        kinds = ("closed_door", "doorway", "corridor")
        for a, b, changed, _, cgrid, _ in route_changes(scene, grid, rng, lambda k: kinds[k % 3], tasks_per_house,
                                                        10 * tasks_per_house):
            tasks.append({"house": int(house), "scene": changed, "grid": cgrid, "graph": graph,
                          "occupancy": mapped.bundle.occupancy, "start": a, "goal": b})
    return tasks


def drive(tasks, backend, planner, log_dir: Path, name: str, desc: str = "") -> list[dict]:
    """Run every task with ``backend`` deciding; one record per task: ``outcome``, ``failure``,
    ``decisions`` (each :class:`~lognav.agent.backends.Decision` as a dict) and ``log`` (the
    decision log's records)."""
    out = []
    for k, task in enumerate(tqdm(tasks, desc=desc or f"agent bench: {name} drives")):
        log = log_dir / f"{name}_{task['house']}_{k}.jsonl"
        log.unlink(missing_ok=True)
        env = Env(task["scene"], CameraConfig(width=160, height=120), grid=task["grid"])
        agent = NavigationAgent(env, task["graph"], task["occupancy"], planner=planner, backend=backend, log_path=log)
        a, b = task["start"], task["goal"]
        result = agent.run(Instruction(p_end=(float(b[0]), float(b[1]), 0.3)), Pose2D(float(a[0]), float(a[1]), 0.0))
        out.append({"outcome": result.outcome, "failure": result.failure,
                    "decisions": [asdict(d) for d in agent.last_decisions],
                    "log": [json.loads(line) for line in log.read_text().splitlines()]})
    return out


def _backends(stack: contextlib.ExitStack) -> tuple[dict, dict]:
    """The backends to ask: rules; llamacpp on ``LOGNAV_GGUF`` or the bundled GGUF; openai on
    ``LOGNAV_LLM_URL`` or, when that is not set, llama-cpp-python's own server started on loopback
    with the same model (closed by ``stack``)."""
    available, missing = {"rules": RulesBackend()}, {}
    try:
        gguf = os.environ.get("LOGNAV_GGUF") or str(default_gguf())
    except BackendError as exc:
        gguf = None
        missing["llamacpp"] = missing["openai"] = str(exc)
    if gguf:
        try:
            available["llamacpp"] = LlamaCppBackend(gguf)
        except BackendError as exc:
            missing["llamacpp"] = str(exc)
    url = os.environ.get("LOGNAV_LLM_URL")
    if not url and gguf:
        try:
            url = stack.enter_context(LlamaServer(gguf)).url
        except BackendError as exc:
            missing["openai"] = str(exc)
    if url:
        available["openai"] = OpenAIBackend(url, timeout=60.0, retries=1)
    return available, missing


def run(out_dir="paper_results/bench", seeds=DEFAULT_EVAL_HOUSES[:3], tasks_per_house: int = 3, seed: int = 0,
        log_dir=None) -> dict:
    """Every available backend drives the tasks and answers the rules' decision points; writes ``agent.json``."""
    t_start = time.perf_counter()
    log_dir = Path(log_dir or cache_root() / "agent_decisions")
    log_dir.mkdir(parents=True, exist_ok=True)
    tasks = agent_tasks(seeds, tasks_per_house, seed)
    planner = LocalPlanner.load()
    figures, per_backend, structured, durations = {"n_tasks": len(tasks)}, {}, {}, {}
    with contextlib.ExitStack() as stack:
        available, missing = _backends(stack)
        reference_runs = None
        for name, backend in available.items():
            t0 = time.perf_counter()
            runs = drive(tasks, backend, planner, log_dir, name)
            durations[name] = round(time.perf_counter() - t0, 1)
            if name == "rules":
                reference_runs = runs
            decisions = [d for r in runs for d in r["decisions"]]
            choices = [d for d in decisions if not d["forced"]]
            asked = [d for d in choices if not d["fallback"] or d["errors"]]  # the model was asked (not the breaker)
            figures[f"{name}_arrived_share"] = float(np.mean([r["outcome"] == "arrived" for r in runs])) if runs else float("nan")
            figures[f"{name}_decisions"] = len(decisions)
            figures[f"{name}_choice_decisions"] = len(choices)
            figures[f"{name}_model_share"] = (float(np.mean([not d["fallback"] for d in choices])) if choices
                                              else float("nan"))
            figures[f"{name}_seconds_per_decision"] = (float(np.median([d["seconds"] for d in asked])) if asked
                                                       else float("nan"))
            per_backend[name] = {"outcomes": [r["outcome"] for r in runs], "failures": [r["failure"] for r in runs],
                                 "fallback_reasons": sorted({d["fallback_why"] for d in choices if d["fallback"]})[:20]}
            if hasattr(backend, "structured"):
                structured[name] = backend.structured
        # the rules' decision points with a choice, asked of every backend
        points = [rec for r in (reference_runs or []) for rec in r["log"]
                  if "context" in rec and len(rec["context"]["O"]) > 1]
        reference = [p["action_taken"] for p in points]
        rng = np.random.default_rng(seed)
        chance = [list(p["context"]["O"])[rng.integers(len(p["context"]["O"]))] for p in points]
        figures["n_choice_points"] = len(points)
        figures["chance_agreement"] = (float(np.mean([c == r for c, r in zip(chance, reference)])) if points
                                       else float("nan"))
        figures["chance_expected"] = (float(np.mean([1.0 / len(p["context"]["O"]) for p in points])) if points
                                      else float("nan"))
        for name, backend in available.items():
            answers = []
            for p in tqdm(points, desc=f"agent bench: {name} at the rules' choice points"):
                if hasattr(backend, "close_breaker"):
                    backend.close_breaker()  # each point on its own: one failure must not silence the rest
                answers.append(backend.decide(p["context"]))
            agree = [d.action == r for d, r in zip(answers, reference)]
            figures[f"{name}_agreement"] = float(np.mean(agree)) if agree else float("nan")
            figures[f"{name}_model_agreement"] = (float(np.mean([a and not d.fallback for d, a in zip(answers, agree)]))
                                                  if answers else float("nan"))
            figures[f"{name}_point_fallback_share"] = (float(np.mean([d.fallback for d in answers])) if answers
                                                       else float("nan"))
    events = [p["context"]["S"].get("event") for p in points]
    figures = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in figures.items()}
    counts = {str(e): events.count(e) for e in sorted(set(events), key=str)}
    write_json(Path(out_dir) / "agent.json", {**figures, "per_backend": per_backend, "choice_point_events": counts,
                                              "not_available": missing, "provenance": provenance(
        config={"tasks_per_house": tasks_per_house, "backends": list(available), "structured_output": structured},
        seeds={"houses": [int(s) for s in seeds], "tasks": seed},
        durations={"total": round(time.perf_counter() - t_start, 1), **{f"drive_{k}": v for k, v in durations.items()}})})
    return figures
