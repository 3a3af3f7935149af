#!/usr/bin/python3
"""A PredictorService written in Python: the plug-in path for a predictor that is not atomd's.

    /usr/bin/python3 clients/python/examples/external_predictor.py --listen 127.0.0.1:50061 &
    atom-bench --server 127.0.0.1:50051 --predictor-server 127.0.0.1:50061 --predictors kalman_cv
    atom-bridge --server 127.0.0.1:50061 --predictor kalman_cv --input data.csv
    /usr/bin/python3 -m atom_gym.compliance --server 127.0.0.1:50061 --predictor kalman_cv

It serves one predictor kind, "kalman_cv": a constant-velocity Kalman filter per agent, over the
state s = (x, y, vx, vy) with white-acceleration process noise of spectral density q (m²/s³) and a
measurement of position and velocity with standard deviations r_p (m) and r_v (m/s):

    predict   s ← F s,  P ← F P Fᵀ + Q     F = [[I, τI], [0, I]],  Q = q·[[τ³/3 I, τ²/2 I], [τ²/2 I, τ I]]
    update    K = P (P + R)⁻¹,  s ← s + K (z − s),  P ← (I − K) P      R = diag(r_p², r_p², r_v², r_v²)

where τ is the time since the previous observation (the observation's own time stamps; the scene's
dt when they do not increase). The first observation of a round sets s = z, P = R. The prediction
starts at the observed position p (knot 0, as the contract says) and moves at the filtered
velocity: knot k = p + k·dt·(vx, vy), k = 0..horizon. The filter smooths noisy tracker velocities;
goals and obstacles are accepted (validated) and unused, so ListPredictors says goal_driven = false
and has_theta = false.

The contract it keeps is proto/atom/v1/predictor.proto's, checked by the compliance suite
(clients/python/atom_gym/compliance): INVALID_ARGUMENT naming the field for a malformed request,
NOT_FOUND for an unknown session id, RESOURCE_EXHAUSTED at --max-sessions, Observe calls on one
session serialised, ObserveStream answering in order and ending at the first error.

It prints "external_predictor listening on HOST:PORT" once serving (--listen HOST:0 picks a free
port) and exits with status 0 on SIGTERM or SIGINT after finishing the calls in flight.
"""

import argparse
import itertools
import math
import os
import signal
import sys
import threading
import time
from concurrent import futures

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import grpc  # noqa: E402
import numpy as np  # noqa: E402

from atom_gym import _proto  # noqa: E402

pb = _proto.predictor_pb2
scenario_pb2 = _proto.scenario_pb2

KIND = "kalman_cv"
MAX_AGENTS = 64     # the protocol's limits (predictor.proto)
MAX_HORIZON = 200
MAX_CORNERS = 256
MAX_LABEL_BYTES = 128


class Invalid(Exception):
    """A request the contract refuses with INVALID_ARGUMENT; the message names the field."""


def _finite(*values):
    return all(math.isfinite(v) for v in values)


def check_scene(scene):
    """Validates a Scene as predictor.proto states it; raises Invalid naming the field."""
    n = len(scene.agents)
    if not 1 <= n <= MAX_AGENTS:
        raise Invalid(f"scene.agents: {n} agents, need 1..{MAX_AGENTS}")
    humans = 0
    for i, agent in enumerate(scene.agents):
        if agent.kind not in (scenario_pb2.AGENT_KIND_ROBOT, scenario_pb2.AGENT_KIND_HUMAN):
            raise Invalid(f"scene.agents[{i}].kind: must be AGENT_KIND_ROBOT or AGENT_KIND_HUMAN")
        humans += agent.kind == scenario_pb2.AGENT_KIND_HUMAN
        if not _finite(agent.goal.x, agent.goal.y):
            raise Invalid(f"scene.agents[{i}].goal: not finite")
        if not (math.isfinite(agent.radius) and agent.radius >= 0.0):
            raise Invalid(f"scene.agents[{i}].radius: {agent.radius}, need a finite value >= 0")
    if humans == 0:
        raise Invalid("scene.agents: no human to predict")
    if not (math.isfinite(scene.dt) and scene.dt > 0.0):
        raise Invalid(f"scene.dt: {scene.dt}, need a finite value > 0")
    if not 1 <= scene.horizon <= MAX_HORIZON:
        raise Invalid(f"scene.horizon: {scene.horizon}, need 1..{MAX_HORIZON}")
    corners = 4 * len(scene.obstacles.segments)
    for p, polygon in enumerate(scene.obstacles.polygons):
        points = [(v.x, v.y) for v in polygon.vertices]
        if not 3 <= len(points) <= 64:
            raise Invalid(f"scene.obstacles.polygons[{p}]: {len(points)} vertices, need 3..64")
        if not all(_finite(x, y) for x, y in points):
            raise Invalid(f"scene.obstacles.polygons[{p}]: a vertex is not finite")
        if not _convex_ccw(points):
            raise Invalid(f"scene.obstacles.polygons[{p}]: not convex and counter-clockwise")
        corners += len(points)
    for s, segment in enumerate(scene.obstacles.segments):
        if not _finite(segment.a.x, segment.a.y, segment.b.x, segment.b.y):
            raise Invalid(f"scene.obstacles.segments[{s}]: an end is not finite")
    if corners > MAX_CORNERS:
        raise Invalid(f"scene.obstacles: {corners} corners, at most {MAX_CORNERS}")


def _convex_ccw(points):
    n = len(points)
    area = 0.0
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = points[i], points[(i + 1) % n], points[(i + 2) % n]
        area += ax * by - bx * ay
        if (bx - ax) * (cy - by) - (by - ay) * (cx - bx) < -1e-9:
            return False
    return area > 0.0


def observation_arrays(observation, num_agents, field="observation"):
    """(time, z) with z the (N, 4) measured states; raises Invalid naming the field."""
    if len(observation.agents) != num_agents:
        raise Invalid(f"{field}.agents: {len(observation.agents)} entries, the session's scene has {num_agents} agents")
    if not math.isfinite(observation.time):
        raise Invalid(f"{field}.time: not finite")
    z = np.array([[a.position.x, a.position.y, a.velocity.x, a.velocity.y] for a in observation.agents])
    bad = np.flatnonzero(~np.isfinite(z).all(axis=1))
    if bad.size:
        raise Invalid(f"{field}.agents[{bad[0]}]: position or velocity not finite")
    return observation.time, z


class KalmanCv:
    """One constant-velocity Kalman filter per agent (see the module docstring)."""

    def __init__(self, num_agents, dt, q, position_sd, velocity_sd):
        self.dt = dt
        self.q = q
        self.r = np.diag([position_sd ** 2] * 2 + [velocity_sd ** 2] * 2)
        self.mean = np.zeros((num_agents, 4))
        self.cov = np.repeat(self.r[None], num_agents, axis=0)
        self.last_time = None

    def begin_round(self):
        self.last_time = None

    def observe(self, time_s, z):
        if self.last_time is None:
            self.mean = z.copy()
            self.cov = np.repeat(self.r[None], len(z), axis=0)
        else:
            tau = time_s - self.last_time if time_s > self.last_time else self.dt
            f = np.eye(4)
            f[0, 2] = f[1, 3] = tau
            g = np.array([[tau ** 3 / 3, tau ** 2 / 2], [tau ** 2 / 2, tau]]) * self.q
            qm = np.kron(g, np.eye(2))
            self.mean = self.mean @ f.T
            self.cov = f @ self.cov @ f.T + qm
            gain = self.cov @ np.linalg.inv(self.cov + self.r)
            self.mean = self.mean + np.einsum("nij,nj->ni", gain, z - self.mean)
            self.cov = (np.eye(4) - gain) @ self.cov
        self.last_time = time_s

    def predict(self, positions, horizon):
        """(N, horizon + 1, 2): from the observed positions (N, 2) at the filtered velocities."""
        k = np.arange(horizon + 1)[None, :, None] * self.dt
        return positions[:, None, :] + k * self.mean[:, None, 2:]


class Session:
    def __init__(self, session_id, scene, model):
        self.id = session_id
        self.kinds = [a.kind for a in scene.agents]
        self.horizon = scene.horizon
        self.model = model
        self.lock = threading.Lock()
        self.step = 0
        self.sequence = 0
        self.closed = False


class PredictorService(_proto.predictor_pb2_grpc.PredictorServiceServicer):
    def __init__(self, args):
        self.args = args
        self.sessions = {}
        self.lock = threading.Lock()
        self.ids = itertools.count(1)
        self.prefix = f"kalman-{os.getpid()}-{int(time.time())}"

    def ListPredictors(self, request, context):
        return pb.ListPredictorsResponse(kinds=[KIND], predictors=[pb.PredictorInfo(
            kind=KIND, summary="constant-velocity Kalman filter per agent (Python, external)", has_theta=False,
            adapts_theta=False, robot_is_belief=False, goal_driven=False, max_agents=MAX_AGENTS,
            max_horizon=MAX_HORIZON)])

    def CreateSession(self, request, context):
        try:
            if request.predictor != KIND:
                shown = "".join(c if " " <= c <= "~" else "?" for c in request.predictor[:80])
                raise Invalid(f"predictor: unknown kind '{shown}' (available: {KIND})")
            for name in ("client_label", "request_id"):
                if len(getattr(request, name).encode()) > MAX_LABEL_BYTES:
                    raise Invalid(f"{name}: longer than {MAX_LABEL_BYTES} bytes")
            check_scene(request.scene)
        except Invalid as e:
            context.abort(grpc.StatusCode.INVALID_ARGUMENT, str(e))
        scene = request.scene
        model = KalmanCv(len(scene.agents), scene.dt, self.args.process_noise, self.args.position_sd,
                         self.args.velocity_sd)
        with self.lock:
            if len(self.sessions) >= self.args.max_sessions:
                context.abort(grpc.StatusCode.RESOURCE_EXHAUSTED,
                              f"{len(self.sessions)} sessions open, the server's --max-sessions")
            session = Session(f"{self.prefix}-{next(self.ids)}", scene, model)
            self.sessions[session.id] = session
        return pb.CreateSessionResponse(session_id=session.id, predictor=KIND, num_agents=len(scene.agents),
                                        horizon=scene.horizon, theta_size=0)

    def _session(self, session_id):
        if not session_id:
            raise Invalid("session_id: empty")
        with self.lock:
            return self.sessions.get(session_id)

    def _observe(self, request):
        """(status code, message, response): one Observe, shared by the unary call and the stream."""
        received = time.monotonic()
        try:
            session = self._session(request.session_id)
        except Invalid as e:
            return grpc.StatusCode.INVALID_ARGUMENT, str(e), None
        if session is None:
            return grpc.StatusCode.NOT_FOUND, f"session_id: no session '{request.session_id[:80]}'", None
        with session.lock:
            if session.closed:  # closed while this call waited for the lock
                return grpc.StatusCode.NOT_FOUND, f"session_id: '{session.id}' was closed", None
            try:
                time_s, z = observation_arrays(request.observation, len(session.kinds))
            except Invalid as e:
                return grpc.StatusCode.INVALID_ARGUMENT, str(e), None
            start = time.monotonic()
            if request.begin_round:
                session.model.begin_round()
                session.step = 0
            session.model.observe(time_s, z)
            paths = session.model.predict(z[:, :2], session.horizon)
            response = pb.ObserveResponse(session_id=session.id, step=session.step, sequence=session.sequence)
            prediction = response.prediction
            for i, kind in enumerate(session.kinds):
                prediction.trajectories.add(agent=i, kind=kind, xy=paths[i].ravel().tolist())
            prediction.wall_time_s = time.monotonic() - start
            session.step += 1
            session.sequence += 1
        response.server_time_s = time.monotonic() - received
        return grpc.StatusCode.OK, "", response

    def Observe(self, request, context):
        code, message, response = self._observe(request)
        if code != grpc.StatusCode.OK:
            context.abort(code, message)
        return response

    def ObserveStream(self, request_iterator, context):
        for request in request_iterator:
            code, message, response = self._observe(request)
            if code != grpc.StatusCode.OK:
                context.abort(code, message)
            yield response

    def CloseSession(self, request, context):
        if not request.session_id:
            context.abort(grpc.StatusCode.INVALID_ARGUMENT, "session_id: empty")
        with self.lock:
            session = self.sessions.pop(request.session_id, None)
        if session is None:
            context.abort(grpc.StatusCode.NOT_FOUND, f"session_id: no session '{request.session_id[:80]}'")
        with session.lock:  # an Observe in flight finishes first
            session.closed = True
            return pb.CloseSessionResponse(observations=session.sequence)


def positive(text):
    value = float(text)
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number > 0")
    return value


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--listen", default="127.0.0.1:50061",
                        help="address to serve on, HOST:PORT (port 0: a free one, printed) (default %(default)s)")
    parser.add_argument("--process-noise", type=positive, default=0.5,
                        help="q, white-acceleration spectral density (m²/s³) (default %(default)s)")
    parser.add_argument("--position-sd", type=positive, default=0.1,
                        help="r_p, standard deviation of an observed position (m) (default %(default)s)")
    parser.add_argument("--velocity-sd", type=positive, default=0.3,
                        help="r_v, standard deviation of an observed velocity (m/s) (default %(default)s)")
    parser.add_argument("--max-sessions", type=int, default=256,
                        help="open sessions at most; beyond, CreateSession is RESOURCE_EXHAUSTED (default %(default)s)")
    parser.add_argument("--workers", type=int, default=8, help="threads serving calls (default %(default)s)")
    parser.add_argument("--grace", type=positive, default=5.0,
                        help="seconds the calls in flight get to finish on SIGTERM (default %(default)s)")
    args = parser.parse_args(argv)
    if args.max_sessions < 1 or args.workers < 1:
        parser.error("--max-sessions and --workers must be >= 1")

    server = grpc.server(futures.ThreadPoolExecutor(max_workers=args.workers))
    _proto.predictor_pb2_grpc.add_PredictorServiceServicer_to_server(PredictorService(args), server)
    port = server.add_insecure_port(args.listen)
    if port == 0:
        sys.exit(f"external_predictor: cannot listen on {args.listen}")
    host = args.listen.rsplit(":", 1)[0]
    stop = threading.Event()
    for signum in (signal.SIGTERM, signal.SIGINT):
        signal.signal(signum, lambda *_: stop.set())
    server.start()
    print(f"external_predictor listening on {host}:{port}", flush=True)
    stop.wait()
    server.stop(args.grace).wait()
    return 0


if __name__ == "__main__":
    sys.exit(main())
