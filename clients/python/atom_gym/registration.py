"""Gymnasium registration: ``AtomGym/<scenario>-v0`` for the built-in scenarios.

Done on ``import atom_gym`` when the ``gymnasium`` package is importable (nothing happens
without it). Then::

    env = gymnasium.make("AtomGym/exchange-v0", address="127.0.0.1:50051",
                         render_mode="rgb_array")

Keyword arguments of ``make`` go to :class:`atom_gym.AtomEnv`. ``address`` defaults to
``$ATOM_GYM_ADDRESS`` or 127.0.0.1:50051.
"""

import os

BUILTIN_SCENARIOS = ("exchange", "corridor", "doorway")
NAMESPACE = "AtomGym"
ENTRY_POINT = "atom_gym.registration:make_env"


def env_id(scenario):
    """The Gymnasium id of a built-in scenario: "AtomGym/<scenario>-v0"."""
    return f"{NAMESPACE}/{scenario}-v0"


def make_env(**kwargs):
    """Entry point of the registered ids: AtomEnv with the address from $ATOM_GYM_ADDRESS."""
    from atom_gym.env import AtomEnv  # late: registration must stay importable on its own
    kwargs.setdefault("address", os.environ.get("ATOM_GYM_ADDRESS", "127.0.0.1:50051"))
    return AtomEnv(**kwargs)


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
            register(id=name, entry_point=ENTRY_POINT, kwargs={"scenario": scenario})
        ids.append(name)
    return ids
