"""One gRPC channel to atomd and the rules every call follows.

* Deadlines on every call: each unary call gets ``timeout`` seconds; on a stream every round
  trip (request sent -> its response received) gets ``timeout``.
* Errors: a failed call raises the :mod:`atom_gym.errors` class of its status code with the
  server's message.
* Authentication: ``token`` is sent as ``authorization: Bearer <token>`` on every call.
* TLS: ``tls=True`` (the system's roots) or a :class:`TlsOptions` (CA bundle, client
  certificate for mutual TLS, server-name override).

A :class:`Connection` may be shared by several clients (``AtomEnv``, ``PredictorClient``,
``PlannerClient``); each of them also accepts an address and then makes its own.
"""

import dataclasses
import os
import threading
import time

import grpc

from atom_gym import _proto
from atom_gym import errors

DEFAULT_ADDRESS = "127.0.0.1:50051"
DEFAULT_TIMEOUT = 30.0


def _pem(value, what):
    """bytes are PEM contents, str / PathLike a file holding them, None nothing."""
    if value is None:
        return None
    if isinstance(value, (bytes, bytearray)):
        return bytes(value)
    if isinstance(value, (str, os.PathLike)):
        try:
            with open(value, "rb") as f:
                return f.read()
        except OSError as e:
            raise ValueError(f"{what}: cannot read {os.fspath(value)!r}: {e.strerror}") from None
    raise TypeError(f"{what}: expected bytes (PEM) or a path, got {type(value).__name__}")


@dataclasses.dataclass
class TlsOptions:
    """TLS settings. Each PEM field is bytes (the contents) or a path to a file.

    Attributes:
        root_certificates: CA bundle to verify the server with; None = the system's roots.
        certificate_chain: client certificate (mutual TLS), together with private_key.
        private_key: the client certificate's key.
        server_name: expected name in the server's certificate if it differs from the
            address's host (e.g. "localhost" when connecting to 127.0.0.1).
    """
    root_certificates: object = None
    certificate_chain: object = None
    private_key: object = None
    server_name: str = None


class Connection:
    """A channel to atomd with deadlines, a bearer token and optional TLS.

    Args:
        address: "host:port" of atomd.
        token: bearer token (str), or None.
        tls: False / None for plaintext, True for TLS with the system's roots, or TlsOptions.
        timeout: deadline of each call (seconds, > 0).
        max_message_bytes: largest message sent or received.
        wait_for_ready: True: a call waits (within its deadline) for an unreachable server
            instead of failing at once with UNAVAILABLE.
        retries: how often call_retrying() repeats a call that failed with UNAVAILABLE or
            DEADLINE_EXCEEDED (>= 0); only for calls made safe to repeat (CreateEnv with a
            request_id, Step with an expected_step).
    """

    def __init__(self, address=DEFAULT_ADDRESS, *, token=None, tls=False, timeout=DEFAULT_TIMEOUT,
                 max_message_bytes=64 << 20, wait_for_ready=False, retries=3):
        if not isinstance(address, str) or not address:
            raise ValueError(f"address: expected 'host:port', got {address!r}")
        timeout = float(timeout)
        if not timeout > 0 or timeout == float("inf"):
            raise ValueError(f"timeout: must be finite and > 0 seconds, got {timeout}")
        if token is not None and (not isinstance(token, str) or not token.strip()):
            raise ValueError("token: must be a non-empty string or None")
        if token is not None and any(c in token.strip() for c in "\r\n"):
            raise ValueError("token: must be one line")
        if isinstance(retries, bool) or not isinstance(retries, int) or not 0 <= retries <= 100:
            raise ValueError(f"retries: expected an int in [0, 100], got {retries!r}")
        self.address = address
        self.timeout = timeout
        self.retries = retries
        self.wait_for_ready = bool(wait_for_ready)
        self._metadata = (("authorization", f"Bearer {token.strip()}"),) if token else ()
        options = [("grpc.max_send_message_length", int(max_message_bytes)),
                   ("grpc.max_receive_message_length", int(max_message_bytes))]
        if tls is True:
            tls = TlsOptions()
        if tls:
            if not isinstance(tls, TlsOptions):
                raise TypeError("tls: expected a bool or atom_gym.TlsOptions")
            chain = _pem(tls.certificate_chain, "tls.certificate_chain")
            key = _pem(tls.private_key, "tls.private_key")
            if (chain is None) != (key is None):
                raise ValueError("tls: certificate_chain and private_key go together")
            credentials = grpc.ssl_channel_credentials(
                root_certificates=_pem(tls.root_certificates, "tls.root_certificates"),
                private_key=key, certificate_chain=chain)
            if tls.server_name:
                options.append(("grpc.ssl_target_name_override", tls.server_name))
            self.channel = grpc.secure_channel(address, credentials, options=options)
        else:
            self.channel = grpc.insecure_channel(address, options=options)
        self.tls = bool(tls)
        self._closed = False
        self._lock = threading.Lock()
        self.env = _proto.env_pb2_grpc.EnvServiceStub(self.channel)
        self.predictor = _proto.predictor_pb2_grpc.PredictorServiceStub(self.channel)
        self.planner = _proto.planner_pb2_grpc.PlannerServiceStub(self.channel)
        self.health_stub = _proto.health_pb2_grpc.HealthStub(self.channel)

    @property
    def metadata(self):
        return self._metadata

    def call(self, method, rpc, request, timeout=None):
        """Calls the unary ``rpc`` with the deadline and metadata; raises AtomError."""
        try:
            return rpc(request, timeout=self.timeout if timeout is None else timeout,
                       metadata=self._metadata, wait_for_ready=self.wait_for_ready)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e, method) from None

    def call_retrying(self, method, rpc, request, timeout=None):
        """call(), repeated up to ``retries`` times (backoff 50 ms, doubling) while it fails
        with UNAVAILABLE or DEADLINE_EXCEEDED. Only for requests the server answers at most
        once (a request_id or expected_step): a repeat may reach a server that already did it."""
        delay = 0.05
        for attempt in range(self.retries + 1):
            try:
                return self.call(method, rpc, request, timeout)
            except (errors.UnavailableError, errors.DeadlineExceededError):
                if attempt == self.retries:
                    raise
            time.sleep(delay)
            delay = min(2 * delay, 2.0)

    def health(self, service="", timeout=None):
        """grpc.health.v1 Check: "SERVING", "NOT_SERVING", ... (raises AtomError)."""
        response = self.call("grpc.health.v1.Health/Check", self.health_stub.Check,
                             _proto.health_pb2.HealthCheckRequest(service=service), timeout)
        return _proto.health_pb2.HealthCheckResponse.ServingStatus.Name(response.status)

    def close(self):
        """Closes the channel. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self.channel.close()

    @property
    def closed(self):
        return self._closed

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return f"Connection({self.address!r}, tls={self.tls})"


def resolve(target, *, token=None, tls=False, timeout=DEFAULT_TIMEOUT):
    """(connection, owned): a Connection as given, or a new one (owned) for an address."""
    if isinstance(target, Connection):
        return target, False
    return Connection(target, token=token, tls=tls, timeout=timeout), True


class ServiceClient:
    """What every service client shares: its Connection (given, or made for an address and then
    owned), ``close()`` (closes the channel only if owned; idempotent) and ``with`` support."""

    def __init__(self, address=DEFAULT_ADDRESS, *, token=None, tls=False, timeout=DEFAULT_TIMEOUT):
        self._conn, self._owns_conn = resolve(address, token=token, tls=tls, timeout=timeout)

    @property
    def connection(self):
        return self._conn

    def close(self):
        """Closes the channel if this client made it. Idempotent."""
        if self._owns_conn:
            self._conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
