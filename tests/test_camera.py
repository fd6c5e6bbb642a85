import numpy as np
import pytest
from conftest import box_room_scene

from lognav.categories import STRUCTURE_CLASSES, semantic_id
from lognav.errors import PoseError
from lognav.scenes.model import SceneObject
from lognav.sim.camera import (
    Camera,
    CameraConfig,
    backproject,
    backproject_grid,
    camera_pose,
)


def test_intrinsics_match_the_field_of_view():
    cfg = CameraConfig()
    K = cfg.intrinsics
    assert (cfg.width, cfg.height, cfg.hfov_deg) == (640, 480, 79.0)
    assert 2 * np.degrees(np.arctan(cfg.width / 2 / K[0, 0])) == pytest.approx(79.0)


def test_camera_pose_axes():
    pose = camera_pose(1.0, 2.0, np.pi / 2)
    assert np.allclose(pose[:3, 2], [0, 1, 0], atol=1e-12)  # looks along +y
    assert np.allclose(pose[:3, 0], [1, 0, 0], atol=1e-12)  # image right = +x
    assert np.allclose(pose[:3, 1], [0, 0, -1], atol=1e-12)  # image down = -z
    assert np.allclose(pose[:3, 3], [1, 2, 0.88])
    assert np.allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3))


def test_depth_of_a_wall_at_known_distance():
    scene = box_room_scene(6.0, 4.0)
    cam = Camera(scene)
    obs = cam.render(camera_pose(2.0, 2.0, 0.0))  # facing the x = 6 wall, its face at x = 5.95
    centre = obs.depth[200:280, 280:360]
    assert np.allclose(centre, 3.95, atol=1e-3)
    # z-depth is constant over a fronto-parallel wall, not the ray length
    wall_rows = obs.semantic[:, 320] == STRUCTURE_CLASSES["wall"]
    assert np.allclose(obs.depth[:, 320][wall_rows & (obs.depth[:, 320] > 0)], 3.95, atol=1e-3)
    assert obs.rgb.shape == (480, 640, 3) and obs.rgb.dtype == np.uint8


def test_depth_range_and_any_resolution():
    scene = box_room_scene(12.0, 4.0)
    cam = Camera(scene)
    obs = cam.render(camera_pose(0.5, 2.0, 0.0), 160, 120)
    assert obs.depth.shape == (120, 160)
    assert obs.depth[60, 80] == 0.0  # the far wall at 11.45 m is beyond 5 m
    assert obs.semantic[60, 80] == STRUCTURE_CLASSES["wall"]  # still seen by the colour camera
    valid = obs.depth[obs.depth > 0]
    assert valid.min() >= 0.5 and valid.max() <= 5.0
    assert (obs.depth == 0).sum() > 0 and (obs.depth > 0).sum() > 0


def test_semantic_and_instance_ids_of_an_object():
    chair = SceneObject(7, "chair", "r", [4.0, 2.0, 0.0], 0.0, [0.5, 0.5, 0.9])
    cam = Camera(box_room_scene(6.0, 4.0, [chair]))
    obs = cam.render(camera_pose(2.0, 2.0, 0.0, pitch=-0.2))
    mask = obs.instance == 7
    assert mask.sum() > 500
    assert np.all(obs.semantic[mask] == semantic_id("chair"))
    # the chair is 2 m away: its visible points lie within its box
    pts = backproject(np.where(mask, obs.depth, 0), obs.intrinsics, obs.world_T_cam)
    assert np.all(pts[:, 0] > 3.7) and np.all(pts[:, 0] < 4.3) and np.all(pts[:, 2] < 0.91)


def test_shading_distinguishes_faces_of_one_colour():
    cam = Camera(box_room_scene(6.0, 4.0))
    obs = cam.render(camera_pose(1.0, 1.0, np.pi / 4))
    walls = obs.semantic == STRUCTURE_CLASSES["wall"]
    assert len(np.unique(obs.rgb[walls].reshape(-1, 3), axis=0)) > 5


def test_pose_outside_the_house_is_rejected():
    cam = Camera(box_room_scene())
    with pytest.raises(PoseError, match="outside the house"):
        cam.render(camera_pose(20.0, 2.0, 0.0))
    with pytest.raises(PoseError, match="finite"):
        cam.render(np.full((4, 4), np.nan))


@pytest.mark.parametrize("stride", [1, 2, 4])
def test_backproject_lands_on_the_camera_own_ray_hits(stride):
    chair = SceneObject(7, "chair", "r", [4.0, 2.0, 0.0], 0.0, [0.5, 0.5, 0.9])
    cam = Camera(box_room_scene(6.0, 4.0, [chair]), CameraConfig(width=160, height=120, max_depth=20.0))
    pose = camera_pose(1.5, 1.2, 0.3, pitch=-0.15)
    t_hit, _, _, dirs, K = cam.cast(pose)
    hits = pose[:3, 3] + t_hit[..., None] * dirs  # where each pixel's ray met the scene
    depth = np.where(np.isfinite(t_hit), t_hit, 0.0).astype(np.float32)
    p_world, valid, v, u = backproject_grid(depth, K, pose, stride)
    assert p_world.shape[:2] == depth[::stride, ::stride].shape
    assert np.array_equal(v[:, 0], np.arange(0, 120, stride)) and np.array_equal(u[0], np.arange(0, 160, stride))
    np.testing.assert_allclose(p_world[valid], hits[v[valid], u[valid]], atol=2e-4)
    flat = backproject(depth, K, pose, stride)
    np.testing.assert_array_equal(flat, p_world[valid])
