"""Locates and imports the gRPC stubs generated at build time.

The stubs are not part of the source tree: the build (target ``atom_python_stubs``, part of
ALL) runs ``protoc --python_out --grpc_python_out`` into ``<build dir>/python``. They are found
in this order:

1. ``$ATOM_GYM_PROTO_DIR``: a directory holding ``atom/v1/env_pb2.py`` (e.g.
   ``build/release/python``); it is put first on ``sys.path``.
2. ``<repository>/build/release/python``, computed from this file's location (what
   ``./run`` builds).
3. Stubs already importable from ``sys.path`` as they are.
"""

import importlib
import os
import pathlib
import sys

_ENV_VAR = "ATOM_GYM_PROTO_DIR"
_REPO_ROOT = pathlib.Path(__file__).resolve().parents[3]
_DEFAULT_DIR = _REPO_ROOT / "build" / "release" / "python"


def _has_stubs(directory):
    return (pathlib.Path(directory) / "atom" / "v1" / "env_pb2.py").is_file()


def _add_to_path(directory):
    directory = str(directory)
    if directory not in sys.path:
        sys.path.insert(0, directory)


def _locate():
    env_dir = os.environ.get(_ENV_VAR)
    if env_dir:
        if not _has_stubs(env_dir):
            raise ImportError(
                f"${_ENV_VAR}={env_dir!r} holds no atom/v1/env_pb2.py; build the stubs "
                "(cmake --build <build dir> --target atom_python_stubs)")
        _add_to_path(env_dir)
        return
    if _has_stubs(_DEFAULT_DIR):
        _add_to_path(_DEFAULT_DIR)
        return
    try:
        importlib.import_module("atom.v1.env_pb2")
        return
    except ImportError:
        # Do not leave a half-imported `atom` (e.g. the repository's C++ folder as a namespace
        # package) behind.
        for name in [m for m in sys.modules if m == "atom" or m.startswith("atom.")]:
            del sys.modules[name]
    raise ImportError(
        f"atom_gym: the generated gRPC stubs were not found (${_ENV_VAR} unset, no "
        f"{_DEFAULT_DIR}, not importable from sys.path). Build them (./run builds "
        "build/release; or cmake --build <dir> --target atom_python_stubs) and/or set "
        f"${_ENV_VAR} to <build dir>/python.")


_locate()

from atom.v1 import env_pb2, env_pb2_grpc  # noqa: E402
from atom.v1 import planner_pb2, planner_pb2_grpc  # noqa: E402
from atom.v1 import predictor_pb2, predictor_pb2_grpc  # noqa: E402
from atom.v1 import scenario_pb2  # noqa: E402

try:  # Prefer grpcio-health-checking's module when installed (one descriptor per symbol).
    from grpc_health.v1 import health_pb2, health_pb2_grpc  # noqa: E402
except ImportError:
    from atom_gym_health.v1 import health_pb2, health_pb2_grpc  # noqa: E402

STUB_DIR = pathlib.Path(env_pb2.__file__).resolve().parents[2]

__all__ = [
    "env_pb2", "env_pb2_grpc", "planner_pb2", "planner_pb2_grpc", "predictor_pb2",
    "predictor_pb2_grpc", "scenario_pb2", "health_pb2", "health_pb2_grpc", "STUB_DIR",
]
