"""Safe retries: AtomEnv repeats a CreateEnv or Step whose reply was lost, and the server
answers the repeat without creating or stepping twice (request_id, expected_step).

A client interceptor lets each call reach the server and then reports UNAVAILABLE to the
caller for the first reply of the chosen method: exactly what a dropped connection after the
server's work looks like.
"""

import grpc
import numpy as np

import atom_gym
from atom_gym import _proto
from atom_gym.connection import Connection
from atom_gym.local_server import LocalServer
from conftest import STOP_GRACE_S, atomd_path


class _LoseFirstReplies(grpc.UnaryUnaryClientInterceptor):
    def __init__(self, method, count=1):
        self.method = method
        self.remaining = count
        self.calls = 0

    def intercept_unary_unary(self, continuation, details, request):
        outcome = continuation(details, request)
        if details.method.endswith(self.method):
            self.calls += 1
            if self.remaining > 0:
                outcome.result()  # the server did the work
                self.remaining -= 1
                raise _LostReply()
        return outcome


class _LostReply(grpc.RpcError, grpc.Call):
    def code(self):
        return grpc.StatusCode.UNAVAILABLE

    def details(self):
        return "the test dropped this reply"

    def initial_metadata(self):
        return ()

    def trailing_metadata(self):
        return ()

    def time_remaining(self):
        return None

    def cancel(self):
        return False

    def is_active(self):
        return False

    def add_callback(self, callback):
        return False


def _connection(address, interceptor):
    conn = Connection(address, timeout=20)
    conn.channel = grpc.intercept_channel(conn.channel, interceptor)
    conn.env = _proto.env_pb2_grpc.EnvServiceStub(conn.channel)
    return conn


def test_a_step_whose_reply_was_lost_is_retried_and_applied_once(address):
    lose = _LoseFirstReplies("/Step", count=1)
    with _connection(address, lose) as conn:
        reference = atom_gym.AtomEnv(address, "exchange")
        env = atom_gym.AtomEnv(conn, "exchange")
        try:
            expected, _ = reference.reset(seed=3)
            obs, _ = env.reset(seed=3)
            np.testing.assert_array_equal(obs, expected)
            action = np.array([0.4, 0.1], dtype=np.float32)
            for _ in range(3):
                expected = reference.step(action)[0]
                obs = env.step(action)[0]
                np.testing.assert_array_equal(obs, expected)  # not one step ahead
            assert lose.calls == 4  # the lost reply's step was sent twice
        finally:
            env.close()
            reference.close()


def test_a_create_whose_reply_was_lost_returns_the_same_env():
    # With room for one env, a retry that created a second env would be RESOURCE_EXHAUSTED.
    local = LocalServer(atomd_path(), ["--workers", "2", "--max-envs", "1"])
    local.start()
    try:
        lose = _LoseFirstReplies("/CreateEnv", count=1)
        with _connection(local.address, lose) as conn:
            env = atom_gym.AtomEnv(conn, "corridor")
            assert lose.calls == 2
            env.reset(seed=0)
            env.close()
            # The one env is closed: its slot is free again.
            atom_gym.AtomEnv(conn, "corridor").close()
    finally:
        assert local.stop(STOP_GRACE_S) == 0
