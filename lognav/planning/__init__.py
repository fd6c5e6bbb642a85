"""Planning on the robot's own map: grid tools (:mod:`~lognav.planning.grid`), the global plan
over G (:mod:`~lognav.planning.global_plan`), the learned local planner and its training
(:mod:`~lognav.planning.local_planner`, :mod:`~lognav.planning.train_local`), the A* baseline
(:mod:`~lognav.planning.classical`) and the executor (:mod:`~lognav.planning.executor`); the
network-based modules are imported by their own names.

Usage::

    from lognav.planning import planning_mask, plan_global
    ok = planning_mask(occ.grid, forbidden, robot_cell, radius=0.23, agent_radius=0.18, resolution=0.05)
    plan = plan_global(graph, occupancy, start_xy, p_end)      # GlobalPlan: waypoints at entrances
    from lognav.planning.local_planner import LocalPlanner
    local = LocalPlanner.load().plan(depth, goal_robot)        # keypoints, dense path, fear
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

__all__ = ["GlobalPlan", "GlobalPlanConfig", "PlanError", "approach_point", "plan_global", "reachable_mask",
           "FOOTPRINT_SLACK_CELLS", "disk", "frontier_mask", "line_clear", "planning_mask", "smooth_path", "spread",
           "stamp"]

_GLOBAL_PLAN_NAMES = ("GlobalPlan", "GlobalPlanConfig", "PlanError", "approach_point", "plan_global", "reachable_mask")


def __getattr__(name):
    # the global planner loads on first use: exploration imports this package for its grid tools,
    # and the map cache keys follow exploration's imports (lognav.provenance.code_digest)
    if name in _GLOBAL_PLAN_NAMES:
        import importlib

        return getattr(importlib.import_module(".global_plan", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
