"""Views of an object: where a camera stands to see it well (image goals, instance crops)."""

from __future__ import annotations

import numpy as np

from ..scenes.model import Scene
from ..scenes.navigability import NavGrid
from .camera import AGENT_CAMERA_HEIGHT, Camera, CameraConfig, camera_pose


def goal_view_pose(scene: Scene, grid: NavGrid, instance_id: int, rng, camera=None, n_candidates: int = 24):
    """A camera pose 1-2 m from an instance that sees it well (most instance pixels).

    Returns
    -------
    world_T_cam : (4, 4) float, or None if no navigable point 1-2 m away sees the object
    """
    obj = scene.object(instance_id)
    xs, ys = grid.cell_centers()
    d = np.hypot(xs - obj.position[0], ys - obj.position[1])
    cells = np.argwhere(grid.largest_component & (d >= 1.0) & (d <= 2.0))
    if len(cells) == 0:
        return None
    camera = camera or Camera(scene, CameraConfig(width=160, height=120))
    best, best_pixels = None, 0
    for cell in cells[rng.choice(len(cells), size=min(n_candidates, len(cells)), replace=False)]:
        xy = grid.to_world(cell)[0]
        target_z = obj.position[2] + obj.size[2] / 2
        yaw = float(np.arctan2(obj.position[1] - xy[1], obj.position[0] - xy[0]))
        pitch = float(np.arctan2(target_z - AGENT_CAMERA_HEIGHT, np.hypot(*(obj.position[:2] - xy))))
        pose = camera_pose(xy[0], xy[1], yaw, pitch=pitch)
        obs = camera.render(pose, 160, 120)
        pixels = int((obs.instance == instance_id).sum())
        if pixels > best_pixels:
            best, best_pixels = pose, pixels
    return best if best_pixels >= 40 else None
