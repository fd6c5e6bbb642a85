"""`lognav navigate` (and the verbs it shares errors with) through the real CLI in a subprocess:
every outcome and every bad input ends with a one-line reason on stderr, the documented exit code
(0 arrived, 1 not arrived, 2 bad input, 130 interrupted), no traceback, and the task's files."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest

HOUSE_SEED, HOUSE_ROOMS, GOAL = 10000, 4, "bed"  # the notebook's small house (tests/test_notebooks.py)


def _default_sigint():
    """In the child: Ctrl-C as in a terminal, even when the test runner was started in the
    background (which leaves SIGINT ignored, and children inherit that)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def lognav(*args, timeout=600, **kwargs):
    return subprocess.run([sys.executable, "-m", "lognav.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, **kwargs)


def assert_clean(proc, code):
    assert proc.returncode == code, (proc.returncode, proc.stdout[-2000:], proc.stderr[-3000:])
    assert "Traceback" not in proc.stderr + proc.stdout


@pytest.fixture(scope="module")
def small_house_map(tmp_path_factory):
    """The small house as a scene JSON and its map bundle (small recording, short field fit; cached)."""
    from dataclasses import replace

    from lognav.explore.config import ExplorationConfig
    from lognav.memory.mapping import MappingConfig
    from lognav.pipeline import map_scene
    from lognav.scenes.procedural import generate_house

    folder = tmp_path_factory.mktemp("house")
    scene = generate_house(HOUSE_SEED, n_rooms=HOUSE_ROOMS)
    scene.save(folder / "house.json")
    mapping = replace(MappingConfig(), field=replace(MappingConfig().field, steps=40))
    mapped = map_scene(scene, ExplorationConfig(width=160, height=120), mapping, progress=False)
    return folder / "house.json", mapped.bundle_path


@pytest.fixture(scope="module")
def changed_house(small_house_map):
    """The small house with a box in the doorway the default start's way to the bed passes, placed
    after mapping: the robot meets trouble, so the backend has choices to make."""
    from lognav.scenes.changes import block_route
    from lognav.scenes.model import Scene
    from lognav.scenes.navigability import NavGrid

    scene_path, bundle = small_house_map
    scene = Scene.load(scene_path)
    grid = NavGrid(scene)
    start = grid.sample_positions(1, np.random.default_rng(0))[0]  # navigate's default start (--seed 0)
    bed = next(o for o in scene.objects if o.category == "bed")
    near = grid.sample_positions(400, np.random.default_rng(1))
    goal = near[np.argmin(np.linalg.norm(near - np.asarray(bed.position[:2]), axis=1))]
    changed, _ = block_route(scene, grid, grid.shortest_path(start, goal), "doorway", np.random.default_rng(0))
    path = scene_path.with_name("changed.json")
    changed.save(path)
    return path, bundle


def task_json(out):
    return json.loads((out / "task.json").read_text())


def test_a_task_that_arrives_exits_0_with_every_file(small_house_map, tmp_path):
    scene, bundle = small_house_map
    out = tmp_path / "out"
    proc = lognav("navigate", scene, GOAL, "--map", bundle, "--out", out)
    assert_clean(proc, 0)
    assert proc.stdout.startswith("arrived")
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("decision")]
    assert lines and "plan" in lines[0] and "done" in lines[-1], "one console line per decision"
    summary = task_json(out)
    assert summary["result"]["outcome"] == "arrived" and summary["path_length_m"] > 0.5
    for name in ("decisions", "topdown", "replay", "task"):
        assert os.path.getsize(summary["files"][name]) > 0
    assert len((out / "decisions.jsonl").read_text().splitlines()) == summary["result"]["decisions"]


def test_a_goal_that_matches_nothing_exits_1_with_the_reason_and_its_files(small_house_map, tmp_path):
    scene, bundle = small_house_map
    out = tmp_path / "out"
    proc = lognav("navigate", scene, "a grand piano", "--map", bundle, "--out", out)
    assert_clean(proc, 1)
    reason = [ln for ln in proc.stderr.splitlines() if ln.startswith("lognav: not arrived")]
    assert len(reason) == 1 and "not found" in reason[0]
    summary = task_json(out)
    assert summary["result"]["failure"] == "not_found" and summary["path_length_m"] == 0.0
    assert os.path.getsize(summary["files"]["topdown"]) > 0
    assert "start" in (out / "replay.html").read_text()[:200_000] or os.path.getsize(summary["files"]["replay"]) > 0


@pytest.mark.parametrize("goal, args, message", [
    ("", [], "no goal"),
    ("   ", [], "no goal"),
])
def test_an_empty_goal_is_bad_input(small_house_map, tmp_path, goal, args, message):
    scene, bundle = small_house_map
    proc = lognav("navigate", scene, goal, "--map", bundle, "--out", tmp_path / "o", *args)
    assert_clean(proc, 2)
    assert message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_text_and_image_together_say_which_is_used(small_house_map, tmp_path):
    scene, bundle = small_house_map
    image = tmp_path / "goal.png"
    assert_clean(lognav("goal-image", scene, GOAL, "-o", image), 0)
    proc = lognav("navigate", scene, "the toilet", "--image", image, "--map", bundle, "--out", tmp_path / "o",
                  "--no-replay")
    assert proc.returncode in (0, 1) and "Traceback" not in proc.stderr
    assert "the image is the goal (the text 'the toilet' not used)" in proc.stderr


def test_a_point_goal_is_reached_and_one_outside_the_map_is_bad_input(small_house_map, tmp_path):
    from lognav.scenes.model import Scene

    scene, bundle = small_house_map
    bed = next(o for o in Scene.load(scene).objects if o.category == "bed")
    x, y = (float(v) for v in bed.position[:2])
    proc = lognav("navigate", scene, "--point", x, y, 0.5, "--map", bundle, "--out", tmp_path / "o", "--no-replay")
    assert_clean(proc, 0)
    assert task_json(tmp_path / "o")["result"]["outcome"] == "arrived"
    proc = lognav("navigate", scene, "--point", 100, 100, "--map", bundle, "--out", tmp_path / "p", "--no-replay")
    assert_clean(proc, 2)
    assert "outside the map" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    proc = lognav("navigate", scene, "--point", 1, 2, 3, 4, "--map", bundle, "--out", tmp_path / "q")
    assert_clean(proc, 2)
    assert "2 or 3 finite coordinates" in proc.stderr


def test_a_model_file_that_is_not_a_gguf_fails_at_once(small_house_map, tmp_path):
    scene, bundle = small_house_map
    fake = tmp_path / "model.gguf"
    fake.write_text("not a model")
    t0 = time.perf_counter()
    proc = lognav("navigate", scene, GOAL, "--backend", "llamacpp", "--llm-model", fake, "--map", bundle,
                  "--out", tmp_path / "o")
    assert_clean(proc, 2)
    assert "is not a GGUF model file" in proc.stderr
    assert time.perf_counter() - t0 < 60, "refused before any mapping or task"
    proc = lognav("navigate", scene, GOAL, "--llm-model", fake, "--map", bundle, "--out", tmp_path / "o")
    assert_clean(proc, 2)
    assert "--llm-model is for --backend llamacpp" in proc.stderr


def test_a_map_that_is_really_a_scene_file_says_so(small_house_map, tmp_path):
    scene, bundle = small_house_map
    for args in (["query", scene, GOAL], ["navigate", scene, GOAL, "--map", scene, "--out", tmp_path / "o"]):
        proc = lognav(*args)
        assert_clean(proc, 2)
        assert "lognav map" in proc.stderr and "scene" in proc.stderr


class _BadServer(BaseHTTPRequestHandler):
    """An OpenAI-compatible server that misbehaves as ``mode`` says."""

    mode = "500"

    def do_POST(self):  # noqa: N802
        self.rfile.read(int(self.headers.get("Content-Length", 0)))
        if self.mode == "hang":
            time.sleep(5.0)
        if self.mode == "500":
            self.send_response(500)
            self.end_headers()
            self.wfile.write(b'{"error": "boom"}')
            return
        content = {"garbage": "the robot should dance", "invalid": '{"action": "explore"}'}.get(self.mode, "")
        body = json.dumps({"choices": [{"message": {"content": content}}]}).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


@pytest.mark.parametrize("mode", ["dead", "500", "garbage", "invalid", "hang"])
def test_a_broken_server_is_visible_and_the_rules_finish_the_task(changed_house, tmp_path, mode):
    scene, bundle = changed_house
    server = None
    if mode == "dead":
        import socket

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            url = f"http://127.0.0.1:{s.getsockname()[1]}"
    else:
        handler = type("Handler", (_BadServer,), {"mode": mode})
        server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        url = f"http://127.0.0.1:{server.server_address[1]}"
    try:
        t0 = time.perf_counter()
        proc = lognav("navigate", scene, GOAL, "--backend", "openai", "--llm-url", url, "--timeout", "1",
                      "--map", bundle, "--out", tmp_path / "o", "--no-replay")
        seconds = time.perf_counter() - t0
    finally:
        if server is not None:
            server.shutdown()
            server.server_close()
    assert_clean(proc, 0)
    decided = [ln for ln in proc.stderr.splitlines() if ln.startswith("decision") and "rules decided:" in ln]
    assert decided, "the trouble's decision was the rules', and the line says why"
    why = {"dead": "does not answer", "500": "HTTP 500", "garbage": "invalid answer", "invalid": "invalid answer",
           "hang": "timed out"}[mode]
    assert why in decided[0], decided[0]
    assert "openai chose 0 of" in proc.stderr
    if mode == "dead":
        assert proc.stderr.count("circuit breaker:") == 1, "the dead server is found once, at the start"
    if mode == "hang":
        assert seconds < 120


def test_ctrl_c_during_mapping_exits_130_without_a_traceback(tmp_path):
    env = {**os.environ, "LOGNAV_CACHE": str(tmp_path / "cache")}  # nothing cached: mapping really runs
    proc = subprocess.Popen([sys.executable, "-m", "lognav.cli", "map", "homes:10001", "-o", str(tmp_path / "m")],
                            preexec_fn=_default_sigint, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    time.sleep(12.0)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (out, err[-2000:])
    assert "Traceback" not in err and "interrupted" in err.splitlines()[-1]


def test_ctrl_c_during_a_task_exits_130_and_writes_its_files(changed_house, tmp_path):
    """Ctrl-C while the task waits for a (slow) server's decision: the task stops there, its files
    are written, exit 130."""
    scene, bundle = changed_house
    server = ThreadingHTTPServer(("127.0.0.1", 0), type("Handler", (_BadServer,), {"mode": "hang"}))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    out = tmp_path / "out"
    try:
        proc = subprocess.Popen([sys.executable, "-m", "lognav.cli", "navigate", str(scene), GOAL, "--map", str(bundle),
                                 "--out", str(out), "--no-replay", "--backend", "openai", "--timeout", "30",
                                 "--llm-url", f"http://127.0.0.1:{server.server_address[1]}"],
                                preexec_fn=_default_sigint, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        err = []
        for line in proc.stderr:
            err.append(line)
            if line.startswith("decision  1"):  # driven into the box: the next decision asks the server
                time.sleep(1.5)
                proc.send_signal(signal.SIGINT)
                break
        rest_out, rest_err = proc.communicate(timeout=120)
    finally:
        server.shutdown()
        server.server_close()
    err = "".join(err) + rest_err
    assert proc.returncode == 130, (rest_out, err[-2000:])
    assert "Traceback" not in err and "interrupted" in err
    summary = task_json(out)
    assert summary["result"]["outcome"] == "interrupted"
    assert os.path.getsize(summary["files"]["topdown"]) > 0
    assert (out / "decisions.jsonl").read_text().splitlines()[-1].startswith('{"decision": 2, "interrupted": true')


def test_the_bundled_model_drives_through_llama_cpp_and_through_its_server(small_house_map, tmp_path):
    from lognav.agent.llm import LlamaServer, default_gguf

    scene, bundle = small_house_map
    proc = lognav("navigate", scene, GOAL, "--backend", "llamacpp", "--map", bundle, "--out", tmp_path / "a",
                  "--no-replay")
    assert_clean(proc, 0)
    assert "llamacpp chose" in proc.stderr and "rules decided" not in proc.stderr
    with LlamaServer(default_gguf(), n_ctx=4096) as server:
        proc = lognav("navigate", scene, GOAL, "--backend", "openai", "--llm-url", server.url, "--timeout", "120",
                      "--map", bundle, "--out", tmp_path / "b", "--no-replay")
    assert_clean(proc, 0)
    assert "openai chose" in proc.stderr and "rules decided" not in proc.stderr


@pytest.fixture(scope="module")
def closed_house(small_house_map):
    """Every door of the bed's room shut after mapping: the map still shows them open."""
    from lognav.scenes.changes import close_door
    from lognav.scenes.model import Scene

    scene_path, bundle = small_house_map
    scene = Scene.load(scene_path)
    bed = next(o for o in scene.objects if o.category == "bed")
    for door in [d for d in scene.doors if bed.room_id in d.rooms]:
        scene = close_door(scene, door.door_id)
    closed = scene_path.with_name("closed.json")
    scene.save(closed)
    return closed, bundle


def test_a_goal_behind_closed_doors_ends_in_an_error_report_exit_1(closed_house, tmp_path):
    """The robot finds the doors closed, replans, and reports that it cannot get there."""
    closed, bundle = closed_house
    out = tmp_path / "out"
    proc = lognav("navigate", closed, GOAL, "--map", bundle, "--out", out, "--no-replay")
    assert_clean(proc, 1)
    assert proc.stderr.strip().splitlines()[-1].startswith("lognav: not arrived: ")
    summary = task_json(out)
    assert summary["result"]["outcome"] == "error" and summary["result"]["execution"]["global_replans"] >= 1
    assert os.path.getsize(summary["files"]["topdown"]) > 0


def test_an_image_of_nothing_known_is_not_found_by_query_and_by_navigate(small_house_map, tmp_path):
    from PIL import Image

    scene, bundle = small_house_map
    grey = tmp_path / "grey.png"
    Image.fromarray(np.full((64, 64, 3), 128, np.uint8)).save(grey)
    proc = lognav("query", bundle, "--image", grey)
    assert_clean(proc, 1)
    assert "not found" in proc.stderr
    out = tmp_path / "o"
    proc = lognav("navigate", scene, "--image", grey, "--map", bundle, "--out", out, "--no-replay")
    assert_clean(proc, 1)
    assert "not found" in proc.stderr.strip().splitlines()[-1]
    assert task_json(out)["result"]["failure"] == "not_found"
