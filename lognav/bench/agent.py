"""``lognav bench agent``: on logged decision points, how often each backend picks the rules' action.

Decision points come from real tasks: the rules agent runs tasks in EVAL houses changed after
mapping (closed doors and boxes on the route, :mod:`lognav.scenes.changes`, so that trouble and
replanning occur), every context is logged, and each backend is then asked for each logged
context. Figures per backend: agreement with the rules (overall and per status event; a fallback
answer is the rules' own, so ``*_model_agreement`` counts the model's valid answers only), the
share of answers that were invalid and fell back to the rules, and the median latency. Beside
them, chance: a uniform pick among the actions allowed at each point (seeded). The ``openai``
backend asks for structured output (a JSON schema whose action is an enum of the allowed names;
the style the server took is in the provenance).

Backends tried: ``rules`` (the reference, agreement 1 by construction); ``llamacpp`` with the
bundled Gemma 3 270M GGUF (:mod:`lognav.agent.llm`; ``LOGNAV_GGUF`` names another); ``openai``
against llama-cpp-python's own server started on loopback with the same model (``LOGNAV_LLM_URL``
names another running server instead). The model is a 270M base model standing in for the paper's
GPT-class agent: its figures say what it does, not what a large model would. Backends that cannot
be started are listed as such with the reason.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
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
from .changes import mapped_house, route_changes


def decision_points(seeds, tasks_per_house: int, seed: int, log_dir: Path) -> list[dict]:
    """Run rules-agent tasks in changed houses and return every logged decision record."""
    encoder = load_encoder()
    planner = LocalPlanner.load()
    records = []
    for house in tqdm(seeds, desc="agent bench: decision points"):
        scene, mapped, graph, grid = mapped_house(house, encoder)
        rng = np.random.default_rng([seed, int(house)])
        kinds = ("closed_door", "doorway", "corridor")
        tasks = route_changes(scene, grid, rng, lambda k: kinds[k % 3], tasks_per_house, 10 * tasks_per_house)
        for done, (a, b, changed, _, cgrid, _) in enumerate(tasks, start=1):
            log = log_dir / f"{house}_{done}.jsonl"
            log.unlink(missing_ok=True)
            env = Env(changed, CameraConfig(width=160, height=120), grid=cgrid)
            agent = NavigationAgent(env, graph, mapped.bundle.occupancy, planner=planner, log_path=log)
            agent.run(Instruction(p_end=(float(b[0]), float(b[1]), 0.3)), Pose2D(float(a[0]), float(a[1]), 0.0))
            records += [json.loads(line) for line in log.read_text().splitlines()]
    return records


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
    """Collect decision points, ask every available backend, write ``agent.json``."""
    t_start = time.perf_counter()
    log_dir = Path(log_dir or cache_root() / "agent_decisions")
    log_dir.mkdir(parents=True, exist_ok=True)
    points = decision_points(seeds, tasks_per_house, seed, log_dir)
    reference = [p["action_taken"] for p in points]
    events = [p["context"]["S"].get("event") for p in points]
    rng = np.random.default_rng(seed)
    chance = [list(p["context"]["O"])[rng.integers(len(p["context"]["O"]))] for p in points]
    figures = {"n_decision_points": len(points),
               "chance_agreement": float(np.mean([c == r for c, r in zip(chance, reference)])) if points else float("nan"),
               "chance_expected": float(np.mean([1.0 / len(p["context"]["O"]) for p in points])) if points else float("nan")}
    per_event, structured = {}, {}
    with contextlib.ExitStack() as stack:
        available, missing = _backends(stack)
        for name, backend in available.items():
            answers = [backend.decide(p["context"]) for p in tqdm(points, desc=f"agent bench: {name}")]
            agree = [d.action == r for d, r in zip(answers, reference)]
            figures[f"{name}_agreement"] = float(np.mean(agree)) if agree else float("nan")
            figures[f"{name}_fallback_share"] = float(np.mean([d.fallback for d in answers])) if answers else float("nan")
            # the model's own choices: a fallback is the rules' answer, so it counts as no agreement
            figures[f"{name}_model_agreement"] = (float(np.mean([a and not d.fallback for d, a in zip(answers, agree)]))
                                                  if answers else float("nan"))
            if hasattr(backend, "structured"):
                structured[name] = backend.structured
            figures[f"{name}_latency_ms_median"] = (float(np.median([d.seconds for d in answers]) * 1e3) if answers
                                                    else float("nan"))
            per_event[name] = {e: float(np.mean([a for a, ev in zip(agree, events) if ev == e]))
                               for e in sorted(set(events), key=str)}
    figures = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in figures.items()}
    counts = {str(e): events.count(e) for e in sorted(set(events), key=str)}
    write_json(Path(out_dir) / "agent.json", {**figures, "per_event_agreement": per_event, "events": counts,
                                              "not_available": missing, "provenance": provenance(
        config={"tasks_per_house": tasks_per_house, "backends": list(available), "structured_output": structured},
        seeds={"houses": [int(s) for s in seeds], "tasks": seed}, durations={"total": round(time.perf_counter() - t_start, 1)})})
    return figures
