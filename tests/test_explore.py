"""Autonomous frontier exploration: coverage, planning on observed cells only, recordings, budgets."""

import numpy as np
import pytest

from lognav.errors import PoseError
from lognav.explore.frontier import ExplorationConfig, explore, occupancy_from_recording
from lognav.io.recording import read_recording
from lognav.memory.occupancy import FREE, OCCUPIED, OccupancyMap
from lognav.planning import grid as G
from lognav.scenes.navigability import NavGrid

SMALL = dict(width=160, height=120)
"""Low resolution keeps each exploration of the 4-room house to a few seconds."""


@pytest.fixture(scope="module")
def house():
    from lognav.scenes.procedural import generate_house

    scene = generate_house(10_000, n_rooms=4)
    grid = NavGrid(scene)
    start = grid.sample_positions(1, np.random.default_rng(3))[0]
    return scene, grid, (float(start[0]), float(start[1]), 0.7)


@pytest.fixture(scope="module")
def lognav_run(house, tmp_path_factory):
    """The paper's policy, recorded, with every ground-truth geodesic query of NavGrid disabled."""
    scene, grid, start = house
    folder = tmp_path_factory.mktemp("explore") / "recording"
    forbidden = ("distance_field", "geodesic_distance", "shortest_path", "_dijkstra", "sample_positions")
    mp = pytest.MonkeyPatch()

    def refuse(*args, **kwargs):
        raise AssertionError("the explorer queried ground-truth geodesics")

    for name in forbidden:
        mp.setattr(NavGrid, name, refuse)
    mp.setattr(NavGrid, "largest_component", property(refuse))
    try:
        result = explore(scene, ExplorationConfig(**SMALL), recording_dir=folder, progress=False, start=start, grid=grid)
    finally:
        mp.undo()
    return result, folder


def test_lognav_policy_covers_the_house(lognav_run, house):
    result, _ = lognav_run
    assert result.stop_reason == "no_frontier" and result.budget is None
    assert result.coverage >= 0.95
    assert result.config.policy == "lognav"
    assert 5.0 < result.path_length < 80.0
    assert result.path_length == pytest.approx(np.linalg.norm(np.diff(result.path, axis=0), axis=1).sum())
    assert result.n_stream_frames > result.n_frames > 20
    assert result.robot_time_s == pytest.approx(result.n_stream_frames / 15.0)
    # the camera looked 30 deg right of the direction of travel on the way
    yaws = np.arctan2(result.world_T_cams[:, 1, 2], result.world_T_cams[:, 0, 2])
    assert len(np.unique(np.round(yaws, 3))) > 10


def test_nearest_policy_covers_the_house(house):
    scene, grid, start = house
    result = explore(scene, ExplorationConfig(policy="nearest", **SMALL), progress=False, start=start, grid=grid)
    assert result.stop_reason == "no_frontier"
    assert result.coverage >= 0.95


def test_recording_reads_back_with_the_same_frames_and_poses(lognav_run):
    result, folder = lognav_run
    rec = read_recording(folder)
    assert len(rec) == result.n_frames
    assert np.array_equal(rec.poses, result.world_T_cams)
    frame = rec.frame(len(rec) - 1)
    assert frame.rgb.shape == (120, 160, 3) and frame.masks is not None and frame.masks.max() > 0
    assert frame.t == pytest.approx(rec.entries[-1]["t"]) and frame.t <= result.robot_time_s
    assert (folder / "exploration.json").exists()


def test_map_rebuilt_from_the_files_alone_equals_the_live_one(lognav_run):
    result, folder = lognav_run
    rebuilt = occupancy_from_recording(folder)
    live = result.occupancy
    assert np.array_equal(rebuilt.origin, live.origin)
    assert np.array_equal(rebuilt.hits, live.hits) and np.array_equal(rebuilt.free_count, live.free_count)


def test_every_plan_crosses_only_cells_observed_free_at_the_time(lognav_run):
    """Replay the recording: at each decision, the map from the frames seen so far must show the
    planned polyline free (the robot's own footprint may still be unseen floor, never occupied)."""
    result, folder = lognav_run
    rec = read_recording(folder)
    cfg = result.config
    occ = OccupancyMap(cfg.occupancy_config)
    footprint = occ.config.agent_radius + G.FOOTPRINT_SLACK_CELLS * occ.resolution
    integrated = 0
    assert len(result.decisions) > 3
    for decision in result.decisions:
        while integrated < decision.n_frames:
            frame = rec.frame(integrated)
            occ.integrate(frame.depth, rec.intrinsics, frame.world_T_cam)
            integrated += 1
        wp = decision.waypoints
        assert np.allclose(wp[0], decision.robot_xy)
        pts = [a + (b - a) * t[:, None] for a, b in zip(wp[:-1], wp[1:])
               for t in [np.linspace(0, 1, max(2, int(np.linalg.norm(b - a) / (occ.resolution / 4)) + 2))]]
        pts = np.concatenate(pts)
        rc = occ.to_cells(pts)
        state = occ.grid[rc[:, 0], rc[:, 1]]
        own = np.linalg.norm(pts - decision.robot_xy, axis=1) <= footprint + 1e-9
        assert not (state == OCCUPIED).any()
        assert (state[~own] == FREE).all()


def test_budgets_stop_the_run(house):
    scene, grid, start = house
    short = explore(scene, ExplorationConfig(max_path_length=1.5, **SMALL), progress=False, start=start, grid=grid)
    assert short.stop_reason == "budget" and short.budget == "path_length"
    assert 1.5 <= short.path_length < 1.6 and short.coverage < 0.95
    few = explore(scene, ExplorationConfig(max_frames=12, **SMALL), progress=False, start=start, grid=grid)
    assert (few.stop_reason, few.budget, few.n_frames) == ("budget", "frames", 12)
    one = explore(scene, ExplorationConfig(max_decisions=1, **SMALL), progress=False, start=start, grid=grid)
    assert (one.stop_reason, one.budget, len(one.decisions)) == ("budget", "decisions", 1)


def test_runs_are_deterministic_for_a_seed(house):
    scene, grid, _ = house
    cfg = ExplorationConfig(max_frames=40, policy="nearest", **SMALL)
    a = explore(scene, cfg, seed=5, progress=False, grid=grid)
    b = explore(scene, cfg, seed=5, progress=False, grid=grid)
    assert np.array_equal(a.path, b.path) and np.array_equal(a.world_T_cams, b.world_T_cams)
    assert a.start == b.start


def test_a_start_inside_an_obstacle_is_refused(house):
    scene, grid, _ = house
    obj = next(o for o in scene.objects if o.parent is None and min(o.size[:2]) > 0.4)
    with pytest.raises(PoseError, match="inside an obstacle"):
        explore(scene, ExplorationConfig(**SMALL), progress=False, start=(obj.position[0], obj.position[1], 0.0),
                grid=grid)


def test_config_is_checked():
    with pytest.raises(ValueError, match="policy"):
        ExplorationConfig(policy="random")
    with pytest.raises(ValueError, match="speed"):
        ExplorationConfig(speed=0)
    assert ExplorationConfig(width=640).occupancy_config.pixel_stride == 4
    assert ExplorationConfig(width=320).occupancy_config.pixel_stride == 2
    assert ExplorationConfig(width=160).occupancy_config.pixel_stride == 1


@pytest.mark.parametrize("width", [160, 320, 640])
def test_exploration_maps_on_160_depth_columns_at_any_width(width):
    """The stride rule is applied once: the map integrates exactly 160 columns per frame."""
    from lognav.memory.occupancy import DEPTH_COLUMNS
    from lognav.sim.camera import backproject_grid

    cfg = ExplorationConfig(width=width, height=width * 3 // 4)
    depth = np.ones((cfg.height, cfg.width), np.float32)
    _, valid, _, _ = backproject_grid(depth, cfg.camera_config.intrinsics, np.eye(4), cfg.occupancy_config.pixel_stride)
    assert valid.shape[1] == DEPTH_COLUMNS
