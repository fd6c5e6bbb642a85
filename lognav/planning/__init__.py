"""Planning: on the robot's own occupancy grid (:mod:`lognav.planning.grid`).

Usage::

    from lognav.planning import planning_mask, smooth_path
    ok = planning_mask(occ.grid, forbidden, robot_cell, radius=0.23, agent_radius=0.18, resolution=0.05)
"""

from .grid import (
           FOOTPRINT_SLACK_CELLS,
           disk,
           frontier_mask,
           line_clear,
           planning_mask,
           smooth_path,
           spread,
           stamp,
)

__all__ = ["FOOTPRINT_SLACK_CELLS", "disk", "frontier_mask", "line_clear", "planning_mask", "smooth_path", "spread",
           "stamp"]
