"""Floor evidence: free space carved over places where the camera saw no floor is not room floor."""

import numpy as np

from lognav.memory.floor import FloorEvidence, FloorEvidenceConfig, rooms_occupancy
from lognav.memory.occupancy import FREE, UNKNOWN, OccupancyConfig, OccupancyMap
from lognav.sim.camera import CameraConfig, camera_pose

HEIGHT = 0.88  # camera height [m]
WALL_X = 4.0  # a wall across the view [m]


def _doorway_view(void_half_angle_deg: float = 15.0):
    """A level camera at the origin looking along +x at a wall 4 m ahead; in the columns within
    ``void_half_angle_deg`` of the axis there is no floor (the outside through an exterior door),
    elsewhere a floor at z = 0. Returns (depth (h, w) [m], K, world_T_cam)."""
    cam = CameraConfig(width=160, height=120)
    K = cam.intrinsics
    world_T_cam = camera_pose(0.0, 0.0, 0.0, HEIGHT)
    v, u = np.mgrid[0:cam.height, 0:cam.width]
    ray = np.stack([(u + 0.5 - K[0, 2]) / K[0, 0], (v + 0.5 - K[1, 2]) / K[1, 1], np.ones(u.shape)], -1) @ world_T_cam[:3, :3].T
    t_wall = (WALL_X - world_T_cam[0, 3]) / ray[..., 0]
    z_wall = HEIGHT + ray[..., 2] * t_wall
    t_floor = np.where(ray[..., 2] < 0, -HEIGHT / np.minimum(ray[..., 2], -1e-9), np.inf)
    void = np.abs(np.degrees(np.arctan2(ray[..., 1], ray[..., 0]))) < void_half_angle_deg
    depth = np.where((z_wall >= 0) & (z_wall <= 2.5), t_wall, 0.0)
    floor_first = (t_floor < t_wall) & ~void
    depth = np.where(floor_first, t_floor, np.where((z_wall >= 0) | ~void, depth, 0.0))
    depth = np.where((depth >= cam.min_depth) & (depth <= cam.max_depth), depth, 0.0)
    return depth.astype(np.float32), K, world_T_cam


def _cell(occ, x, y):
    return tuple(occ.to_cells(np.array([[x, y]]))[0])


def test_free_space_over_no_floor_is_not_room_floor():
    depth, K, world_T_cam = _doorway_view()
    occ = OccupancyMap(OccupancyConfig(min_hits=1))
    evidence = FloorEvidence()
    for _ in range(2):  # two views, as FloorEvidenceConfig.min_views asks
        occ.integrate(depth, K, world_T_cam)
        evidence.add(depth, K, world_T_cam)
    rooms = rooms_occupancy(occ, evidence)
    outside, inside = _cell(occ, 3.0, 0.0), _cell(occ, 3.0, 1.6)
    assert occ.grid[outside] == FREE and occ.grid[inside] == FREE, "the planner's map carves both up to the wall"
    assert rooms.grid[outside] == UNKNOWN, "no floor was seen there: not a room's floor"
    assert rooms.grid[inside] == FREE
    # nearer than the floor's first visible row the camera says nothing: kept
    assert rooms.grid[_cell(occ, 1.0, 0.0)] == FREE
    # the wall is the same obstacle in both maps, and the planner's map is not changed
    assert np.array_equal(rooms.hits, occ.hits) and rooms is not occ
    assert occ.grid[outside] == FREE


def test_one_view_or_floor_seen_elsewhere_keeps_the_cell():
    depth, K, world_T_cam = _doorway_view()
    occ = OccupancyMap(OccupancyConfig(min_hits=1))
    occ.integrate(depth, K, world_T_cam)
    once = FloorEvidence()
    once.add(depth, K, world_T_cam)
    assert rooms_occupancy(occ, once).grid[_cell(occ, 3.0, 0.0)] == FREE, "one view is not enough"
    # a floor everywhere (no void columns): no cell is lost
    full, K, world_T_cam = _doorway_view(void_half_angle_deg=0.0)
    occ2 = OccupancyMap(OccupancyConfig(min_hits=1))
    ev = FloorEvidence()
    for _ in range(3):
        occ2.integrate(full, K, world_T_cam)
        ev.add(full, K, world_T_cam)
    assert not ev.no_floor(occ2).any()
    assert np.array_equal(rooms_occupancy(occ2, ev).grid, occ2.grid)


def test_a_floor_beyond_the_sensor_range_says_nothing():
    depth, K, world_T_cam = _doorway_view(void_half_angle_deg=0.0)
    occ = OccupancyMap(OccupancyConfig(min_hits=1))
    occ.integrate(depth, K, world_T_cam)
    blind = np.where(depth > 2.0, 0.0, depth).astype(np.float32)  # a sensor that sees 2 m only
    ev = FloorEvidence(FloorEvidenceConfig(depth_range=(0.5, 2.0)))
    for _ in range(3):
        ev.add(blind, K, world_T_cam)
    assert not ev.no_floor(occ).any()
    assert rooms_occupancy(occ, None) is occ


def test_a_column_that_returns_nothing_says_nothing():
    # a wall nearer than the sensor's minimum depth returns nothing at all, like the empty outside;
    # only a column that saw something beyond the floor's place tells that the floor is missing
    depth, K, world_T_cam = _doorway_view()
    cols = np.nonzero((depth == 0).sum(0) > depth.shape[0] // 3)[0]
    too_near = depth.copy()
    too_near[:, cols] = 0.0
    occ = OccupancyMap(OccupancyConfig(min_hits=1))
    ev = FloorEvidence()
    for _ in range(3):
        occ.integrate(depth, K, world_T_cam)
        ev.add(too_near, K, world_T_cam)
    assert len(cols) and not ev.no_floor(occ).any()
