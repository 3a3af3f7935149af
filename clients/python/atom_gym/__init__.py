"""atom_gym: the Python client of AToM Gym's gRPC server (atomd).

* :class:`AtomEnv` — a remote environment with Gymnasium's interface
  (``reset``/``step``/``render``/``close``, ``observation_space``/``action_space``);
* :class:`AtomVectorEnv` — N environments stepped as one batch by the server (Gymnasium's
  ``VectorEnv``), optionally split over several servers;
* :class:`PredictorClient` — prediction sessions (AToM, game_static, CV, social force);
* :class:`PlannerClient` — the sampling-MPC planner;
* :mod:`atom_gym.errors` — one exception class per gRPC status code.

The gRPC stubs are generated at build time (see :mod:`atom_gym._proto` for where they are
looked up). With ``gymnasium`` installed, ``AtomGym/<scenario>-v0`` ids are registered
(``gymnasium.make`` gives an AtomEnv, ``gymnasium.make_vec`` an AtomVectorEnv).
"""

from atom_gym import _proto  # noqa: F401  (locates the generated stubs first)
from atom_gym.connection import Connection, TlsOptions
from atom_gym.env import AtomEnv
from atom_gym.errors import (AtomError, CancelledError, DeadlineExceededError, FailedPreconditionError,
                             InternalError, InvalidArgumentError, NotFoundError, PermissionDeniedError,
                             ResourceExhaustedError, UnauthenticatedError, UnavailableError,
                             UnimplementedError)
from atom_gym.planner import Plan, PlannerClient
from atom_gym.predictor import Prediction, PredictorClient, PredictorSession
from atom_gym.registration import register_envs
from atom_gym.spaces import GYMNASIUM_AVAILABLE, Box
from atom_gym.vector_env import AtomVectorEnv, PredictionLayout, replica_addresses

__version__ = "0.1.0"

#: The Gymnasium ids registered on import ([] without gymnasium).
REGISTERED_IDS = register_envs()

__all__ = [
    "AtomEnv", "AtomError", "AtomVectorEnv", "Box", "CancelledError", "Connection", "DeadlineExceededError",
    "FailedPreconditionError", "GYMNASIUM_AVAILABLE", "InternalError", "InvalidArgumentError",
    "NotFoundError", "PermissionDeniedError", "Plan", "PlannerClient", "Prediction",
    "PredictionLayout", "PredictorClient", "PredictorSession", "REGISTERED_IDS", "ResourceExhaustedError", "TlsOptions",
    "UnauthenticatedError", "UnavailableError", "UnimplementedError", "register_envs",
    "replica_addresses",
]
