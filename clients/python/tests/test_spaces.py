"""Space checks in the spirit of Gymnasium's env checker, plus atom_gym.Box itself."""

import numpy as np
import pytest

import atom_gym
from atom_gym import Box
from atom_gym.registration import BUILTIN_SCENARIOS
from helpers import run_episode


@pytest.mark.parametrize("scenario", BUILTIN_SCENARIOS)
def test_spaces_match_the_spec(address, scenario):
    with atom_gym.AtomEnv(address, scenario) as env:
        n = env.num_agents
        obs_space, act_space = env.observation_space, env.action_space
        assert isinstance(obs_space, Box) and isinstance(act_space, Box)  # gymnasium absent
        assert obs_space.shape == (3 + 8 * n,) and obs_space.dtype == np.float32
        assert obs_space.low.dtype == obs_space.high.dtype == np.float32
        assert act_space.shape == (2,) and act_space.dtype == np.float32
        # The cap as float32 rounded toward zero: every action in the box is within the cap.
        cap = env.env_spec.robot_max_speed
        vmax = np.float32(cap)
        if float(vmax) > cap:
            vmax = np.nextafter(vmax, np.float32(0))
        np.testing.assert_array_equal(act_space.low, [-vmax, -vmax])
        np.testing.assert_array_equal(act_space.high, [vmax, vmax])
        assert float(act_space.high.max()) <= cap
        assert act_space.is_bounded()
        assert np.all(obs_space.low <= obs_space.high)


@pytest.mark.parametrize("scenario", BUILTIN_SCENARIOS)
def test_every_observation_lies_in_the_observation_space(address, scenario):
    with atom_gym.AtomEnv(address, scenario) as env:
        env.action_space.seed(0)
        for round_ in range(2):
            actions = [env.action_space.sample() for _ in range(300)]
            observations, *_ = run_episode(env, options={"round": round_}, actions=actions)
            for obs in observations:
                assert obs.dtype == env.observation_space.dtype
                assert obs.shape == env.observation_space.shape
                assert env.observation_space.contains(obs), obs


def test_action_samples_are_within_bounds_and_seeded(env):
    space = env.action_space
    space.seed(42)
    a = np.stack([space.sample() for _ in range(500)])
    space.seed(42)
    b = np.stack([space.sample() for _ in range(500)])
    assert np.array_equal(a, b)
    assert a.dtype == np.float32
    assert all(space.contains(x) for x in a)
    assert np.all(a >= space.low) and np.all(a <= space.high)
    space.seed(43)
    c = np.stack([space.sample() for _ in range(500)])
    assert not np.array_equal(a, c)
    assert space.seed(7) == [7]


def test_sampled_actions_are_accepted_by_the_server(env):
    env.reset(seed=0)
    env.action_space.seed(1)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert not info["action_clipped"] or np.linalg.norm(info["command"]) <= env.env_spec.robot_max_speed + 1e-9


def test_box_contains_rejects_what_gymnasium_rejects():
    box = Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    assert box.contains(np.zeros(2, dtype=np.float32))
    assert box.contains([0.5, -0.5])  # a list is converted to the dtype
    assert not box.contains(np.zeros(3, dtype=np.float32))  # shape
    assert not box.contains(np.array([1.5, 0.0], dtype=np.float32))  # bounds
    assert not box.contains(np.zeros(2, dtype=np.float64))  # float64 does not cast safely
    assert not box.contains("ab")
    assert np.zeros(2, dtype=np.float32) in box


def test_box_sampling_of_unbounded_and_half_bounded_dimensions():
    box = Box(np.array([-np.inf, 0.0, -np.inf, -1.0]), np.array([np.inf, np.inf, 5.0, 1.0]),
              dtype=np.float32, seed=3)
    assert not box.is_bounded() and not box.is_bounded("below") and not box.is_bounded("above")
    samples = np.stack([box.sample() for _ in range(1000)])
    assert np.all(np.isfinite(samples))
    assert all(box.contains(s) for s in samples)
    assert np.all(samples[:, 1] >= 0.0) and np.all(samples[:, 2] <= 5.0)


def test_box_validates_its_arguments():
    with pytest.raises(ValueError, match="low > high"):
        Box(1.0, 0.0, shape=(1,))
    with pytest.raises(ValueError, match="NaN"):
        Box(np.nan, 0.0, shape=(1,))
    with pytest.raises(TypeError, match="floating"):
        Box(0, 1, shape=(1,), dtype=np.int32)
    with pytest.raises(ValueError, match="seed"):
        Box(0.0, 1.0, shape=(1,), seed=-3)


def test_box_from_proto_checks_the_message():
    from atom_gym import _proto, spaces
    proto = _proto.env_pb2.BoxSpace(shape=[2], dtype=_proto.env_pb2.DTYPE_FLOAT32, low=[0.0], high=[1.0, 1.0])
    with pytest.raises(ValueError, match="entries"):
        spaces.box_from_proto(proto)
    proto = _proto.env_pb2.BoxSpace(shape=[1], dtype=_proto.env_pb2.DTYPE_UNSPECIFIED, low=[0.0], high=[1.0])
    with pytest.raises(ValueError, match="dtype"):
        spaces.box_from_proto(proto)
