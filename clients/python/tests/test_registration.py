"""Gymnasium registration: the no-gymnasium path here, the gymnasium path with a stand-in
module in a subprocess (gymnasium is not installed on this machine)."""

import os
import subprocess
import sys
import textwrap

import atom_gym
from atom_gym import registration

PYTHON_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_without_gymnasium_everything_still_works(env):
    assert not atom_gym.GYMNASIUM_AVAILABLE
    assert atom_gym.REGISTERED_IDS == []
    assert registration.register_envs() == []
    assert isinstance(env.action_space, atom_gym.Box)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert env.unwrapped is env and env.spec is None


def test_the_builtin_list_is_the_servers(address):
    """registration's list (generated at build time from env's registry) is what atomd's
    ListScenarios serves, in the same order."""
    import grpc
    from atom_gym._proto import env_pb2, env_pb2_grpc
    with grpc.insecure_channel(address) as channel:
        response = env_pb2_grpc.EnvServiceStub(channel).ListScenarios(env_pb2.ListScenariosRequest(), timeout=20)
    assert registration.BUILTIN_SCENARIOS == tuple(s.name for s in response.scenarios)
    assert registration.BUILTIN_SCENARIOS[:3] == ("exchange", "corridor", "doorway")  # the paper's order


def test_register_envs_with_a_given_register_function(address, monkeypatch):
    calls = []
    ids = registration.register_envs(register=lambda **kw: calls.append(kw))
    assert ids == [f"AtomGym/{s}-v0" for s in registration.BUILTIN_SCENARIOS]
    assert [c["id"] for c in calls] == ids
    assert calls[1]["kwargs"] == {"scenario": "corridor"}
    module, attr = calls[0]["entry_point"].split(":")
    factory = getattr(__import__(module, fromlist=[attr]), attr)
    monkeypatch.setenv("ATOM_GYM_ADDRESS", address)
    with factory(**calls[2]["kwargs"]) as env:
        assert env.env_spec.scenario == "doorway"


FAKE_GYMNASIUM = '''
"""A stand-in for the gymnasium package: just what atom_gym touches."""
import numpy as np
registry = {}
def register(id, entry_point=None, kwargs=None, **_):
    registry[id] = (entry_point, kwargs)
class Env:
    metadata = {"render_modes": []}
    render_mode = None
    spec = None
    _np_random = None
    @property
    def np_random(self):
        if self._np_random is None:
            self._np_random = np.random.default_rng()
        return self._np_random
    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._np_random = np.random.default_rng(seed)
    @property
    def unwrapped(self):
        return self
    def __enter__(self):
        return self
    def __exit__(self, *a):
        self.close()
class _Logger:
    warnings = []
    def warn(self, msg):
        self.warnings.append(msg)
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


def test_with_gymnasium_ids_are_registered_and_spaces_are_gymnasiums(tmp_path, address):
    package = tmp_path / "gymnasium"
    package.mkdir()
    (package / "__init__.py").write_text(FAKE_GYMNASIUM)
    (package / "spaces.py").write_text(FAKE_SPACES)
    script = textwrap.dedent(f"""
        import gymnasium, gymnasium.spaces
        import atom_gym
        assert atom_gym.GYMNASIUM_AVAILABLE
        assert atom_gym.REGISTERED_IDS == [f"AtomGym/{{s}}-v0" for s in atom_gym.registration.BUILTIN_SCENARIOS]
        assert atom_gym.REGISTERED_IDS[:3] == ["AtomGym/exchange-v0", "AtomGym/corridor-v0", "AtomGym/doorway-v0"]
        assert gymnasium.registry["AtomGym/exchange-v0"] == ("atom_gym.registration:make_env", {{"scenario": "exchange"}})
        assert issubclass(atom_gym.AtomEnv, gymnasium.Env)
        env = atom_gym.AtomEnv({address!r}, "exchange")
        assert isinstance(env.action_space, gymnasium.spaces.Box)
        obs, info = env.reset(seed=1)
        assert env.observation_space.contains(obs)
        assert env.render() is None and gymnasium.logger.warnings  # no render_mode: warned
        env.close()
        env.close()
        print("ok")
    """)
    pythonpath = os.pathsep.join([str(tmp_path), PYTHON_DIR, os.environ.get("PYTHONPATH", "")])
    result = subprocess.run([sys.executable, "-c", script], env=dict(os.environ, PYTHONPATH=pythonpath),
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"
