"""Golden frames of the renderer: depth, semantic and instance ids at fixed poses of a fixed house.

``tests/test_render_golden.py`` renders the same poses and compares. The house is frozen as scene
JSON (``render_house.json``), so only the mesh builder and the renderer (open3d's
RaycastingScene) are under test, not the procedural generator. The lock installs open3d-cpu 0.19.0
on x86_64 and open3d 0.20.0 on aarch64; both must reproduce these frames.

Regenerate (only after a deliberate change to the mesh or the camera, and say so in the commit)::

    .venv/bin/python tests/golden/make_render_golden.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
HOUSE = HERE / "render_house.json"
FRAMES = HERE / "render_frames.npz"
WIDTH, HEIGHT = 160, 120
"""Golden image size [px] (the mapping's exploration resolution)."""
HOUSE_SEED, HOUSE_ROOMS = 10_000, 5


def golden_poses(scene) -> np.ndarray:
    """(n, 4, 4) float: ``world_T_cam`` inside every room, looking at the room's nearest object.

    A room without objects is looked across (fixed yaw); each view thus sees furniture and walls.
    """
    from lognav.sim.camera import camera_pose

    poses = []
    objects = np.array([o.position[:2] for o in scene.objects])
    for k, room in enumerate(scene.rooms):
        point = room.shape.representative_point()  # inside even an L-shaped room
        here = np.array([point.x, point.y])
        inside = [p for p in objects if scene.room_at(p) is room]
        if inside:
            target = min(inside, key=lambda p: np.linalg.norm(p - here))
            yaw = float(np.arctan2(*(target - here)[::-1]))
            here = here - 1.2 * (target - here) / max(np.linalg.norm(target - here), 1e-6)  # step back
            if scene.room_at(here) is not room:
                here = np.array([point.x, point.y])
        else:
            yaw = k * 2 * np.pi / 5 + 0.3
        poses.append(camera_pose(float(here[0]), float(here[1]), yaw=yaw))
    return np.stack(poses)


def render_frames(scene) -> dict[str, np.ndarray]:
    """Depth (n, h, w) float32 [m], semantic and instance (n, h, w) int32 at :func:`golden_poses`."""
    from lognav.sim.camera import Camera

    camera = Camera(scene)
    obs = [camera.render(pose, WIDTH, HEIGHT) for pose in golden_poses(scene)]
    return {"depth": np.stack([o.depth for o in obs]), "semantic": np.stack([o.semantic for o in obs]),
            "instance": np.stack([o.instance for o in obs])}


def main() -> None:
    import open3d

    from lognav.scenes.model import Scene
    from lognav.scenes.procedural import generate_house

    if not HOUSE.exists():
        generate_house(HOUSE_SEED, n_rooms=HOUSE_ROOMS).save(HOUSE)
    frames = render_frames(Scene.load(HOUSE))
    np.savez_compressed(FRAMES, open3d_version=np.array(open3d.__version__), **frames)
    print(f"{FRAMES}: {len(frames['depth'])} poses at {WIDTH}x{HEIGHT}, open3d {open3d.__version__}")


if __name__ == "__main__":
    main()
