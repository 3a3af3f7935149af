"""PlannerClient against a real atomd."""

import numpy as np
import pytest

import atom_gym


@pytest.fixture
def planner(address):
    p = atom_gym.PlannerClient(address)
    yield p
    p.close()


def test_plan_on_predicted_humans(planner, env, address):
    env.reset(seed=0)
    with atom_gym.PredictorClient(address) as predictors:
        with predictors.create_session("atom", env.scene(horizon=6)) as session:
            prediction = session.observe_env(env)
    positions, velocities, _ = env.joint_state()
    r = env.robot_index
    goal = env.env_spec.agents[r].goal
    kwargs = dict(max_speed=env.env_spec.robot_max_speed, dt=env.dt, humans=prediction, preset="exchange",
                  obstacles=env.scene().obstacles)
    plan = planner.plan(positions[r], velocities[r], (goal.x, goal.y), **kwargs)
    assert plan.status == "ok" and plan.feasible
    assert plan.velocity.shape == (2,) and plan.trajectory.ndim == 2 and plan.trajectory.shape[1] == 2
    np.testing.assert_allclose(plan.trajectory[0], positions[r])
    assert np.linalg.norm(plan.velocity) <= env.env_spec.robot_max_speed + 1e-9
    assert 0 < plan.num_feasible <= plan.num_candidates
    again = planner.plan(positions[r], velocities[r], (goal.x, goal.y), **kwargs)
    np.testing.assert_array_equal(plan.trajectory, again.trajectory)  # stateless, deterministic
    # The plan drives the env.
    _, _, _, _, info = env.step(plan.velocity.astype(np.float32))
    np.testing.assert_allclose(info["command"], plan.velocity, atol=1e-12)


def test_plan_with_explicit_paths_and_params(planner):
    path = np.array([[2.0, 0.0], [1.5, 0.0], [1.0, 0.0]])
    plan = planner.plan((0.0, 0.0), (0.0, 0.0), (4.0, 0.0), max_speed=1.0, dt=0.5,
                        humans=[(path, 0.3, 0), {"path": path + [0.0, 3.0]}],
                        params={"num_headings": 16, "rollout_steps": 4})
    assert plan.trajectory.shape == (5, 2)
    assert plan.num_candidates > 0


def test_planner_errors(planner):
    with pytest.raises(atom_gym.InvalidArgumentError, match="dt"):
        planner.plan((0, 0), (0, 0), (1, 0), max_speed=1.0, dt=0.0)
    with pytest.raises(atom_gym.InvalidArgumentError, match="preset"):
        planner.plan((0, 0), (0, 0), (1, 0), max_speed=1.0, dt=1.0, preset="nope")
    with pytest.raises(ValueError, match="shape"):
        planner.plan((0, 0), (0, 0), (1, 0), max_speed=1.0, dt=1.0, humans=[(np.zeros((2, 3)), 0.2)])
    with pytest.raises(ValueError, match="params"):
        planner.plan((0, 0), (0, 0), (1, 0), max_speed=1.0, dt=1.0, params={"bogus": 1})
