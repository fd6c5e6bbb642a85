"""The closed-loop driver: a local planner on live depth, one control step at a time."""

import numpy as np
from conftest import box_room_scene

from lognav.planning.closed_loop import advance, drive_closed_loop, path_collision_free
from lognav.planning.local_planner import LocalPlanner
from lognav.scenes.model import SceneObject
from lognav.scenes.navigability import NavGrid
from lognav.sim.camera import Camera, CameraConfig


def test_advance_cuts_the_polyline_at_the_distance():
    path = np.array([[1.0, 0.0], [1.0, 1.0]])
    assert np.allclose(advance(path, (0.0, 0.0), 0.5), [[0.5, 0.0]])
    assert np.allclose(advance(path, (0.0, 0.0), 1.5), [[1.0, 0.0], [1.0, 0.5]])
    assert np.allclose(advance(path, (0.0, 0.0), 9.0), path)  # a shorter path ends where it ends
    assert advance(np.zeros((0, 2)), (0.0, 0.0), 1.0).shape == (0, 2)


def test_closed_loop_drives_round_a_box_on_live_depth():
    box = SceneObject(1, "cabinet", "r", np.array([3.0, 2.0, 0.0]), 0.0, np.array([0.6, 1.0, 0.9]))
    scene = box_room_scene(width=6.0, depth=4.0, objects=[box])
    planner = LocalPlanner.load()
    cam = Camera(scene, CameraConfig(width=planner.config.depth_width, height=planner.config.depth_height))
    grid = NavGrid(scene)
    out = drive_closed_loop(planner, cam, grid, (1.0, 2.0, 0.0), np.array([5.0, 2.0]))
    assert out["reached"] and out["collision_free"]
    assert 4.0 < out["driven_m"] < 6.0 and out["steps"] <= 24  # round the box, not a wander
    # a goal behind the wall cannot be reached: the loop ends at its step limit or on a collision
    blocked = drive_closed_loop(planner, cam, grid, (1.0, 2.0, 0.0), np.array([7.0, 2.0]), max_steps=30)
    assert not blocked["reached"]


class _HalfPlane:
    """Free space x < 1 m: anything with ``is_traversable`` can be the driver's free space."""

    def is_traversable(self, xy):
        return bool(xy[0] < 1.0)


def test_path_collision_free_checks_the_path_and_only_the_horizon():
    path = np.array([[2.0, 0.0]])
    assert not path_collision_free(_HalfPlane(), path, (0.0, 0.0))
    assert path_collision_free(_HalfPlane(), path, (0.0, 0.0), horizon=0.9)  # the crossing is at 1 m
    assert path_collision_free(_HalfPlane(), np.array([[0.9, 0.5]]), (0.0, 0.0))


def test_on_state_sees_every_planning_step_with_the_goal_in_the_robot_frame():
    scene = box_room_scene(width=6.0, depth=4.0)
    planner = LocalPlanner.load()
    cam = Camera(scene, CameraConfig(width=planner.config.depth_width, height=planner.config.depth_height))
    goal_world = np.array([4.0, 2.0])
    states = []
    out = drive_closed_loop(planner, cam, NavGrid(scene), (1.0, 2.0, 0.0), goal_world,
                            on_state=lambda pose, goal, depth: states.append((pose, goal, depth.shape)))
    assert out["reached"] and len(states) == out["steps"]
    for (x, y, yaw), goal, shape in states:
        assert shape == (planner.config.depth_height, planner.config.depth_width)
        # the goal in the robot frame, rotated back, points from the pose to the goal
        c, s = np.cos(yaw), np.sin(yaw)
        assert np.allclose([x + c * goal[0] - s * goal[1], y + s * goal[0] + c * goal[1]], goal_world, atol=1e-6)
    assert np.isclose(np.linalg.norm(states[0][1]), np.linalg.norm(goal_world - [1.0, 2.0]))
