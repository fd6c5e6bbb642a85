"""Floor evidence: free space carved over places where the camera saw no floor is not room floor."""

from dataclasses import replace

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


def _observed(views):
    """The occupancy and the floor evidence of the frames ``views``: (depth, K, world_T_cam) each."""
    occ, evidence = OccupancyMap(OccupancyConfig(min_hits=1)), FloorEvidence()
    for depth, K, world_T_cam in views:
        occ.integrate(depth, K, world_T_cam)
        evidence.add(depth, K, world_T_cam)
    return occ, evidence


def _with(evidence, **changes):
    """The same frames' evidence under another config."""
    other = FloorEvidence(replace(evidence.config, **changes))
    other._missing, other._seen = evidence._missing, evidence._seen
    return other


def _cell(occ, x, y):
    return tuple(occ.to_cells(np.array([[x, y]]))[0])


def test_free_space_over_no_floor_is_not_room_floor():
    occ, evidence = _observed([_doorway_view()] * 2)  # two views, as FloorEvidenceConfig.min_views asks
    rooms = rooms_occupancy(occ, evidence)
    outside, inside = _cell(occ, 3.0, 0.0), _cell(occ, 3.0, 1.6)
    assert occ.grid[outside] == FREE and occ.grid[inside] == FREE, "the planner's map carves both up to the wall"
    assert rooms.grid[outside] == UNKNOWN, "no floor was seen there: not a room's floor"
    assert rooms.grid[inside] == FREE
    # nearer than the floor's first visible row no pixel checks the carve; it joins the cells seen
    # to have no floor, so it has none either; the robot's own place stays floor (it stands on it)
    assert rooms.grid[_cell(occ, 1.0, 0.0)] == UNKNOWN
    assert rooms.grid[_cell(occ, 0.0, 0.0)] == FREE
    kept = rooms_occupancy(occ, _with(evidence, grow_unseen=False))
    assert kept.grid[_cell(occ, 1.0, 0.0)] == FREE and kept.grid[outside] == UNKNOWN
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
    occ2, ev = _observed([_doorway_view(void_half_angle_deg=0.0)] * 3)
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


def _floor_ends_at(door_x: float, cam_x: float):
    """A level camera at (cam_x, 0) looking along +x: floor for x < door_x, none beyond (the outside
    past an exterior door), a wall at WALL_X. Returns (depth (h, w) [m], K, world_T_cam)."""
    cam = CameraConfig(width=160, height=120)
    K = cam.intrinsics
    world_T_cam = camera_pose(cam_x, 0.0, 0.0, HEIGHT)
    v, u = np.mgrid[0:cam.height, 0:cam.width]
    ray = np.stack([(u + 0.5 - K[0, 2]) / K[0, 0], (v + 0.5 - K[1, 2]) / K[1, 1], np.ones(u.shape)], -1) @ world_T_cam[:3, :3].T
    t_wall = (WALL_X - cam_x) / ray[..., 0]
    z_wall = HEIGHT + ray[..., 2] * t_wall
    t_floor = np.where(ray[..., 2] < 0, -HEIGHT / np.minimum(ray[..., 2], -1e-9), np.inf)
    on_floor = (t_floor < t_wall) & (cam_x + ray[..., 0] * t_floor < door_x)
    depth = np.where(on_floor, t_floor, np.where((z_wall >= 0) & (z_wall <= 2.5) & (t_floor >= t_wall), t_wall, 0.0))
    depth = np.where((depth >= cam.min_depth) & (depth <= cam.max_depth), depth, 0.0)
    return depth.astype(np.float32), K, world_T_cam  # depth is z: the ray parameter for unit-z rays


def test_growth_stops_at_floor_seen_from_further_back():
    # standing 1.2 m before a door to the outside, no pixel sees floor (it begins 1.46 m ahead); a
    # view from 2 m further back sees the floor up to the door: the carve outside goes, inside stays
    occ, evidence = _observed([_floor_ends_at(1.2, cam_x) for cam_x in (0.0, 0.0, -2.0, -2.0)])
    rooms = rooms_occupancy(occ, evidence)
    for x in (1.6, 3.0):
        assert occ.grid[_cell(occ, x, 0.0)] == FREE and rooms.grid[_cell(occ, x, 0.0)] == UNKNOWN, x
    for x in (-1.0, 0.0, 0.8):
        assert rooms.grid[_cell(occ, x, 0.0)] == FREE, x
    # the near view alone: the robot's own place is floor, the unchecked stretch before the door not
    occ1, ev1 = _observed([_floor_ends_at(1.2, 0.0)] * 2)
    alone = rooms_occupancy(occ1, ev1)
    assert alone.grid[_cell(occ1, 0.0, 0.0)] == FREE and alone.grid[_cell(occ1, 3.0, 0.0)] == UNKNOWN


def test_a_small_no_floor_patch_does_not_grow():
    # a sliver of no floor (+-2 deg, about 0.5 m^2: a patch beside furniture, not the outside)
    occ, evidence = _observed([_doorway_view(void_half_angle_deg=2.0)] * 2)
    none = evidence.no_floor(occ)
    area = none.sum() * occ.resolution**2
    assert 0.1 < area < evidence.config.grow_min_area
    assert np.array_equal(none, _with(evidence, grow_unseen=False).no_floor(occ))
    assert rooms_occupancy(occ, evidence).grid[_cell(occ, 1.0, 0.0)] == FREE
