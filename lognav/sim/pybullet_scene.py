"""The same scene in pybullet (DIRECT mode): rendering with its TinyRenderer for comparison.

Used by ``lognav bench render`` to compare our raycasting camera with pybullet's software
renderer on identical geometry, and by the physics deployment built on top of it.
"""

from __future__ import annotations

import numpy as np

from ..scenes.geometry import LabelledMesh, scene_mesh
from ..scenes.model import Scene
from .camera import CameraConfig


class PybulletScene:
    """Loads a scene's labelled mesh into a private pybullet DIRECT client.

    Parameters
    ----------
    source : Scene or LabelledMesh
    collision : bool
        Also create static collision shapes (needed for physics, not for rendering).
    """

    def __init__(self, source, collision: bool = False):
        import pybullet as p

        self._p = p
        self.client = p.connect(p.DIRECT)
        mesh: LabelledMesh = scene_mesh(source) if isinstance(source, Scene) else source
        keys = np.stack([mesh.face_semantic, mesh.face_instance], 1)
        self.body_ids = []
        for sem, inst in np.unique(keys, axis=0):
            part = mesh.select((mesh.face_semantic == sem) & (mesh.face_instance == inst))
            used = np.unique(part.faces)
            remap = np.full(len(mesh.vertices), -1)
            remap[used] = np.arange(len(used))
            verts = mesh.vertices[used].tolist()
            idx = remap[part.faces].ravel().tolist()
            rgba = list(np.clip(part.face_color.mean(0), 0, 1)) + [1.0]
            vis = p.createVisualShape(p.GEOM_MESH, vertices=verts, indices=idx, rgbaColor=rgba,
                                      physicsClientId=self.client)
            col = -1
            if collision:
                col = p.createCollisionShape(p.GEOM_MESH, vertices=verts, indices=idx,
                                             flags=p.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=self.client)
            self.body_ids.append(p.createMultiBody(0, col, vis, physicsClientId=self.client))

    def render(self, world_T_cam: np.ndarray, config: CameraConfig | None = None):
        """RGB (h, w, 3) uint8 and OpenGL depth buffer (h, w) from the pose ``world_T_cam``."""
        p = self._p
        cfg = config or CameraConfig()
        eye = world_T_cam[:3, 3]
        target = eye + world_T_cam[:3, 2]
        up = -world_T_cam[:3, 1]
        view = p.computeViewMatrix(eye.tolist(), target.tolist(), up.tolist())
        vfov = 2 * np.degrees(np.arctan(np.tan(np.radians(cfg.hfov_deg) / 2) * cfg.height / cfg.width))
        proj = p.computeProjectionMatrixFOV(vfov, cfg.width / cfg.height, 0.1, 20.0)
        _, _, rgba, depth, _ = p.getCameraImage(cfg.width, cfg.height, view, proj, renderer=p.ER_TINY_RENDERER,
                                                physicsClientId=self.client)
        rgba = np.asarray(rgba, np.uint8).reshape(cfg.height, cfg.width, 4)
        return rgba[..., :3], np.asarray(depth, np.float32).reshape(cfg.height, cfg.width)

    def close(self) -> None:
        """Disconnect the client."""
        if self.client is not None:
            self._p.disconnect(self.client)
            self.client = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
