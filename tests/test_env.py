"""The Env (ground truth, collision-checked moves, the camera) and the Policy loop."""

import numpy as np
import pytest
from conftest import box_room_scene

from lognav.errors import PoseError
from lognav.scenes.model import SceneObject
from lognav.sim.camera import CameraConfig
from lognav.sim.env import (
    Env,
    Look,
    MoveTo,
    Rotate,
    SetHeading,
    StepResult,
    Stop,
    run_policy,
)
from lognav.sim.robot import Pose2D


@pytest.fixture
def env():
    box = SceneObject(3, "cabinet", "r", [3.0, 2.0, 0.0], 0.0, [0.6, 1.2, 0.9])
    return Env(box_room_scene(6.0, 4.0, [box]), CameraConfig(width=160, height=120))


def test_moves_are_collision_checked_like_a_bumper(env):
    first = env.reset(Pose2D(1.0, 2.0, 0.0))
    assert first.pose == Pose2D(1.0, 2.0, 0.0) and not first.done
    free = env.step(MoveTo((1.5, 2.0)))
    assert not free.blocked and free.moved == pytest.approx(0.5) and free.pose.x == pytest.approx(1.5)
    hit = env.step(MoveTo((4.0, 2.0)))  # the cabinet spans x 2.7..3.3; the robot's radius is 0.18 m
    assert hit.blocked and 2.3 < hit.pose.x < 2.7 - 0.1 and env.collisions == 1
    assert np.allclose(env.true_path[0], [1.0, 2.0]) and len(env.true_path) == 3


def test_turns_and_looks(env):
    env.reset(Pose2D(1.0, 2.0, 0.0))
    turned = env.step(Rotate(np.pi / 2))
    assert turned.pose.yaw == pytest.approx(np.pi / 2) and turned.moved == 0.0
    assert env.step(SetHeading(-1.0)).pose.yaw == -1.0
    env.step(SetHeading(0.0))
    look = env.step(Look(pan=0.0)).observation
    assert look.depth.shape == (120, 160) and (look.instance == 3).any()  # the cabinet ahead
    side = env.step(Look(pan=np.pi / 2)).observation
    assert not (side.instance == 3).any()  # panned away from it
    assert np.allclose(side.world_T_cam[:3, 2], [0, 1, 0], atol=1e-6)


def test_stop_and_max_steps_end_the_episode(env):
    env.reset(Pose2D(1.0, 2.0, 0.0))
    done = env.step(Stop("arrived"))
    assert done.done and done.why == "arrived"
    limited = Env(env.scene, CameraConfig(width=80, height=60), max_steps=2)
    limited.reset(Pose2D(1.0, 2.0, 0.0))
    assert not limited.step(Rotate(0.1)).done
    assert limited.step(Rotate(0.1)).why == "max_steps"


def test_bad_start_and_bad_action_are_refused(env):
    with pytest.raises(RuntimeError, match="reset"):
        env.step(Rotate(0.1))
    with pytest.raises(PoseError):
        env.reset(Pose2D(3.0, 2.0, 0.0))  # inside the cabinet
    env.reset(Pose2D(1.0, 2.0, 0.0))
    with pytest.raises(TypeError, match="unknown action"):
        env.step("move_forward")


class ForwardThenStop:
    """A policy that drives 1 m forward in 0.25 m moves, looks, and stops."""

    def reset(self, first: StepResult) -> None:
        self.start, self.n = first.pose, 0

    def act(self, last: StepResult):
        self.n += 1
        if self.n <= 4:
            return MoveTo((self.start.x + 0.25 * self.n, self.start.y))
        return Look() if self.n == 5 else Stop("done")


def test_run_policy_loop(env):
    log = run_policy(env, ForwardThenStop(), Pose2D(0.5, 1.0, 0.0))
    assert log.last.done and log.last.why == "done" and log.steps == 6
    assert log.actions == {"MoveTo": 4, "Look": 1, "Stop": 1}
    assert log.last.pose.x == pytest.approx(1.5)


def test_the_explorer_is_a_policy_that_never_holds_ground_truth(small_house):
    from lognav.explore import ExplorationConfig, FrontierExplorer, explore
    from lognav.scenes.navigability import NavGrid
    from lognav.sim.robot import Robot

    result = explore(small_house, ExplorationConfig(width=160, height=120, max_frames=60), seed=1, progress=False)
    assert result.stop_reason == "budget" and result.n_frames == 60
    explorer = FrontierExplorer(ExplorationConfig(width=160, height=120))
    held = [type(v) for v in vars(explorer).values()]
    assert not any(t in (Env, NavGrid, Robot) for t in held)
    # the odometry path the policy kept is the true one (perfect odometry in simulation)
    env = Env(small_house, CameraConfig(width=160, height=120))
    res = env.reset(result.start)
    explorer.reset(res)
    for _ in range(400):
        res = env.step(explorer.act(res))
    np.testing.assert_array_equal(np.asarray(explorer.path), env.true_path)
