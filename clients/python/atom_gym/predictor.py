"""PredictorClient: human-motion prediction sessions (PredictorService) returning numpy.

    client = PredictorClient("127.0.0.1:50051")
    session = client.create_session("atom", env.scene(horizon=10))
    pred = session.observe(positions, velocities, time=t)       # positions: N×2 (m)
    pred.trajectories      # (N, horizon + 1, 2): knot 0 = now, knot k = t + k·dt
    pred.theta_mean        # (2N,) = [v_max_0, d_0, v_max_1, d_1, ...]; empty for cv / sf
    pred.theta_cov         # (2N, 2N)
    for pred in session.stream(observations): ...                 # ObserveStream

The robot's trajectory entry is the *human-predicted* robot trajectory for the game
predictors ("atom", "game_static"), a constant-velocity extrapolation for "cv" and "sf".
"""

import dataclasses
import queue
import threading

import grpc
import numpy as np
from google.protobuf import json_format

from atom_gym import _proto
from atom_gym import connection as _connection
from atom_gym import errors

predictor_pb2 = _proto.predictor_pb2
scenario_pb2 = _proto.scenario_pb2

_KIND_NAMES = {scenario_pb2.AGENT_KIND_ROBOT: "robot", scenario_pb2.AGENT_KIND_HUMAN: "human"}
_KIND_VALUES = {"robot": scenario_pb2.AGENT_KIND_ROBOT, "human": scenario_pb2.AGENT_KIND_HUMAN}


@dataclasses.dataclass
class Prediction:
    """One Observe's result, as numpy arrays (float64).

    Attributes:
        session_id, step (0-based within the round), sequence (over the session).
        trajectories: (N, horizon + 1, 2) predicted positions, knot 0 = the observation.
        kinds: "robot" / "human" per agent.
        theta_mean: (2N,) θ̂ = [v_max, preferred distance] per agent; (0,) for cv / sf.
        theta_cov: (2N, 2N) covariance of θ̂; (0, 0) for cv / sf.
        solver: the game solve's summary (status, iterations, residual, ...).
        wall_time_s: predictor time on the server; server_time_s: incl. queueing.
        proto: the atom.v1.Prediction (e.g. for AtomEnv.set_render_prediction).
    """
    session_id: str
    step: int
    sequence: int
    trajectories: np.ndarray
    kinds: list
    theta_mean: np.ndarray
    theta_cov: np.ndarray
    solver: dict
    wall_time_s: float
    server_time_s: float
    proto: object = dataclasses.field(repr=False, default=None)

    @property
    def theta(self):
        """θ̂ as (N, 2): column 0 = v_max (m/s), column 1 = preferred distance (m)."""
        return self.theta_mean.reshape(-1, 2)

    @property
    def theta_std(self):
        """Standard deviations of θ̂ as (N, 2)."""
        return np.sqrt(np.clip(np.diag(self.theta_cov), 0.0, None)).reshape(-1, 2)

    def human_trajectories(self):
        """{agent index: (horizon + 1, 2)} of the humans."""
        return {i: t for i, (t, k) in enumerate(zip(self.trajectories, self.kinds)) if k == "human"}

    def robot_trajectory(self):
        """The robot entry's trajectory (the human-predicted robot for game predictors), or None."""
        for t, k in zip(self.trajectories, self.kinds):
            if k == "robot":
                return t
        return None


def prediction_from_proto(response):
    """A Prediction from an atom.v1.ObserveResponse (shapes checked)."""
    p = response.prediction
    n = len(p.trajectories)
    lengths = {len(t.xy) for t in p.trajectories}
    if n == 0 or len(lengths) != 1 or next(iter(lengths)) % 2 != 0:
        raise errors.InternalError(f"prediction: {n} trajectories of lengths {sorted(lengths)}",
                                   method="PredictorService/Observe")
    knots = next(iter(lengths)) // 2
    trajectories = np.empty((n, knots, 2))
    kinds = []
    for i, t in enumerate(p.trajectories):
        trajectories[i] = np.asarray(t.xy, dtype=np.float64).reshape(knots, 2)
        kinds.append(_KIND_NAMES.get(t.kind, "unspecified"))
    size = len(p.theta_mean)
    if len(p.theta_cov) != size * size:
        raise errors.InternalError(f"prediction: theta_cov has {len(p.theta_cov)} entries for "
                                   f"theta_size {size}", method="PredictorService/Observe")
    solver = {"status": p.solver.status, "iterations": p.solver.iterations,
              "residual": p.solver.residual,
              "unconverged_sigma_solves": p.solver.unconverged_sigma_solves,
              "total_iterations": p.solver.total_iterations,
              "message": p.solver.message, "step_norm": p.solver.step_norm}
    return Prediction(session_id=response.session_id, step=response.step, sequence=response.sequence,
                      trajectories=trajectories, kinds=kinds,
                      theta_mean=np.asarray(p.theta_mean, dtype=np.float64),
                      theta_cov=np.asarray(p.theta_cov, dtype=np.float64).reshape(size, size),
                      solver=solver, wall_time_s=p.wall_time_s, server_time_s=response.server_time_s,
                      proto=p)


def _xy(value, what):
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected a pair (x, y) of numbers, got {value!r}") from None
    return scenario_pb2.Vec2(x=x, y=y)


def obstacles_from_dict(value, out):
    """Fills an atom.v1.Obstacles from {"segments": [((ax, ay), (bx, by)), ...],
    "polygons": [[(x, y), ...], ...]} (or copies an Obstacles message)."""
    if value is None:
        return out
    if isinstance(value, predictor_pb2.Obstacles):
        out.CopyFrom(value)
        return out
    if not isinstance(value, dict) or set(value) - {"segments", "polygons"}:
        raise ValueError("obstacles: expected {'segments': [...], 'polygons': [...]}")
    for i, seg in enumerate(value.get("segments", [])):
        if len(seg) != 2:
            raise ValueError(f"obstacles.segments[{i}]: expected two points")
        s = out.segments.add()
        s.a.CopyFrom(_xy(seg[0], f"obstacles.segments[{i}].a"))
        s.b.CopyFrom(_xy(seg[1], f"obstacles.segments[{i}].b"))
    for i, poly in enumerate(value.get("polygons", [])):
        p = out.polygons.add()
        for j, v in enumerate(poly):
            p.vertices.add().CopyFrom(_xy(v, f"obstacles.polygons[{i}][{j}]"))
    return out


def scene_from(scene, horizon=None):
    """An atom.v1.Scene from a Scene message or a dict:

    {"agents": [{"kind": "robot" | "human", "goal": (x, y), "radius": 0.25}, ...],
     "dt": 0.4, "horizon": 12, "obstacles": {...}}   (obstacles optional, see obstacles_from_dict)
    """
    out = predictor_pb2.Scene()
    if isinstance(scene, predictor_pb2.Scene):
        out.CopyFrom(scene)
    elif isinstance(scene, dict):
        unknown = set(scene) - {"agents", "dt", "horizon", "obstacles"}
        if unknown:
            raise ValueError(f"scene: unknown keys {sorted(unknown)}")
        for i, agent in enumerate(scene.get("agents", [])):
            if not isinstance(agent, dict):
                raise ValueError(f"scene.agents[{i}]: expected a dict")
            kind = agent.get("kind", "human")
            if kind not in _KIND_VALUES:
                raise ValueError(f"scene.agents[{i}].kind: 'robot' or 'human', got {kind!r}")
            a = out.agents.add(kind=_KIND_VALUES[kind], radius=float(agent.get("radius", 0.25)))
            a.goal.CopyFrom(_xy(agent.get("goal", (0.0, 0.0)), f"scene.agents[{i}].goal"))
        out.dt = float(scene.get("dt", 0.0))
        out.horizon = int(scene.get("horizon", 0))
        obstacles_from_dict(scene.get("obstacles"), out.obstacles)
    else:
        raise TypeError(f"scene: expected an atom.v1.Scene or a dict, got {type(scene).__name__}")
    if horizon is not None:
        out.horizon = int(horizon)
    return out


def config_from(config):
    """An atom.v1.PredictorConfig from a message, a dict in the proto's JSON mapping
    (e.g. {"atom": {"dynamics": "DYNAMICS_DOUBLE_INTEGRATOR"}}) or None (defaults)."""
    if config is None:
        return predictor_pb2.PredictorConfig()
    if isinstance(config, predictor_pb2.PredictorConfig):
        return config
    if isinstance(config, dict):
        try:
            return json_format.ParseDict(config, predictor_pb2.PredictorConfig())
        except json_format.ParseError as e:
            raise ValueError(f"config: {e}") from None
    raise TypeError(f"config: expected an atom.v1.PredictorConfig, a dict or None, got {type(config).__name__}")


def observation_request(session_id, positions, velocities=None, time=0.0, begin_round=False):
    """An atom.v1.ObserveRequest from N×2 positions (and velocities; default zero)."""
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"positions: expected shape (N, 2), got {p.shape}")
    v = np.zeros_like(p) if velocities is None else np.asarray(velocities, dtype=np.float64)
    if v.shape != p.shape:
        raise ValueError(f"velocities: expected shape {p.shape}, got {v.shape}")
    request = predictor_pb2.ObserveRequest(session_id=session_id, begin_round=bool(begin_round))
    request.observation.time = float(time)
    for (px, py), (vx, vy) in zip(p.tolist(), v.tolist()):
        a = request.observation.agents.add()
        a.position.x, a.position.y = px, py
        a.velocity.x, a.velocity.y = vx, vy
    return request


class PredictorSession:
    """One predictor's state on the server (θ̂ persists across rounds). Use as a context
    manager or call :meth:`close`."""

    def __init__(self, conn, response, owner=None):
        self._conn = conn
        self._owner = owner
        self.session_id = response.session_id
        self.predictor = response.predictor
        self.num_agents = response.num_agents
        self.horizon = response.horizon
        self.theta_size = response.theta_size
        self._closed = False
        self._lock = threading.Lock()
        self.last_prediction = None

    def observe(self, positions, velocities=None, *, time=0.0, begin_round=False):
        """One joint observation (N×2 positions in m, velocities in m/s) → Prediction.

        begin_round=True: a new round starts here (the predictor forgets the previous
        observation but keeps θ̂)."""
        request = observation_request(self.session_id, positions, velocities, time, begin_round)
        response = self._conn.call("PredictorService/Observe", self._conn.predictor.Observe, request)
        self.last_prediction = prediction_from_proto(response)
        return self.last_prediction

    def observe_env(self, env):
        """Observes an AtomEnv's current knot; a knot with step 0 begins a round."""
        positions, velocities, time = env.joint_state()
        return self.observe(positions, velocities, time=time, begin_round=env.last_observation.step == 0)

    def stream(self, observations, timeout=None):
        """Observe over one ObserveStream: yields a Prediction per observation, in order.

        observations: an iterable of dicts {"positions", "velocities" (optional), "time",
        "begin_round" (optional)} or tuples (positions, velocities, time[, begin_round]).
        Each round trip has its own deadline (``timeout``, default the connection's): when it
        passes the stream is cancelled and DeadlineExceededError is raised."""
        timeout = self._conn.timeout if timeout is None else float(timeout)
        requests = queue.Queue()
        done = object()

        def request_iter():
            while True:
                item = requests.get()
                if item is done:
                    return
                yield item

        call = self._conn.predictor.ObserveStream(request_iter(), metadata=self._conn.metadata)
        timed_out = threading.Event()
        try:
            for item in observations:
                if isinstance(item, dict):
                    unknown = set(item) - {"positions", "velocities", "time", "begin_round"}
                    if unknown:
                        raise ValueError(f"observation: unknown keys {sorted(unknown)}")
                    request = observation_request(self.session_id, item["positions"], item.get("velocities"),
                                                  item.get("time", 0.0), item.get("begin_round", False))
                else:
                    request = observation_request(self.session_id, *item)
                requests.put(request)
                timer = threading.Timer(timeout, lambda: (timed_out.set(), call.cancel()))
                timer.daemon = True
                timer.start()
                try:
                    response = next(call)
                except StopIteration:
                    raise errors.InternalError("the server ended the stream early",
                                               method="PredictorService/ObserveStream") from None
                except grpc.RpcError as e:
                    if timed_out.is_set():
                        raise errors.DeadlineExceededError(
                            f"no response within {timeout} s", method="PredictorService/ObserveStream") from None
                    raise errors.from_rpc_error(e, "PredictorService/ObserveStream") from None
                finally:
                    timer.cancel()
                self.last_prediction = prediction_from_proto(response)
                yield self.last_prediction
        finally:
            requests.put(done)
            if not timed_out.is_set():
                try:  # drain the server's half-close; the stream ends cleanly
                    for _ in call:
                        pass
                except grpc.RpcError:
                    pass
            call.cancel()

    def close(self):
        """Frees the session (idempotent); returns the number of observations it served."""
        with self._lock:
            if self._closed:
                return None
            self._closed = True
        try:
            response = self._conn.call("PredictorService/CloseSession", self._conn.predictor.CloseSession,
                                       predictor_pb2.CloseSessionRequest(session_id=self.session_id))
            return response.observations
        except (errors.NotFoundError, errors.UnavailableError, errors.DeadlineExceededError):
            return None

    @property
    def closed(self):
        return self._closed

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return f"PredictorSession({self.predictor!r}, {self.session_id!r})"


class PredictorClient(_connection.ServiceClient):
    """PredictorService client.

    Args:
        address: "host:port" or a shared :class:`atom_gym.Connection`.
        token, tls, timeout: as for :class:`atom_gym.Connection`.
    """

    def list_predictors(self):
        """The predictor kinds the server offers, e.g. ["atom", "game_static", "cv", "sf"]."""
        response = self._conn.call("PredictorService/ListPredictors", self._conn.predictor.ListPredictors,
                                   predictor_pb2.ListPredictorsRequest())
        return list(response.kinds)

    def create_session(self, kind, scene, *, config=None, horizon=None, client_label="atom_gym"):
        """Creates a session of predictor ``kind`` for ``scene`` (see scene_from; e.g.
        AtomEnv.scene()); config: see config_from. Returns a PredictorSession."""
        request = predictor_pb2.CreateSessionRequest(predictor=str(kind), client_label=str(client_label))
        request.scene.CopyFrom(scene_from(scene, horizon))
        request.config.CopyFrom(config_from(config))
        response = self._conn.call("PredictorService/CreateSession", self._conn.predictor.CreateSession, request)
        return PredictorSession(self._conn, response, owner=self)
