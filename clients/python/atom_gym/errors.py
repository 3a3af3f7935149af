"""Exceptions of atom_gym: one class per gRPC status code, carrying the server's message.

Every failed call raises a subclass of :class:`AtomError`; ``str(error)`` is
``"<Service>/<Method>: <server's message>"`` (the server names the field and the reason, e.g.
``"EnvService/Step: action: expected 2 values, got 3"``). The subclasses also derive from the
closest built-in exception, so ``except ValueError`` catches an ``INVALID_ARGUMENT``.
"""

import grpc


class AtomError(Exception):
    """A call to atomd failed.

    Attributes:
        code: the :class:`grpc.StatusCode`.
        details: the server's message as sent (empty if it sent none).
        method: ``"<Service>/<Method>"`` of the failed call.
    """

    code = grpc.StatusCode.UNKNOWN

    def __init__(self, details, method="", code=None):
        self.details = details
        self.method = method
        if code is not None:
            self.code = code
        prefix = f"{method}: " if method else ""
        super().__init__(f"{prefix}{details}" if details else f"{prefix}{self.code.name}")


class InvalidArgumentError(AtomError, ValueError):
    """INVALID_ARGUMENT: the request is malformed (the message names the field)."""
    code = grpc.StatusCode.INVALID_ARGUMENT


class NotFoundError(AtomError, LookupError):
    """NOT_FOUND: an unknown env / session id or scenario name."""
    code = grpc.StatusCode.NOT_FOUND


class FailedPreconditionError(AtomError, RuntimeError):
    """FAILED_PRECONDITION: e.g. step() before reset() or after the episode ended."""
    code = grpc.StatusCode.FAILED_PRECONDITION


class ResourceExhaustedError(AtomError, RuntimeError):
    """RESOURCE_EXHAUSTED: a server limit (envs, sessions, queue, sizes) was hit."""
    code = grpc.StatusCode.RESOURCE_EXHAUSTED


class UnauthenticatedError(AtomError, PermissionError):
    """UNAUTHENTICATED: missing or wrong bearer token."""
    code = grpc.StatusCode.UNAUTHENTICATED


class PermissionDeniedError(AtomError, PermissionError):
    """PERMISSION_DENIED."""
    code = grpc.StatusCode.PERMISSION_DENIED


class UnavailableError(AtomError, ConnectionError):
    """UNAVAILABLE: the server cannot be reached (or is shutting down)."""
    code = grpc.StatusCode.UNAVAILABLE


class DeadlineExceededError(AtomError, TimeoutError):
    """DEADLINE_EXCEEDED: the call did not finish within its timeout."""
    code = grpc.StatusCode.DEADLINE_EXCEEDED


class CancelledError(AtomError):
    """CANCELLED."""
    code = grpc.StatusCode.CANCELLED


class InternalError(AtomError, RuntimeError):
    """INTERNAL, DATA_LOSS, UNKNOWN and the other server-side failures."""
    code = grpc.StatusCode.INTERNAL


class UnimplementedError(AtomError, NotImplementedError):
    """UNIMPLEMENTED: the server does not offer this call."""
    code = grpc.StatusCode.UNIMPLEMENTED


_BY_CODE = {cls.code: cls for cls in (
    InvalidArgumentError, NotFoundError, FailedPreconditionError, ResourceExhaustedError,
    UnauthenticatedError, PermissionDeniedError, UnavailableError, DeadlineExceededError,
    CancelledError, InternalError, UnimplementedError)}


def error_class(code):
    """The AtomError subclass of a grpc.StatusCode (AtomError itself for unmapped codes)."""
    return _BY_CODE.get(code, AtomError)


def from_rpc_error(error, method):
    """Converts a grpc.RpcError of a call to ``method`` into the matching AtomError."""
    code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
    details = error.details() if hasattr(error, "details") else str(error)
    if code is None:
        code = grpc.StatusCode.UNKNOWN
    return error_class(code)(details or "", method=method, code=code)
