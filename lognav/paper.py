"""``lognav paper``: regenerate ``paper_results/`` headless.

Runs every numbered notebook in ``notebooks/`` with papermill (each writes its own artifacts
under ``paper_results/``), then the benchmarks. A notebook whose executed copy is newer than both
the notebook and the library is skipped, so an interrupted run resumes where it stopped.
"""

from __future__ import annotations

import time
from pathlib import Path

from .provenance import REPO_ROOT, provenance, write_json

KERNEL = "lognav"
QUICK_PARAMETERS = {
    "00_scenes": {"width": 160, "height": 120},
    "01_scene_representation": {"n_rooms": 4, "width": 160, "height": 120, "field_steps": 40},
}
"""Small parameters per notebook for ``--quick`` runs (the tests use the same)."""


def ensure_kernel(name: str = KERNEL) -> None:
    """Register this interpreter's Jupyter kernel under ``name`` if it is missing."""
    import subprocess
    import sys

    from jupyter_client.kernelspec import KernelSpecManager

    if name not in KernelSpecManager().find_kernel_specs():
        subprocess.run([sys.executable, "-m", "ipykernel", "install", "--sys-prefix", "--name", name,
                        "--display-name", "Python (lognav)"], check=True, capture_output=True)


def _library_mtime() -> float:
    return max(p.stat().st_mtime for p in (REPO_ROOT / "lognav").rglob("*.py"))


def run_paper(out_dir="paper_results", quick: bool = False, notebooks_dir=None) -> dict:
    """Execute all notebooks and benchmarks; returns ``{name: status}``."""
    import papermill as pm

    out_dir = Path(out_dir)
    executed_dir = out_dir / "notebooks"
    executed_dir.mkdir(parents=True, exist_ok=True)
    notebooks_dir = Path(notebooks_dir or REPO_ROOT / "notebooks")
    ensure_kernel()
    summary, durations = {}, {}
    newest_code = _library_mtime()
    for nb in sorted(notebooks_dir.glob("[0-9][0-9]_*.ipynb")):
        target = executed_dir / nb.name
        if target.exists() and target.stat().st_mtime > max(nb.stat().st_mtime, newest_code) and not quick:
            summary[nb.stem] = "up to date (skipped)"
            continue
        params = {"out_dir": str(out_dir.resolve())}
        if quick:
            params.update(QUICK_PARAMETERS.get(nb.stem, {}))
        t0 = time.perf_counter()
        tmp = target.with_suffix(".partial.ipynb")
        pm.execute_notebook(str(nb), str(tmp), parameters=params, kernel_name=KERNEL, progress_bar=True,
                            cwd=str(REPO_ROOT))
        tmp.replace(target)
        durations[nb.stem] = round(time.perf_counter() - t0, 1)
        summary[nb.stem] = f"ran in {durations[nb.stem]} s"
    from .bench import render

    t0 = time.perf_counter()
    render.run(out_dir=out_dir / "bench", n_frames=10 if quick else 30)
    durations["bench_render"] = round(time.perf_counter() - t0, 1)
    summary["bench render"] = f"ran in {durations['bench_render']} s"
    write_json(out_dir / "paper_run.json", {"summary": summary, "provenance": provenance({"quick": quick}, durations=durations)})
    return summary
