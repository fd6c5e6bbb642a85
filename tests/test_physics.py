"""Physics deployment: the Husky in pybullet moves, stalls at walls, and the agent drives it; point navigation."""

import numpy as np
import pytest
from test_navigation import ring_memory, ring_scene  # noqa: F401 (fixture)

from lognav.agent.loop import Instruction, NavigationAgent
from lognav.planning.executor import ExecutorConfig
from lognav.sim.camera import CameraConfig
from lognav.sim.env import Env, Look, MoveTo
from lognav.sim.physics import PhysicsEnv
from lognav.sim.robot import Pose2D


@pytest.fixture(scope="module")
def physics_env():
    env = PhysicsEnv(ring_scene(), CameraConfig(width=160, height=120))
    yield env
    env.close()


def test_the_husky_drives_through_a_door_and_stalls_at_a_wall(physics_env):
    env = physics_env
    env.reset(Pose2D(1.0, 1.5, 0.0))
    r = env.step(MoveTo((5.0, 1.5)))
    assert not r.blocked and np.linalg.norm(r.pose.xy - (5.0, 1.5)) < 0.06
    assert env.sim_time == pytest.approx(4.0 / env.physics.max_speed, rel=0.35)
    r = env.step(MoveTo((9.0, 1.5)))  # the outer wall's face is at x = 7.95
    assert r.blocked and 7.6 < r.pose.x < 7.9
    assert env.collisions == 1
    assert env.step(Look()).observation.depth.shape == (120, 160)


@pytest.mark.parametrize("planner", ["grid", "point"])
def test_the_agent_arrives_in_physics_and_with_point_navigation(ring_memory, physics_env, planner):  # noqa: F811
    _, occ, graph = ring_memory
    for env in (physics_env, Env(ring_scene(), CameraConfig(width=160, height=120))):
        agent = NavigationAgent(env, graph, occ, executor=ExecutorConfig(planner=planner))
        result = agent.run(Instruction(p_end=(7.0, 1.5, 0.4)), Pose2D(1.0, 1.5, 0.0))
        assert result.outcome == "arrived", (type(env).__name__, result.reason)
        assert np.linalg.norm(env.true_path[-1] - (7.0, 1.5)) < 1.0
