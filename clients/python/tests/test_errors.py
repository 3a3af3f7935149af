"""Error mapping: every failure is an AtomError subclass carrying the server's message."""

import socket

import grpc
import numpy as np
import pytest

import atom_gym
from atom_gym import errors
from atom_gym.connection import Connection
from atom_gym.local_server import LocalServer
from conftest import STOP_GRACE_S, atomd_path


def test_bad_action_raises_the_servers_invalid_argument(env):
    env.reset(seed=0)
    with pytest.raises(atom_gym.InvalidArgumentError) as info:
        env.step([0.1, 0.2, 0.3])
    e = info.value
    assert isinstance(e, ValueError) and isinstance(e, atom_gym.AtomError)
    assert e.code == grpc.StatusCode.INVALID_ARGUMENT
    assert e.method == "EnvService/Step"
    assert "action" in e.details and "3 values" in e.details  # the server's own words
    assert str(e) == f"EnvService/Step: {e.details}"


def test_non_finite_action(env):
    env.reset(seed=0)
    with pytest.raises(atom_gym.InvalidArgumentError, match="action"):
        env.step(np.array([np.nan, 0.0], dtype=np.float32))
    with pytest.raises(atom_gym.InvalidArgumentError, match="not numeric"):
        env.step(["fast", "left"])


def test_step_before_reset_and_after_the_end(env):
    with pytest.raises(atom_gym.FailedPreconditionError) as info:
        env.step([0.0, 0.0])
    assert info.value.details
    env.reset(seed=0)
    while True:
        *_, terminated, truncated, _ = env.step([-1.0, 0.0])
        if terminated or truncated:
            break
    with pytest.raises(atom_gym.FailedPreconditionError):
        env.step([-1.0, 0.0])


def test_unknown_scenario_is_not_found(address):
    with pytest.raises(atom_gym.NotFoundError, match="no_such_scenario"):
        atom_gym.AtomEnv(address, "no_such_scenario")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_server_is_unavailable():
    with pytest.raises(atom_gym.UnavailableError) as info:
        # A refused connection fails at once; the generous deadline only keeps a loaded machine
        # from turning it into DEADLINE_EXCEEDED.
        atom_gym.AtomEnv(f"127.0.0.1:{_free_port()}", "exchange", timeout=20.0)
    assert isinstance(info.value, ConnectionError)


def test_deadline_exceeded(address):
    # retries=0: the default repeats a CreateEnv whose deadline passed, and a repeat can be
    # answered from the server's request_id cache within gRPC's 1 ms timer granularity.
    with Connection(address, timeout=1e-6, retries=0) as conn:
        with pytest.raises(atom_gym.DeadlineExceededError) as info:
            atom_gym.AtomEnv(conn, "exchange")
    assert isinstance(info.value, TimeoutError)


def test_error_classes_cover_the_status_codes():
    assert errors.error_class(grpc.StatusCode.RESOURCE_EXHAUSTED) is atom_gym.ResourceExhaustedError
    assert errors.error_class(grpc.StatusCode.UNAUTHENTICATED) is atom_gym.UnauthenticatedError
    assert errors.error_class(grpc.StatusCode.ABORTED) is atom_gym.AtomError
    e = errors.error_class(grpc.StatusCode.ABORTED)("why", method="X/Y", code=grpc.StatusCode.ABORTED)
    assert e.code == grpc.StatusCode.ABORTED and str(e) == "X/Y: why"


@pytest.fixture(scope="module")
def token_server(tmp_path_factory):
    token_file = tmp_path_factory.mktemp("token") / "token"
    token_file.write_text("s3cret-token\n")
    server = LocalServer(atomd_path(), ["--auth-token-file", str(token_file)], token="s3cret-token")
    server.start()
    yield server
    assert server.stop(STOP_GRACE_S) == 0


def test_token_auth(token_server):
    with pytest.raises(atom_gym.UnauthenticatedError):
        atom_gym.AtomEnv(token_server.address, "exchange")
    with pytest.raises(atom_gym.UnauthenticatedError):
        atom_gym.AtomEnv(token_server.address, "exchange", token="wrong")
    with atom_gym.AtomEnv(token_server.address, "exchange", token="s3cret-token") as env:
        env.reset(seed=0)
        env.step([0.0, 0.0])
    with atom_gym.PredictorClient(token_server.address, token="s3cret-token") as client:
        assert "atom" in client.list_predictors()
    with pytest.raises(ValueError, match="token"):
        atom_gym.Connection(token_server.address, token="two\nlines")


def test_resource_exhausted_when_the_env_limit_is_reached():
    with LocalServer(atomd_path(), ["--max-envs", "1"]) as server:
        with atom_gym.AtomEnv(server.address, "exchange"):
            with pytest.raises(atom_gym.ResourceExhaustedError) as info:
                atom_gym.AtomEnv(server.address, "exchange")
            assert info.value.details
