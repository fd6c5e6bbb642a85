"""``lognav bench render``: frames per second of our camera and of pybullet's TinyRenderer.

Both render the same procedural house from the same poses in the same process; figures go to
``paper_results/bench/render.json`` as a flat ``figure -> number`` mapping plus provenance.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..provenance import provenance, write_json
from ..scenes.navigability import NavGrid
from ..scenes.procedural import generate_house
from ..seeds import DEFAULT_EVAL_HOUSES
from ..sim.camera import Camera, CameraConfig, camera_pose
from ..sim.pybullet_scene import PybulletScene


def _fps(render, poses, desc) -> float:
    render(poses[0])  # warm-up (first-call allocations)
    t0 = time.perf_counter()
    for pose in tqdm(poses, desc=desc, leave=False):
        render(pose)
    return len(poses) / (time.perf_counter() - t0)


def run(out_dir="paper_results/bench", n_frames: int = 30, seed: int = DEFAULT_EVAL_HOUSES[0],
        n_rooms: int = 8) -> dict:
    """Measure and write the render benchmark.

    Parameters
    ----------
    out_dir : path
        Folder of ``render.json``.
    n_frames : int
        Frames per measurement.
    seed, n_rooms : int
        The procedural house rendered.

    Returns
    -------
    dict
        The figures written.
    """
    t_start = time.perf_counter()
    scene = generate_house(seed, n_rooms=n_rooms)
    grid = NavGrid(scene)
    rng = np.random.default_rng(seed)
    xy = grid.sample_positions(n_frames, rng)
    yaws = rng.uniform(-np.pi, np.pi, n_frames)

    poses = [camera_pose(x, y, yaw) for (x, y), yaw in zip(xy, yaws)]
    figures = {}
    for w, h in ((640, 480), (160, 120)):
        cam = Camera(scene, CameraConfig(width=w, height=h))
        figures[f"ours_fps_{h}x{w}"] = _fps(cam.render, poses, f"raycasting {h}x{w}")
        with PybulletScene(scene) as pb:
            cfg = CameraConfig(width=w, height=h)
            figures[f"pybullet_tiny_fps_{h}x{w}"] = _fps(lambda pose: pb.render(pose, cfg), poses, f"TinyRenderer {h}x{w}")
        figures[f"speedup_ours_over_pybullet_{h}x{w}"] = figures[f"ours_fps_{h}x{w}"] / figures[f"pybullet_tiny_fps_{h}x{w}"]
    figures = {k: round(float(v), 3) for k, v in figures.items()}
    payload = dict(figures)
    payload["provenance"] = provenance(
        config={"scene": scene.name, "n_rooms": n_rooms, "n_frames": n_frames, "faces": int(len(Camera(scene, CameraConfig(160, 120)).mesh.faces))},
        seeds={"house": seed}, durations={"total": round(time.perf_counter() - t_start, 2)},
    )
    write_json(Path(out_dir) / "render.json", payload)
    return figures
