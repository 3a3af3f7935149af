"""AtomVectorEnv: N environments of one scenario stepped as one batch (Gymnasium's VectorEnv).

The server steps the batch (EnvService CreateVectorEnv / VectorReset / VectorStep[Stream],
env/vector_env.h); every array travels as one little-endian buffer that is decoded here with
``np.frombuffer`` — no Python work per environment or per element.

Interface (Gymnasium 1.x ``VectorEnv``)::

    with AtomVectorEnv("127.0.0.1:50051", "exchange", num_envs=64) as envs:
        obs, infos = envs.reset(seed=0)                  # obs [N, D] float32
        obs, rewards, terminations, truncations, infos = envs.step(actions)   # actions [N, 2]

* ``num_envs``; ``single_observation_space`` (Box [D] float32), ``single_action_space``
  (Box [2] float32, ±robot_max_speed as the server states it, rounded to float32);
  ``observation_space`` / ``action_space`` the batched Boxes [N, D] / [N, 2].
* ``step`` returns ``rewards`` float64 [N], ``terminations`` / ``truncations`` bool [N].
  ``actions``: any array-like of shape [N, 2] (vx, vy in m/s per env), float32 or float64,
  finite; sent as one float32/float64 tensor (other dtypes are converted to float64).
* ``reset(seed=s)``: env i is seeded with s + i and its rounds restart at round 0 (as
  ``AtomEnv.reset(seed=s + i)``); ``seed`` may also be the list [s, s + 1, ...].
  ``reset()`` continues every env's generator and starts every env's next round; the very
  first reset without a seed uses the constructor's ``seed`` (default 0): env i gets seed + i.
  ``options={"round": r}`` / ``{"restart": True}`` apply to every env.
* Infos are Gymnasium's dict of arrays, each key with its ``"_key"`` mask (bool [N]):

  ==================  =============  ==================================================
  key                 dtype [N]      meaning
  ==================  =============  ==================================================
  ``round``           int32          the observation's round (0-based)
  ``step``            int32          the observation's step within the round
  ``collisions``      int32          robot–human collisions begun in this step
  ``reached_goal``    bool           the robot reached its goal in this step
  ``autoreset``       bool           env i was reset by this call (the autoreset)
  ==================  =============  ==================================================

  The masks of these keys are all True (every env reports them in every call).

Autoreset (``autoreset_mode``, ``metadata["autoreset_mode"]``):

* ``"next_step"`` (default, Gymnasium's NEXT_STEP): an env whose episode ended in step t
  is reset by step t+1, whose action for it is ignored; that step returns the reset
  observation with reward 0, both flags False and ``infos["autoreset"][i]`` True.
* ``"same_step"`` (Gymnasium's SAME_STEP): the env is reset in the step that ended it; that
  step returns the *reset* observation with the ended step's reward and flags, and the info
  arrays describe the new episode. Exactly as Gymnasium's SyncVectorEnv, and only in a step
  where at least one env ended, infos also hold
  ``"final_obs"`` — an object array [N]: the ended episode's last observation (float32 [D])
  where env i ended, None elsewhere; ``"_final_obs"`` — bool [N], True where env i ended;
  ``"final_info"`` — a dict with ``round``, ``step``, ``collisions``, ``reached_goal`` of
  the ended step (zero where no env ended) and their ``"_key"`` masks (True where ended);
  ``"_final_info"`` — the same bool [N] mask.

Prediction-augmented observations (``predictor="cv"`` / ``"sf"`` / ``"atom"`` /
``"game_static"``, ``prediction_horizon=H``): every env has its own predictor, and each
row ends with, for every human h in scenario order (the robot skipped) and k = 1..H, the
predicted (px, py) of h at knot k: D = 3 + 8·M + 2·H·(M−1). ``prediction_layout`` (a
:class:`PredictionLayout`) gives the predictor, H, the humans' agent indices and the block's
offset; ``prediction_layout.predictions(obs)`` views the block as [N, humans, H, 2].

Several servers. ``address`` may name several atomd servers (a list, or "h1:p1,h2:p2";
:func:`replica_addresses` lists the replicas behind a Kubernetes headless Service): the batch
is split into contiguous parts (``split`` sizes, default as even as possible), part p at
offset o is a server-side vector env whose env j is env o + j of the batch, seeded with
seed + o + j. Results are therefore independent of the split. The parts are stepped
concurrently (one request in flight per part), so the servers run in parallel. With more
than one part, actions are checked for finiteness here (a refused part would leave the
others advanced). If a server fails in the middle of a step (unreachable, deadline), the
other parts may have advanced: the exception names the failure, and ``reset()`` brings the
batch back in step.

Transport: ``transport="stream"`` (default) keeps one VectorStepStream per part, request and
response in lockstep; ``"unary"`` sends one VectorStep call per step. Each round trip has the
connection's ``timeout``.

Errors are :mod:`atom_gym.errors` classes: a wrong action shape or a NaN/Inf action raises
:class:`~atom_gym.errors.InvalidArgumentError` and no env advances; ``step()`` before
``reset()`` FailedPreconditionError.
"""

import dataclasses
import queue
import socket
import threading
import time
import weakref

import grpc
import numpy as np

from atom_gym import _proto
from atom_gym import connection as _connection
from atom_gym import errors
from atom_gym import spaces
from atom_gym.env import _check_seed, _scenario_request

try:
    import gymnasium as _gymnasium
    import gymnasium.vector as _gym_vector
except ImportError:
    _gymnasium = None
    _gym_vector = None

env_pb2 = _proto.env_pb2

_UINT64_MASK = (1 << 64) - 1
_MODES = {"next_step": env_pb2.AUTORESET_MODE_NEXT_STEP, "same_step": env_pb2.AUTORESET_MODE_SAME_STEP}
_MODE_NAMES = {v: k for k, v in _MODES.items()}
# Gymnasium's AutoresetMode values, accepted as well.
_GYM_MODE_VALUES = {"NextStep": "next_step", "SameStep": "same_step"}
_TRANSPORTS = ("stream", "unary")
_END = object()  # ends a request queue


def _gym_autoreset_mode(name):
    """gymnasium.vector.AutoresetMode for a mode name, when gymnasium has it; else the name."""
    enum = getattr(_gym_vector, "AutoresetMode", None) if _gym_vector is not None else None
    if enum is None:
        return name
    return enum.NEXT_STEP if name == "next_step" else enum.SAME_STEP


def _mode_name(mode):
    value = getattr(mode, "value", mode)  # a gymnasium AutoresetMode
    if isinstance(value, str):
        value = _GYM_MODE_VALUES.get(value, value)
        if value in _MODES:
            return value
    raise ValueError(f"autoreset_mode: expected 'next_step' or 'same_step', got {mode!r}")


class _FallbackVectorEnv:
    """The part of gymnasium.vector.VectorEnv that AtomVectorEnv relies on (no gymnasium)."""

    metadata = {}
    spec = None
    render_mode = None
    closed = False
    _np_random = None
    _np_random_seed = None

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._np_random = np.random.default_rng(seed)
            self._np_random_seed = seed

    @property
    def np_random(self):
        """The vector env's numpy Generator (seeded by reset(seed=...))."""
        if self._np_random is None:
            seed_seq = np.random.SeedSequence()
            self._np_random = np.random.Generator(np.random.PCG64(seed_seq))
            self._np_random_seed = seed_seq.entropy
        return self._np_random

    @np_random.setter
    def np_random(self, value):
        self._np_random = value
        self._np_random_seed = -1

    @property
    def np_random_seed(self):
        if self._np_random_seed is None:
            _ = self.np_random
        return self._np_random_seed

    @property
    def unwrapped(self):
        return self

    def render(self):
        raise NotImplementedError(f"{self} render function is not implemented.")


_VectorEnvBase = _gym_vector.VectorEnv if _gym_vector is not None else _FallbackVectorEnv


def _box(low, high, dtype):
    """A Box (gymnasium's when available) of these bounds."""
    if spaces.GYMNASIUM_AVAILABLE:
        from gymnasium import spaces as gym_spaces
        return gym_spaces.Box(low=low, high=high, shape=low.shape, dtype=dtype)
    return spaces.Box(low, high, shape=low.shape, dtype=dtype)


def _batch_box(space, n):
    repeats = (n,) + (1,) * len(space.shape)
    return _box(np.tile(np.asarray(space.low), repeats), np.tile(np.asarray(space.high), repeats), space.dtype)


@dataclasses.dataclass(frozen=True)
class PredictionLayout:
    """Where the prediction block lies in an observation row (CreateVectorEnvResponse).

    Attributes:
        predictor: the predictor kind ("cv", "sf", "atom", "game_static").
        horizon: H, predicted knots 1..H per human.
        agents: the predicted humans' agent indices, in block order.
        offset: index of the block's first value in a row (3 + 8·M).
        size: values in the block, 2·H·len(agents).
    """
    predictor: str
    horizon: int
    agents: tuple
    offset: int

    @property
    def size(self):
        return 2 * self.horizon * len(self.agents)

    def predictions(self, observations):
        """The block of observations [..., D] as a view [..., len(agents), H, 2] (px, py)."""
        obs = np.asarray(observations)
        block = obs[..., self.offset:self.offset + self.size]
        return block.reshape(obs.shape[:-1] + (len(self.agents), self.horizon, 2))


def replica_addresses(service, port=None):
    """Every address a host name resolves to, as sorted "ip:port" strings — the replicas of a
    Kubernetes Deployment behind a headless Service (``"atomd-headless:50051"``).

    service: "host:port", or a host with ``port``."""
    if port is None:
        host, sep, port = str(service).rpartition(":")
        if not sep or not host:
            raise ValueError(f"service: expected 'host:port', got {service!r}")
    else:
        host = str(service)
    host = host.strip("[]")
    try:
        infos = socket.getaddrinfo(host, int(port), type=socket.SOCK_STREAM)
    except socket.gaierror as e:
        raise errors.UnavailableError(f"cannot resolve {host!r}: {e}", method="replica_addresses") from None
    ips = sorted({info[4][0] for info in infos})
    return [f"[{ip}]:{port}" if ":" in ip else f"{ip}:{port}" for ip in ips]


def _addresses(address):
    """A list of str / Connection from the address argument."""
    if isinstance(address, (str, _connection.Connection)):
        items = [address]
    else:
        try:
            items = list(address)
        except TypeError:
            raise TypeError(f"address: expected 'host:port', a Connection or a list of them, got "
                            f"{type(address).__name__}") from None
    out = []
    for item in items:
        if isinstance(item, str):
            out.extend(a.strip() for a in item.split(",") if a.strip())
        elif isinstance(item, _connection.Connection):
            out.append(item)
        else:
            raise TypeError(f"address: expected 'host:port' or a Connection, got {type(item).__name__}")
    if not out:
        raise ValueError("address: no server given")
    return out


def _split_sizes(num_envs, parts, split):
    if split is None:
        base, extra = divmod(num_envs, parts)
        return [base + (1 if p < extra else 0) for p in range(parts)]
    sizes = list(split)
    if len(sizes) != parts:
        raise ValueError(f"split: {len(sizes)} sizes for {parts} addresses")
    for s in sizes:
        if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0:
            raise ValueError(f"split: sizes must be ints >= 0, got {sizes}")
    if sum(sizes) != num_envs:
        raise ValueError(f"split: sizes {sizes} add up to {sum(sizes)}, not num_envs={num_envs}")
    return [int(s) for s in sizes]


_NP_DTYPES = {
    env_pb2.DTYPE_FLOAT32: np.dtype("<f4"),
    env_pb2.DTYPE_FLOAT64: np.dtype("<f8"),
    env_pb2.DTYPE_UINT8: np.dtype("u1"),
    env_pb2.DTYPE_INT32: np.dtype("<i4"),
}
_BOOL = np.dtype(np.bool_)


def _array(tensor, dtype_code, m, d, field, method, as_dtype=None):
    """The Tensor's data as a read-only array [m] (or [m, d] when d), without copying."""
    if tensor.dtype != dtype_code:
        raise errors.InternalError(f"batch.{field}: dtype {tensor.dtype}, expected {dtype_code}", method=method)
    try:
        a = np.frombuffer(tensor.data, dtype=as_dtype or _NP_DTYPES[dtype_code])
        if d:
            return a.reshape(m, d)
        if a.shape[0] == m:
            return a
    except ValueError:
        pass
    raise errors.InternalError(f"batch.{field}: {len(tensor.data)} bytes for {m} envs", method=method)


_F32, _F64, _U8, _I32 = env_pb2.DTYPE_FLOAT32, env_pb2.DTYPE_FLOAT64, env_pb2.DTYPE_UINT8, env_pb2.DTYPE_INT32
# (field, dtype code, numpy dtype to view as, is it a row of D values)
_FIELDS = (("observations", _F32, None, True), ("rewards", _F64, None, False),
           ("terminated", _U8, _BOOL, False), ("truncated", _U8, _BOOL, False),
           ("round", _I32, None, False), ("step", _I32, None, False), ("collisions", _I32, None, False),
           ("reached_goal", _U8, _BOOL, False), ("autoreset", _U8, _BOOL, False))
_FINAL_FIELDS = (("final_observations", _F32, None, True), ("final_round", _I32, None, False),
                 ("final_step", _I32, None, False), ("final_collisions", _I32, None, False),
                 ("final_reached_goal", _U8, _BOOL, False))


def _decode(b, m, d, same_step, method):
    """{field: array} of one part's VectorBatch (views of its buffers)."""
    if b.num_envs != m:
        raise errors.InternalError(f"batch.num_envs {b.num_envs}, expected {m}", method=method)
    arrays = {name: _array(getattr(b, name), code, m, d if row else 0, name, method, view)
              for name, code, view, row in _FIELDS}
    if same_step:
        ended = _array(b.final_valid, _U8, m, 0, "final_valid", method, _BOOL) if b.HasField("final_valid") \
            else np.zeros(m, dtype=np.bool_)
        arrays["final_valid"] = ended
        any_ended = ended.any()
        for name, code, view, row in _FINAL_FIELDS:
            if any_ended:
                arrays[name] = _array(getattr(b, name), code, m, d if row else 0, name, method, view)
            else:  # not read: no env of this part ended
                arrays[name] = np.zeros((m, d) if row else (m,), dtype=view or _NP_DTYPES[code])
    return arrays


_INFO_KEYS = ("round", "step", "collisions", "reached_goal", "autoreset")
_FINAL_INFO_KEYS = ("round", "step", "collisions", "reached_goal")


class _Part:
    """One server-side vector env: envs offset .. offset + num_envs - 1 of the batch."""

    def __init__(self, conn, owns_conn, offset, num_envs):
        self.conn = conn
        self.owns_conn = owns_conn
        self.offset = offset
        self.num_envs = num_envs
        self.env_id = ""
        self.requests = None  # the open VectorStepStream's request queue
        self.call = None      # ... and its response iterator
        self.sent_at = None   # monotonic time of the request whose response was not read yet
        self.timed_out = False

    def open_stream(self):
        self.requests = queue.SimpleQueue()
        self.call = self.conn.env.VectorStepStream(iter(self.requests.get, _END), metadata=self.conn.metadata)
        self.sent_at = None

    def send(self, request):
        self.timed_out = False
        self.sent_at = time.monotonic()
        self.requests.put(request)

    def drop_stream(self, drain=False):
        """Ends the stream (half-close; drained when asked) and forgets it."""
        if self.call is None:
            return
        call, self.call = self.call, None
        self.requests.put(_END)
        self.requests = None
        if drain and self.sent_at is None:  # let the server end the stream (bounded wait)
            try:
                call.exception(timeout=min(self.conn.timeout, 5.0))
            except (grpc.FutureTimeoutError, grpc.FutureCancelledError):
                pass
        call.cancel()
        self.sent_at = None


class AtomVectorEnv(_VectorEnvBase):
    """N remote AToM Gym environments stepped as one batch, with Gymnasium's VectorEnv API.

    Args:
        address: "host:port" of atomd, a :class:`atom_gym.Connection`, or several of them (a
            list, or a comma-separated str): the batch is then split over those servers.
        scenario: a built-in scenario name, a ``.textproto`` path or an atom.v1.Scenario.
        num_envs: N, 1..the servers' --max-vector-envs (per part).
        scenario_text: an inline scenario in protobuf text format (instead of ``scenario``).
        autoreset_mode: "next_step" (default) or "same_step" (or gymnasium's AutoresetMode).
        predictor: None, or a predictor kind ("cv", "sf", "atom", "game_static") whose
            predictions are appended to each observation row (see the module docs).
        prediction_horizon: H (1..200) with a predictor.
        seed: seed of the first reset that carries none (env i: seed + i); default 0.
        threads: threads stepping each part on its server (0 = the server's default, 1);
            results do not depend on it.
        transport: "stream" (VectorStepStream, default) or "unary" (VectorStep calls).
        split: sizes of the parts, one per address (default: as even as possible).
        copy: True (default): returned arrays are fresh and writable; False: read-only views
            of the received buffers where possible (one copy less).
        token, tls, timeout: as for :class:`atom_gym.Connection` (timeout: every call and
            every stream round trip, s).
        client_label: shown in the servers' logs.
    """

    def __init__(self, address=_connection.DEFAULT_ADDRESS, scenario="exchange", num_envs=1, *,
                 scenario_text=None, autoreset_mode="next_step", predictor=None, prediction_horizon=0,
                 seed=None, threads=0, transport="stream", split=None, copy=True, token=None, tls=False,
                 timeout=_connection.DEFAULT_TIMEOUT, client_label="atom_gym"):
        self.closed = True
        self._parts = []
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs: expected an int >= 1, got {num_envs!r}")
        if transport not in _TRANSPORTS:
            raise ValueError(f"transport: expected 'stream' or 'unary', got {transport!r}")
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 0:
            raise ValueError(f"threads: expected an int >= 0, got {threads!r}")
        mode = _mode_name(autoreset_mode)
        if predictor is None:
            predictor = ""
        if not isinstance(predictor, str):
            raise TypeError(f"predictor: expected a str or None, got {type(predictor).__name__}")
        if isinstance(prediction_horizon, bool) or not isinstance(prediction_horizon, (int, np.integer)) \
                or prediction_horizon < 0:
            raise ValueError(f"prediction_horizon: expected an int >= 0, got {prediction_horizon!r}")
        self._default_seed = 0 if seed is None else _check_seed(seed)
        addresses = _addresses(address)
        sizes = _split_sizes(int(num_envs), len(addresses), split)

        self.num_envs = int(num_envs)
        self.autoreset_mode = mode
        self.transport = transport
        self.copy = bool(copy)
        self._reset_once = False
        self._watch = None  # the stream watchdog thread
        self._watch_stop = threading.Event()
        self.prediction_failures = 0

        request = env_pb2.CreateVectorEnvRequest(
            autoreset_mode=_MODES[mode], threads=int(threads), predictor=predictor,
            prediction_horizon=int(prediction_horizon), client_label=str(client_label))
        _scenario_request(scenario, scenario_text, request)
        try:
            offset = 0
            for target, size in zip(addresses, sizes):
                if size == 0:
                    continue
                conn, owns = _connection.resolve(target, token=token, tls=tls, timeout=timeout)
                part = _Part(conn, owns, offset, size)
                self._parts.append(part)
                request.num_envs = size
                request.seed = (self._default_seed + offset) & _UINT64_MASK
                response = conn.call("EnvService/CreateVectorEnv", conn.env.CreateVectorEnv, request)
                part.env_id = response.vector_env_id
                if offset == 0:
                    first = response
                elif response.single_observation_space != first.single_observation_space or \
                        response.spec.action_space != first.spec.action_space:
                    raise errors.FailedPreconditionError(
                        f"the server at {conn.address} describes another env than {self._parts[0].conn.address} "
                        "(different versions?)", method="EnvService/CreateVectorEnv")
                offset += size
        except BaseException:
            self._close_parts()
            raise
        self.closed = False
        self._spec = first.spec
        self.single_observation_space = spaces.box_from_proto(first.single_observation_space,
                                                              "single_observation_space")
        self.single_action_space = spaces.box_from_proto(first.spec.action_space, "action_space")
        self.observation_space = _batch_box(self.single_observation_space, self.num_envs)
        self.action_space = _batch_box(self.single_action_space, self.num_envs)
        self.observation_size = int(self.single_observation_space.shape[0])
        if first.HasField("prediction_layout"):
            pl = first.prediction_layout
            self.prediction_layout = PredictionLayout(pl.predictor, int(pl.horizon), tuple(int(a) for a in pl.agents),
                                                      int(pl.offset))
        else:
            self.prediction_layout = None
        self.metadata = {"autoreset_mode": _gym_autoreset_mode(mode), "render_modes": []}

    # ---- description --------------------------------------------------------------------

    @property
    def env_spec(self):
        """The atom.v1.EnvSpec of one sub-env (its observation_space is the base observation)."""
        return self._spec

    @property
    def dt(self):
        return self._spec.dt

    @property
    def num_agents(self):
        return len(self._spec.agents)

    @property
    def robot_index(self):
        return self._spec.robot

    @property
    def parts(self):
        """[(address, offset, num_envs, vector_env_id)] per server-side part."""
        return [(p.conn.address, p.offset, p.num_envs, p.env_id) for p in self._parts]

    # ---- Gymnasium API ------------------------------------------------------------------

    def reset(self, *, seed=None, options=None):
        """Resets every env; returns (observations [N, D], infos). See the module docs."""
        self._check_open("reset")
        seed = self._base_seed(seed)
        reset_options = self._reset_options(options)
        if seed is None and not self._reset_once:
            base = self._default_seed  # the first reset: explicit seeds, so every part agrees
        else:
            base = seed
        if base is not None and not reset_options.HasField("round"):
            reset_options.restart = True
        requests = []
        for part in self._parts:
            request = env_pb2.VectorResetRequest(vector_env_id=part.env_id)
            request.options.CopyFrom(reset_options)
            if base is not None:
                request.seed = (base + part.offset) & _UINT64_MASK
            requests.append(request)
        if seed is not None:
            super().reset(seed=seed)
        responses = self._unary("VectorReset", requests)
        self._reset_once = True
        return self._result(responses, reset=True)

    def step(self, actions):
        """One step of every env; returns (observations, rewards, terminations, truncations,
        infos) with leading dimension N."""
        self._check_open("step")
        data, code = self._actions(actions)
        requests = []
        row = 2 * data.itemsize
        buffer = data.tobytes() if len(self._parts) > 1 else None
        for part in self._parts:
            request = env_pb2.VectorStepRequest(vector_env_id=part.env_id)
            t = request.actions
            t.dtype = code
            t.shape.extend((part.num_envs, 2))
            t.data = buffer[part.offset * row:(part.offset + part.num_envs) * row] if buffer is not None \
                else data.tobytes()
            requests.append(request)
        if self.transport == "stream":
            responses = self._stream(requests)
        else:
            responses = self._unary("VectorStep", requests)
        return self._result(responses, reset=False)

    def close(self, **kwargs):
        """Ends the streams, frees the server-side vector envs and the channels this env made.
        Idempotent."""
        if self.closed:
            return
        self.closed = True
        self._close_parts()

    def close_extras(self, **kwargs):
        self._close_parts()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown: nothing to report to
            pass

    def __repr__(self):
        spec = getattr(self, "_spec", None)
        name = spec.scenario if spec is not None else "?"
        return f"AtomVectorEnv({name}, num_envs={self.num_envs}, parts={len(self._parts)})"

    # ---- helpers ------------------------------------------------------------------------

    def _check_open(self, what):
        if self.closed:
            raise errors.FailedPreconditionError(f"{what}() on a closed vector env", method="AtomVectorEnv")

    def _base_seed(self, seed):
        """The batch's base seed (env i: base + i) of reset(seed=...), or None."""
        if seed is None:
            return None
        if isinstance(seed, (list, tuple, np.ndarray)):
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: a list of {len(seeds)} seeds for num_envs={self.num_envs}")
            if all(s is None for s in seeds):
                return None
            base = _check_seed(seeds[0], "seed[0]")
            for i, s in enumerate(seeds):
                if s is None or _check_seed(s, f"seed[{i}]") != (base + i) & _UINT64_MASK:
                    raise ValueError("seed: the server seeds env i with seed + i; a list must be "
                                     f"[s, s + 1, ..., s + {self.num_envs - 1}] (or all None)")
            return base
        return _check_seed(seed)

    @staticmethod
    def _reset_options(options):
        reset_options = env_pb2.ResetOptions()
        if options is None:
            return reset_options
        if not isinstance(options, dict):
            raise TypeError(f"options: expected a dict or None, got {type(options).__name__}")
        if "reset_mask" in options:
            raise ValueError("options['reset_mask']: partial resets are not supported (every env is reset)")
        unknown = set(options) - {"round", "restart"}
        if unknown:
            raise ValueError(f"options: unknown keys {sorted(unknown)} (known: 'round', 'restart')")
        r = options.get("round")
        if r is not None:
            if isinstance(r, bool) or not isinstance(r, (int, np.integer)) or r < 0:
                raise ValueError(f"options['round']: expected an int >= 0, got {r!r}")
            reset_options.round = int(r)
        if options.get("restart", False):
            reset_options.restart = True
        return reset_options

    def _actions(self, actions):
        """(contiguous little-endian float32/float64 [N, 2] array, DType)."""
        a = actions if isinstance(actions, np.ndarray) else np.asarray(actions)
        if a.shape != (self.num_envs, 2):
            raise errors.InvalidArgumentError(
                f"actions: shape {a.shape}, expected ({self.num_envs}, 2) (vx, vy per env)", method="AtomVectorEnv.step")
        if a.dtype == np.float32:
            a, code = np.ascontiguousarray(a, dtype="<f4"), _F32
        else:
            try:
                a, code = np.ascontiguousarray(a, dtype="<f8"), _F64
            except (TypeError, ValueError) as e:
                raise errors.InvalidArgumentError(f"actions: not numeric ({e})", method="AtomVectorEnv.step") from None
        if len(self._parts) > 1:
            finite = np.isfinite(a)
            if not finite.all():
                k = int(np.flatnonzero(~finite.reshape(-1))[0])
                v = a.reshape(-1)[k]
                raise errors.InvalidArgumentError(
                    f"actions[{k // 2}][{k % 2}] (env {k // 2}, {'vy' if k % 2 else 'vx'}) is "
                    f"{'NaN' if np.isnan(v) else ('+Inf' if v > 0 else '-Inf')}; actions must be finite",
                    method="AtomVectorEnv.step")
        return a, code

    def _unary(self, rpc_name, requests):
        method = f"EnvService/{rpc_name}"
        if len(requests) == 1:
            part = self._parts[0]
            return [part.conn.call(method, getattr(part.conn.env, rpc_name), requests[0])]
        futures = [getattr(part.conn.env, rpc_name).future(
            request, timeout=part.conn.timeout, metadata=part.conn.metadata, wait_for_ready=part.conn.wait_for_ready)
            for part, request in zip(self._parts, requests)]
        responses, failure = [], None
        for future in futures:  # every part answers before anything is raised
            try:
                responses.append(future.result())
            except grpc.RpcError as e:
                failure = failure or errors.from_rpc_error(e, method)
        if failure is not None:
            raise failure
        return responses

    def _stream(self, requests):
        method = "EnvService/VectorStepStream"
        for part in self._parts:
            if part.sent_at is not None:  # an interrupted round trip: its response would be out of step
                part.drop_stream()
            if part.call is None:
                part.open_stream()
                self._start_watch()
        for part, request in zip(self._parts, requests):  # every server starts at once
            part.send(request)
        responses, failure = [], None
        for part in self._parts:  # every part answers before anything is raised
            try:
                responses.append(next(part.call))
                part.sent_at = None
            except (StopIteration, grpc.RpcError) as e:
                part.sent_at = None
                timed_out = part.timed_out
                part.drop_stream()
                if failure is not None:
                    continue
                if isinstance(e, StopIteration):
                    failure = errors.InternalError("the server ended the stream early", method=method)
                elif timed_out:
                    failure = errors.DeadlineExceededError(f"no response within {part.conn.timeout} s", method=method)
                else:
                    failure = errors.from_rpc_error(e, method)
        if failure is not None:
            raise failure
        return responses

    def _start_watch(self):
        if self._watch is None:
            self._watch = threading.Thread(target=_watchdog, args=(self._watch_stop, weakref.ref(self)),
                                           name="atom-vector-watchdog", daemon=True)
            self._watch.start()

    def _result(self, responses, reset):
        n, d = self.num_envs, self.observation_size
        same_step = self.autoreset_mode == "same_step" and not reset
        method = "EnvService/VectorReset" if reset else "EnvService/VectorStep"
        per_part = []
        failures = 0
        for part, response in zip(self._parts, responses):
            b = response.batch
            per_part.append(_decode(b, part.num_envs, d, same_step, method))
            failures += b.prediction_failures
        self.prediction_failures = failures
        if len(per_part) == 1:
            batch = per_part[0]
            if self.copy:
                batch = {k: v.copy() for k, v in batch.items()}
        else:
            batch = {k: np.concatenate([p[k] for p in per_part]) for k in per_part[0]}
        infos = {}
        mask = np.ones(n, dtype=np.bool_)
        for key in _INFO_KEYS:
            infos[key] = batch[key]
            infos["_" + key] = mask.copy()
        obs = batch["observations"]
        if reset:
            return obs, infos
        if same_step:
            ended = batch["final_valid"]
            if ended.any():
                final_obs = np.full(n, None, dtype=object)
                final_rows = batch["final_observations"]
                for i in np.flatnonzero(ended):
                    final_obs[i] = final_rows[i]
                final_info = {}
                for key in _FINAL_INFO_KEYS:
                    values = batch["final_" + key]
                    final_info[key] = np.where(ended, values, np.zeros((), dtype=values.dtype))
                    final_info["_" + key] = ended.copy()
                infos["final_obs"] = final_obs
                infos["_final_obs"] = ended.copy()
                infos["final_info"] = final_info
                infos["_final_info"] = ended.copy()
        return obs, batch["rewards"], batch["terminated"], batch["truncated"], infos

    def _close_parts(self):
        self._watch_stop.set()
        for part in self._parts:
            part.drop_stream(drain=True)
            if part.env_id:
                try:
                    part.conn.call("EnvService/CloseVectorEnv", part.conn.env.CloseVectorEnv,
                                   env_pb2.CloseVectorEnvRequest(vector_env_id=part.env_id))
                except (errors.NotFoundError, errors.UnavailableError, errors.DeadlineExceededError,
                        errors.CancelledError):
                    pass  # already reclaimed, or the server is gone: nothing left to free
                part.env_id = ""
            if part.owns_conn:
                part.conn.close()


def _watchdog(stop, env_ref):
    """Cancels a stream whose round trip takes longer than its connection's timeout (holds the
    env weakly: a forgotten env is still collected and closed)."""
    interval = 0.05
    while not stop.wait(interval):
        env = env_ref()
        if env is None:
            return
        now = time.monotonic()
        parts = list(env._parts)
        del env
        interval = min([1.0] + [p.conn.timeout / 4 for p in parts])
        for part in parts:
            sent_at, call = part.sent_at, part.call
            if sent_at is not None and call is not None and now - sent_at > part.conn.timeout:
                part.timed_out = True
                call.cancel()
