"""The README's results table, generated from the committed result files.

Every number in the table is read from ``paper_results/bench/*.json``; the paper's numbers are the
cited reference data the navigation benchmarks store beside their own (``paper_mp3d``, the paper's
Table 1) and :data:`PAPER_LOCAL_PLANNING` (the paper's local-planning ablation). Nothing is typed
into the README by hand: ``python -m lognav.readme_table`` rewrites the table between the markers
``<!-- results-table -->`` and ``<!-- /results-table -->`` in ``README.md``, and
``tests/test_readme_table.py`` fails when the README's table is not what this module makes of the
committed files.
"""

from __future__ import annotations

import json
import re
import sys
from dataclasses import dataclass
from pathlib import Path

from .bench import BENCHMARKS

REPO_ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "<!-- results-table -->", "<!-- /results-table -->"

PAPER_LOCAL_PLANNING = {"learned": "34/40", "point": "21/40"}
"""The paper's local-planning ablation (its table "Ablations on Local Planning strategy"): SR summed
over 0-3 obstacles set after exploration, 10 runs each, LOG-Nav vs "w/o Local Planning" (real robot)."""


@dataclass(frozen=True)
class Row:
    """One row: a figure (or figures joined by " / ") of one benchmark's JSON."""

    label: str
    bench: str
    keys: tuple[str, ...]
    """Dotted keys into the benchmark's JSON."""
    paper: tuple[str, ...] = ()
    """Dotted keys into the same JSON for the paper's numbers, or literal strings starting with "="."""


ROWS: tuple[Row, ...] = (
    Row("ObjectNav SR / SPL", "navigation", ("figures.lognav_objectnav_sr", "figures.lognav_objectnav_spl"),
        ("paper_mp3d.objectnav.sr", "paper_mp3d.objectnav.spl")),
    Row("InstanceNav (text) SR / SPL", "navigation",
        ("figures.lognav_instancenav_text_sr", "figures.lognav_instancenav_text_spl"),
        ("paper_mp3d.instancenav_text.sr", "paper_mp3d.instancenav_text.spl")),
    Row("InstanceNav (image) SR / SPL", "navigation",
        ("figures.lognav_instancenav_image_sr", "figures.lognav_instancenav_image_spl"),
        ("paper_mp3d.instancenav_image.sr", "paper_mp3d.instancenav_image.spl")),
    Row("ObjectNav SR / SPL, realistic homes", "navigation_homes",
        ("figures.lognav_objectnav_sr", "figures.lognav_objectnav_spl"),
        ("paper_mp3d.objectnav.sr", "paper_mp3d.objectnav.spl")),
    Row("InstanceNav (text) SR / SPL, homes", "navigation_homes",
        ("figures.lognav_instancenav_text_sr", "figures.lognav_instancenav_text_spl"),
        ("paper_mp3d.instancenav_text.sr", "paper_mp3d.instancenav_text.spl")),
    Row("InstanceNav (image) SR / SPL, homes", "navigation_homes",
        ("figures.lognav_instancenav_image_sr", "figures.lognav_instancenav_image_spl"),
        ("paper_mp3d.instancenav_image.sr", "paper_mp3d.instancenav_image.spl")),
    Row("oracle goal, all tasks SR / SPL", "navigation", ("figures.oracle_goal_all_sr", "figures.oracle_goal_all_spl")),
    Row("obstacles after mapping: SR learned local planner / point navigation", "deployment",
        ("figures.learned_success", "figures.point_success"),
        ("=" + PAPER_LOCAL_PLANNING["learned"], "=" + PAPER_LOCAL_PLANNING["point"])),
    Row("goal localization ObjectNav / text / image", "query",
        ("figures.objectnav_localization_rate", "figures.instancenav_text_localization_rate",
         "figures.instancenav_image_localization_rate")),
    Row("homes: rooms P / R, doors P / R", "topology",
        ("figures.homes_room_precision", "figures.homes_room_recall", "figures.homes_door_precision",
         "figures.homes_door_recall")),
    Row("changed houses: arrived / error reported", "changes", ("figures.all_arrived", "figures.all_error_reported")),
    Row("Table exp_sim, one harness: ObjectNav SPL, LOG-Nav", "tab_sim", ("figures.lognav_objectnav_spl",),
        ("paper.lognav_objectnav_spl",)),
    Row("... ObjectNav SPL: CoW / L3MVN / ESC / VLFM / PixNav / HOV-SG", "tab_sim",
        tuple(f"figures.{m}_objectnav_spl" for m in ("cow", "l3mvn", "esc", "vlfm", "pixnav", "hovsg")),
        tuple(f"paper.{m}_objectnav_spl" for m in ("cow", "l3mvn", "esc", "vlfm", "pixnav", "hovsg"))),
    Row("... InstanceNav (text) SPL: LOG-Nav / CoW / ESC", "tab_sim",
        tuple(f"figures.{m}_instancenav_text_spl" for m in ("lognav", "cow", "esc")),
        tuple(f"paper.{m}_instancenav_text_spl" for m in ("lognav", "cow", "esc"))),
    Row("Table exp_real (Husky in pybullet), SR: chair, sink, sofa (text / image each)", "tab_real",
        tuple(f"figures.{t}_{g}_sr" for t in ("chair", "sink", "couch") for g in ("text", "image")),
        tuple(f"ref:exp_real.rows.{i}.sr" for i in range(6))),
    Row("Table ablation3 (pybullet), 3 obstacles: time [s] w/o local planning / LOG-Nav", "tab_ablation_local",
        ("figures.without_local_planning_3_time_s", "figures.lognav_3_time_s"),
        ("ref:ablation3.rows.3.without_local_planning.time_cost_s", "ref:ablation3.rows.3.lognav.time_cost_s")),
    Row("Table additional_exp, LOG-Nav SPL@1 / SPL@60 in one house", "tab_runs",
        ("figures.lognav_spl@1", "figures.lognav_spl@60"),
        ("ref:additional_exp.rows.4.spl.1", "ref:additional_exp.rows.4.spl.60")),
)


def lookup(data, dotted: str):
    """``data["a"]["b"]`` for ``"a.b"`` (a list indexed by a number); a key ``"ref:..."`` looks into
    the paper's cited reference data (``data/paper_reference.json``, its ``artifacts``)."""
    if dotted.startswith("ref:"):
        from .eval.reference import load_reference

        data, dotted = load_reference()["artifacts"], dotted[4:]
    for part in dotted.split("."):
        data = data[int(part)] if isinstance(data, list) else data[part]
    if isinstance(data, list) and len(data) == 2:  # the paper's "k/n" counts
        return data[0] / data[1]
    return data


NOTEBOOK_TABLES = {"tab_sim": "03_tab_sim", "tab_real": "04_tab_real", "tab_runs": "06_tab_runs",
                   "fig_ablation_global": "07_fig_ablation_global", "tab_ablation_local": "08_tab_ablation_local"}
"""Tables written by notebooks (``paper_results/NAME.json``) -> the notebook; a row's ``bench``
may name one of them."""


def _source(name: str) -> tuple[str, str]:
    """(the file that makes ``name``, its JSON) as repository paths."""
    if name in NOTEBOOK_TABLES:
        return f"notebooks/{NOTEBOOK_TABLES[name]}.ipynb", f"paper_results/{name}.json"
    spec = BENCHMARKS[name]
    return spec.module.replace(".", "/") + ".py", f"paper_results/bench/{spec.output_name}"


def _load(bench_dir: Path, name: str) -> dict:
    data = json.loads((bench_dir.parent / _source(name)[1].split("/", 1)[1]).read_text())
    if "figures" not in data:  # the flat benchmarks: figure -> number at the top
        data = {**data, "figures": data}
    return data


def _fmt(value) -> str:
    if isinstance(value, str) and value.startswith("="):
        return value[1:]
    return f"{float(value):.1f}" if abs(float(value)) >= 10 else f"{float(value):.3f}"


def render(repo_root: Path | str = REPO_ROOT) -> str:
    """The table (markdown, without the markers) made from ``paper_results/bench/*.json``."""
    root = Path(repo_root)
    bench_dir = root / "paper_results" / "bench"
    lines = ["| headline figure | paper | ours | made by |", "|---|---|---|---|"]
    for row in ROWS:
        data = _load(bench_dir, row.bench)
        ours = " / ".join(_fmt(lookup(data, k)) for k in row.keys)
        paper = " / ".join(_fmt(k if k.startswith("=") else lookup(data, k)) for k in row.paper) or "--"
        commit = str(data.get("provenance", {}).get("git_commit", ""))[:7]
        source, result = _source(row.bench)
        made_by = f"[`{row.bench}`]({source}) ([json]({result}){', ' + commit if commit else ''})"
        lines.append(f"| {row.label} | {paper} | {ours} | {made_by} |")
    return "\n".join(lines) + "\n"


def readme_table(text: str) -> str | None:
    """The table between the markers of a README's text (None when the markers are missing)."""
    match = re.search(re.escape(BEGIN) + r"\n(.*?)" + re.escape(END), text, re.S)
    return match.group(1) if match else None


def write(readme: Path | str = REPO_ROOT / "README.md", repo_root: Path | str = REPO_ROOT) -> bool:
    """Rewrite the README's table from the result files; True when it changed."""
    path = Path(readme)
    text = path.read_text()
    if readme_table(text) is None:
        raise SystemExit(f"{path}: no {BEGIN} ... {END} block")
    new = re.sub(re.escape(BEGIN) + r"\n.*?" + re.escape(END), lambda _: f"{BEGIN}\n{render(repo_root)}{END}",
                 text, count=1, flags=re.S)
    if new != text:
        path.write_text(new)
    return new != text


if __name__ == "__main__":
    changed = write(*sys.argv[1:2])
    print("README.md: results table " + ("rewritten" if changed else "unchanged"))
