"""The robot's body, set once: every default that depends on its size or its camera reads it here.

The values are habitat's ObjectNav agent (the paper's setting): radius 0.18 m, height 0.88 m, the
RGB-D camera at 0.88 m. :class:`lognav.scenes.navigability.AgentConfig` (ground-truth navigable
grid), :class:`lognav.memory.occupancy.OccupancyConfig` (the robot's own map) and the camera pose
(:func:`lognav.sim.camera.camera_pose`) all take their defaults from :data:`EMBODIMENT`.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Embodiment:
    """Size of the robot and where its camera sits."""

    radius: float = 0.18
    """Footprint radius [m]."""
    height: float = 0.88
    """Height [m]: geometry above it does not block the robot."""
    camera_height: float = 0.88
    """Height of the RGB-D camera's optical centre above the floor [m]."""


EMBODIMENT = Embodiment()
"""The embodiment of every default in the package."""
