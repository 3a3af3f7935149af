"""Gymnasium registration: ``AtomGym/<scenario>-v0`` for the built-in scenarios.

Done on ``import atom_gym`` when the ``gymnasium`` package is importable (nothing happens
without it). Then::

    env = gymnasium.make("AtomGym/exchange-v0", address="127.0.0.1:50051",
                         render_mode="rgb_array")

Keyword arguments of ``make`` go to :class:`atom_gym.AtomEnv`. ``address`` defaults to
``$ATOM_GYM_ADDRESS`` or 127.0.0.1:50051.

The ids also carry a ``vector_entry_point``, so Gymnasium 1.x's ``make_vec`` builds one
:class:`atom_gym.AtomVectorEnv` (the server steps the whole batch) instead of N AtomEnvs::

    envs = gymnasium.make_vec("AtomGym/exchange-v0", num_envs=64, autoreset_mode="same_step")

Its keyword arguments go to AtomVectorEnv; ``address`` defaults to ``$ATOM_GYM_ADDRESS``,
which may list several servers ("h1:p1,h2:p2": the batch is split over them).
"""

import os

from atom_gym import _proto


def _builtin_scenarios():
    """The built-in scenarios in listing order: ``builtin_scenarios.txt`` beside the generated
    stubs, written at build time by ``atom-bench --list-scenarios`` (clients/python/CMakeLists.txt)."""
    path = _proto.STUB_DIR / "builtin_scenarios.txt"
    try:
        names = tuple(line.strip() for line in path.read_text(encoding="utf-8").splitlines() if line.strip())
    except OSError as e:
        raise ImportError(f"atom_gym: cannot read the built-in scenario list {path} ({e}); build it "
                          "(cmake --build <build dir> --target atom_python_scenarios)") from e
    if not names:
        raise ImportError(f"atom_gym: the built-in scenario list {path} is empty")
    return names


BUILTIN_SCENARIOS = _builtin_scenarios()
NAMESPACE = "AtomGym"
ENTRY_POINT = "atom_gym.registration:make_env"
VECTOR_ENTRY_POINT = "atom_gym.registration:make_vector_env"


def env_id(scenario):
    """The Gymnasium id of a built-in scenario: "AtomGym/<scenario>-v0"."""
    return f"{NAMESPACE}/{scenario}-v0"


def make_env(**kwargs):
    """Entry point of the registered ids: AtomEnv with the address from $ATOM_GYM_ADDRESS."""
    from atom_gym.env import AtomEnv  # late: registration must stay importable on its own
    kwargs.setdefault("address", os.environ.get("ATOM_GYM_ADDRESS", "127.0.0.1:50051"))
    return AtomEnv(**kwargs)


def make_vector_env(num_envs=1, **kwargs):
    """Vector entry point of the registered ids (gymnasium.make_vec): an AtomVectorEnv of
    num_envs envs with the address from $ATOM_GYM_ADDRESS."""
    from atom_gym.vector_env import AtomVectorEnv  # late, as make_env
    kwargs.setdefault("address", os.environ.get("ATOM_GYM_ADDRESS", "127.0.0.1:50051"))
    return AtomVectorEnv(num_envs=num_envs, **kwargs)


def register_envs(register=None):
    """Registers the ids with ``register`` (gymnasium.register by default); returns the ids,
    or [] when gymnasium is not importable and no ``register`` is given."""
    if register is None:
        try:
            import gymnasium
        except ImportError:
            return []
        register = gymnasium.register
        known = set(gymnasium.registry.keys()) if hasattr(gymnasium, "registry") else set()
    else:
        known = set()
    ids = []
    for scenario in BUILTIN_SCENARIOS:
        name = env_id(scenario)
        if name not in known:
            kwargs = {"scenario": scenario}
            try:
                register(id=name, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT, kwargs=kwargs)
            except TypeError:  # a gymnasium without vector entry points (before 0.28)
                register(id=name, entry_point=ENTRY_POINT, kwargs=kwargs)
        ids.append(name)
    return ids
