import numpy as np
import pytest
from conftest import box_room_scene

from lognav.memory.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap, coverage
from lognav.scenes.navigability import NavGrid
from lognav.sim.camera import Camera, CameraConfig, camera_pose


@pytest.fixture(scope="module")
def room():
    scene = box_room_scene(6.0, 4.0)
    return scene, Camera(scene, CameraConfig(160, 120)), NavGrid(scene)


def test_wall_in_front_is_occupied_and_the_way_there_free(room):
    scene, cam, _ = room
    occ = OccupancyMap()
    obs = cam.render(camera_pose(2.0, 2.0, 0.0))
    occ.integrate(obs.depth, obs.intrinsics, obs.world_T_cam)
    g = occ.grid
    wall_cells = occ.to_cells(np.array([[5.93, 2.0], [5.97, 2.0]]))
    way = occ.to_cells(np.array([[4.0, 2.0]]))[0]
    behind = occ.to_cells(np.array([[1.0, 2.0]]))[0]
    assert any(g[tuple(c)] == OCCUPIED for c in wall_cells)  # the face at x = 5.95 m
    assert g[tuple(way)] == FREE
    assert g[tuple(behind)] == UNKNOWN  # never looked back


def test_a_full_turn_covers_the_room_and_grows_the_map(room):
    scene, cam, grid = room
    occ = OccupancyMap()
    for yaw in np.linspace(-np.pi, np.pi, 12, endpoint=False):
        obs = cam.render(camera_pose(3.0, 2.0, yaw))
        occ.integrate(obs.depth, obs.intrinsics, obs.world_T_cam)
    assert coverage(occ, grid.traversable, grid.origin, grid.resolution) > 0.95
    # occupied cells sit on the walls (the outline +- the half thickness), nowhere inside
    cells = np.argwhere(occ.grid == OCCUPIED)
    xy = occ.to_world(cells)
    d_wall = np.minimum.reduce([np.abs(xy[:, 0]), np.abs(xy[:, 0] - 6), np.abs(xy[:, 1]), np.abs(xy[:, 1] - 4)])
    assert np.all(d_wall < 0.12)
    assert occ.traversable().sum() > 0.7 * grid.traversable.sum()
    assert len(occ.frontiers()) == 0  # a closed room seen all round has no frontier


def test_frontiers_appear_at_the_edge_of_the_seen(room):
    scene, cam, _ = room
    occ = OccupancyMap()
    obs = cam.render(camera_pose(1.0, 2.0, 0.0))
    occ.integrate(obs.depth, obs.intrinsics, obs.world_T_cam)
    assert len(occ.frontiers()) >= 1


def test_round_trip_arrays():
    occ = OccupancyMap()
    occ._ensure(np.zeros(2), np.ones(2))
    occ.hits[5, 5] = 3
    back = OccupancyMap.from_arrays(occ.origin, occ.hits, occ.free_count)
    assert np.array_equal(back.grid, occ.grid)
