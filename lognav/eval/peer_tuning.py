"""The peers' few parameters chosen on TUNE houses, as LOG-Nav's were: a grid search, written to
``data/peer_params.json`` (read by each peer's factory, :func:`lognav.baselines.params.tuned_config`).

The search (:data:`SEARCH`) runs in two stages, each a grid over the values listed, scored by the
mean SPL over the peer's tasks (ObjectNav and InstanceNav text) on the same TUNE episodes
(:data:`TUNE_HOUSES`: procedural ``rows`` and homes from :data:`lognav.seeds.TUNE_HOUSE_SEEDS`, a
ProcTHOR tuning house; never an evaluation house):

1. CoW's detection threshold (the stop rule every map-less peer shares);
2. with that threshold, each other peer's own parameter: the frontier ``value_weight`` of L3MVN,
   ESC and VLFM, PixNav's ``give_up_frames``.

Ties go to the value listed first (the defaults come first). Every candidate's records are cached
(resumable); the JSON keeps every candidate's score beside the choice.

Run (about 25 min on 2 cores)::

    python -m lognav.eval.peer_tuning
"""

from __future__ import annotations

import hashlib
import json
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..baselines import get_method
from ..baselines.params import PARAMS_PATH, config_class, with_params
from ..io.atomic import atomic_write_text
from ..io.cache import cache_root
from ..provenance import provenance
from ..seeds import TUNE_HOUSE_SEEDS
from .harness import HarnessConfig, method_tasks, run_method
from .suites import house_suites

TUNE_HOUSES = {"procedural_seeds": tuple(TUNE_HOUSE_SEEDS[:2]), "home_seeds": tuple(TUNE_HOUSE_SEEDS[:1]),
               "n_procthor_tune": 1}
"""The houses searched on (TUNE split only)."""

EPISODES_PER_TASK = 3
"""Episodes per task per tuning house."""

SEARCH = {
    "cow": {"threshold": (0.6, 0.5, 0.7)},
    "l3mvn": {"value_weight": (4.0, 0.0, 2.0, 8.0)},
    "esc": {"value_weight": (4.0, 0.0, 2.0, 8.0)},
    "vlfm": {"value_weight": (20.0, 0.0, 10.0, 40.0)},
    "pixnav": {"give_up_frames": (40, 20)},
}
"""Per peer, its parameter and the values tried (the default first). HOV-SG has none searched: its
map is LOG-Nav's and its path rule has no free parameter that trades anything on these houses."""

SHARED_THRESHOLD = {"l3mvn": "threshold", "esc": "threshold", "vlfm": "threshold", "pixnav": "detector.threshold"}
"""Where each peer takes CoW's chosen detection threshold (stage 2)."""


def tune_scenes():
    """The TUNE houses (:data:`TUNE_HOUSES`) as loaded scenes."""
    houses = house_suites(TUNE_HOUSES["procedural_seeds"], TUNE_HOUSES["n_procthor_tune"], TUNE_HOUSES["home_seeds"],
                          procthor_split="tune")
    return [h.load() for h in houses]


def _job(method, scene, records_path, harness, cache_dir, params):
    config = with_params(config_class(method)(), params)  # the defaults with this candidate's values
    return run_method(method, scene, records_path, harness, method_config=config, cache_dir=cache_dir, progress=False)


def score(records: list[dict]) -> float:
    """Mean over tasks of each task's mean SPL (every task weighs the same)."""
    tasks = sorted({r["task"] for r in records})
    return float(np.mean([np.mean([r["spl"] for r in records if r["task"] == t]) for t in tasks])) if tasks else 0.0


def evaluate(method: str, params: dict, scenes, cache_dir=None, workers=None, progress: bool = True) -> dict:
    """One candidate on the TUNE episodes: its ``score``, SR and SPL per task, episodes."""
    from ..pipeline import in_processes

    harness = HarnessConfig(tasks=method_tasks(method), episodes_per_task=EPISODES_PER_TASK)
    key = hashlib.sha256(json.dumps({"params": params, "harness": asdict(harness)}, sort_keys=True).encode()).hexdigest()[:12]
    folder = cache_root(cache_dir).resolve() / "tables" / "peer_tuning" / f"{method}-{key}"
    jobs = [(method, s, str(folder / f"{s.name}.jsonl"), harness, str(cache_root(cache_dir).resolve()), params)
            for s in scenes]
    records = [r for rs in in_processes(_job, jobs, workers=workers, desc=f"tune {method} {params}", progress=progress)
               for r in rs]
    per_task = {t: {"sr": round(float(np.mean([r["success"] for r in records if r["task"] == t])), 4),
                    "spl": round(float(np.mean([r["spl"] for r in records if r["task"] == t])), 4)}
                for t in sorted({r["task"] for r in records})}
    return {"params": params, "score": round(score(records), 4), "per_task": per_task, "episodes": len(records)}


def tune(methods=tuple(SEARCH), cache_dir=None, workers=None, progress: bool = True, out=PARAMS_PATH) -> dict:
    """Run the two-stage search and write ``out`` (atomically); returns what it wrote."""
    t0 = time.perf_counter()
    scenes = tune_scenes()
    result = {}

    def search(method, fixed):
        (name, values), = SEARCH[method].items()
        tried = [evaluate(method, {**fixed, name: v}, scenes, cache_dir, workers, progress) for v in values]
        best = max(range(len(tried)), key=lambda i: (tried[i]["score"], -i))  # ties: the earlier value
        result[method] = {"chosen": tried[best]["params"], "search": {name: list(values)}, "candidates": tried}

    if "cow" in methods:
        search("cow", {})
    threshold = result.get("cow", {}).get("chosen", {}).get("threshold")
    for method in methods:
        if method == "cow":
            continue
        fixed = {SHARED_THRESHOLD[method]: threshold} if threshold is not None and method in SHARED_THRESHOLD else {}
        search(method, fixed)
    payload = {"format": "lognav-peer-params", "version": 1, "objective": "mean over tasks of SPL",
               "houses": {"procedural": list(TUNE_HOUSES["procedural_seeds"]), "homes": list(TUNE_HOUSES["home_seeds"]),
                          "procthor_tune": TUNE_HOUSES["n_procthor_tune"], "scenes": [s.name for s in scenes]},
               "episodes_per_task": EPISODES_PER_TASK, "methods": result,
               "provenance": provenance({"search": {k: {n: list(v) for n, v in d.items()} for k, d in SEARCH.items()}},
                                        durations={"total_s": round(time.perf_counter() - t0, 1)})}
    atomic_write_text(Path(out), json.dumps(payload, indent=1) + "\n")
    return payload


def main(argv=None) -> int:
    methods = tuple(argv) if argv else tuple(SEARCH)
    payload = tune(methods)
    for m, r in payload["methods"].items():
        print(f"{m}: chose {r['chosen']} (scores {[c['score'] for c in r['candidates']]})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))


__all__ = ["EPISODES_PER_TASK", "SEARCH", "TUNE_HOUSES", "evaluate", "score", "tune", "tune_scenes"]
