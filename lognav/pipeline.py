"""From a house to its scene memory: explore it, keep the recording, build the map bundle.

This layer sits above :mod:`lognav.explore` (which records) and :mod:`lognav.memory` (which maps
a recording and never explores), so neither imports the other for orchestration. Both steps are
cached by content under the cache root (:mod:`lognav.io.cache`): the recording by the scene, the
exploration config, the seed and the core library's source; the map by the recording's files,
the mapping config, the encoder and the source (:func:`lognav.memory.mapping.cached_map`).

Usage::

    from lognav.pipeline import map_scene
    mapped = map_scene(scene)          # MappedScene: recording folder, bundle, timings
    mapped.bundle.graph                # the topometric graph G (JSON form)
"""

from __future__ import annotations

import hashlib
import inspect
import json
import multiprocessing
import os
import shutil
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .explore.frontier import ExplorationConfig, explore
from .io.atomic import atomic_write_text
from .io.cache import cache_root, exclusive
from .memory.mapping import MappingConfig, cached_map, map_cache_path
from .provenance import recording_code_digest


@dataclass
class MappedScene:
    """A house explored and mapped.

    Attributes
    ----------
    scene_name : str
    recording : Path
        The posed RGB-D recording folder (:mod:`lognav.io.recording`).
    bundle : lognav.memory.bundle.MapBundle
        The scene memory: occupancy, G, the field, P*.
    bundle_path : Path
        Where the bundle is cached.
    exploration : dict
        The exploration summary kept beside the recording: ``coverage``, ``path_length_m``,
        ``n_frames``, ``stop_reason``, ``duration_s``, ``path`` ((n, 2) world frame [m]).
    timings : dict
        Seconds: ``explore`` and every mapping stage (``frames``, ``tracks``, ``graph``,
        ``targets``, ``field``, ``total``), as measured when each was built (not when reloaded).
    """

    scene_name: str
    recording: Path
    bundle: object
    bundle_path: Path
    exploration: dict
    timings: dict = field(default_factory=dict)


LOCATION_KEYS = ("source",)
"""Scene metadata that says where a file was read from (``scene_from_procthor`` puts its path
there): not content, so not part of any cache key (a house read from another clone is the same house)."""


def scene_content(scene) -> dict:
    """``scene.to_dict()`` without the metadata that only locates its file (:data:`LOCATION_KEYS`)."""
    data = scene.to_dict()
    meta = data.get("metadata")
    if isinstance(meta, dict) and any(k in meta for k in LOCATION_KEYS):
        data["metadata"] = {k: v for k, v in meta.items() if k not in LOCATION_KEYS}
    return data


def recording_folder(scene, exploration: ExplorationConfig | None = None, seed: int = 0, cache_dir=None) -> Path:
    """Where :func:`record_scene` keeps this house's recording; the content key is in its name."""
    exploration = exploration or ExplorationConfig()
    h = hashlib.sha256(recording_code_digest().encode())
    h.update(inspect.getsource(record_scene).encode())
    h.update(json.dumps(scene_content(scene), sort_keys=True).encode())
    h.update(json.dumps(asdict(exploration), sort_keys=True, default=str).encode())
    h.update(str(seed).encode())
    return cache_root(cache_dir) / "recordings" / f"{scene.name}-{h.hexdigest()[:16]}"


def default_workers() -> int:
    """Processes for work split by house: ``$LOGNAV_WORKERS`` if set, else the CPU count."""
    value = os.environ.get("LOGNAV_WORKERS")
    if value is None:
        return os.cpu_count() or 1
    try:
        workers = int(value)
    except ValueError:
        raise ValueError(f"LOGNAV_WORKERS={value!r} is not a whole number; set it to 1 to record houses one "
                         "at a time, or unset it to use every core") from None
    if workers < 1:
        raise ValueError(f"LOGNAV_WORKERS={value!r}: needs at least 1")
    return workers


def _init_worker(parent: int) -> None:
    """Initializer of a worker process: one torch thread (the processes share the cores), and an
    exit when the process that started it is gone (a killed benchmark's workers otherwise go on
    writing into the cache for as long as their job lasts). ``parent``: its pid, passed from the
    parent, since it may die before this runs."""
    import threading

    import torch

    torch.set_num_threads(1)

    def watch_parent() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch_parent, name="watch-parent", daemon=True).start()


def in_processes(fn, jobs, workers: int | None = None, desc: str = "", progress: bool = True) -> list:
    """``fn(*job)`` for every job, ``workers`` spawned processes at a time (each its own
    interpreter, one torch thread each; default :func:`default_workers`, never more than the
    jobs); with one worker, in this process. The results come in the order of ``jobs``.

    ``fn`` and the jobs must pickle (a module-level function, scenes, configs). A job that raises
    raises here, after the jobs already running have finished (their results are cached by ``fn``
    where it caches, so a rerun resumes).
    """
    from tqdm.auto import tqdm

    jobs = list(jobs)
    workers = min(default_workers() if workers is None else int(workers), len(jobs))
    if workers <= 1:
        return [fn(*job) for job in tqdm(jobs, desc=desc, disable=not progress or not jobs)]
    results: list = [None] * len(jobs)
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                             initializer=_init_worker, initargs=(os.getpid(),)) as pool:
        futures = {pool.submit(fn, *job): i for i, job in enumerate(jobs)}
        for future in tqdm(as_completed(futures), total=len(futures), desc=f"{desc} ({workers} processes)",
                           disable=not progress):
            results[futures[future]] = future.result()
    return results


def record_scenes(jobs, workers: int | None = None, cache_dir=None, progress: bool = True) -> list[tuple[Path, dict]]:
    """:func:`record_scene` for many houses, the ones not cached yet ``workers`` at a time.

    Exploration runs on one core (numpy and the ray caster), so houses are recorded in parallel
    processes (:func:`in_processes`); a recording does not depend on which process made it, so the
    result is the same as one by one.

    Parameters
    ----------
    jobs : iterable of (Scene, ExplorationConfig or None, int seed)
    workers : int, optional
        Processes (default :func:`default_workers`); 1 records in this process.
    cache_dir : path, optional
        Cache root, as for :func:`record_scene`.

    Returns
    -------
    list of (Path of the recording folder, dict exploration summary), in the order of ``jobs``
    """
    jobs = [(scene, exploration or ExplorationConfig(), int(seed)) for scene, exploration, seed in jobs]
    root = cache_root(cache_dir).resolve()
    todo = {}
    for scene, exploration, seed in jobs:  # one process per missing recording, never two on the same
        folder = recording_folder(scene, exploration, seed, root)
        if not (folder / "exploration_summary.json").exists():
            todo.setdefault(folder, (scene, exploration, seed))
    if len(todo) > 1 and (default_workers() if workers is None else int(workers)) > 1:
        # in parallel; with one worker or one house the loop below records, showing each exploration
        in_processes(record_scene, [(*job, root, False) for job in todo.values()], workers, "recording houses",
                     progress)
    return [record_scene(scene, exploration, seed, root, progress) for scene, exploration, seed in jobs]


def _registered_name(encoder):
    """The name a worker process loads ``encoder`` by (None: the default); TypeError for an
    encoder object that is not the registered one of its name (a process could not load it)."""
    from .encoders.protocol import _LOADED

    if encoder is None or isinstance(encoder, str):
        return encoder
    if _LOADED.get(getattr(encoder, "name", None)) is encoder:
        return encoder.name
    raise TypeError(f"encoder {getattr(encoder, 'name', encoder)!r} is not a registered encoder, so a worker "
                    "process cannot load it (register it with lognav.encoders.register_encoder)")


def _build_map_job(scene, exploration, mapping, encoder_name, seed, root) -> str:
    return str(map_scene(scene, exploration, mapping, encoder_name, seed, root, progress=False).bundle_path)


def map_scenes(jobs, encoder=None, workers: int | None = None, cache_dir=None, progress: bool = True) -> list[MappedScene]:
    """:func:`map_scene` for many houses: the missing recordings (:func:`record_scenes`), then the
    maps not cached yet, ``workers`` at a time in processes of one torch thread each.

    A map is the same whichever process built it (the field trains on one torch thread wherever it
    runs: :func:`lognav.memory.field.train_field`), so the result is the same as one by one.

    Parameters
    ----------
    jobs : iterable of (Scene, ExplorationConfig or None, MappingConfig or None, int seed)
    encoder : Encoder or name, optional
        A registered encoder (an unregistered one maps in this process only: ``workers=1``).
    workers : int, optional
        Processes (default :func:`default_workers`); 1 maps in this process.
    cache_dir : path, optional

    Returns
    -------
    list of MappedScene, in the order of ``jobs``
    """
    jobs = [(scene, exploration or ExplorationConfig(), mapping or MappingConfig(), int(seed))
            for scene, exploration, mapping, seed in jobs]
    root = cache_root(cache_dir).resolve()
    workers = default_workers() if workers is None else int(workers)
    recordings = record_scenes([(scene, exploration, seed) for scene, exploration, _, seed in jobs], workers, root,
                               progress=False)
    todo = {}
    for job, (folder, _) in zip(jobs, recordings):
        path = map_cache_path(folder, encoder, job[2], root / "maps")
        if not path.exists():
            todo.setdefault(path, job)
    workers = min(workers, len(todo))
    try:
        name = _registered_name(encoder)
    except TypeError:
        workers = 1  # an encoder object of the caller's own: it maps here
    if workers > 1:
        in_processes(_build_map_job, [(scene, exploration, mapping, name, seed, root)
                                      for scene, exploration, mapping, seed in todo.values()],
                     workers, "building maps", progress)
    return [map_scene(scene, exploration, mapping, encoder, seed, root, progress) for scene, exploration, mapping, seed in jobs]


def record_scene(scene, exploration: ExplorationConfig | None = None, seed: int = 0, cache_dir=None,
                 progress: bool = True) -> tuple[Path, dict]:
    """Explore a house once and keep its recording, keyed by the scene, the config, the seed and
    the source that makes recordings (:func:`lognav.provenance.recording_code_digest` and this
    function's own), so a change to the topology or the field reuses them.

    Parameters
    ----------
    scene : Scene
    exploration : ExplorationConfig, optional
    seed : int
        Seed of the exploration start pose.
    cache_dir : path, optional
        Cache root (default :func:`lognav.io.cache.cache_root`); the recording goes to its
        ``recordings/`` folder.

    Returns
    -------
    (Path of the recording folder, dict exploration summary: coverage, path length, frames, ...)
    """
    exploration = exploration or ExplorationConfig()
    folder = recording_folder(scene, exploration, seed, cache_dir)
    done = folder / "exploration_summary.json"
    if not done.exists():
        # one writer per recording: two processes exploring the same house into one .partial
        # folder interleaved their frames (a recording missing its first 350 frames was kept)
        with exclusive(folder.with_name(folder.name + ".lock")):
            if not done.exists():  # another process may have made it while this one waited
                partial = folder.with_name(folder.name + ".partial")
                shutil.rmtree(partial, ignore_errors=True)  # an interrupted run restarts its house
                result = explore(scene, exploration, recording_dir=partial, seed=seed, progress=progress)
                summary = {"coverage": result.coverage, "path_length_m": result.path_length,
                           "n_frames": result.n_frames, "stop_reason": result.stop_reason,
                           "duration_s": result.duration_s, "path": np.round(np.asarray(result.path), 3).tolist()}
                atomic_write_text(partial / "exploration_summary.json", json.dumps(summary, indent=1))
                shutil.rmtree(folder, ignore_errors=True)
                partial.rename(folder)
    return folder, json.loads(done.read_text())


def map_scene(scene, exploration: ExplorationConfig | None = None, mapping: MappingConfig | None = None,
              encoder=None, seed: int = 0, cache_dir=None, progress: bool = True) -> MappedScene:
    """Explore a house and build its memory, reusing cached recordings and maps.

    Parameters
    ----------
    scene : Scene
    exploration : ExplorationConfig, optional
    mapping : MappingConfig, optional
    encoder : Encoder or name, optional
    seed : int
        Seed of the exploration start pose.
    cache_dir : path, optional
        Cache root (default :func:`lognav.io.cache.cache_root`).

    Returns
    -------
    MappedScene
    """
    folder, summary = record_scene(scene, exploration, seed, cache_dir, progress)
    bundle, path = cached_map(folder, encoder, mapping, cache_dir=cache_root(cache_dir) / "maps", progress=progress)
    timings = {"explore": summary.get("duration_s"), **bundle.metadata.get("durations_s", {})}
    return MappedScene(scene.name, folder, bundle, path, summary, timings)
