"""AtomVectorEnv against real atomd servers: spaces, both autoreset modes step by step against
N single AtomEnvs, seeding, a batch split over two servers, transports, predictions, errors and
the make_vec registration (with a stand-in gymnasium in a subprocess)."""

import os
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import atom_gym
from atom_gym import AtomEnv, AtomVectorEnv
from atom_gym.local_server import LocalServer
from conftest import STOP_GRACE_S, atomd_path

PYTHON_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INFO_KEYS = ("round", "step", "collisions", "reached_goal", "autoreset")


@pytest.fixture(scope="module")
def noisy_text(scenario_dir):
    """exchange with noisy humans: seeds change the episodes."""
    text = (scenario_dir / "exchange.textproto").read_text()
    marker = "wait_steps: 10 }"
    assert marker in text
    return text.replace(marker, marker + " noise_std: 0.05", 1)


@pytest.fixture(scope="module")
def second_server():
    local = LocalServer(atomd_path(), ["--workers", "2"])
    local.start()
    yield local
    assert local.stop(STOP_GRACE_S) == 0


def policy(obs, spec, rng):
    """Per env: toward the goal at a speed that differs per env, plus noise — so the envs'
    episodes end at different steps, some at the goal, some truncated."""
    n = obs.shape[0]
    layout = spec.observation_layout
    base = layout.header_size + layout.agent_stride * spec.robot
    p = obs[:, base:base + 2].astype(np.float64)
    g = obs[:, base + 4:base + 6].astype(np.float64)
    d = g - p
    dist = np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
    speed = np.linspace(1.0, 0.3, n)[:, None] * spec.robot_max_speed
    return (d / dist * speed + rng.normal(0.0, 0.2, size=(n, 2))).astype(np.float32)


def check_infos(infos, n, keys=INFO_KEYS):
    for key in keys:
        assert infos[key].shape == (n,), key
        assert infos["_" + key].dtype == np.bool_ and infos["_" + key].all(), key
    assert infos["round"].dtype == infos["step"].dtype == infos["collisions"].dtype == np.int32
    assert infos["reached_goal"].dtype == infos["autoreset"].dtype == np.bool_


def test_spaces_shapes_and_dtypes(address, env):
    with AtomVectorEnv(address, "exchange", num_envs=4) as envs:
        assert envs.num_envs == 4 and envs.autoreset_mode == "next_step"
        assert envs.metadata["autoreset_mode"] == "next_step"  # gymnasium's AutoresetMode with gymnasium
        assert isinstance(envs.single_observation_space, atom_gym.Box)
        assert envs.single_observation_space == env.observation_space
        assert envs.single_action_space == env.action_space
        assert envs.single_action_space.dtype == np.float32
        assert envs.single_action_space.high[0] == np.float32(env.env_spec.robot_max_speed)
        assert envs.observation_space.shape == (4,) + env.observation_space.shape
        assert envs.action_space.shape == (4, 2) and envs.action_space.dtype == np.float32
        assert np.array_equal(envs.observation_space.low[3], env.observation_space.low)
        assert envs.prediction_layout is None and envs.num_agents == 2 and envs.dt == env.dt
        obs, infos = envs.reset(seed=0)
        assert obs.shape == (4, envs.observation_size) and obs.dtype == np.float32
        assert envs.observation_space.contains(obs)
        check_infos(infos, 4)
        assert not infos["autoreset"].any() and (infos["step"] == 0).all()
        obs, rewards, terminations, truncations, infos = envs.step(envs.action_space.sample())
        assert obs.shape == (4, envs.observation_size) and obs.dtype == np.float32
        assert rewards.shape == (4,) and rewards.dtype == np.float64
        assert terminations.dtype == truncations.dtype == np.bool_ and terminations.shape == (4,)
        check_infos(infos, 4)
        assert (infos["step"] == 1).all() and "final_obs" not in infos
        obs[0, 0] = -1.0  # copy=True: writable arrays of our own
        rewards[0] = 0.0
        # Actions: float64, lists, other dtypes.
        envs.step(np.zeros((4, 2)))
        envs.step([[0.5, 0.0]] * 4)
        envs.step(np.zeros((4, 2), dtype=np.int64))
    assert envs.closed
    with AtomVectorEnv(address, "exchange", num_envs=2, copy=False) as envs:  # views of the received buffers
        obs, _ = envs.reset(seed=0)
        obs2, rewards, *_ = envs.step(np.zeros((2, 2)))
        assert not obs.flags.writeable and not rewards.flags.writeable and obs2.shape == obs.shape


def _compare_step(vec_out, singles, last_done, actions, mode):
    """Steps the single envs as the vector env must have; asserts equality, returns done."""
    obs, rewards, terms, truncs, infos = vec_out
    n = len(singles)
    done = np.zeros(n, dtype=bool)
    for i, env in enumerate(singles):
        if mode == "next_step" and last_done[i]:
            o, info = env.reset()
            assert np.array_equal(obs[i], o), i
            assert rewards[i] == 0.0 and not terms[i] and not truncs[i] and infos["autoreset"][i]
            assert infos["round"][i] == info["round"] and infos["step"][i] == 0
            continue
        o, r, te, tr, info = env.step(actions[i])
        assert rewards[i] == r and terms[i] == te and truncs[i] == tr, i
        assert infos["collisions"][i] == info["robot_human_collisions"]
        done[i] = te or tr
        if mode == "same_step" and done[i]:
            assert infos["_final_obs"][i] and infos["_final_info"][i]
            assert np.array_equal(infos["final_obs"][i], o), i
            fi = infos["final_info"]
            assert fi["round"][i] == info["round"] and fi["step"][i] == info["step"]
            assert fi["reached_goal"][i] == info["reached_goal"] and fi["_step"][i]
            o, info = env.reset()
            assert infos["autoreset"][i] and infos["step"][i] == 0
        else:
            assert not infos["autoreset"][i]
            assert infos["reached_goal"][i] == info["reached_goal"]
            if mode == "same_step" and "final_obs" in infos:
                assert infos["final_obs"][i] is None and not infos["_final_obs"][i]
                assert infos["final_info"]["step"][i] == 0 and not infos["final_info"]["_step"][i]
        assert np.array_equal(obs[i], o), i
        assert infos["round"][i] == info["round"] and infos["step"][i] == info["step"]
    return done


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_equals_n_single_envs_with_the_same_seeds_and_actions(address, noisy_text, mode):
    n, seed, steps = 3, 40, 70
    singles = [AtomEnv(address, scenario_text=noisy_text) for _ in range(n)]
    rng = np.random.default_rng(1)
    try:
        with AtomVectorEnv(address, scenario_text=noisy_text, num_envs=n, autoreset_mode=mode) as envs:
            assert envs.autoreset_mode == mode
            obs, infos = envs.reset(seed=seed)
            for i, env in enumerate(singles):
                o, info = env.reset(seed=seed + i)
                assert np.array_equal(obs[i], o) and infos["round"][i] == info["round"] == 0
            done = np.zeros(n, dtype=bool)
            ends = autoresets = 0
            for _ in range(steps):
                actions = policy(obs, envs.env_spec, rng)
                out = envs.step(actions)
                autoresets += int(out[4]["autoreset"].sum())
                if mode == "same_step":
                    assert ("final_obs" in out[4]) == bool((out[2] | out[3]).any())
                done = _compare_step(out, singles, done, actions, mode)
                ends += int(done.sum())
                obs = out[0]
            assert ends >= 2 * n and autoresets >= 2 * n  # several episodes per env, rounds advanced
            assert envs.prediction_failures == 0
    finally:
        for env in singles:
            env.close()


def _rollout(envs, steps, seed=None, options=None, actions_seed=3):
    rng = np.random.default_rng(actions_seed)
    obs, infos = envs.reset(seed=seed, options=options)
    out = [(obs, infos["round"])]
    for _ in range(steps):
        o, r, te, tr, info = envs.step(rng.uniform(-1.0, 1.0, size=(envs.num_envs, 2)))
        out.append((o, r, te, tr, info["round"], info["step"], info["autoreset"]))
    return out


def _assert_rollouts_equal(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            assert u.dtype == v.dtype and np.array_equal(u, v)


def test_seeding(address, noisy_text):
    with AtomVectorEnv(address, scenario_text=noisy_text, num_envs=3) as envs:
        first = _rollout(envs, 25)          # the first reset without a seed: seed 0
        again = _rollout(envs, 25, seed=0)
        _assert_rollouts_equal(first, again)
        other = _rollout(envs, 25, seed=1)
        assert any(not np.array_equal(x[0], y[0]) for x, y in zip(again, other))
        listed = _rollout(envs, 25, seed=[1, 2, 3])
        _assert_rollouts_equal(other, listed)
        with pytest.raises(ValueError, match="seed"):
            envs.reset(seed=[1, 1, 1])
        with pytest.raises(ValueError, match="num_envs"):
            envs.reset(seed=[1, 2])
        with pytest.raises(TypeError):
            envs.reset(seed="1")
        # np_random is seeded like Gymnasium's
        envs.reset(seed=9)
        a = envs.np_random.random()
        envs.reset(seed=9)
        assert envs.np_random.random() == a
        # reset() continues: every env's next round; options apply to every env
        _, infos = envs.reset(seed=5)
        assert (infos["round"] == 0).all()
        _, infos = envs.reset()
        assert (infos["round"] == 1).all()
        _, infos = envs.reset(options={"round": 6})
        assert (infos["round"] == 6).all()
        _, infos = envs.reset(options={"restart": True})
        assert (infos["round"] == 0).all()
        with pytest.raises(ValueError, match="unknown keys"):
            envs.reset(options={"rund": 1})
        with pytest.raises(ValueError, match="reset_mask"):
            envs.reset(options={"reset_mask": np.ones(3, dtype=bool)})
        with pytest.raises(atom_gym.InvalidArgumentError, match="round"):
            envs.reset(options={"round": 99})
    # env i of a batch seeded s is AtomEnv seeded s + i; the constructor's seed is the first
    # unseeded reset's
    with AtomVectorEnv(address, scenario_text=noisy_text, num_envs=3, seed=7) as envs:
        from_constructor = _rollout(envs, 25)
        _assert_rollouts_equal(from_constructor, _rollout(envs, 25, seed=7))


def test_split_over_two_servers_equals_one_server(address, second_server, noisy_text):
    n, steps = 5, 45
    with AtomVectorEnv(address, scenario_text=noisy_text, num_envs=n) as one:
        expected_unseeded = _rollout(one, steps)
        expected = _rollout(one, steps, seed=11, options={"round": 2})
        expected_next = _rollout(one, steps)
    for split in (None, (1, 4), (4, 1)):
        for transport in ("stream", "unary"):
            with AtomVectorEnv([address, second_server.address], scenario_text=noisy_text, num_envs=n,
                               split=split, transport=transport) as two:
                sizes = [p[2] for p in two.parts]
                assert sizes == list(split or (3, 2)) and [p[1] for p in two.parts] == [0, sizes[0]]
                _assert_rollouts_equal(expected_unseeded, _rollout(two, steps))
                _assert_rollouts_equal(expected, _rollout(two, steps, seed=11, options={"round": 2}))
                _assert_rollouts_equal(expected_next, _rollout(two, steps))
    # A comma-separated address list, one server twice (two channels), and a 0-sized part.
    with AtomVectorEnv(f"{address},{second_server.address},{address}", scenario_text=noisy_text, num_envs=n,
                       split=(2, 0, 3), autoreset_mode="same_step") as three:
        assert len(three.parts) == 2
        with AtomVectorEnv(address, scenario_text=noisy_text, num_envs=n, autoreset_mode="same_step") as one:
            a, b = _rollout(three, steps, seed=2), _rollout(one, steps, seed=2)
            _assert_rollouts_equal(a, b)


def test_split_final_obs_over_two_servers(address, second_server, noisy_text):
    kwargs = dict(scenario_text=noisy_text, num_envs=4, autoreset_mode="same_step")
    with AtomVectorEnv(address, **kwargs) as one, \
            AtomVectorEnv([address, second_server.address], **kwargs) as two:
        obs, _ = one.reset(seed=3)
        two.reset(seed=3)
        rng = np.random.default_rng(0)
        seen = 0
        for _ in range(40):
            actions = policy(obs, one.env_spec, rng)
            a, b = one.step(actions), two.step(actions)
            obs = a[0]
            assert a[4].keys() == b[4].keys()
            if "final_obs" in a[4]:
                seen += 1
                assert np.array_equal(a[4]["_final_obs"], b[4]["_final_obs"])
                for x, y in zip(a[4]["final_obs"], b[4]["final_obs"]):
                    assert (x is None and y is None) or np.array_equal(x, y)
                for key, value in a[4]["final_info"].items():
                    assert np.array_equal(value, b[4]["final_info"][key]), key
        assert seen >= 2


def test_stream_and_unary_transports_agree(address, noisy_text):
    with AtomVectorEnv(address, scenario_text=noisy_text, num_envs=4, transport="unary") as unary, \
            AtomVectorEnv(address, scenario_text=noisy_text, num_envs=4, transport="stream", threads=2) as stream:
        _assert_rollouts_equal(_rollout(unary, 30, seed=4), _rollout(stream, 30, seed=4))


def test_prediction_block(address, env):
    horizon = 3
    with AtomVectorEnv(address, "exchange", num_envs=2, predictor="cv", prediction_horizon=horizon) as envs:
        layout = envs.prediction_layout
        m = envs.num_agents
        base = 3 + 8 * m
        assert layout.predictor == "cv" and layout.horizon == horizon and layout.offset == base
        assert layout.agents == (0,) and layout.size == 2 * horizon * (m - 1)
        assert envs.single_observation_space.shape == (base + layout.size,)
        assert envs.observation_space.shape == (2, base + layout.size)
        assert np.isinf(envs.single_observation_space.high[base:]).all()
        obs, _ = envs.reset(seed=0)
        assert obs.shape == (2, base + layout.size)
        for _ in range(3):
            obs, *_ = envs.step(np.full((2, 2), [-1.0, 0.0]))
        single, _ = env.reset(seed=0)
        for _ in range(3):
            single, *_ = env.step([-1.0, 0.0])
        assert np.array_equal(obs[0, :base], single)  # the base observation is unchanged
        pred = layout.predictions(obs)
        assert pred.shape == (2, 1, horizon, 2)
        # constant velocity: the human's position plus k·dt times its velocity
        human = 3 + 8 * layout.agents[0]
        p, v = obs[:, human:human + 2], obs[:, human + 2:human + 4]
        for k in range(1, horizon + 1):
            np.testing.assert_allclose(pred[:, 0, k - 1], p + k * envs.dt * v, atol=1e-4)
        assert envs.prediction_failures == 0


def test_errors(address, second_server):
    with pytest.raises(atom_gym.NotFoundError):
        AtomVectorEnv(address, "no_such_scenario", num_envs=2)
    with pytest.raises(ValueError, match="num_envs"):
        AtomVectorEnv(address, "exchange", num_envs=0)
    with pytest.raises(atom_gym.AtomError):  # beyond --max-vector-envs
        AtomVectorEnv(address, "exchange", num_envs=100000)
    with pytest.raises(ValueError, match="autoreset_mode"):
        AtomVectorEnv(address, "exchange", autoreset_mode="later")
    with pytest.raises(ValueError, match="transport"):
        AtomVectorEnv(address, "exchange", transport="carrier pigeon")
    with pytest.raises(ValueError, match="split"):
        AtomVectorEnv([address, address], "exchange", num_envs=3, split=(1, 1))
    with pytest.raises(atom_gym.InvalidArgumentError, match="prediction_horizon|predictor"):
        AtomVectorEnv(address, "exchange", predictor="cv", prediction_horizon=0)
    for transport in ("stream", "unary"):
        with AtomVectorEnv(address, "exchange", num_envs=3, transport=transport) as envs:
            with pytest.raises(atom_gym.FailedPreconditionError):
                envs.step(np.zeros((3, 2)))
            envs.reset(seed=0)
            with pytest.raises(atom_gym.InvalidArgumentError, match=r"shape \(2, 2\)"):
                envs.step(np.zeros((2, 2)))
            with pytest.raises(atom_gym.InvalidArgumentError, match="numeric"):
                envs.step([["a", "b"]] * 3)
            bad = np.zeros((3, 2))
            bad[2, 1] = np.nan
            with pytest.raises(atom_gym.InvalidArgumentError, match=r"env 2.*finite") as info:
                envs.step(bad)
            assert info.value.method.startswith("EnvService/VectorStep")  # the server's check
            # no env advanced, and the env steps on (a new stream after the failed one)
            _, _, _, _, infos = envs.step(np.zeros((3, 2)))
            assert (infos["step"] == 1).all()
    with AtomVectorEnv([address, second_server.address], "exchange", num_envs=3) as envs:
        envs.reset(seed=0)
        bad = np.zeros((3, 2), dtype=np.float32)
        bad[2, 0] = np.inf
        with pytest.raises(atom_gym.InvalidArgumentError, match=r"env 2, vx\) is \+Inf"):
            envs.step(bad)  # checked here: the first part must not advance alone
        _, _, _, _, infos = envs.step(np.zeros_like(bad))
        assert (infos["step"] == 1).all()
    envs = AtomVectorEnv(address, "exchange", num_envs=2)
    ids = [p[3] for p in envs.parts]
    envs.close()
    envs.close()
    with pytest.raises(atom_gym.FailedPreconditionError, match="closed"):
        envs.reset()
    conn = atom_gym.Connection(address)
    with pytest.raises(atom_gym.NotFoundError):  # close freed the server's vector env
        conn.call("EnvService/VectorReset", conn.env.VectorReset,
                  atom_gym._proto.env_pb2.VectorResetRequest(vector_env_id=ids[0]))
    conn.close()


def test_unreachable_server_is_unavailable():
    with pytest.raises(atom_gym.UnavailableError):
        AtomVectorEnv("127.0.0.1:1", "exchange", num_envs=2, timeout=2.0)


def test_shared_connection_and_replica_addresses(address, server):
    conn = atom_gym.Connection(address)
    with AtomVectorEnv(conn, "corridor", num_envs=2) as envs:
        envs.reset()
        assert envs.env_spec.scenario == "corridor"
    assert not conn.closed  # not owned: left open
    conn.close()
    assert f"127.0.0.1:{server.port}" in atom_gym.replica_addresses(f"localhost:{server.port}")
    assert atom_gym.replica_addresses("127.0.0.1", 5) == ["127.0.0.1:5"]


FAKE_GYMNASIUM = '''
"""A stand-in for the gymnasium package: what atom_gym touches, and make_vec's
vector_entry_point path."""
import importlib
import numpy as np
from gymnasium import vector
registry = {}
class EnvSpec:
    def __init__(self, id, entry_point, vector_entry_point, kwargs):
        self.id, self.entry_point, self.vector_entry_point, self.kwargs = id, entry_point, vector_entry_point, kwargs
def register(id, entry_point=None, vector_entry_point=None, kwargs=None, **_):
    registry[id] = EnvSpec(id, entry_point, vector_entry_point, dict(kwargs or {}))
def make_vec(id, num_envs=1, vectorization_mode=None, vector_kwargs=None, wrappers=None, **kwargs):
    spec = registry[id]
    assert vectorization_mode in (None, "vector_entry_point") and spec.vector_entry_point is not None
    module, attr = spec.vector_entry_point.split(":")
    env = getattr(importlib.import_module(module), attr)(num_envs=num_envs, **dict(spec.kwargs, **kwargs))
    env.unwrapped.spec = spec
    assert isinstance(env.metadata["autoreset_mode"], vector.AutoresetMode)
    return env
class Env:
    metadata = {"render_modes": []}
    render_mode = None
    spec = None
class _Logger:
    def warn(self, msg):
        pass
logger = _Logger()
'''

FAKE_SPACES = '''
import numpy as np
class Box:
    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        self.low, self.high, self.shape, self.dtype = low, high, tuple(shape), np.dtype(dtype)
    def contains(self, x):
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))
'''

FAKE_VECTOR = '''
from enum import Enum
import numpy as np
class AutoresetMode(Enum):
    NEXT_STEP = "NextStep"
    SAME_STEP = "SameStep"
    DISABLED = "Disabled"
class VectorEnv:
    metadata = {}
    spec = None
    render_mode = None
    closed = False
    _np_random = None
    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._np_random = np.random.default_rng(seed)
    @property
    def unwrapped(self):
        return self
'''


def test_make_vec_with_gymnasium(tmp_path, address):
    package = tmp_path / "gymnasium"
    package.mkdir()
    (package / "__init__.py").write_text(FAKE_GYMNASIUM)
    (package / "spaces.py").write_text(FAKE_SPACES)
    (package / "vector.py").write_text(FAKE_VECTOR)
    script = textwrap.dedent(f"""
        import os
        import numpy as np
        import gymnasium, gymnasium.spaces, gymnasium.vector
        import atom_gym
        assert gymnasium.registry["AtomGym/corridor-v0"].vector_entry_point == "atom_gym.registration:make_vector_env"
        assert issubclass(atom_gym.AtomVectorEnv, gymnasium.vector.VectorEnv)
        os.environ["ATOM_GYM_ADDRESS"] = {address!r}
        envs = gymnasium.make_vec("AtomGym/exchange-v0", num_envs=3, autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP)
        assert isinstance(envs, atom_gym.AtomVectorEnv) and envs.num_envs == 3
        assert envs.spec.id == "AtomGym/exchange-v0" and envs.env_spec.scenario == "exchange"
        assert envs.metadata["autoreset_mode"] is gymnasium.vector.AutoresetMode.SAME_STEP
        assert envs.autoreset_mode == "same_step"
        assert isinstance(envs.single_observation_space, gymnasium.spaces.Box)
        assert isinstance(envs.observation_space, gymnasium.spaces.Box) and envs.observation_space.shape[0] == 3
        obs, infos = envs.reset(seed=1)
        assert envs.observation_space.contains(obs)
        obs, rewards, terminations, truncations, infos = envs.step(np.zeros((3, 2)))
        assert obs.shape == (3, 19) and (infos["step"] == 1).all()
        envs.close()
        with gymnasium.make_vec("AtomGym/doorway-v0", num_envs=2) as envs:
            assert envs.metadata["autoreset_mode"] is gymnasium.vector.AutoresetMode.NEXT_STEP
        print("ok")
    """)
    pythonpath = os.pathsep.join([str(tmp_path), PYTHON_DIR, os.environ.get("PYTHONPATH", "")])
    result = subprocess.run([sys.executable, "-c", script], env=dict(os.environ, PYTHONPATH=pythonpath),
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"


def test_without_gymnasium_make_vector_env_is_the_entry_point(address, monkeypatch):
    from atom_gym import registration
    monkeypatch.setenv("ATOM_GYM_ADDRESS", address)
    with registration.make_vector_env(num_envs=2, scenario="doorway") as envs:
        assert isinstance(envs, AtomVectorEnv) and envs.env_spec.scenario == "doorway" and envs.num_envs == 2
        assert envs.unwrapped is envs and envs.spec is None


class _StandInService:
    """A stand-in EnvService (Python gRPC) whose steps take `delay` seconds (None: they never
    answer in time)."""

    def __init__(self, delay=None):
        import threading
        from atom_gym import _proto
        self.pb = _proto.env_pb2
        self.delay = delay
        self.release = threading.Event()
        self.num_envs = 0

    def _tensor(self, t, dtype, shape, fill=0):
        itemsize = {1: 4, 2: 8, 3: 1, 4: 4}[dtype]
        t.dtype = dtype
        t.shape.extend(shape)
        t.data = bytes([fill]) * (int(np.prod(shape)) * itemsize)

    def _batch(self, b):
        pb, n = self.pb, self.num_envs
        b.num_envs = n
        self._tensor(b.observations, pb.DTYPE_FLOAT32, (n, 3))
        self._tensor(b.rewards, pb.DTYPE_FLOAT64, (n,))
        for name in ("terminated", "truncated", "reached_goal", "autoreset"):
            self._tensor(getattr(b, name), pb.DTYPE_UINT8, (n,))
        for name in ("round", "step", "collisions"):
            self._tensor(getattr(b, name), pb.DTYPE_INT32, (n,))

    def _wait(self):
        if self.delay is None:
            self.release.wait(10)
        else:
            time.sleep(self.delay)

    def CreateVectorEnv(self, request, context):
        pb = self.pb
        self.num_envs = request.num_envs
        r = pb.CreateVectorEnvResponse(vector_env_id="v1", num_envs=request.num_envs,
                                       autoreset_mode=pb.AUTORESET_MODE_NEXT_STEP)
        for box, n in ((r.single_observation_space, 3), (r.spec.observation_space, 3), (r.spec.action_space, 2)):
            box.shape.append(n)
            box.dtype = pb.DTYPE_FLOAT32
            box.low.extend([-1.0] * n)
            box.high.extend([1.0] * n)
        r.spec.scenario = "stand-in"
        return r

    def VectorReset(self, request, context):
        r = self.pb.VectorResetResponse(vector_env_id="v1")
        self._batch(r.batch)
        return r

    def VectorStep(self, request, context):
        self._wait()
        r = self.pb.VectorStepResponse(vector_env_id="v1")
        self._batch(r.batch)
        return r

    def VectorStepStream(self, request_iterator, context):
        for request in request_iterator:
            yield self.VectorStep(request, context)

    def CloseVectorEnv(self, request, context):
        return self.pb.CloseVectorEnvResponse()


@pytest.fixture
def stand_in_server():
    """A factory: stand_in_server(delay) starts a stand-in server and returns its address."""
    import concurrent.futures
    import grpc
    from atom_gym import _proto
    started = []

    def start(delay=None):
        service = _StandInService(delay)
        server = grpc.server(concurrent.futures.ThreadPoolExecutor(max_workers=4))
        servicer = type("Servicer", (_proto.env_pb2_grpc.EnvServiceServicer,), {
            name: (lambda f: lambda self, request, context: f(request, context))(getattr(service, name))
            for name in ("CreateVectorEnv", "VectorReset", "VectorStep", "VectorStepStream", "CloseVectorEnv")})()
        _proto.env_pb2_grpc.add_EnvServiceServicer_to_server(servicer, server)
        port = server.add_insecure_port("127.0.0.1:0")
        server.start()
        started.append((service, server))
        return f"127.0.0.1:{port}"

    yield start
    for service, server in started:
        service.release.set()
        server.stop(0)


@pytest.mark.parametrize("transport", ["stream", "unary"])
def test_a_round_trip_past_the_timeout_is_deadline_exceeded(stand_in_server, transport):
    with AtomVectorEnv(stand_in_server(), "stand-in", num_envs=2, timeout=0.4, transport=transport) as envs:
        obs, infos = envs.reset()
        assert obs.shape == (2, 3) and (infos["step"] == 0).all()
        start = time.monotonic()
        with pytest.raises(atom_gym.DeadlineExceededError):
            envs.step(np.zeros((2, 2)))
        assert 0.3 < time.monotonic() - start < 3.0


@pytest.mark.parametrize("transport", ["stream", "unary"])
def test_parts_are_stepped_concurrently(stand_in_server, transport):
    delay = 0.3
    addresses = [stand_in_server(delay), stand_in_server(delay), stand_in_server(delay)]
    with AtomVectorEnv(addresses, "stand-in", num_envs=6, transport=transport) as envs:
        envs.reset()
        envs.step(np.zeros((6, 2)))  # the streams open
        start = time.monotonic()
        obs, *_ = envs.step(np.zeros((6, 2)))
        elapsed = time.monotonic() - start
        assert obs.shape == (6, 3)
        assert delay <= elapsed < 2 * delay, elapsed  # one after the other would take 3 × delay
