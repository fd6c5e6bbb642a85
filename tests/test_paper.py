"""``lognav paper``: content-key skipping, resume after an interruption, --force, and the
reproduction report (on small stand-in steps; the real notebooks run in test_notebooks.py)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from lognav.bench import BENCHMARKS, Figure
from lognav.paper import (
    QUICK_PARAMETERS,
    Step,
    lookup,
    paper_steps,
    parse_reports,
    report_markdown,
    reproduction_ledger,
    reproduction_report,
    results_summary,
    run_paper,
    select_steps,
    step_key,
    step_states,
    verdict,
)


class Recorder:
    """Steps that write a JSON figure and count their runs; one can be made to fail once."""

    def __init__(self, values: dict):
        self.values, self.runs, self.fail_once = dict(values), [], set()

    def step(self, name: str, tolerance: float = 0.01) -> Step:
        def action(out_dir: Path):
            if name in self.fail_once:
                self.fail_once.discard(name)
                raise KeyboardInterrupt(f"interrupted in {name}")
            self.runs.append(name)
            (out_dir / "bench").mkdir(parents=True, exist_ok=True)
            (out_dir / "bench" / f"{name}.json").write_text(json.dumps(
                {"rate": self.values[name], "nested": {"fps": 10.0}, "provenance": {"git_commit": "abc"}}))
        return Step(f"bench {name}", (f"bench/{name}.json",), {"parameters": {"value": name}}, action,
                    (Figure("rate", tolerance), Figure("nested.fps", timing=True)))


@pytest.fixture
def folders(tmp_path):
    return tmp_path / "results", tmp_path / "cache", tmp_path / "committed"


def _run(rec, names, folders, **kw):
    out, cache, ref = folders
    return run_paper(out_dir=out, steps=[rec.step(n) for n in names], cache_dir=cache, reference_dir=ref,
                     progress=False, **kw)


def test_second_run_skips_by_content_key_and_force_reruns(folders):
    rec = Recorder({"a": 0.5, "b": 0.7})
    first = _run(rec, "ab", folders)
    assert rec.runs == ["a", "b"] and first["summary"]["bench a"].startswith("ran in")
    second = _run(rec, "ab", folders)
    assert rec.runs == ["a", "b"], "nothing changed, so nothing reruns"
    assert second["summary"]["bench b"] == "up to date (same content key, skipped)"
    _run(rec, "ab", folders, force=True)
    assert rec.runs == ["a", "b", "a", "b"]


def test_a_missing_output_or_a_changed_key_reruns_only_that_step(folders):
    out, _, _ = folders
    rec = Recorder({"a": 0.5, "b": 0.7})
    _run(rec, "ab", folders)
    (out / "bench" / "b.json").unlink()
    _run(rec, "ab", folders)
    assert rec.runs == ["a", "b", "b"]
    # file times play no part: touching an output does not rerun it
    (out / "bench" / "a.json").touch()
    _run(rec, "ab", folders)
    assert rec.runs == ["a", "b", "b"]


def test_the_key_covers_parameters_and_source():
    rec = Recorder({"a": 0.5})
    step = rec.step("a")
    other = Step(step.name, step.outputs, {"parameters": {"value": "changed"}}, step.action)
    assert step_key(step, "digest1") != step_key(other, "digest1")
    assert step_key(step, "digest1") != step_key(step, "digest2")
    assert step_key(step, "digest1") == step_key(rec.step("a"), "digest1")


def test_an_interrupted_run_resumes_where_it_stopped(folders):
    rec = Recorder({"a": 0.5, "b": 0.7, "c": 0.9})
    rec.fail_once.add("b")
    with pytest.raises(KeyboardInterrupt):
        _run(rec, "abc", folders)
    assert rec.runs == ["a"]
    result = _run(rec, "abc", folders)
    assert rec.runs == ["a", "b", "c"], "a finished before the interruption and is not redone"
    assert result["summary"]["bench a"].startswith("up to date")


def test_reproduction_report_compares_with_the_committed_run(folders):
    out, _, ref = folders
    committed = Recorder({"a": 0.5, "b": 0.7, "c": 0.9})
    run_paper(out_dir=ref, steps=[committed.step(n) for n in "abc"], cache_dir=folders[1] / "x", progress=False)
    rec = Recorder({"a": 0.5, "b": 0.705, "c": 0.95})
    report = _run(rec, "abc", folders)["reproduction"]
    by_step = {(r["step"], r["figure"]): r for r in report["figures"]}
    assert by_step[("bench a", "rate")]["verdict"] == "same"
    assert by_step[("bench b", "rate")]["verdict"] == "within tolerance"
    assert by_step[("bench c", "rate")]["verdict"] == "differs"
    assert by_step[("bench c", "nested.fps")]["verdict"].startswith("timing")
    assert report["verdict"] == "not reproduced" and report["n_not_reproduced"] == 1
    written = json.loads((out / "reproduction.json").read_text())
    assert written["verdict"] == "not reproduced" and "architecture" in written["provenance"]["machine"]
    md = (out / "reproduction.md").read_text()
    assert md.startswith("# Reproduction: not reproduced") and "| bench c | `rate` | 0.9 | 0.95 | 0.01 | differs |" in md
    # the same values again: reproduced
    rec2 = Recorder({"a": 0.5, "b": 0.7, "c": 0.9})
    assert _run(rec2, "abc", folders, force=True)["reproduction"]["verdict"] == "reproduced"


def test_results_summary_reads_each_figure_and_its_provenance_off_the_results(folders):
    out, cache, ref = folders
    rec = Recorder({"a": 0.5, "b": 0.25})
    _run(rec, "ab", folders)
    md = (out / "results.md").read_text()  # written by every run
    rows = {line.split(" | ")[0]: line for line in md.splitlines() if line.startswith("| a ") or line.startswith("| b ")}
    assert "rate 0.5; fps (timing) 10" in rows["| a"] and "rate 0.25" in rows["| b"]
    assert rows["| a"].split(" | ")[1] == "abc"  # the commit the result's provenance names
    (out / "bench" / "b.json").unlink()
    assert "| b | - | - | - | - | not run (no `bench/b.json`) |" in results_summary(out, [rec.step(n) for n in "ab"])


def test_only_runs_and_compares_the_named_steps(folders):
    out, cache, ref = folders
    committed = Recorder({"a": 0.5, "b": 0.7, "c": 0.9})
    run_paper(out_dir=ref, steps=[committed.step(n) for n in "abc"], cache_dir=cache / "x", progress=False)
    rec = Recorder({"a": 0.5, "b": 0.1, "c": 0.9})
    result = _run(rec, "abc", folders, only=["c", "bench a"])
    assert rec.runs == ["a", "c"], "run order kept, b not run"
    report = result["reproduction"]
    assert report["verdict"] == "reproduced", "b differs but was not part of this run"
    assert report["only"] == ["bench a", "bench c"] and report["not_compared"] == ["bench b"]
    assert {r["step"] for r in report["figures"]} == {"bench a", "bench c"}
    assert "not compared: bench b" in (out / "reproduction.md").read_text()
    assert json.loads((out / "paper_run.json").read_text())["provenance"]["config"]["only"] == ["bench a", "bench c"]


def test_only_with_an_unknown_name_lists_the_steps():
    from lognav.errors import UsageError

    rec = Recorder({"a": 0.5, "b": 0.7})
    steps = [rec.step(n) for n in "ab"]
    with pytest.raises(UsageError, match=r"no paper step named 'quer'; the steps are: a, b"):
        select_steps(steps, ["quer"])
    assert select_steps(steps, None) == steps


def test_step_states_say_what_would_run_and_how_long_it_took(folders):
    out, cache, ref = folders
    rec = Recorder({"a": 0.5, "b": 0.7})
    _run(rec, "a", folders)
    rows = step_states(out_dir=out, steps=[rec.step(n) for n in "ab"], cache_dir=cache, reference_dir=ref)
    assert [r["step"] for r in rows] == ["bench a", "bench b"]
    assert rows[0]["up_to_date"] and rows[0]["last_run"] == "this folder" and rows[0]["last_duration_s"] >= 0
    assert not rows[1]["up_to_date"] and rows[1]["last_duration_s"] is None


def test_verdicts_and_lookup():
    fig = Figure("x", 0.02)
    assert verdict(fig, 0.9, 0.9) == "same"
    assert verdict(fig, 0.9, 0.915) == "within tolerance"
    assert verdict(fig, 0.9, 0.95) == "differs"
    assert verdict(fig, None, 0.9).startswith("new")
    assert verdict(fig, 0.9, None).startswith("missing")
    assert lookup({"figures": {"a_0.95": 3}}, "figures.a_0.95") == 3
    assert lookup({"a": 1}, "b.c") is None
    nothing = reproduction_report([], {}, Path("."))
    assert nothing["verdict"] == "nothing compared" and nothing["n_figures"] == 0  # no proof either way
    assert report_markdown(nothing, "x86_64").startswith("# Reproduction: nothing compared")
    assert "neither shows nor disproves" in report_markdown(nothing, "x86_64")


def test_paper_steps_cover_every_notebook_and_benchmark():
    steps = paper_steps()
    names = [s.name for s in steps]
    notebooks = sorted(p.stem for p in (Path(__file__).resolve().parent.parent / "notebooks").glob("[0-9][0-9]_*.ipynb"))
    assert names == [f"notebook {n}" for n in notebooks] + [f"bench {b}" for b in BENCHMARKS]
    assert set(QUICK_PARAMETERS) == set(notebooks)
    # every benchmark has headline figures, judged ones among them except the render speed bench
    for spec in BENCHMARKS.values():
        assert spec.headline, spec.name
        assert spec.name == "render" or any(not f.timing for f in spec.headline), spec.name
    quick = {s.name: s.key_parts for s in paper_steps(quick=True)}
    assert quick["bench render"]["parameters"] == {"n_frames": 10}


def test_headline_figures_exist_in_the_committed_results():
    from lognav.paper import committed_json
    from lognav.provenance import REPO_ROOT

    for spec in BENCHMARKS.values():
        data = committed_json(f"bench/{spec.output_name}", REPO_ROOT / "paper_results")
        assert data is not None, f"paper_results/bench/{spec.output_name} is not committed"
        missing = [f.key for f in spec.headline if lookup(data, f.key) is None]
        assert not missing, f"{spec.name}: headline figures {missing} not in its committed JSON"



def test_committed_results_come_from_a_clean_tree():
    import json
    import subprocess

    from lognav.provenance import REPO_ROOT

    files = subprocess.run(["git", "ls-files", "paper_results"], cwd=REPO_ROOT, capture_output=True, text=True,
                           check=True).stdout.split()
    dirty = []
    for name in files:
        if not name.endswith(".json"):
            continue
        data = json.loads((REPO_ROOT / name).read_text())
        commit = str(data.get("provenance", {}).get("git_commit", "")) if isinstance(data, dict) else ""
        if commit.endswith("-dirty"):
            dirty.append(name)
    assert not dirty, f"results stamped from a tree with uncommitted code: {dirty}"


def test_provenance_names_the_cpu_model():
    from lognav.provenance import cpu_model

    x86 = "processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 9R14\nflags\t: fpu\n"
    arm = "processor\t: 0\nBogoMIPS\t: 2000.00\nCPU implementer\t: 0x41\nCPU part\t: 0xd0c\n"
    assert cpu_model(x86) == "AMD EPYC 9R14"
    assert cpu_model(arm) == "CPU part 0xd0c"
    assert cpu_model("") == ""


def test_the_report_shows_houses_whose_counts_differ_under_a_reproduced_mean():
    from lognav.paper import house_differences

    old = {"houses": [{"house": "h1", "n_pred_rooms": 14, "extract_s": 0.2, "merged_mean_iou": 0.9},
                      {"house": "h2", "n_pred_rooms": 18, "ok": True}]}
    new = {"houses": [{"house": "h1", "n_pred_rooms": 13, "extract_s": 0.3, "merged_mean_iou": 0.8},
                      {"house": "h2", "n_pred_rooms": 19, "ok": False}, {"house": "h3", "n_pred_rooms": 2}]}
    diffs = house_differences(old, new)
    assert diffs == [{"house": "h1", "fields": {"n_pred_rooms": [14, 13]}},
                     {"house": "h2", "fields": {"n_pred_rooms": [18, 19]}}]
    assert house_differences(old, old) == [] and house_differences(None, new) == []
    report = {"verdict": "reproduced", "n_same": 1, "n_within_tolerance": 0, "n_not_reproduced": 0, "n_timings": 0,
              "figures": [], "houses_differ": [{"step": "bench topology", **d} for d in diffs]}
    md = report_markdown(report, "x86_64")
    assert "| bench topology | h1 | `n_pred_rooms` 14 -> 13 |" in md and md.startswith("# Reproduction: reproduced")


def _report(rows, only=None):
    """A report as :func:`reproduction_report` returns it, from ``(step, figure, verdict)`` rows."""
    figures = [{"step": st, "figure": fig, "committed": 1.0, "this_run": 1.0, "tolerance": 0.01, "verdict": v}
               for st, fig, v in rows]
    bad = [f for f in figures if f["verdict"] not in ("same", "within tolerance") and not f["verdict"].startswith("timing")]
    return {"verdict": "not reproduced" if bad else "reproduced", "n_same": 0, "n_within_tolerance": 0,
            "n_not_reproduced": len(bad), "n_timings": 0, "figures": figures, "houses_differ": [],
            **({"only": only, "not_compared": ["bench z"]} if only else {})}


def test_the_ledger_names_each_steps_newest_report_and_the_code_changed_since(tmp_path):
    head, before = (subprocess.run(["git", "rev-parse", "--short=7", ref], capture_output=True, text=True,
                                   cwd=Path(__file__).parent).stdout.strip() for ref in ("HEAD", "HEAD~1"))
    if not head:
        pytest.skip("not a git checkout")
    older = _report([("bench a", "rate", "differs")], only=["notebook n", "bench a"])
    newer = _report([("bench a", "rate", "same"), ("bench a", "ratio", "within tolerance"),
                     ("bench a", "fps", "timing (machine-dependent, not judged)")], only=["bench a"])
    (tmp_path / f"reproduction_{before or 'fffffff'}_a.md").write_text(report_markdown(older, "x86_64, 3.11.7"))
    (tmp_path / f"reproduction_{head}_a.md").write_text(report_markdown(newer, "aarch64, 3.11.7"))
    # a file of several reports, each under its own heading
    several = "# Reports of two runs\n\n## --only b\n\n" + report_markdown(_report([("bench b", "rate", "same")]), "x86_64, 3.11.7")
    (tmp_path / "reproduction_abcdef0.md").write_text(several.replace("# Reproduction:", "### Reproduction:"))
    parsed = parse_reports(tmp_path)
    assert {(r["report"][:21], r["step"], r["verdict"]) for r in parsed} >= {
        (f"reproduction_{head}_a"[:21], "bench a", "reproduced"), ("reproduction_abcdef0.", "bench b", "reproduced")}
    assert [r["verdict"] for r in parsed if r["step"] == "notebook n"] == ["ran"]  # run, nothing to judge
    rec = Recorder({})
    steps = [Step("notebook n", ("n.html",), {}, lambda out: None), rec.step("a"), rec.step("b"), rec.step("c")]
    rows = {line.split(" | ")[0][2:]: line.split(" | ") for line in reproduction_ledger(tmp_path, steps).splitlines()
            if line.startswith("| notebook") or line.startswith("| bench")}
    # the newer commit's report speaks for bench a: 1 same, 1 within, the timing not judged; HEAD's own code
    assert rows["bench a"][1:5] == [head, rows["bench a"][2], "aarch64", "reproduced"]
    assert rows["bench a"][5:8] == ["1 / 1 / 0", "0", "2"]
    assert rows["notebook n"][4] == "ran"
    assert rows["bench b"][1] == "abcdef0" and rows["bench b"][6] == "-"  # no such commit: nothing to count
    assert rows["bench c"][4] == "no report"
