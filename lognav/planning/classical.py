"""Classical local planner: A* (scikit-image's minimum-cost-path search) on a local occupancy grid
built from the same depth frame the learned planner reads.

The baseline of ``lognav bench planner`` (the executor's own fallback plans on its live map of
every frame so far, :meth:`lognav.planning.executor.Executor._grid_path`). The grid is the
robot's own occupancy mapping (:class:`OccupancyMap`) of one frame in the robot frame; cells within ``clearance`` of an observed obstacle are forbidden,
observed free cells cost 1 and unobserved ones ``unknown_cost`` (the robot may cross what it has
not seen, e.g. the floor under its own camera, but prefers what it has).

Frames: robot frame ``x`` forward, ``y`` left [m], as :mod:`lognav.planning.local_planner`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from skimage.graph import MCP_Geometric

from ..embodiment import EMBODIMENT
from ..memory.occupancy import FREE, OCCUPIED, OccupancyConfig, OccupancyMap
from ..sim.camera import camera_pose
from .grid import smooth_path
from .local_planner import LocalPlan, clamp_goal, densify


SAFETY_MARGIN = 0.12
"""Distance a local path keeps from what the frame shows, beyond the robot radius [m]; the A*
clearance and the learned planner's training loss both use it. It covers an obstacle's extent
beyond the face one frame shows and the two 5 cm rasterisations (the frame's and the world's):
with 0.02 m, a third of the A* paths on TUNE houses 9006-9013 collided (whole paths collision-free
0.65; 0.83 with this margin and ``unknown_cost`` 10), on TUNE houses 9000-9003 35 of 65 collisions
with furniture the frame had seen."""


@dataclass(frozen=True)
class ClassicalPlannerConfig:
    """A* on one depth frame."""

    resolution: float = 0.05
    """Cell size of the local grid [m]."""
    clearance: float = EMBODIMENT.radius + SAFETY_MARGIN
    """Forbidden distance from observed obstacles [m] (see :data:`SAFETY_MARGIN`)."""
    unknown_cost: float = 10.0
    """Cost per metre of unobserved cells relative to observed free ones (3.0 before: 0.825 against
    0.835 collision-free on the same TUNE problems)."""
    max_goal_distance: float = 4.0
    """A farther goal is pulled in along its direction [m]."""
    spacing: float = 0.1
    """Spacing of the dense path [m]."""


class ClassicalPlanner:
    """A* on a local grid from one depth frame (same call as :class:`~lognav.planning.local_planner.LocalPlanner`).

    Parameters
    ----------
    intrinsics : (3, 3) float [px], of the depth images it will get
    config : ClassicalPlannerConfig
    camera_height : float [m]
    """

    def __init__(self, intrinsics: np.ndarray, config: ClassicalPlannerConfig | None = None,
                 camera_height: float = EMBODIMENT.camera_height):
        self.intrinsics = np.asarray(intrinsics, float)
        self.config = config or ClassicalPlannerConfig()
        self.camera_height = camera_height

    def local_grid(self, depth: np.ndarray) -> OccupancyMap:
        """The frame's occupancy in the robot frame (the robot at the origin facing +x)."""
        cfg = self.config
        occ = OccupancyMap(OccupancyConfig(resolution=cfg.resolution, min_hits=1, pixel_stride=1, margin=0.5),
                           origin=(-1.0, -cfg.max_goal_distance - 0.5),
                           shape=(int((2 * cfg.max_goal_distance + 1.0) / cfg.resolution),
                                  int((cfg.max_goal_distance + 2.0) / cfg.resolution)))
        occ.integrate(depth, self.intrinsics, camera_pose(0.0, 0.0, 0.0, self.camera_height))
        return occ

    def plan(self, depth: np.ndarray, goal_robot) -> LocalPlan:
        """Plan to ``goal_robot`` (2,) robot frame [m] on ``depth`` (h, w) [m]; if the goal cell cannot
        be reached, to the reachable cell nearest it. ``fear`` is 1 when nothing is reachable."""
        t0 = time.perf_counter()
        cfg = self.config
        goal = clamp_goal(goal_robot, cfg.max_goal_distance)
        occ = self.local_grid(depth)
        grid = occ.grid
        clear = ndimage.distance_transform_edt(grid != OCCUPIED) * cfg.resolution > cfg.clearance
        costs = np.where(clear, np.where(grid == FREE, 1.0, cfg.unknown_cost), np.inf)
        start = tuple(occ.to_cells(np.zeros((1, 2)))[0])
        costs[start] = 1.0
        end = occ.to_cells(goal[None])[0]
        end = np.clip(end, 0, np.array(grid.shape) - 1)
        mcp = MCP_Geometric(costs, fully_connected=True)
        dist, _ = mcp.find_costs([start])
        if not np.isfinite(dist[tuple(end)]):
            reach = np.argwhere(np.isfinite(dist))
            end = reach[np.argmin(np.linalg.norm(reach - end, axis=1))]
        cells = np.asarray(mcp.traceback(tuple(int(v) for v in end)))
        fear = 0.0 if len(cells) > 1 or np.allclose(end, start) else 1.0
        mask = clear.copy()
        mask[start] = True
        keypoints = occ.to_world(smooth_path(cells, mask))[1:]
        if len(keypoints) == 0:
            keypoints = np.zeros((1, 2))
        return LocalPlan(keypoints, densify(keypoints, cfg.spacing), fear, goal, time.perf_counter() - t0)
