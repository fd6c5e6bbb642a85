"""Simulator: the raycasting RGB-D camera (RGB, depth, semantic and instance ids), robot motion with
collisions, and views of objects. The pybullet scene (``lognav.sim.pybullet_scene``) is imported
on its own, so that using the camera does not load pybullet.

The :class:`Env` (a robot in a house; the only holder of ground truth) and the :class:`Policy`
interface (``reset``, ``act``) that every controller implements are in :mod:`lognav.sim.env`.

Usage::

    from lognav.sim import Camera, camera_pose
    obs = Camera(scene).render(camera_pose(2.0, 1.5, yaw=0.0))   # Observation: rgb, depth, ...
"""

from ..scenes.navigability import NavGrid
from .camera import Camera, CameraConfig, Observation, backproject, camera_pose
from .env import (
           Action,
           Env,
           Look,
           MoveTo,
           Policy,
           Rotate,
           SetHeading,
           StepResult,
           Stop,
           run_policy,
)
from .robot import Pose2D, Robot
from .views import goal_view_pose

__all__ = ["Action", "Camera", "CameraConfig", "Env", "Look", "MoveTo", "NavGrid", "Observation", "Policy", "Pose2D",
           "Robot", "Rotate", "SetHeading", "StepResult", "Stop", "backproject", "camera_pose", "goal_view_pose",
           "run_policy"]
