"""Execute every notebook headless with papermill and small parameters; check what it writes.

Each notebook needs small parameters in ``lognav.paper.QUICK_PARAMETERS`` (the same ones
``lognav paper --quick`` uses) and an entry in ``NOTEBOOKS``: the files it must write into
``out_dir`` (always redirected to the test's temporary folder).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from lognav.paper import QUICK_PARAMETERS

REPO = Path(__file__).resolve().parent.parent
KERNEL = "lognav"

NOTEBOOKS = {
    "00_scenes.ipynb": {
        "outputs": {  # file name -> smallest plausible size [bytes]
            "00_scenes_topdown_procedural.png": 20_000,
            "00_scenes_topdown_procthor.png": 20_000,
            "00_scenes_topdown_home.png": 20_000,
            "00_scenes_ego_rgbd.png": 10_000,
            "00_scenes_meshcat.html": 1_000_000,
        },
    },
    "01_scene_representation.ipynb": {
        "outputs": {
            "01_exploration_occupancy.png": 15_000,
            "01_topometric_graph.png": 15_000,
            "01_query_heatmap.png": 15_000,
            "01_field_semantic.html": 1_000_000,
        },
    },
    "02_navigation_episode.ipynb": {
        "outputs": {
            "02_plan_topdown.png": 15_000,
            "02_local_plans_ego.png": 10_000,
            "02_decisions.jsonl": 1_000,
            "02_task.json": 500,
        },
    },
    "03_tab_sim.ipynb": {
        "outputs": {"tab_sim.csv": 300, "tab_sim.md": 1_000, "tab_sim_episodes.csv": 200, "tab_sim.json": 500,
                    "tab_sim.png": 10_000},
        "check": "check_tab_sim",
    },
    "04_tab_real.ipynb": {
        "outputs": {"tab_real.csv": 200, "tab_real.md": 500, "tab_real.json": 500, "tab_real.png": 10_000},
        "check": "check_robot_table",
    },
    "08_tab_ablation_local.ipynb": {
        "outputs": {"tab_ablation_local.csv": 100, "tab_ablation_local.md": 400, "tab_ablation_local.json": 500,
                    "tab_ablation_local.png": 10_000},
        "check": "check_robot_table",
    },
    "05_fig_navigation.ipynb": {
        "outputs": {"05_fig_navigation.png": 20_000, "05_0_task.json": 500, "05_0_plan_topdown.png": 15_000},
    },
    "06_tab_runs.ipynb": {
        "outputs": {"tab_runs.csv": 100, "tab_runs.md": 400, "tab_runs.json": 300, "tab_runs.png": 10_000},
        "check": "check_tab_runs",
    },
    "07_fig_ablation_global.ipynb": {
        "outputs": {"fig_ablation_global.csv": 100, "fig_ablation_global.md": 300, "fig_ablation_global.json": 300,
                    "fig_ablation_global.png": 10_000},
        "check": "check_fig_ablation_global",
    },
}


def check_robot_table(out_dir: Path) -> None:
    """A robot table read back: every row of the paper's present, one trial a row (two planners for
    the ablation), counts within the trials, the paper's numbers beside ours."""
    (name, n_rows, planners), = [spec for spec in (("tab_real", 6, 1), ("tab_ablation_local", 4, 2))
                                 if (out_dir / f"{spec[0]}.json").is_file()]
    data = json.loads((out_dir / f"{name}.json").read_text())
    assert len(data["rows"]) == n_rows and len(data["trials"]) == n_rows * planners
    for trial in data["trials"]:
        assert trial["path_length_m"] >= 0 and trial["sim_time_s"] >= 0 and isinstance(trial["success"], bool)
    if name == "tab_real":
        assert all(r["sr"] in ("0/1", "1/1") and r["trials"] == 1 for r in data["rows"])
    else:
        assert all(r["lognav_trials"] == r["without_local_planning_trials"] == 1 for r in data["rows"])
    assert "10/10" in (out_dir / f"{name}.md").read_text()  # the paper's, cited beside ours


def check_tab_runs(out_dir: Path) -> None:
    """Every method's SPL@n read back, in range, the paper's rows beside ours."""
    import csv

    rows = {r["method"]: r for r in csv.DictReader((out_dir / "tab_runs.csv").open())}
    assert set(rows) == {"cow", "esc"}
    for r in rows.values():
        assert all(0.0 <= float(r[k]) <= float(r[k.replace("spl", "sr")]) <= 1.0 for k in r if k.startswith("spl@"))
    assert rows["esc"]["keeps_map"] == "True" and rows["cow"]["keeps_map"] == "False"
    assert "- / 0.083" in (out_dir / "tab_runs.md").read_text()  # the paper's LOG-Nav SPL@1, cited (not run here)


def check_fig_ablation_global(out_dir: Path) -> None:
    """Both methods' rows read back, on the same episodes, in range, the bins ordered."""
    import csv

    rows = list(csv.DictReader((out_dir / "fig_ablation_global.csv").open()))
    assert {r["method"] for r in rows} == {"lognav", "lognav_no_global"}
    for method in ("lognav", "lognav_no_global"):
        mine = [r for r in rows if r["method"] == method]
        assert sum(int(r["n"]) for r in mine) == 2  # the smoke profile's two episodes, each in one bin
        assert all(0.0 <= float(r["spl"]) <= float(r["sr"]) <= 1.0 for r in mine)
        assert [float(r["lo_m"]) for r in mine] == sorted(float(r["lo_m"]) for r in mine)


def check_tab_sim(out_dir: Path) -> None:
    """The smoke table's numbers read back: every method of the profile measured, in range, SPL <= SR,
    the paper's rows present and marked as cited, the JSON's figures those of the CSV."""
    import csv

    from lognav.eval.tables import PROFILES

    rows = list(csv.DictReader((out_dir / "tab_sim.csv").open()))
    ours = [r for r in rows if r["cited"] == "False"]
    cited = [r for r in rows if r["cited"] == "True"]
    config = PROFILES["smoke"]
    pooled = {r["method"]: r for r in ours if r["suite"] == "all" and r["task"] == "objectnav"}
    assert set(pooled) == set(config.methods)
    for r in ours:
        sr, spl, n = float(r["sr"]), float(r["spl"]), int(r["n"])
        assert 0.0 <= spl <= sr <= 1.0 and n == config.episodes_per_task * len(config.procedural_seeds)
        assert float(r["sr_lo"]) <= sr <= float(r["sr_hi"])
    assert {r["method"] for r in cited} >= {"cow", "zson", "psl", "hovsg", "lognav"} and all(r["n"] == "" for r in cited)
    figures = json.loads((out_dir / "tab_sim.json").read_text())["figures"]
    assert figures["lognav_objectnav_sr"] == float(pooled["lognav"]["sr"])
    assert "| CoW (`cow`) |" in (out_dir / "tab_sim.md").read_text()

ALL = sorted(p.name for p in (REPO / "notebooks").glob("*.ipynb"))


def _kernel_python():
    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

    try:
        return KernelSpecManager().get_kernel_spec(KERNEL).argv[0]
    except NoSuchKernel:
        return None


def _is_this_environment(python) -> bool:
    """Whether ``python`` lives in this interpreter's bin folder (``python`` or ``python3`` alike)."""
    return python is not None and Path(python).parent.resolve() == Path(sys.executable).parent.resolve()


@pytest.fixture(scope="session")
def kernel():
    """The ``lognav`` Jupyter kernel, registered for this interpreter's prefix if missing."""
    if not _is_this_environment(_kernel_python()):
        subprocess.run([sys.executable, "-m", "ipykernel", "install", "--sys-prefix", "--name", KERNEL,
                        "--display-name", "Python (lognav)"], check=True, capture_output=True, timeout=120)
    found = _kernel_python()
    if not _is_this_environment(found):
        pytest.fail(f"Jupyter kernel {KERNEL!r} runs {found}, not this interpreter {sys.executable}: another "
                    f"kernelspec of that name shadows the one in {sys.prefix} (see `jupyter kernelspec list`)")
    return KERNEL


def test_every_notebook_has_test_parameters():
    missing = sorted(set(ALL) - set(NOTEBOOKS))
    assert not missing, f"add the expected outputs of {missing} to NOTEBOOKS in {__file__}"
    no_params = sorted(n for n in ALL if Path(n).stem not in QUICK_PARAMETERS)
    assert not no_params, f"add small parameters for {no_params} to lognav.paper.QUICK_PARAMETERS"


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in ALL if n in NOTEBOOKS])
def test_notebook_runs(name, kernel, tmp_path):
    import nbformat
    import papermill as pm
    from test_notebook_outputs import progress_lines

    from lognav.paper import _notebook_env
    from lognav.viz import is_blank

    spec = NOTEBOOKS[name]
    out_dir = tmp_path / "results"
    executed = tmp_path / name
    params = {**QUICK_PARAMETERS[Path(name).stem], "out_dir": str(out_dir)}
    try:
        with _notebook_env():  # the kernel's environment under `lognav paper`
            pm.execute_notebook(str(REPO / "notebooks" / name), str(executed), parameters=params, kernel_name=kernel,
                                cwd=str(tmp_path), progress_bar=False, log_output=False, execution_timeout=600)
    except pm.PapermillExecutionError as exc:
        pytest.fail(f"{name} failed in cell {exc.exec_count}: {exc.ename}: {exc.evalue}")

    nb = nbformat.read(executed, as_version=4)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors, [f"{e.ename}: {e.evalue}" for e in errors]
    bars = progress_lines(json.loads(executed.read_text()))
    assert not bars, f"{name} saved {len(bars)} progress-bar lines, e.g. {bars[:3]}"
    assert any("parameters" in c.metadata.get("tags", []) for c in nb.cells), "no cell tagged 'parameters'"
    assert any("injected-parameters" in c.metadata.get("tags", []) for c in nb.cells)
    for fname, min_size in spec["outputs"].items():
        path = out_dir / fname
        assert path.is_file(), f"{name} did not write {fname}"
        assert path.stat().st_size >= min_size, f"{fname} is only {path.stat().st_size} bytes"
        if path.suffix == ".png":
            assert not is_blank(path), f"{fname} is blank"
        if path.suffix == ".html":
            assert "new MeshCat.Viewer" in path.read_text(), f"{fname} is not a meshcat page"
    if "check" in spec:
        globals()[spec["check"]](out_dir)
    # figures are displayed inline, not only saved
    pngs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
            if "image/png" in o.get("data", {})]
    assert pngs, f"{name} displays no figure"
