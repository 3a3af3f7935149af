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

BUILTIN_SCENARIOS = ("exchange", "corridor", "doorway")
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
