"""``lognav paper``: regenerate ``paper_results/`` headless and say whether it reproduced.

Runs every numbered notebook in ``notebooks/`` with papermill (each writes its own artifacts under
``paper_results/``), then every registered benchmark (:data:`lognav.bench.BENCHMARKS`), then
compares each benchmark's headline figures with the committed ones and writes
``paper_results/reproduction.json`` and ``.md``.

Skipping is decided by a *content key* per step: the sha256 of the step's notebook or benchmark
parameters, the notebook file, the library's source, ``data/``, ``environment.lock``,
``pyproject.toml`` and the machine's architecture. A finished step records its key under
``.cache/paper/``; a later run skips it only while the key is the same and its outputs exist, so an
interrupted run resumes where it stopped and any change reruns what it can affect. File times
play no part (after ``git clone`` they are checkout times). ``force=True`` reruns everything.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import platform
import re
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .bench import BENCHMARKS, Figure
from .errors import UsageError
from .io.atomic import atomic_write_text
from .io.cache import cache_dir as default_cache_dir
from .provenance import REPO_ROOT, git_commit, provenance, write_json

KERNEL = "lognav"
QUICK_PARAMETERS = {
    "00_scenes": {"width": 160, "height": 120},
    "01_scene_representation": {"n_rooms": 4, "width": 160, "height": 120, "field_steps": 40},
    "02_navigation_episode": {"n_rooms": 4, "width": 160, "height": 120, "field_steps": 40, "replay": False, "goal": "bed"},
    "03_tab_sim": {"profile": "smoke"},
    "04_tab_real": {"profile": "smoke"},
    "05_fig_navigation": {"houses": [10000], "goals": ["bed"], "width": 160, "height": 120, "field_steps": 40},
    "06_tab_runs": {"profile": "smoke"},
    "07_fig_ablation_global": {"profile": "smoke"},
    "08_tab_ablation_local": {"profile": "smoke"},
}
"""Small parameters per notebook for ``--quick`` runs and the tests (tests/test_notebooks.py)."""

def _table_figures(methods, tasks, tolerance: float) -> tuple[Figure, ...]:
    return tuple(Figure(f"figures.{m}_{t}_{k}", tolerance) for m in methods for t in tasks for k in ("sr", "spl"))


NOTEBOOK_HEADLINES = {
    "03_tab_sim": ("tab_sim.json", _table_figures(("cow", "l3mvn", "esc", "vlfm", "pixnav", "hovsg"),
                                                  ("objectnav", "instancenav_text"), 0.03)
                   + _table_figures(("lognav",), ("objectnav", "instancenav_text", "instancenav_image"), 0.03)),
    "04_tab_real": ("tab_real.json", tuple(Figure(f"figures.{t}_{g}_sr", 0.2) for t in ("chair", "sink", "couch")
                                           for g in ("text", "image"))),
    "06_tab_runs": ("tab_runs.json", tuple(Figure(f"figures.{m}_spl@{n}", 0.05) for m in ("cow", "vlfm", "pixnav", "l3mvn",
                                                                                       "esc", "lognav")
                                           for n in (1, 10, 20, 30, 60))),
    "08_tab_ablation_local": ("tab_ablation_local.json",
                              tuple(Figure(f"figures.{p}_{n}_success", 2) for p in ("without_local_planning", "lognav")
                                    for n in range(4))),
    "07_fig_ablation_global": ("fig_ablation_global.json",
                               tuple(Figure(f"figures.{m}_{b}_spl", 0.05) for m in ("lognav", "lognav_no_global")
                                     for b in ("0-3m", "3-6m", "6-9m", "9-12m", "ge12m"))),
}
"""Notebooks whose table joins the headline figures: notebook stem -> (the JSON it writes, its
figures). A rerun on one machine gives the same records (the tolerance is for another machine's
floating point: a different stop in a few of some 240 episodes per method)."""

SOURCE_GLOBS = ("lognav/**/*.py", "data/**/*", "environment.lock", "pyproject.toml")
"""Files whose content every step's key includes (relative to the repository)."""


@dataclass(frozen=True)
class Step:
    """One unit of ``lognav paper``: a notebook or a benchmark."""

    name: str
    """Shown in the summary (``notebook 00_scenes``, ``bench query``)."""
    outputs: tuple[str, ...]
    """Files it writes, relative to the output folder; all must exist for a skip."""
    key_parts: dict
    """What the content key hashes besides the shared source digest (parameters, file digests)."""
    action: Callable[[Path], object]
    """Runs the step; gets the output folder."""
    headline: tuple[Figure, ...] = ()
    """Figures of ``outputs[0]`` (a JSON) to compare with the committed run."""


def _sha256_file(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def source_digest(root: Path = REPO_ROOT) -> str:
    """sha256 over the library, its data, the lock and the machine's architecture."""
    h = hashlib.sha256(platform.machine().encode())
    files = sorted({p for pattern in SOURCE_GLOBS for p in root.glob(pattern) if p.is_file()})
    for path in files:
        if "__pycache__" in path.parts:
            continue
        h.update(str(path.relative_to(root)).encode())
        h.update(_sha256_file(path).encode())
    return h.hexdigest()


def step_key(step: Step, digest: str) -> str:
    """The content key of ``step``: any change to what it reads changes it."""
    payload = json.dumps({"step": step.name, "parts": step.key_parts, "source": digest}, sort_keys=True, default=str)
    return hashlib.sha256(payload.encode()).hexdigest()


def ensure_kernel(name: str = KERNEL) -> None:
    """Register this interpreter's Jupyter kernel under ``name`` if it is missing."""
    import sys

    from jupyter_client.kernelspec import KernelSpecManager

    if name not in KernelSpecManager().find_kernel_specs():
        subprocess.run([sys.executable, "-m", "ipykernel", "install", "--sys-prefix", "--name", name,
                        "--display-name", "Python (lognav)"], check=True, capture_output=True)


NOTEBOOK_ENV = {"TQDM_DISABLE": "1", "HF_HUB_DISABLE_PROGRESS_BARS": "1"}
"""Environment the notebooks' kernels start with: other libraries' default progress bars (tqdm's,
Hugging Face's "Loading weights") stay out of the saved outputs. lognav's own bars follow the
notebooks' ``progress`` parameter (False): an explicit ``tqdm(disable=...)``, and every
``tqdm.notebook`` bar, ignores ``TQDM_DISABLE``."""


@contextlib.contextmanager
def _notebook_env():
    """``os.environ`` with :data:`NOTEBOOK_ENV` while the block runs (a kernel started inside inherits it)."""
    saved = {k: os.environ.get(k) for k in NOTEBOOK_ENV}
    os.environ.update(NOTEBOOK_ENV)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _notebook_action(notebook: Path, params: dict):
    def run(out_dir: Path) -> None:
        import papermill as pm

        ensure_kernel()
        target = out_dir / "notebooks" / notebook.name
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_suffix(".partial.ipynb")
        with _notebook_env():
            pm.execute_notebook(str(notebook), str(tmp), parameters={**params, "out_dir": str(out_dir.resolve())},
                                kernel_name=KERNEL, progress_bar=False, cwd=str(REPO_ROOT))
        tmp.replace(target)  # only a finished notebook counts as an output
    return run


def _notebook_outputs(notebook: Path) -> tuple[str, ...]:
    return (f"notebooks/{notebook.name}",)


def paper_steps(quick: bool = False, notebooks_dir=None, benchmarks=None) -> list[Step]:
    """Every step of ``lognav paper``: the numbered notebooks, then the registered benchmarks."""
    notebooks_dir = Path(notebooks_dir or REPO_ROOT / "notebooks")
    steps = []
    for nb in sorted(notebooks_dir.glob("[0-9][0-9]_*.ipynb")):
        params = dict(QUICK_PARAMETERS.get(nb.stem, {})) if quick else {}
        table, headline = NOTEBOOK_HEADLINES.get(nb.stem, (None, ()))
        outputs = ((table,) if table else ()) + _notebook_outputs(nb)
        steps.append(Step(f"notebook {nb.stem}", outputs, {"notebook": _sha256_file(nb), "parameters": params},
                          _notebook_action(nb, params), headline if not quick else ()))
    for spec in (benchmarks or BENCHMARKS).values():
        params = {**spec.params, **(spec.quick if quick else {})}
        steps.append(Step(f"bench {spec.name}", (f"bench/{spec.output_name}",), {"parameters": params},
                          lambda out_dir, spec=spec: spec.run(out_dir / "bench", quick=quick),
                          spec.headline))
    return steps


def select_steps(steps: list[Step], only) -> list[Step]:
    """The steps named in ``only`` (``query``, ``bench query``, ``00_scenes`` or ``notebook 00_scenes``),
    in run order; every step when ``only`` is empty.

    Raises
    ------
    UsageError
        A name that is no step, with the list of steps.
    """
    if not only:
        return list(steps)
    short = {s.name: s.name.split(" ", 1)[-1] for s in steps}
    wanted = {str(n).strip() for n in only}
    unknown = sorted(n for n in wanted if n not in short and n not in short.values())
    if unknown:
        raise UsageError(f"no paper step named {', '.join(map(repr, unknown))}; the steps are: "
                         + ", ".join(short.values()) + " (`lognav paper --list` shows them with their last durations)")
    return [s for s in steps if s.name in wanted or short[s.name] in wanted]


# ---------------------------------------------------------------------------------------------
# Reproduction report
# ---------------------------------------------------------------------------------------------

def lookup(data: dict, dotted_key: str):
    """``data["a"]["b"]`` for ``"a.b"``; None where a part is missing (keys may hold dots)."""
    if dotted_key in data:
        return data[dotted_key]
    head, _, rest = dotted_key.partition(".")
    if rest and isinstance(data.get(head), dict):
        return lookup(data[head], rest)
    return None


def verdict(figure: Figure, committed, reproduced) -> str:
    """same / within tolerance / differs; timings are shown, never judged."""
    if committed is None:
        return "new (not in the committed run)"
    if reproduced is None:
        return "missing from this run"
    if figure.timing:
        return "timing (machine-dependent, not judged)"
    diff = abs(float(reproduced) - float(committed))
    if diff <= 1e-12:
        return "same"
    return "within tolerance" if diff <= figure.tolerance + 1e-12 else "differs"


JUDGED_OK = ("same", "within tolerance")

NOTHING_COMPARED = "nothing compared"
"""The verdict of a run whose steps have no headline figures (e.g. ``--only 00_scenes``): no proof either way."""


def _git(*args) -> str | None:
    """git's stdout (stripped) in the repository, or None where git fails or is missing."""
    try:
        out = subprocess.run(["git", *args], cwd=REPO_ROOT, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def committed_json(relative_path: str, reference_dir: Path):
    """A result file as committed: ``git show HEAD:...`` inside the repository, else the file."""
    reference_dir = Path(reference_dir).resolve()
    path = reference_dir / relative_path
    try:
        shown = _git("show", f"HEAD:{path.relative_to(REPO_ROOT).as_posix()}")
        if shown is not None:
            return json.loads(shown)
    except (ValueError, json.JSONDecodeError):
        pass
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def snapshot_committed(steps: list[Step], reference_dir: Path) -> dict:
    """``{step name: committed JSON or None}`` for the steps with headline figures (read before running)."""
    return {s.name: committed_json(s.outputs[0], reference_dir) for s in steps if s.headline}


def house_differences(committed: dict | None, reproduced: dict | None) -> list[dict]:
    """Houses whose whole-number figures (rooms, doors, matches...) differ between two results
    with a ``houses`` list of per-house rows (``{"house": name, ...}``; timings ``*_s`` and bools
    left out): ``[{"house", "fields": {key: [committed, this run]}}]``. A headline mean can
    reproduce while a loss in one house and a gain in another cancel; this shows them."""
    if not committed or not reproduced:
        return []
    old_rows = {r.get("house"): r for r in committed.get("houses", ()) if isinstance(r, dict)}
    out = []
    for row in reproduced.get("houses", ()):
        old = old_rows.get(row.get("house")) if isinstance(row, dict) else None
        if old is None:
            continue
        fields = {k: [old.get(k), v] for k, v in row.items()
                  if isinstance(v, int) and not isinstance(v, bool) and not k.endswith("_s") and old.get(k) != v}
        if fields:
            out.append({"house": row["house"], "fields": fields})
    return out


def reproduction_report(steps: list[Step], committed: dict, out_dir: Path) -> dict:
    """Each headline figure beside the committed one, with its tolerance and verdict, and the
    houses whose counts differ (:func:`house_differences`; shown, not judged)."""
    rows, houses = [], []
    for step in steps:
        if not step.headline:
            continue
        try:
            new = json.loads((out_dir / step.outputs[0]).read_text())
        except (OSError, json.JSONDecodeError):
            new = None
        old = committed.get(step.name)
        old_commit = lookup(old, "provenance.git_commit") if old else None
        houses += [{"step": step.name, **d} for d in house_differences(old, new)]
        for fig in step.headline:
            a = lookup(old, fig.key) if old else None
            b = lookup(new, fig.key) if new else None
            rows.append({"step": step.name, "figure": fig.key, "committed": a, "this_run": b,
                         "tolerance": None if fig.timing else fig.tolerance, "verdict": verdict(fig, a, b),
                         "committed_at": old_commit})
    judged = [r for r in rows if not r["verdict"].startswith("timing")]
    bad = [r for r in judged if r["verdict"] not in JUDGED_OK]
    # a run of notebooks alone compares nothing: say so rather than "not reproduced" (nor "reproduced")
    verdict_ = NOTHING_COMPARED if not rows else "not reproduced" if bad else "reproduced"
    return {"verdict": verdict_,
            "n_figures": len(rows), "n_judged": len(judged), "n_same": sum(r["verdict"] == "same" for r in rows),
            "n_within_tolerance": sum(r["verdict"] == "within tolerance" for r in rows),
            "n_not_reproduced": len(bad), "n_timings": len(rows) - len(judged), "figures": rows,
            "houses_differ": houses}


def _fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def report_markdown(report: dict, machine: str) -> str:
    lines = [f"# Reproduction: {report['verdict']}", "",
             f"This run ({machine}) against the committed results: {report['n_same']} figures the same, "
             f"{report['n_within_tolerance']} within tolerance, {report['n_not_reproduced']} not reproduced, "
             f"{report['n_timings']} timings shown but not judged (they depend on the machine)."
             + (" The steps run have no headline figures (notebooks only): this run neither shows nor disproves "
                "reproduction; run a benchmark step, or all of `lognav paper`, to compare."
                if report["verdict"] == NOTHING_COMPARED else "")
             + (f" Only {', '.join(report['only'])} (`--only`); not compared: {', '.join(report['not_compared'])}."
                if report.get("only") else ""), "",
             "| step | figure | committed | this run | tolerance | verdict |", "|---|---|---|---|---|---|"]
    for r in report["figures"]:
        lines.append(f"| {r['step']} | `{r['figure']}` | {_fmt(r['committed'])} | {_fmt(r['this_run'])} | "
                     f"{_fmt(r['tolerance'])} | {r['verdict']} |")
    if report.get("houses_differ"):
        lines += ["", "Houses whose counts differ (shown, not judged: the verdict is the headline figures'; "
                  "a loss in one house and a gain in another can cancel in a mean):", "",
                  "| step | house | committed -> this run |", "|---|---|---|"]
        for d in report["houses_differ"]:
            changes = "; ".join(f"`{k}` {a} -> {b}" for k, (a, b) in d["fields"].items())
            lines.append(f"| {d['step']} | {d['house']} | {changes} |")
    return "\n".join(lines) + "\n"


def results_summary(out_dir="paper_results", steps: list[Step] | None = None) -> str:
    """Markdown of every benchmark's headline figures as its JSON under ``out_dir`` holds them, each
    with the commit, machine, date and duration of the run that wrote it (its provenance).

    Written by every full ``lognav paper`` run and by ``lognav paper --results`` (which runs
    nothing) to ``paper_results/results.md``: the one place that says which figure came from which
    code, read off the results themselves, never typed.
    """
    out_dir = Path(out_dir)
    steps = steps if steps is not None else paper_steps()
    lines = ["# Results: the headline figures of each benchmark", "",
             "Generated from `paper_results/bench/*.json` (`lognav paper --results`); each row's commit, machine and "
             "date are those of the run that wrote the file. A `-dirty` commit or an `at write` commit means the "
             "tree was not clean or changed during the run. Timings depend on the machine and on what else ran.", "",
             "| benchmark | commit | machine | created | minutes | headline figures |", "|---|---|---|---|---|---|"]
    for step in steps:
        if not step.name.startswith("bench ") and not step.headline:
            continue
        label_ = step.name[6:] if step.name.startswith("bench ") else step.name
        try:
            data = json.loads((out_dir / step.outputs[0]).read_text())
        except (OSError, json.JSONDecodeError):
            lines.append(f"| {label_} | - | - | - | - | not run (no `{step.outputs[0]}`) |")
            continue
        prov = data.get("provenance") or {}
        commit = str(prov.get("git_commit") or "-")
        short = commit[:7] + ("-dirty" if commit.endswith("-dirty") else "")
        if prov.get("git_commit_at_write"):
            short += f" (at write {str(prov['git_commit_at_write'])[:7]})"
        machine_info = prov.get("machine") or {}
        machine = f"{machine_info.get('architecture', '-')}, {machine_info.get('cpus', '-')} cpus"
        total = lookup(prov, "durations_s.total")
        minutes = f"{float(total) / 60:.1f}" if isinstance(total, (int, float)) else "-"
        figures = []
        for fig in step.headline:
            value = lookup(data, fig.key)
            label = fig.key.split(".")[-1] + (" (timing)" if fig.timing else "")
            figures.append(f"{label} {_fmt(value)}")
        lines.append(f"| {label_} | {short} | {machine} | {str(prov.get('created', '-'))[:10]} | {minutes} | "
                     + "; ".join(figures) + " |")
    return "\n".join(lines) + "\n"


_REPORT_SECTION = re.compile(r"^#{1,3} Reproduction: (.+?)\s*$", re.M)
_REPORT_COMMIT = re.compile(r"^reproduction_([0-9a-f]{7,40})(?:_|\.md$)")
_REPORT_MACHINE = re.compile(r"^This run \(([^,)]+)")
_REPORT_ONLY = re.compile(r"Only (.+?) \(`--only`\)")
_REPORT_ROW = re.compile(r"^\| ((?:bench|notebook) [^|]+?) \| `[^`]*` \|(?:[^|]*\|){3} ([^|]+?) \|\s*$")


def parse_reports(out_dir="paper_results") -> list[dict]:
    """Every section of the reproduction reports under ``out_dir`` (``reproduction*.md``), per step.

    A report is what :func:`report_markdown` wrote, kept as ``reproduction_<commit>[_<steps>].md``
    (several sections allowed, each headed ``Reproduction: <verdict>``); ``reproduction.md`` is the
    last run's, its commit read off ``reproduction.json``.

    Returns
    -------
    list of dict
        ``{"report", "commit", "machine", "step", "verdict", "n_same", "n_within", "n_differs"}``
        per step a section ran: its figures' verdicts counted (timings left out); ``verdict`` is
        the step's own (``reproduced`` / ``not reproduced``, or ``ran`` for a notebook).
    """
    out_dir = Path(out_dir)
    rows = []
    for path in sorted(out_dir.glob("reproduction*.md")):
        match = _REPORT_COMMIT.match(path.name)
        commit = match.group(1) if match else None
        if commit is None and path.name == "reproduction.md":
            try:
                commit = str(json.loads((out_dir / "reproduction.json").read_text())["provenance"]["git_commit"])[:7]
            except (OSError, KeyError, TypeError, json.JSONDecodeError):
                commit = None
        text = path.read_text()
        heads = list(_REPORT_SECTION.finditer(text))
        for i, head in enumerate(heads):
            body = text[head.end():heads[i + 1].start() if i + 1 < len(heads) else len(text)]
            machine = next((m.group(1) for m in map(_REPORT_MACHINE.match, body.splitlines()) if m), None)
            only = _REPORT_ONLY.search(body)
            per_step: dict[str, list[str]] = {name: [] for name in only.group(1).split(", ")} if only else {}
            for line in body.splitlines():
                row = _REPORT_ROW.match(line)
                if row:
                    per_step.setdefault(row.group(1), []).append(row.group(2))
            for step, verdicts in per_step.items():
                judged = [v for v in verdicts if not v.startswith("timing")]
                bad = [v for v in judged if v not in JUDGED_OK]
                rows.append({"report": path.name, "commit": commit, "machine": machine, "step": step,
                             "verdict": ("not reproduced" if bad else "reproduced") if judged else "ran",
                             "n_same": judged.count("same"), "n_within": judged.count("within tolerance"),
                             "n_differs": len(bad)})
    return rows


LEDGER_PATHS = tuple(dict.fromkeys(g.split("/")[0] for g in SOURCE_GLOBS)) + ("notebooks",)
"""What "files changed since" counts: the content key's sources and the notebooks."""


def reproduction_ledger(out_dir="paper_results", steps: list[Step] | None = None) -> str:
    """Markdown: per step, its newest reproduction report (by the date of the commit that ran it),
    that step's verdict there, and how many library files changed between that commit and HEAD.

    The newest report is the one that speaks for today's code; the count of files changed since
    says how far it does (0: the same library, data and lock as HEAD).
    """
    steps = steps if steps is not None else paper_steps()
    reports = parse_reports(out_dir)
    commits = {r["commit"] for r in reports if r["commit"]}
    dates = {c: _git("show", "-s", "--format=%cI", c) for c in commits}
    changed = {c: _git("diff", "--name-only", c, "HEAD", "--", *LEDGER_PATHS) for c in commits}
    lines = ["## Reproduction: each step's newest report", "",
             "Read off the reports kept in `paper_results/reproduction*.md` (each the `reproduction.md` of a run, "
             "most by `--only` on a fresh clone, named by the commit that ran it); the newest per step by its "
             "commit's date. *files changed since* counts files of `lognav/`, `data/`, `notebooks/`, "
             "`environment.lock` and `pyproject.toml` that differ between that commit and HEAD (0: the same code).",
             "", "| step | commit | commit date | machine | verdict | same / within / differs | files changed since | "
             "reports | report |", "|---|---|---|---|---|---|---|---|---|"]
    for step in steps:
        mine = [r for r in reports if r["step"] == step.name]
        if not mine:
            lines.append(f"| {step.name} | - | - | - | no report | - | - | 0 | - |")
            continue
        newest = max(mine, key=lambda r: (dates.get(r["commit"]) or "", r["report"]))
        files = changed.get(newest["commit"])
        n_changed = "-" if files is None else str(len(files.splitlines()))
        lines.append(f"| {step.name} | {newest['commit'] or '-'} | {(dates.get(newest['commit']) or '-')[:10]} | "
                     f"{newest['machine'] or '-'} | {newest['verdict']} | {newest['n_same']} / {newest['n_within']} / "
                     f"{newest['n_differs']} | {n_changed} | {len(mine)} | `{newest['report']}` |")
    return "\n".join(lines) + "\n"


def write_results_summary(out_dir="paper_results", steps: list[Step] | None = None) -> Path:
    """Write :func:`results_summary` to ``out_dir/results.md`` (atomically)."""
    path = Path(out_dir) / "results.md"
    atomic_write_text(path, results_summary(out_dir, steps) + "\n" + reproduction_ledger(out_dir, steps))
    return path


# ---------------------------------------------------------------------------------------------
# The run
# ---------------------------------------------------------------------------------------------

def _cache_file(cache_dir: Path, out_dir: Path, step: Step) -> Path:
    folder = hashlib.sha256(str(out_dir.resolve()).encode()).hexdigest()[:12]
    return cache_dir / folder / (step.name.replace(" ", "_").replace("/", "_") + ".json")


def _is_done(record_path: Path, key: str, out_dir: Path, step: Step) -> bool:
    try:
        record = json.loads(record_path.read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return record.get("key") == key and all((out_dir / o).is_file() for o in step.outputs)


def step_states(out_dir="paper_results", quick: bool = False, steps: list[Step] | None = None, cache_dir=None,
                reference_dir=None) -> list[dict]:
    """Per step: whether a run would skip it, and how long it took last (here, else in the committed run).

    Returns
    -------
    list of dict
        ``{"step", "up_to_date", "last_duration_s", "last_run"}`` in run order; ``last_run`` says
        where the duration comes from (``this folder``, the committed result's ``committed <commit>``,
        else the committed ``paper_run.json``'s) or is None.
    """
    out_dir = Path(out_dir)
    cache_dir = Path(cache_dir or default_cache_dir("paper"))
    steps = steps if steps is not None else paper_steps(quick)
    digest = source_digest()
    last_run = committed_json("paper_run.json", Path(reference_dir or out_dir)) or {}
    run_durations = lookup(last_run, "provenance.durations_s") or {}
    rows = []
    for step in steps:
        record_path = _cache_file(cache_dir, out_dir, step)
        try:
            record = json.loads(record_path.read_text())
        except (OSError, json.JSONDecodeError):
            record = None
        duration, source = (record.get("duration_s"), "this folder") if record else (None, None)
        if duration is None and step.name.startswith("bench "):
            committed = committed_json(step.outputs[0], Path(reference_dir or out_dir))
            total = lookup(committed, "provenance.durations_s.total") if committed else None
            if total is not None:
                duration = total
                source = f"committed {str(lookup(committed, 'provenance.git_commit'))[:7]}"
        if duration is None and step.name in run_durations:
            duration = run_durations[step.name]
            source = f"committed paper run {str(lookup(last_run, 'provenance.git_commit'))[:7]}"
        rows.append({"step": step.name, "up_to_date": _is_done(record_path, step_key(step, digest), out_dir, step),
                     "last_duration_s": duration, "last_run": source})
    return rows


def run_paper(out_dir="paper_results", quick: bool = False, force: bool = False, notebooks_dir=None,
              steps: list[Step] | None = None, cache_dir=None, reference_dir=None, progress: bool = True,
              only=None) -> dict:
    """Run every step whose content key changed; then the reproduction report.

    Parameters
    ----------
    out_dir : path
        Results folder (``paper_results``).
    quick : bool
        Small parameters everywhere (a smoke run); the report then says "not compared".
    force : bool
        Rerun every step even if its content key is unchanged.
    steps : list of Step, optional
        Instead of :func:`paper_steps` (tests).
    cache_dir : path, optional
        Where content keys are recorded (default ``paper`` under the cache root, :mod:`lognav.io.cache`).
    reference_dir : path, optional
        Where the committed results live (default: ``out_dir``; read from git HEAD when inside
        the repository, so a resumed run still compares with the commit, not its own output).
    only : sequence of str, optional
        Run and compare only these steps (:func:`select_steps`); the report then says which
        steps it covers and that the others were not compared.

    Returns
    -------
    dict
        ``{"summary": {step name: status}, "reproduction": report}``.
    """
    from tqdm.auto import tqdm

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cache_dir = Path(cache_dir or default_cache_dir("paper"))
    all_steps = steps if steps is not None else paper_steps(quick, notebooks_dir)
    steps = select_steps(all_steps, only)
    committed = {} if quick else snapshot_committed(steps, Path(reference_dir or out_dir))
    commit = git_commit()
    if commit.endswith("-dirty"):
        print("lognav paper: the tree has uncommitted changes; results are stamped "
              f"{commit}: commit first if they are to be committed")
    digest = source_digest()
    summary, durations = {}, {}
    for step in tqdm(steps, desc="lognav paper", unit="step", disable=not progress):
        key = step_key(step, digest)
        record = _cache_file(cache_dir, out_dir, step)
        if not force and _is_done(record, key, out_dir, step):
            summary[step.name] = "up to date (same content key, skipped)"
            continue
        t0 = time.perf_counter()
        step.action(out_dir)
        durations[step.name] = round(time.perf_counter() - t0, 1)
        missing = [o for o in step.outputs if not (out_dir / o).is_file()]
        if missing:
            raise RuntimeError(f"{step.name} finished but did not write {missing} under {out_dir}")
        write_json(record, {"key": key, "step": step.name, "duration_s": durations[step.name],
                            "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "outputs": list(step.outputs)})
        summary[step.name] = f"ran in {durations[step.name]} s"

    machine = f"{platform.machine()}, {platform.python_version()}"
    if quick:
        report = {"verdict": "not compared (quick parameters)", "figures": []}
    else:
        report = reproduction_report(steps, committed, out_dir)
        if only:
            report["only"] = [s.name for s in steps]
            report["not_compared"] = [s.name for s in all_steps if s not in steps]
        write_json(out_dir / "reproduction.json", {**report, "provenance": provenance({"quick": quick})})
        atomic_write_text(out_dir / "reproduction.md", report_markdown(report, machine))
        write_results_summary(out_dir, all_steps)
    write_json(out_dir / "paper_run.json", {"summary": summary, "reproduction": report.get("verdict"),
                                            "provenance": provenance({"quick": quick, "force": force,
                                                                      "only": [s.name for s in steps] if only else None},
                                                                     durations=durations)})
    return {"summary": summary, "reproduction": report}
