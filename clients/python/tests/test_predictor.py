"""PredictorClient against a real atomd: shapes, θ fields, adaptation, streams, sessions."""

import numpy as np
import pytest

import atom_gym
from helpers import go_to_goal


@pytest.fixture
def client(address):
    c = atom_gym.PredictorClient(address)
    yield c
    c.close()


def test_list_predictors(client):
    assert set(client.list_predictors()) >= {"atom", "game_static", "cv", "sf"}


@pytest.mark.parametrize("horizon", [1, 10])
def test_atom_prediction_shapes_and_theta(client, env, horizon):
    obs, info = env.reset(seed=0)
    n = env.num_agents
    with client.create_session("atom", env.scene(), horizon=horizon) as session:
        assert session.num_agents == n and session.horizon == horizon and session.theta_size == 2 * n
        pred = session.observe_env(env)
    assert pred.trajectories.shape == (n, horizon + 1, 2) and pred.trajectories.dtype == np.float64
    np.testing.assert_array_equal(pred.trajectories[:, 0], info["positions"])  # knot 0 = now
    assert pred.kinds == env.agent_kinds
    assert pred.theta_mean.shape == (2 * n,) and pred.theta_cov.shape == (2 * n, 2 * n)
    assert pred.theta.shape == (n, 2)
    # The exchange scenario's belief priors: 0.8 m/s, 2.0 m for both agents.
    np.testing.assert_allclose(pred.theta, [[0.8, 2.0], [0.8, 2.0]])
    np.testing.assert_allclose(pred.theta_cov, pred.theta_cov.T)
    assert np.all(np.linalg.eigvalsh(pred.theta_cov) > 0)
    assert np.all(pred.theta_std > 0)
    assert pred.solver["status"] in ("converged", "max_iterations", "max_time")
    # A round's first step has no belief update: the prediction solve is every solve.
    assert pred.solver["total_iterations"] == pred.solver["iterations"] > 0
    assert pred.step == 0 and pred.sequence == 0
    assert np.all(np.isfinite(pred.trajectories))
    assert pred.robot_trajectory().shape == (horizon + 1, 2)
    assert list(pred.human_trajectories()) == [0]


def test_theta_adapts_over_a_round(client, env):
    env.reset(seed=0)
    with client.create_session("atom", env.scene(horizon=5)) as session:
        first = session.observe_env(env)
        for _ in range(8):
            _, _, terminated, truncated, _ = env.step(go_to_goal(env))
            last = session.observe_env(env)
            if terminated or truncated:
                break
    assert last.step > 0 and last.sequence == last.step
    assert last.solver["total_iterations"] > last.solver["iterations"]  # and the sigma-point solves
    assert not np.allclose(first.theta_mean, last.theta_mean)
    assert np.all(np.isfinite(last.theta_mean)) and np.all(last.theta[:, 0] > 0)


@pytest.mark.parametrize("kind", ["cv", "sf"])
def test_non_game_predictors_have_no_theta(client, env, kind):
    env.reset(seed=0)
    with client.create_session(kind, env.scene(horizon=4)) as session:
        assert session.theta_size == 0
        pred = session.observe_env(env)
    assert pred.trajectories.shape == (2, 5, 2)
    assert pred.theta_mean.shape == (0,) and pred.theta_cov.shape == (0, 0)


def test_stream_equals_unary_observes(client, env):
    env.reset(seed=0)
    observations = []
    for _ in range(6):
        positions, velocities, time = env.joint_state()
        observations.append({"positions": positions, "velocities": velocities, "time": time})
        env.step(go_to_goal(env))
    with client.create_session("atom", env.scene(horizon=6)) as unary:
        expected = [unary.observe(o["positions"], o["velocities"], time=o["time"]) for o in observations]
    with client.create_session("atom", env.scene(horizon=6)) as streamed:
        got = list(streamed.stream(observations))
        # A second stream on the same session continues it.
        more = list(streamed.stream([(observations[-1]["positions"], None, 99.0)]))
    assert len(got) == len(expected)
    for a, b in zip(expected, got):
        assert a.sequence == b.sequence
        np.testing.assert_array_equal(a.trajectories, b.trajectories)
        np.testing.assert_array_equal(a.theta_mean, b.theta_mean)
        np.testing.assert_array_equal(a.theta_cov, b.theta_cov)
    assert more[0].sequence == len(observations)


def test_stream_errors_carry_the_server_message(client, env):
    env.reset(seed=0)
    with client.create_session("cv", env.scene(horizon=3)) as session:
        bad = [(np.zeros((2, 2)), None, 0.0), (np.full((2, 2), np.nan), None, 1.0)]
        with pytest.raises(atom_gym.InvalidArgumentError, match="finite"):
            list(session.stream(bad))


def test_dict_scene_and_config(client):
    scene = {"agents": [{"kind": "human", "goal": (5.0, 0.0)}, {"kind": "robot", "goal": (0.0, 0.0), "radius": 0.3}],
             "dt": 0.4, "horizon": 8, "obstacles": {"segments": [((0.0, 2.0), (5.0, 2.0))]}}
    config = {"atom": {"dynamics": "DYNAMICS_DOUBLE_INTEGRATOR", "human_prior": {"v_max": 1.2}}}
    with client.create_session("atom", scene, config=config) as session:
        pred = session.observe([[0.0, 0.0], [5.0, 0.2]], [[1.0, 0.0], [-1.0, 0.0]], time=0.0)
    assert pred.trajectories.shape == (2, 9, 2)
    assert pred.theta[0, 0] == pytest.approx(1.2)
    with pytest.raises(ValueError, match="config"):
        client.create_session("atom", scene, config={"atom": {"no_such_field": 1}})
    with pytest.raises(ValueError, match="kind"):
        client.create_session("atom", {"agents": [{"kind": "cat"}], "dt": 1, "horizon": 2})


def test_server_side_validation(client, env):
    with pytest.raises(atom_gym.InvalidArgumentError, match="predictor"):
        client.create_session("no_such_predictor", env.scene())
    with pytest.raises(atom_gym.InvalidArgumentError, match="horizon"):
        client.create_session("cv", env.scene(horizon=0))
    with client.create_session("cv", env.scene(horizon=3)) as session:
        with pytest.raises(atom_gym.InvalidArgumentError) as info:
            session.observe(np.zeros((3, 2)))  # 3 agents for a 2-agent scene
        assert info.value.code.name == "INVALID_ARGUMENT" and "agents" in str(info.value)
        with pytest.raises(ValueError, match="shape"):
            session.observe(np.zeros(4))


def test_session_close_twice_then_not_found(client, env):
    env.reset(seed=0)
    session = client.create_session("cv", env.scene(horizon=3))
    session.observe_env(env)
    assert session.close() == 1
    assert session.close() is None
    with pytest.raises(atom_gym.NotFoundError):
        session.observe_env(env)
