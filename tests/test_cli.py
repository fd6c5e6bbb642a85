import json

import pytest

from lognav.cli import main


def test_bench_render_writes_flat_json(tmp_path, capsys):
    assert main(["bench", "render", "--frames", "3", "--out-dir", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "render.json").read_text())
    for res in ("480x640", "120x160"):
        ours, theirs = data[f"ours_fps_{res}"], data[f"pybullet_tiny_fps_{res}"]
        assert ours > 0 and theirs > 0
        assert data[f"speedup_ours_over_pybullet_{res}"] == pytest.approx(ours / theirs, rel=0.01)
    assert data["ours_fps_120x160"] > data["ours_fps_480x640"]  # fewer rays, faster
    assert data["provenance"]["git_commit"]
    assert "ours_fps_480x640" in capsys.readouterr().out


def test_scene_and_episode_commands(tmp_path):
    scene_path, mesh_path, eps_path = tmp_path / "s.json", tmp_path / "s.glb", tmp_path / "e.json"
    assert main(["scene", "generate", "10004", str(scene_path), "--rooms", "4", "--mesh", str(mesh_path)]) == 0
    assert mesh_path.stat().st_size > 10_000
    assert main(["episodes", str(scene_path), "objectnav", "2", str(eps_path), "--seed", "1"]) == 0
    assert len(json.loads(eps_path.read_text())["episodes"]) == 2
    home_path = tmp_path / "h.json"
    assert main(["scene", "generate", "10004", str(home_path), "--generator", "homes"]) == 0
    home = json.loads(home_path.read_text())
    assert home["name"] == "home_10004" and home["metadata"]["generator"] == "lognav.scenes.homes"


def test_errors_are_reported_not_raised(tmp_path, capsys):
    assert main(["episodes", str(tmp_path / "missing.json"), "objectnav", "1", str(tmp_path / "e.json")]) == 2
    assert "missing.json" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    assert main(["episodes", str(bad), "objectnav", "1", str(tmp_path / "e.json")]) == 2
    assert "format" in capsys.readouterr().err
    assert main(["bench", "nope"]) == 2


def test_paper_list_and_only(tmp_path, capsys):
    assert main(["paper", "--list", "--out-dir", str(tmp_path), "--only", "render", "00_scenes"]) == 0
    out = capsys.readouterr().out
    assert "notebook 00_scenes: would run" in out and "bench render: would run" in out and "2 of 2 steps" in out
    assert not (tmp_path / "paper_run.json").exists(), "--list runs nothing"
    assert main(["paper", "--out-dir", str(tmp_path), "--only", "rendr"]) == 2
    assert "no paper step named 'rendr'" in capsys.readouterr().err
    assert main(["paper", "--results", "--out-dir", str(tmp_path)]) == 0  # runs nothing, reads what is there
    assert "| navigation | - | - | - | - | not run (no `bench/navigation.json`) |" in capsys.readouterr().out
    assert (tmp_path / "results.md").exists() and not (tmp_path / "paper_run.json").exists()


def test_query_a_missing_or_corrupt_map_says_so(tmp_path, capsys):
    from lognav.cli import main

    assert main(["query", str(tmp_path / "none.lognav"), "a bed"]) == 2
    bad = tmp_path / "bad.lognav"
    bad.write_bytes(b"not a zip")
    assert main(["query", str(bad), "a bed"]) == 2
    err = capsys.readouterr().err
    assert "none.lognav" in err and "bad.lognav" in err


def test_navigate_needs_a_known_scene_and_a_goal(capsys):
    from lognav.cli import main

    assert main(["navigate", "procedural:abc", "a bed"]) == 2
    assert "integer seed" in capsys.readouterr().err
    assert main(["navigate", "homes:x", "a bed"]) == 2
    assert "homes:SEED needs an integer seed" in capsys.readouterr().err
    from lognav.cli import _load_scene

    assert _load_scene("homes:10001").name == "home_10001"
