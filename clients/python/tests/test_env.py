"""AtomEnv against a real atomd: episode loop, seeding, reset options, close, scenarios."""

import pathlib

import numpy as np
import pytest

import atom_gym
from atom_gym import AtomEnv
from helpers import assert_info_equal, go_to_goal, run_episode


def test_episode_loop_reaches_the_goal_or_ends(env):
    observations, rewards, terminated, truncated, infos = run_episode(env, seed=0)
    assert terminated or truncated
    assert len(observations) == len(rewards) + 1 >= 2
    for k, (obs, info) in enumerate(zip(observations, infos)):
        assert info["step"] == k
        assert info["round"] == 0
        assert obs[1] == k  # header: round, step, time
        assert obs[2] == pytest.approx(k * env.dt)
    assert all(isinstance(r, float) and np.isfinite(r) for r in rewards)
    last = infos[-1]
    if terminated:
        assert last["reached_goal"]
    else:
        assert last["step_limit"] or last["scripts_done"]


def test_reset_and_step_signatures(env):
    result = env.reset(seed=1)
    assert isinstance(result, tuple) and len(result) == 2
    obs, info = result
    assert isinstance(obs, np.ndarray) and isinstance(info, dict)
    result = env.step(env.action_space.sample())
    assert isinstance(result, tuple) and len(result) == 5
    obs, reward, terminated, truncated, info = result
    assert isinstance(obs, np.ndarray)
    assert isinstance(reward, float)
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    assert isinstance(info, dict)
    for key in ("command", "action_clipped", "collisions", "goal_distance", "reached_goal", "humans",
                "positions", "velocities"):
        assert key in info


def test_reset_with_the_same_seed_replays_the_episode_bit_for_bit(env):
    env.action_space.seed(5)
    actions = [env.action_space.sample() for _ in range(200)]
    first = run_episode(env, seed=11, actions=actions)
    env.reset()  # something in between: the next round
    second = run_episode(env, seed=11, actions=actions)
    assert len(first[0]) == len(second[0])
    for a, b in zip(first[0], second[0]):
        assert a.dtype == b.dtype == np.float32
        assert np.array_equal(a, b)
    assert first[1] == second[1]
    assert first[2:4] == second[2:4]
    for a, b in zip(first[4], second[4]):
        assert_info_equal(a, b)  # also: no wall-clock value can hide in info


def test_seeded_reset_seeds_np_random_like_gymnasium(env):
    env.reset(seed=3)
    a = env.np_random.random(4)
    env.reset(seed=3)
    b = env.np_random.random(4)
    assert np.array_equal(a, b)


def test_reset_without_seed_starts_the_next_round(env):
    _, info0 = env.reset(seed=0)
    _, info1 = env.reset()
    _, info2 = env.reset()
    assert [info0["round"], info1["round"], info2["round"]] == [0, 1, 2]
    assert info0["num_rounds"] == env.num_rounds == 8
    assert not info1["wrapped"]


def test_reset_options_pick_a_round(env):
    obs, info = env.reset(options={"round": 5})
    assert info["round"] == 5 and obs[0] == 5
    _, info = env.reset(options={"restart": True})
    assert info["round"] == 0
    _, info = env.reset(seed=4, options={"round": 2})
    assert info["round"] == 2 and info["seed"] == 4
    with pytest.raises(ValueError, match="unknown keys"):
        env.reset(options={"rund": 1})
    with pytest.raises(ValueError, match="round"):
        env.reset(options={"round": -1})
    with pytest.raises(atom_gym.InvalidArgumentError, match="round"):
        env.reset(options={"round": 99})  # the server's check


def test_wrap_after_the_last_round(env):
    env.reset(options={"round": env.num_rounds - 1})
    _, info = env.reset()
    assert info["round"] == 0 and info["wrapped"]


def test_info_holds_simulation_values_only(env):
    _, info = env.reset(seed=2)
    _, _, _, _, info = env.step([0.5, 0.0])
    assert info["time"] == pytest.approx(env.dt)
    forbidden = ("wall_time", "clock", "timestamp", "elapsed", "latency", "server_time")
    for key in info:
        assert not any(f in key for f in forbidden), key
    np.testing.assert_allclose(info["command"], [0.5, 0.0])


def test_observation_matches_the_float64_values(env):
    obs, info = env.reset(seed=0)
    layout = env.env_spec.observation_layout
    for i in range(env.num_agents):
        base = layout.header_size + layout.agent_stride * i
        np.testing.assert_array_equal(obs[base:base + 2], info["positions"][i].astype(np.float32))
        np.testing.assert_array_equal(obs[base + 2:base + 4], info["velocities"][i].astype(np.float32))
    assert env.agent_kinds == ["human", "robot"] and env.robot_index == 1


def test_close_may_be_called_twice(address):
    env = AtomEnv(address, "corridor")
    env.reset()
    env.close()
    env.close()
    assert env.closed
    with pytest.raises(atom_gym.FailedPreconditionError, match="closed"):
        env.step([0.0, 0.0])


def test_close_releases_the_server_env(address):
    env = AtomEnv(address, "exchange")
    env_id = env.env_id
    conn = atom_gym.Connection(address)
    env.close()
    with pytest.raises(atom_gym.NotFoundError):
        conn.call("EnvService/Reset", conn.env.Reset, atom_gym._proto.env_pb2.ResetRequest(env_id=env_id))
    conn.close()


def test_context_manager_and_shared_connection(address):
    with atom_gym.Connection(address) as conn:
        with AtomEnv(conn, "doorway") as env:
            env.reset(seed=0)
            env.step(go_to_goal(env))
        assert env.closed and not conn.closed  # the env does not close a shared channel


def test_inline_scenarios(address, scenario_dir):
    text = (scenario_dir / "exchange.textproto").read_text()
    by_text = AtomEnv(address, scenario_text=text)
    by_path = AtomEnv(address, pathlib.Path(scenario_dir / "exchange.textproto"))
    by_name = AtomEnv(address, "exchange")
    try:
        runs = [run_episode(e, seed=9) for e in (by_text, by_path, by_name)]
        for other in runs[1:]:
            assert all(np.array_equal(a, b) for a, b in zip(runs[0][0], other[0]))
    finally:
        for e in (by_text, by_path, by_name):
            e.close()


def test_bad_inline_scenario_reports_line_and_column(address):
    with pytest.raises(atom_gym.InvalidArgumentError) as info:
        AtomEnv(address, scenario_text='name: "x"\ndt: "fast"\n')
    assert ":2:" in str(info.value)


def test_constructor_validates_arguments(address):
    with pytest.raises(ValueError, match="render_mode"):
        AtomEnv(address, "exchange", render_mode="human")
    with pytest.raises(ValueError, match="render_width"):
        AtomEnv(address, "exchange", render_width=0)
    with pytest.raises(ValueError, match="scenario"):
        AtomEnv(address, "")
    with pytest.raises(ValueError, match="seed"):
        AtomEnv(address, "exchange", seed=-1)
    with pytest.raises(ValueError, match="timeout"):
        AtomEnv(address, "exchange", timeout=0)


def test_create_seed_is_used_by_the_first_reset(address):
    a = AtomEnv(address, "exchange", seed=21)
    b = AtomEnv(address, "exchange")
    try:
        _, info_a = a.reset()
        _, info_b = b.reset(seed=21)
        assert info_a["seed"] == info_b["seed"] == 21
    finally:
        a.close()
        b.close()


@pytest.fixture
def noisy_env(address, scenario_dir):
    text = (scenario_dir / "exchange.textproto").read_text()
    marker = "wait_steps: 10 }"
    assert marker in text
    text = text.replace(marker, marker + " noise_std: 0.05", 1)
    env = AtomEnv(address, scenario_text=text)
    yield env
    env.close()


def test_seed_determines_a_noisy_episode(noisy_env):
    actions = [np.array([-1.0, 0.0], dtype=np.float32)] * 30
    a = run_episode(noisy_env, seed=11, actions=actions)
    b = run_episode(noisy_env, seed=11, actions=actions)
    c = run_episode(noisy_env, seed=12, actions=actions)
    assert all(np.array_equal(x, y) for x, y in zip(a[0], b[0]))
    assert a[1] == b[1]
    assert any(not np.array_equal(x, y) for x, y in zip(a[0], c[0]))


# ---- frames (EnvService.Render) ---------------------------------------------------------

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_render_mode_rgb_array_returns_an_h_w_3_uint8_frame(address):
    env = AtomEnv(address, "exchange", render_mode="rgb_array", render_width=320)
    try:
        env.reset(seed=0)
        env.step(np.array([-1.0, 0.0], dtype=np.float32))
        frame = env.render()
        assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
        assert frame.ndim == 3 and frame.shape[1] == 320 and frame.shape[2] == 3 and frame.shape[0] >= 1
        assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3  # a picture, not a blank
        # the robot's centre pixel has the robot's colour (same transform as env/render.h)
        spec = env.env_spec
        lo, hi = spec.bounds.min, spec.bounds.max
        margin = 0.5
        scale = 320 / (hi.x - lo.x + 2 * margin)
        positions, _, _ = env.joint_state()
        x, y = positions[env.robot_index]
        col = int(160 + scale * (x - 0.5 * (lo.x + hi.x)))
        row = int(frame.shape[0] / 2 - scale * (y - 0.5 * (lo.y + hi.y)))
        assert tuple(frame[row, col]) == (31, 119, 180)
    finally:
        env.close()


def test_render_png_and_sizes(env):
    env.reset(seed=0)
    png = env.render_png(width=200, height=120)
    assert png.startswith(PNG_SIGNATURE) and png[12:16] == b"IHDR"
    assert int.from_bytes(png[16:20], "big") == 200 and int.from_bytes(png[20:24], "big") == 120
    assert env.render_rgb(width=200, height=120).shape == (120, 200, 3)
    assert env.render_rgb(width=64).shape[1] == 64


def test_render_draws_an_attached_prediction(address, env):
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.array([-1.0, 0.0], dtype=np.float32))
    plain = env.render_rgb(width=320)
    client = atom_gym.PredictorClient(address)
    try:
        session = client.create_session("cv", env.scene(horizon=10))
        positions, velocities, t = env.joint_state()
        prediction = session.observe(positions, velocities, time=t)
        attached = env.attach_predictor(session).render_rgb(width=320)
        assert attached.shape == plain.shape and not np.array_equal(attached, plain)
        inline = env.attach_predictor(None).set_render_prediction(prediction).render_rgb(width=320)
        assert not np.array_equal(inline, plain)
        env.set_render_prediction(None)
        assert np.array_equal(env.render_rgb(width=320), plain)
        session.close()
        env.attach_predictor(session)
        with pytest.raises(atom_gym.NotFoundError, match="session_id"):
            env.render_png()
        env.attach_predictor(None)
    finally:
        client.close()


def test_render_errors(env):
    with pytest.raises(atom_gym.FailedPreconditionError, match="Reset"):
        env.render_png()
    env.reset(seed=0)
    with pytest.raises(atom_gym.InvalidArgumentError, match="options.width"):
        env.render_png(width=-1)
    with pytest.raises(atom_gym.InvalidArgumentError, match="options.height"):
        env.render_png(width=64, height=5000)
    with pytest.raises(atom_gym.ResourceExhaustedError, match="max-message-bytes"):
        env.render_rgb(width=4096, height=4096)
    assert env.render_png(width=64).startswith(PNG_SIGNATURE)
