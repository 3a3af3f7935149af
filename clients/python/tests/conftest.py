"""Fixtures: a real atomd started on a free loopback port for the test session.

Environment (set by ctest, see tests/clients/CMakeLists.txt):
  ATOM_GYM_ATOMD       path of the atomd binary (default <repo>/build/release/bin/atomd)
  ATOM_GYM_PROTO_DIR   the generated stubs (<build dir>/python), read by atom_gym itself
"""

import os
import pathlib
import sys

import pytest

PYTHON_DIR = pathlib.Path(__file__).resolve().parents[1]
REPO_ROOT = PYTHON_DIR.parents[1]
if str(PYTHON_DIR) not in sys.path:
    sys.path.insert(0, str(PYTHON_DIR))

from atom_gym.local_server import LocalServer  # noqa: E402


# How long a test waits for atomd to exit on SIGTERM before it kills it: beyond atomd's own bound,
# --shutdown-grace (30 s by default), so that a kill means a shutdown that broke its bound.
# (Measured: with no call in flight, every gRPC Python channel still open to atomd holds its exit
# about 1-5 s, up to the grace: 20 of them, 20 s; an open question, noted on issue 14.)
STOP_GRACE_S = 40.0


def atomd_path():
    path = os.environ.get("ATOM_GYM_ATOMD", str(REPO_ROOT / "build" / "release" / "bin" / "atomd"))
    if not os.access(path, os.X_OK):
        pytest.fail(f"atomd not found at {path!r}: build it and/or set ATOM_GYM_ATOMD", pytrace=False)
    return path


@pytest.fixture(scope="session")
def server():
    """A LocalServer (attributes address, port, process) shared by the whole session."""
    local = LocalServer(atomd_path(), ["--workers", "2"])
    local.start()
    yield local
    status = local.stop(STOP_GRACE_S)
    assert status == 0, f"atomd exited with {status} on SIGTERM"


@pytest.fixture(scope="session")
def address(server):
    return server.address


@pytest.fixture
def env(address):
    from atom_gym import AtomEnv
    e = AtomEnv(address, "exchange")
    yield e
    e.close()


@pytest.fixture(scope="session")
def scenario_dir():
    return REPO_ROOT / "env" / "scenarios"
