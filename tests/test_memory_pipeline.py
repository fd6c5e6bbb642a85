"""The mapping pipeline end to end on a small house, with a stand-in encoder (the shipped image
tower's quality is tested in test_encoders and measured by ``lognav bench query``)."""

import zipfile
from pathlib import Path

import numpy as np
import pytest

from lognav.configs import FIELD_CONFIGS
from lognav.encoders.text import text_tower
from lognav.memory.bundle import BundleError, load_bundle
from lognav.memory.mapping import MappingConfig, cached_map
from lognav.memory.query import GoalQuery, QueryError
from lognav.pipeline import map_scene


class HistogramEncoder:
    """Protocol-conforming stand-in: Sentence-BERT for text, a colour histogram projection for images."""

    name = "test-histogram"
    dim = 384

    def __init__(self):
        self.text = text_tower()
        self.projection = np.random.default_rng(0).normal(size=(48, 384))

    def encode_text(self, texts):
        return self.text.encode_text(texts)

    def encode_image(self, images):
        h = np.stack([np.concatenate([np.histogram(im[..., c], 16, (0, 256))[0] for c in range(3)]) for im in images])
        e = h.astype(float) @ self.projection
        return (e / np.linalg.norm(e, axis=1, keepdims=True)).astype(np.float32)


@pytest.fixture(scope="module")
def mapped(tmp_path_factory, small_house):
    from lognav.explore.frontier import ExplorationConfig

    cache = tmp_path_factory.mktemp("cache")
    config = MappingConfig(field=FIELD_CONFIGS["tiny"])
    out = map_scene(small_house, ExplorationConfig(width=160, height=120), config, HistogramEncoder(), seed=0,
                    cache_dir=cache, progress=False)
    return out, cache, config


def test_bundle_holds_the_whole_memory(mapped):
    out, _, _ = mapped
    b = out.bundle
    assert out.exploration["coverage"] >= 0.9
    assert b.encoder["name"] == "test-histogram"
    assert b.points.shape[1] == 3 and len(b.points) > 1000
    assert b.graph["format"] and len([n for n in b.graph["nodes"] if n["kind"] == "region"]) >= 3
    assert len(b.tracks) >= 3
    assert set(b.field.heads) >= {"vision", "semantic", "region"}
    assert np.isfinite(b.metadata["durations_s"]["field"])
    assert out.timings["explore"] > 0 and out.timings["field"] > 0


def test_bundle_occupancy_is_the_map_the_robot_planned_on(mapped):
    from lognav.explore.frontier import ExplorationConfig, occupancy_from_recording

    out, _, _ = mapped
    # MappingConfig.occupancy is None: the recording's own exploration config is used
    assert out.bundle.occupancy.config == ExplorationConfig(width=160, height=120).occupancy_config
    assert np.array_equal(out.bundle.occupancy.grid, occupancy_from_recording(out.recording).grid)


def test_cache_reuses_the_map(mapped):
    out, cache, config = mapped
    again, path = cached_map(out.recording, HistogramEncoder(), config, cache_dir=cache / "maps", progress=False)
    assert path == out.bundle_path
    assert np.array_equal(again.points, out.bundle.points)


def test_bundle_round_trip_and_bad_files(mapped, tmp_path):
    out, _, _ = mapped
    path = out.bundle.save(tmp_path / "m.lognav-map")
    back = load_bundle(path)
    p = back.points[:50]
    a, b = out.bundle.field.embed(p), back.field.embed(p)
    assert all(np.allclose(a[k], b[k], atol=1e-6) for k in a)
    assert np.array_equal(back.occupancy.grid, out.bundle.occupancy.grid)
    assert np.array_equal(back.occupancy.overhead, out.bundle.occupancy.overhead)
    assert back.occupancy.config == out.bundle.occupancy.config
    truncated = tmp_path / "cut.lognav-map"
    truncated.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(BundleError, match="corrupted or truncated"):
        load_bundle(truncated)
    other = tmp_path / "v9.lognav-map"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(other, "w") as dst:
        for item in src.namelist():
            data = src.read(item)
            if item == "manifest.json":
                data = data.replace(b'"version": 1', b'"version": 9')
            dst.writestr(item, data)
    with pytest.raises(BundleError, match="version 9"):
        load_bundle(other)
    with pytest.raises(BundleError, match="does not exist"):
        load_bundle(tmp_path / "none.lognav-map")


def test_point_goals_are_snapped_or_rejected(mapped):
    out, _, _ = mapped
    q = GoalQuery(out.bundle, HistogramEncoder())
    occ = out.bundle.occupancy
    free = occ.to_world(np.argwhere(occ.traversable())[:1])[0]
    r = q.point([free[0], free[1], 0.5])
    assert r.found and np.allclose(r.p_end[:2], free)
    wall = occ.to_world(np.argwhere(occ.grid == 1)[:1])[0]
    snapped = q.point(wall)
    assert snapped.found and np.linalg.norm(snapped.p_end[:2] - wall) <= 1.0
    with pytest.raises(QueryError, match="outside the map"):
        q.point([1e3, 1e3, 0.0])
    with pytest.raises(QueryError, match="empty text goal"):
        q.text("  ")
    with pytest.raises(QueryError, match="uint8 RGB"):
        q.image(np.zeros((4, 4)))


def test_houses_recorded_in_parallel_processes_are_the_ones_recorded_one_by_one(tmp_path):
    from lognav.explore.frontier import ExplorationConfig
    from lognav.memory.mapping import recording_digest
    from lognav.pipeline import record_scenes, recording_folder
    from lognav.scenes.procedural import generate_house

    houses = [generate_house(10_001, n_rooms=2), generate_house(10_002, n_rooms=2)]
    config = ExplorationConfig(width=80, height=60)
    jobs = [(h, config, 0) for h in houses] + [(houses[0], config, 0)]  # a house asked twice is recorded once
    parallel = record_scenes(jobs, workers=2, cache_dir=tmp_path / "a", progress=False)
    serial = record_scenes(jobs[:2], workers=1, cache_dir=tmp_path / "b", progress=False)
    assert [p for p, _ in parallel] == [recording_folder(h, config, 0, tmp_path / "a") for h in (*houses, houses[0])]
    for (pa, sa), (pb, sb) in zip(parallel, serial):
        assert recording_digest(pa) == recording_digest(pb)
        assert {k: v for k, v in sa.items() if k != "duration_s"} == {k: v for k, v in sb.items() if k != "duration_s"}
    assert len([d for d in (tmp_path / "a" / "recordings").iterdir() if d.is_dir()]) == 2
    assert sorted(d.suffix for d in (tmp_path / "a" / "recordings").iterdir() if not d.is_dir()) == [".lock"] * 2


def test_maps_built_in_parallel_processes_are_the_ones_built_here_on_any_thread_count(tmp_path):
    import hashlib

    import torch

    from lognav.explore.frontier import ExplorationConfig
    from lognav.encoders import load_encoder
    from lognav.pipeline import _registered_name, map_scenes
    from lognav.scenes.procedural import generate_house

    def weights(mapped):
        h = hashlib.sha256()
        for _, v in sorted(mapped.bundle.field.state_dict().items()):
            h.update(v.detach().numpy().tobytes())
        return h.hexdigest()

    houses = [generate_house(10_001, n_rooms=2), generate_house(10_002, n_rooms=2)]
    mapping = MappingConfig(field=FIELD_CONFIGS["tiny"])
    jobs = [(h, ExplorationConfig(width=80, height=60), mapping, 0) for h in houses]
    parallel = map_scenes(jobs, workers=2, cache_dir=tmp_path / "a", progress=False)  # one torch thread each
    threads = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        serial = map_scenes(jobs, workers=1, cache_dir=tmp_path / "b", progress=False)
    finally:
        torch.set_num_threads(threads)
    assert torch.get_num_threads() == threads
    for a, b in zip(parallel, serial):
        assert a.scene_name == b.scene_name and a.bundle_path.name == b.bundle_path.name
        assert weights(a) == weights(b)
        assert a.bundle.graph == b.bundle.graph
    assert _registered_name(None) is None and _registered_name(load_encoder()) == load_encoder().name
    with pytest.raises(TypeError, match="registered encoder"):  # map_scenes maps with it in this process
        _registered_name(HistogramEncoder())


def test_workers_from_the_environment(monkeypatch):
    from lognav.pipeline import default_workers

    monkeypatch.setenv("LOGNAV_WORKERS", "3")
    assert default_workers() == 3
    for bad in ("two", "0"):
        monkeypatch.setenv("LOGNAV_WORKERS", bad)
        with pytest.raises(ValueError, match="LOGNAV_WORKERS"):
            default_workers()


def test_a_house_read_from_another_folder_has_the_same_recording_key(tmp_path):
    import shutil
    import warnings

    from lognav.pipeline import recording_folder, scene_content
    from lognav.scenes.procthor import load_procthor, procthor_houses

    original = procthor_houses()[0]
    copy = tmp_path / "elsewhere" / original.name
    copy.parent.mkdir()
    shutil.copy(original, copy)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a, b = load_procthor(original), load_procthor(copy)
    assert a.metadata["source"] != b.metadata["source"], "the path is kept for the user"
    assert "source" not in scene_content(a)["metadata"]
    assert recording_folder(a, cache_dir=tmp_path) == recording_folder(b, cache_dir=tmp_path)


def _hold_lock(lock_path, log_path, tag, seconds):
    """Worker of the lock test: note when it holds ``lock_path`` and when it lets go."""
    import time

    from lognav.io.cache import exclusive

    with exclusive(lock_path):
        with open(log_path, "a") as log:
            log.write(f"{tag} in\n")
        time.sleep(seconds)
        with open(log_path, "a") as log:
            log.write(f"{tag} out\n")


def test_two_processes_making_one_cached_item_take_turns(tmp_path):
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    lock, log = tmp_path / "item.lock", tmp_path / "log.txt"
    procs = [ctx.Process(target=_hold_lock, args=(lock, log, tag, 0.5)) for tag in ("a", "b")]
    for p in procs:
        p.start()
    for p in procs:
        p.join(30)
    lines = log.read_text().split()
    assert len(lines) == 8 and [p.exitcode for p in procs] == [0, 0]
    # never both inside: each "in" is followed by its own "out"
    pairs = [lines[i:i + 4] for i in range(0, 8, 4)]
    assert all(p[0] == p[2] and p[1] == "in" and p[3] == "out" for p in pairs), lines


def test_workers_exit_when_their_parent_is_killed(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    script = ("import time\nfrom lognav.pipeline import in_processes\n"
              "if __name__ == '__main__':\n    in_processes(time.sleep, [(60,), (60,)], workers=2, progress=False)\n")
    (tmp_path / "parent.py").write_text(script)
    parent = subprocess.Popen([sys.executable, str(tmp_path / "parent.py")])

    def children():
        out = []
        for stat in Path("/proc").glob("[0-9]*/stat"):
            try:
                fields = stat.read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == parent.pid:
                out.append(int(stat.parent.name))
        return out

    deadline = time.time() + 60
    while len(children()) < 2 and time.time() < deadline:
        time.sleep(0.2)
    workers = children()
    assert len(workers) >= 2, "the pool did not start"
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()

    def alive(pid):
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            return False
        return state != "Z"

    deadline = time.time() + 20
    while any(alive(w) for w in workers) and time.time() < deadline:
        time.sleep(0.2)
    assert not any(alive(w) for w in workers), "workers outlived their killed parent"
