"""Simulator: the raycasting RGB-D camera (RGB, depth, semantic and instance ids), robot motion with
collisions, and views of objects. The pybullet scene (``lognav.sim.pybullet_scene``) is imported
on its own, so that using the camera does not load pybullet.

Usage::

    from lognav.sim import Camera, camera_pose
    obs = Camera(scene).render(camera_pose(2.0, 1.5, yaw=0.0))   # Observation: rgb, depth, ...
"""

from ..scenes.navigability import NavGrid
from .camera import Camera, CameraConfig, Observation, backproject, camera_pose
from .robot import Pose2D, Robot
from .views import goal_view_pose

__all__ = ["Camera", "CameraConfig", "NavGrid", "Observation", "Pose2D", "Robot", "backproject", "camera_pose",
           "goal_view_pose"]
