"""RGB-D camera on open3d's RaycastingScene: RGB, depth, semantic and instance images.

Conventions
-----------
* Camera frame (OpenCV): ``x`` right, ``y`` down, ``z`` forward (the optical axis).
* ``world_T_cam`` : (4, 4) float, the pose of the camera in the world (z-up) frame; it maps
  ``p_cam`` (homogeneous) to ``p_world``. Its inverse ``cam_T_world`` is open3d's "extrinsic".
* Intrinsics ``K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` with square pixels,
  ``fx = (width / 2) / tan(hfov / 2)``, ``cx = width / 2``, ``cy = height / 2``.
* Depth is the z coordinate in the camera frame [m] (not the ray length), set to 0 outside
  ``depth_range`` like a real depth sensor. Semantic and instance ids are given for every ray that
  hits anything (0 = nothing hit).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..embodiment import EMBODIMENT
from ..errors import PoseError
from ..scenes.geometry import LabelledMesh, scene_mesh
from ..scenes.model import Scene

AGENT_CAMERA_HEIGHT = EMBODIMENT.camera_height
"""Camera height above the floor [m] (:data:`lognav.embodiment.EMBODIMENT`)."""


@dataclass(frozen=True)
class CameraConfig:
    """Pinhole camera parameters (defaults: habitat ObjectNav / the paper's setting)."""

    width: int = 640
    """Image width [px]."""
    height: int = 480
    """Image height [px]."""
    hfov_deg: float = 79.0
    """Horizontal field of view [deg]."""
    min_depth: float = 0.5
    """Closest valid depth [m]; nearer returns 0."""
    max_depth: float = 5.0
    """Farthest valid depth [m]; farther returns 0."""

    @property
    def intrinsics(self) -> np.ndarray:
        """(3, 3) float: the pinhole matrix K [px]."""
        fx = (self.width / 2.0) / np.tan(np.deg2rad(self.hfov_deg) / 2.0)
        return np.array([[fx, 0.0, self.width / 2.0], [0.0, fx, self.height / 2.0], [0.0, 0.0, 1.0]])


@dataclass
class Observation:
    """One rendered frame.

    Attributes
    ----------
    rgb : (h, w, 3) uint8
    depth : (h, w) float32 [m], 0 where invalid
    semantic : (h, w) int32, semantic class ids
    instance : (h, w) int32, object instance ids (0 for structure or nothing)
    world_T_cam : (4, 4) float
    intrinsics : (3, 3) float
    """

    rgb: np.ndarray
    depth: np.ndarray
    semantic: np.ndarray
    instance: np.ndarray
    world_T_cam: np.ndarray
    intrinsics: np.ndarray


def camera_pose(x: float, y: float, yaw: float, height: float = AGENT_CAMERA_HEIGHT, pitch: float = 0.0) -> np.ndarray:
    """``world_T_cam`` of a camera at ``(x, y, height)`` looking along ``yaw``.

    Parameters
    ----------
    x, y : float, world frame [m]
    yaw : float [rad], heading of the optical axis from +x, counter-clockwise
    height : float [m]
    pitch : float [rad], positive tilts the camera up

    Returns
    -------
    (4, 4) float
    """
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    forward = np.array([cy * cp, sy * cp, sp])
    right = np.array([sy, -cy, 0.0])
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = right, down, forward
    pose[:3, 3] = (x, y, height)
    return pose


class Camera:
    """Renders a scene (or any :class:`LabelledMesh`) from camera poses.

    Parameters
    ----------
    source : Scene or LabelledMesh
        What to render; a scene is also used to check that poses lie inside the house.
    config : CameraConfig
    mesh : LabelledMesh, optional
        Geometry to render for a scene instead of its own (a user's mesh, see
        :func:`lognav.scenes.mesh_io.load_user_scene`).
    """

    def __init__(self, source, config: CameraConfig | None = None, mesh: LabelledMesh | None = None):
        import open3d as o3d

        self.config = config or CameraConfig()
        self.scene = source if isinstance(source, Scene) else None
        if mesh is not None:
            self.mesh = mesh
        else:
            self.mesh = scene_mesh(source) if isinstance(source, Scene) else source
        self._raycaster = o3d.t.geometry.RaycastingScene()
        tmesh = o3d.t.geometry.TriangleMesh()
        tmesh.vertex.positions = o3d.core.Tensor(self.mesh.vertices.astype(np.float32))
        tmesh.triangle.indices = o3d.core.Tensor(self.mesh.faces.astype(np.int32))
        self._raycaster.add_triangles(tmesh)  # one geometry: primitive ids index faces
        self._face_semantic = np.append(self.mesh.face_semantic, 0).astype(np.int32)
        self._face_instance = np.append(self.mesh.face_instance, 0).astype(np.int32)
        self._face_color = np.vstack([self.mesh.face_color, np.zeros((1, 3), np.float32)])
        lo, hi = self.mesh.vertices.min(0), self.mesh.vertices.max(0)
        self._bounds = (lo, hi)

    def _check_pose(self, world_T_cam: np.ndarray) -> None:
        world_T_cam = np.asarray(world_T_cam, dtype=float)
        if world_T_cam.shape != (4, 4) or not np.all(np.isfinite(world_T_cam)):
            raise PoseError(f"world_T_cam must be a finite (4, 4) matrix, got shape {world_T_cam.shape}")
        p = world_T_cam[:3, 3]
        if self.scene is not None:
            if self.scene.room_at(p[:2]) is None or not (0.0 < p[2] < self._bounds[1][2]):
                lo, hi = self.scene.bounds()
                raise PoseError(
                    f"camera at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) m is outside the house "
                    f"{self.scene.name!r} (rooms span x {lo[0]:.2f}..{hi[0]:.2f}, y {lo[1]:.2f}..{hi[1]:.2f}); "
                    "place it inside a room, above the floor"
                )
        elif np.any(p < self._bounds[0] - 1.0) or np.any(p > self._bounds[1] + 1.0):
            raise PoseError(f"camera at {np.round(p, 2).tolist()} m is far outside the mesh bounds")

    def cast(self, world_T_cam: np.ndarray, width: int | None = None, height: int | None = None):
        """Raw ray hits: z-depth (inf where nothing is hit), face ids and normals, as numpy arrays."""
        import open3d as o3d

        self._check_pose(world_T_cam)
        cfg = self.config
        w, h = width or cfg.width, height or cfg.height
        K = cfg.intrinsics.copy()
        K[0] *= w / cfg.width
        K[1] *= h / cfg.height
        rays = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
            o3d.core.Tensor(K), o3d.core.Tensor(np.linalg.inv(world_T_cam)), w, h
        )
        hits = self._raycaster.cast_rays(rays)
        t_hit = hits["t_hit"].numpy()  # z-depth: the pinhole rays have unit z in the camera frame
        prim = hits["primitive_ids"].numpy().astype(np.int64)
        prim[prim == o3d.t.geometry.RaycastingScene.INVALID_ID] = -1
        return t_hit, prim, hits["primitive_normals"].numpy(), rays.numpy()[..., 3:], K

    def render(self, world_T_cam: np.ndarray, width: int | None = None, height: int | None = None) -> Observation:
        """Render RGB, depth, semantic and instance images from ``world_T_cam``.

        Raises
        ------
        PoseError
            If the camera lies outside the house.
        """
        cfg = self.config
        t_hit, prim, normals, dirs, K = self.cast(world_T_cam, width, height)
        depth = np.where((t_hit >= cfg.min_depth) & (t_hit <= cfg.max_depth), t_hit, 0.0).astype(np.float32)
        semantic = self._face_semantic[prim]
        instance = self._face_instance[prim]
        # Lambert shading on the face normal plus a soft distance falloff, so that faces of one colour
        # at different angles stay distinguishable.
        unit_dirs = dirs / np.linalg.norm(dirs, axis=-1, keepdims=True)
        lambert = np.abs(np.sum(normals * unit_dirs, axis=-1))
        light = 0.35 + 0.65 * lambert
        light *= 1.0 / (1.0 + 0.03 * np.where(np.isfinite(t_hit), t_hit, 0.0))
        rgb = self._face_color[prim] * light[..., None]
        rgb = (np.clip(rgb, 0, 1) * 255).astype(np.uint8)
        return Observation(rgb, depth, semantic, instance, np.asarray(world_T_cam, float), K)


def backproject_grid(depth: np.ndarray, intrinsics: np.ndarray, world_T_cam: np.ndarray, stride: int = 1):
    """Lift every ``stride``-th pixel row and column to the world, keeping the image layout.

    The one back-projection of the package: each sampled pixel ``(v, u)`` is lifted along the ray
    through its own centre ``(u + 0.5, v + 0.5)``, the ray the renderer cast for it.

    Parameters
    ----------
    depth : (h, w) float [m], z-depth, 0 = invalid
    intrinsics : (3, 3) float [px]
    world_T_cam : (4, 4) float
    stride : int
        Sample every ``stride``-th row and column, starting at pixel (0, 0).

    Returns
    -------
    p_world : (h', w', 3) float, world frame [m] (garbage where ``valid`` is False)
    valid : (h', w') bool, depth > 0
    v, u : (h', w') int, the pixel row and column of each sample
    """
    stride = max(1, int(stride))
    v, u = np.mgrid[0:depth.shape[0]:stride, 0:depth.shape[1]:stride]
    z = depth[v, u]
    p_cam = np.stack([(u + 0.5 - intrinsics[0, 2]) / intrinsics[0, 0] * z,
                      (v + 0.5 - intrinsics[1, 2]) / intrinsics[1, 1] * z, z], axis=-1)
    return p_cam @ world_T_cam[:3, :3].T + world_T_cam[:3, 3], z > 0, v, u


def backproject(depth: np.ndarray, intrinsics: np.ndarray, world_T_cam: np.ndarray, stride: int = 1) -> np.ndarray:
    """Lift valid depth pixels (every ``stride``-th row and column) to world points.

    Parameters
    ----------
    depth : (h, w) float [m], z-depth, 0 = invalid
    intrinsics : (3, 3) float
    world_T_cam : (4, 4) float
    stride : int

    Returns
    -------
    p_world : (n, 3) float, world frame [m], one per sampled pixel with depth > 0 (row-major order)
    """
    p_world, valid, _, _ = backproject_grid(depth, intrinsics, world_T_cam, stride)
    return p_world[valid]
