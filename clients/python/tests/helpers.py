"""Shared helpers of the atom_gym tests."""

import numpy as np


def go_to_goal(env, speed_fraction=1.0):
    """The robot's velocity straight at its goal at the speed cap (float32 action)."""
    positions, _, _ = env.joint_state()
    robot = env.robot_index
    goal = env.env_spec.agents[robot].goal
    d = np.array([goal.x, goal.y]) - positions[robot]
    dist = np.linalg.norm(d)
    vmax = env.env_spec.robot_max_speed * speed_fraction
    v = d / dist * min(vmax, dist / env.dt) if dist > 1e-9 else np.zeros(2)
    return v.astype(np.float32)


def run_episode(env, seed=None, options=None, actions=None, max_steps=500):
    """Plays one episode; returns (observations, rewards, terminated, truncated, infos)."""
    obs, info = env.reset(seed=seed, options=options)
    observations, rewards, infos = [obs], [], [info]
    terminated = truncated = False
    for k in range(max_steps):
        action = actions[k] if actions is not None else go_to_goal(env)
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    return observations, rewards, terminated, truncated, infos


def assert_info_equal(a, b, path="info"):
    """Deep equality of info dicts (numpy arrays bit for bit)."""
    assert type(a) is type(b), f"{path}: {type(a)} vs {type(b)}"
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            assert_info_equal(a[k], b[k], f"{path}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            assert_info_equal(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and np.array_equal(a, b), path
    else:
        assert a == b, f"{path}: {a!r} vs {b!r}"
