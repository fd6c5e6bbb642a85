"""Exploration: the paper's frontier policy (and a nearest-frontier baseline) driving the robot
through an unseen house while it records posed RGB-D (:mod:`lognav.io.recording`).

Usage::

    from lognav.explore import ExplorationConfig, explore
    result = explore(scene, ExplorationConfig(width=320, height=240), recording_dir="rec/")
"""

from .frontier import (
    POLICIES,
    ExplorationConfig,
    ExplorationResult,
    FrontierExplorer,
    explore,
    occupancy_from_recording,
)

__all__ = ["POLICIES", "ExplorationConfig", "ExplorationResult", "FrontierExplorer", "explore", "occupancy_from_recording"]
