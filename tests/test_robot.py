import numpy as np
import pytest
from conftest import box_room_scene

from lognav.errors import PoseError
from lognav.scenes.navigability import NavGrid
from lognav.sim.robot import FORWARD_STEP, TURN_ANGLE, Pose2D, Robot


@pytest.fixture(scope="module")
def grid():
    return NavGrid(box_room_scene(6.0, 4.0))


def test_discrete_actions(grid):
    robot = Robot(grid, Pose2D(1.0, 2.0, 0.0))
    assert FORWARD_STEP == 0.25 and TURN_ANGLE == pytest.approx(np.deg2rad(30))
    assert robot.step("move_forward")
    assert robot.pose.xy == pytest.approx([1.25, 2.0])
    robot.step("turn_left"); robot.step("turn_left"); robot.step("turn_left")
    assert robot.pose.yaw == pytest.approx(np.pi / 2)
    robot.step("move_forward")
    assert robot.pose.xy == pytest.approx([1.25, 2.25])
    robot.step("turn_right")
    assert robot.pose.yaw == pytest.approx(np.pi / 3)
    assert robot.steps == 6
    assert robot.path_length == pytest.approx(0.5)
    with pytest.raises(ValueError, match="unknown action"):
        robot.step("jump")


def test_collision_stops_at_the_wall(grid):
    robot = Robot(grid, Pose2D(5.0, 2.0, 0.0))
    for _ in range(10):
        robot.step("move_forward")
    # the wall face is at 5.95 m, the agent radius 0.18 m
    assert robot.pose.x == pytest.approx(5.95 - 0.18, abs=0.05)
    assert robot.collisions > 0
    assert robot.path_length == pytest.approx(robot.pose.x - 5.0, abs=1e-9)


def test_waypoint_following_records_the_path(grid):
    robot = Robot(grid, Pose2D(1.0, 1.0, 0.0))
    assert robot.follow([(3.0, 1.0), (3.0, 3.0)])
    assert robot.pose.xy == pytest.approx([3.0, 3.0])
    assert robot.path_length == pytest.approx(4.0)
    assert robot.pose.yaw == pytest.approx(np.pi / 2)
    assert robot.steps == 16  # 4 m in pieces of at most 0.25 m
    blocked = Robot(grid, Pose2D(1.0, 1.0, 0.0))
    assert not blocked.follow([(9.0, 1.0)])
    assert blocked.pose.x < 5.95


def test_start_inside_an_obstacle_is_rejected(grid):
    with pytest.raises(PoseError, match="inside an obstacle"):
        Robot(grid, Pose2D(0.1, 2.0, 0.0))
