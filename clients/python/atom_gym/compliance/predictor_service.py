"""PredictorService compliance: the contract of proto/atom/v1/predictor.proto as executable checks.

Each check is a function of a :class:`Target` (an endpoint and one predictor kind it offers) that
raises :class:`ComplianceError` saying what the endpoint did against what the contract says. The
checks talk gRPC directly (the generated stubs, no atom_gym client), so they test the wire. What
they hold an endpoint to, from the proto's comments:

  ListPredictors   kinds: non-empty, distinct; the kind under test among them; `predictors`
                   empty or one PredictorInfo per kind in the same order, limits within 0..64
                   agents and 0..200 steps.
  CreateSession    a valid scene (a robot and a human, a wall, a polygon) is accepted: a fresh
                   non-empty session id, the kind, agent count and horizon echoed, theta_size =
                   2 per agent for a kind with θ, 0 otherwise. INVALID_ARGUMENT for an unknown
                   kind and for each malformed scene: no agents, more than max_agents, no human, an
                   unspecified agent kind, a non-finite goal or radius, a negative radius, dt <= 0
                   or not finite, horizon 0 or above 200, a polygon of two vertices.
  Observe          one trajectory per agent in scene order (agent index, kind), horizon + 1
                   finite knots, knot 0 the observed position (to 1e-9 m);
                   θ̂ of theta_size and its theta_size² covariance, finite; wall and server times
                   finite and >= 0; step 0, 1, 2 … within a round and back to 0 on begin_round,
                   sequence counting every answered call; INVALID_ARGUMENT for a wrong number of
                   agents and a non-finite time, position or velocity, after which the session
                   still answers; NOT_FOUND for an unknown session id.
  ObserveStream    one response per request, in order; the first error ends the stream with its
                   status (NOT_FOUND for an unknown session, INVALID_ARGUMENT for a bad
                   observation) after the earlier responses; the session stays open after the
                   client closes the stream.
  CloseSession     answers the number of Observe calls served; the id is gone afterwards
                   (Observe and CloseSession: NOT_FOUND).

Run them with :func:`run` or ``python3 -m atom_gym.compliance``.
"""

import math
import time

import grpc

from atom_gym import _proto

pb = _proto.predictor_pb2
scenario_pb2 = _proto.scenario_pb2

ROBOT = scenario_pb2.AGENT_KIND_ROBOT
HUMAN = scenario_pb2.AGENT_KIND_HUMAN
PROTOCOL_MAX_AGENTS = 64
PROTOCOL_MAX_HORIZON = 200
DT = 0.4
HORIZON = 8
KNOT0_TOLERANCE = 1e-9  # m: knot 0 is the observed position (a float64 round trip, no smoothing)


class ComplianceError(AssertionError):
    """The endpoint broke the contract; the message says how."""


def expect(condition, message):
    if not condition:
        raise ComplianceError(message)


def expect_code(call, code, what):
    """Runs call(); it must fail with gRPC status `code`."""
    try:
        call()
    except grpc.RpcError as e:
        expect(e.code() == code, f"{what}: expected {code.name}, got {e.code().name} ({e.details()})")
        return e
    raise ComplianceError(f"{what}: expected {code.name}, the call succeeded")


class Target:
    """An endpoint and the predictor kind under test. Sessions made through :meth:`create` are
    closed by :meth:`close` (or on leaving a ``with`` block)."""

    def __init__(self, address, kind, *, token=None, tls_ca=None, timeout=30.0):
        self.address = address
        self.kind = kind
        self.timeout = timeout
        if tls_ca is not None:
            self.channel = grpc.secure_channel(address, grpc.ssl_channel_credentials(root_certificates=tls_ca))
        else:
            self.channel = grpc.insecure_channel(address)
        self.metadata = (("authorization", f"Bearer {token}"),) if token else None
        self.stub = _proto.predictor_pb2_grpc.PredictorServiceStub(self.channel)
        self._sessions = []
        self._listed = None
        self.scene_kinds = {}  # session id -> the agent kinds of its scene

    def call(self, method, request):
        return getattr(self.stub, method)(request, timeout=self.timeout, metadata=self.metadata)

    def stream(self, requests):
        return list(self.stub.ObserveStream(iter(requests), timeout=self.timeout, metadata=self.metadata))

    def listed(self):
        if self._listed is None:
            self._listed = self.call("ListPredictors", pb.ListPredictorsRequest())
        return self._listed

    def info(self):
        """The PredictorInfo of the kind, or None if the endpoint gives none."""
        for info in self.listed().predictors:
            if info.kind == self.kind:
                return info
        return None

    def create(self, scene=None, kind=None):
        request = pb.CreateSessionRequest(predictor=self.kind if kind is None else kind,
                                          client_label="atom_gym.compliance")
        request.scene.CopyFrom(scene if scene is not None else valid_scene())
        response = self.call("CreateSession", request)
        self._sessions.append(response.session_id)
        self.scene_kinds[response.session_id] = [a.kind for a in request.scene.agents]
        return response

    def observe(self, session_id, step, begin_round=False, **changes):
        return self.call("Observe", observe_request(session_id, step, begin_round, **changes))

    def close(self):
        for session_id in self._sessions:
            try:
                self.call("CloseSession", pb.CloseSessionRequest(session_id=session_id))
            except grpc.RpcError:
                pass
        self._sessions = []
        self.channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def valid_scene(agents=None, horizon=HORIZON, dt=DT):
    """A human crossing from left to right and a robot the other way, a wall and a box between."""
    scene = pb.Scene(dt=dt, horizon=horizon)
    for kind, goal in agents or [(HUMAN, (8.0, 0.0)), (ROBOT, (0.0, 0.6))]:
        scene.agents.add(kind=kind, goal=scenario_pb2.Vec2(x=goal[0], y=goal[1]), radius=0.25)
    scene.obstacles.segments.add(a=scenario_pb2.Vec2(x=-1.0, y=-2.0), b=scenario_pb2.Vec2(x=9.0, y=-2.0))
    box = scene.obstacles.polygons.add()
    for x, y in [(3.5, 3.0), (4.5, 3.0), (4.5, 4.0), (3.5, 4.0)]:
        box.vertices.add(x=x, y=y)
    return scene


def state_at(step, agent):
    """Agent `agent` (0 = the human, 1 = the robot, more: humans further up) at observation `step`."""
    t = step * DT
    if agent == 1:
        return (8.0 - 0.8 * t, 0.6), (-0.8, 0.0)
    return (0.8 * t, -0.5 * agent if agent else 0.0), (0.8, 0.0)


def observe_request(session_id, step, begin_round=False, *, agents=2, time_s=None, position=None, velocity=None):
    """The observation at `step`; position/velocity replace agent 0's (to make bad requests)."""
    request = pb.ObserveRequest(session_id=session_id, begin_round=begin_round)
    request.observation.time = step * DT if time_s is None else time_s
    for i in range(agents):
        p, v = state_at(step, i)
        if i == 0:
            p = position or p
            v = velocity or v
        request.observation.agents.add(position=scenario_pb2.Vec2(x=p[0], y=p[1]),
                                       velocity=scenario_pb2.Vec2(x=v[0], y=v[1]))
    return request


def check_prediction(target, created, request, response, horizon=HORIZON):
    """The shape and value rules of one ObserveResponse."""
    n = created.num_agents
    prediction = response.prediction
    expect(response.session_id == created.session_id,
           f"ObserveResponse.session_id {response.session_id!r}, expected {created.session_id!r}")
    expect(len(prediction.trajectories) == n, f"{len(prediction.trajectories)} trajectories for {n} agents")
    for i, trajectory in enumerate(prediction.trajectories):
        expect(trajectory.agent == i, f"trajectories[{i}].agent = {trajectory.agent}: not in scene order")
        kind = target.scene_kinds[created.session_id][i]
        expect(trajectory.kind == kind,
               f"trajectories[{i}].kind = {trajectory.kind}, the scene's agent is {kind}")
        expect(len(trajectory.xy) == 2 * (horizon + 1),
               f"trajectories[{i}].xy: {len(trajectory.xy)} values, expected 2 × (horizon {horizon} + 1)")
        expect(all(math.isfinite(v) for v in trajectory.xy), f"trajectories[{i}].xy: a value is not finite")
        observed = request.observation.agents[i].position
        gap = math.hypot(trajectory.xy[0] - observed.x, trajectory.xy[1] - observed.y)
        expect(gap <= KNOT0_TOLERANCE, f"trajectories[{i}]: knot 0 is {gap:.3g} m from the observed position")
    theta = created.theta_size
    expect(len(prediction.theta_mean) == theta,
           f"theta_mean has {len(prediction.theta_mean)} values, theta_size {theta}")
    expect(len(prediction.theta_cov) == theta * theta,
           f"theta_cov has {len(prediction.theta_cov)} values for theta_size {theta}")
    expect(all(math.isfinite(v) for v in list(prediction.theta_mean) + list(prediction.theta_cov)),
           "theta_mean or theta_cov holds a value that is not finite")
    solver = prediction.solver
    if solver.solve_status in pb.SolveStatus.values() and solver.solve_status != pb.SOLVE_STATUS_UNSPECIFIED:
        name = pb.SolveStatus.Name(solver.solve_status).removeprefix("SOLVE_STATUS_").lower()
        expect(solver.status in ("", name),
               f"solver.status {solver.status!r} disagrees with solver.solve_status {name!r}")
    for name, value in (("prediction.wall_time_s", prediction.wall_time_s), ("server_time_s", response.server_time_s)):
        expect(math.isfinite(value) and value >= 0.0, f"{name} = {value}: expected a finite value >= 0")


def create_valid(target, scene=None):
    return target.create(scene if scene is not None else valid_scene())


# ---------------------------------------------------------------------------------------------
# The checks.

def check_list_predictors(target):
    listed = target.listed()
    kinds = list(listed.kinds)
    expect(kinds, "ListPredictors: no kinds")
    expect(len(set(kinds)) == len(kinds), f"ListPredictors: a kind is listed twice ({kinds})")
    expect(all(kinds), "ListPredictors: an empty kind name")
    expect(target.kind in kinds, f"ListPredictors: '{target.kind}' is not among the kinds {kinds}")
    if listed.predictors:
        names = [info.kind for info in listed.predictors]
        expect(names == kinds, f"ListPredictors: predictors {names} do not match kinds {kinds} one for one")
        for info in listed.predictors:
            expect(0 <= info.max_agents <= PROTOCOL_MAX_AGENTS, f"{info.kind}: max_agents {info.max_agents}")
            expect(0 <= info.max_horizon <= PROTOCOL_MAX_HORIZON, f"{info.kind}: max_horizon {info.max_horizon}")
            expect(info.has_theta or not info.adapts_theta, f"{info.kind}: adapts_theta without has_theta")


def check_create_session(target):
    first = create_valid(target)
    second = create_valid(target)
    expect(first.session_id, "CreateSession: empty session_id")
    expect(first.session_id != second.session_id, f"CreateSession: two sessions share the id {first.session_id!r}")
    expect(first.predictor == target.kind, f"CreateSession: predictor {first.predictor!r}, asked {target.kind!r}")
    expect(first.num_agents == 2, f"CreateSession: num_agents {first.num_agents} for 2 agents")
    expect(first.horizon == HORIZON, f"CreateSession: horizon {first.horizon}, asked {HORIZON}")
    info = target.info()
    if info is not None:
        expected = 4 if info.has_theta else 0
        expect(first.theta_size == expected,
               f"CreateSession: theta_size {first.theta_size}, expected {expected} (has_theta={info.has_theta})")
    else:
        expect(first.theta_size in (0, 4), f"CreateSession: theta_size {first.theta_size} for 2 agents")


def check_create_session_unknown_kind(target):
    kind = "no-such-predictor-kind"
    expect(kind not in target.listed().kinds, "the unknown kind is listed")
    expect_code(lambda: target.create(valid_scene(), kind=kind), grpc.StatusCode.INVALID_ARGUMENT,
                "CreateSession with an unknown kind")


def _bad_scenes(limit):
    def edit(change):
        scene = valid_scene()
        change(scene)
        return scene

    too_many = valid_scene(agents=[(HUMAN, (1.0, float(i))) for i in range(limit + 1)])
    yield "no agents", edit(lambda s: s.ClearField("agents"))
    yield f"{limit + 1} agents", too_many
    yield "no human", edit(lambda s: setattr(s.agents[0], "kind", ROBOT))
    yield "an unspecified agent kind", edit(lambda s: setattr(s.agents[0], "kind", 0))
    yield "a NaN goal", edit(lambda s: setattr(s.agents[0].goal, "x", math.nan))
    yield "an infinite goal", edit(lambda s: setattr(s.agents[1].goal, "y", math.inf))
    yield "a negative radius", edit(lambda s: setattr(s.agents[0], "radius", -0.1))
    yield "a NaN radius", edit(lambda s: setattr(s.agents[0], "radius", math.nan))
    yield "dt 0", edit(lambda s: setattr(s, "dt", 0.0))
    yield "dt < 0", edit(lambda s: setattr(s, "dt", -0.4))
    yield "dt NaN", edit(lambda s: setattr(s, "dt", math.nan))
    yield "horizon 0", edit(lambda s: setattr(s, "horizon", 0))
    yield f"horizon {PROTOCOL_MAX_HORIZON + 1}", edit(lambda s: setattr(s, "horizon", PROTOCOL_MAX_HORIZON + 1))
    yield "a polygon of two vertices", edit(lambda s: s.obstacles.polygons[0].vertices.__delitem__(slice(2, None)))


def check_create_session_refuses_bad_scenes(target):
    info = target.info()
    limit = info.max_agents if info is not None and info.max_agents else PROTOCOL_MAX_AGENTS
    for what, scene in _bad_scenes(limit):
        expect_code(lambda: target.create(scene), grpc.StatusCode.INVALID_ARGUMENT, f"CreateSession with {what}")


def check_observe_prediction(target):
    created = create_valid(target)
    for step in range(3):
        request = observe_request(created.session_id, step)
        check_prediction(target, created, request, target.call("Observe", request))


def check_observe_horizons(target):
    info = target.info()
    top = info.max_horizon if info is not None and info.max_horizon else PROTOCOL_MAX_HORIZON
    for horizon in sorted({1, min(25, top)}):
        created = create_valid(target, valid_scene(horizon=horizon))
        expect(created.horizon == horizon, f"CreateSession: horizon {created.horizon}, asked {horizon}")
        for step in range(2):
            request = observe_request(created.session_id, step)
            check_prediction(target, created, request, target.call("Observe", request), horizon=horizon)


def check_observe_three_humans(target):
    scene = valid_scene(agents=[(HUMAN, (8.0, 0.0)), (ROBOT, (0.0, 0.6)), (HUMAN, (8.0, -1.0))])
    created = create_valid(target, scene)
    expect(created.num_agents == 3, f"CreateSession: num_agents {created.num_agents} for 3 agents")
    for step in range(2):
        request = observe_request(created.session_id, step, agents=3)
        check_prediction(target, created, request, target.call("Observe", request))


def check_observe_steps_and_rounds(target):
    created = create_valid(target)
    seen = []
    for step, begin in [(0, False), (1, False), (2, False), (0, True), (1, False)]:
        response = target.observe(created.session_id, step, begin_round=begin)
        seen.append((response.step, response.sequence))
    expect(seen == [(0, 0), (1, 1), (2, 2), (0, 3), (1, 4)],
           f"(step, sequence) over three steps, begin_round, one more: {seen}, expected "
           "[(0, 0), (1, 1), (2, 2), (0, 3), (1, 4)]")


def check_observe_refuses_bad_observations(target):
    created = create_valid(target)
    target.observe(created.session_id, 0)
    bad = [("one agent of two", {"agents": 1}), ("three agents of two", {"agents": 3}),
           ("a NaN time", {"time_s": math.nan}), ("an infinite time", {"time_s": -math.inf}),
           ("a NaN position", {"position": (math.nan, 0.0)}), ("an infinite velocity", {"velocity": (0.0, math.inf)})]
    for what, changes in bad:
        expect_code(lambda: target.observe(created.session_id, 1, **changes), grpc.StatusCode.INVALID_ARGUMENT,
                    f"Observe with {what}")
    request = observe_request(created.session_id, 1)
    response = target.call("Observe", request)  # the session survives refused requests
    check_prediction(target, created, request, response)


def check_unknown_session_is_not_found(target):
    unknown = "no-such-session-0123456789"
    expect_code(lambda: target.observe(unknown, 0), grpc.StatusCode.NOT_FOUND, "Observe on an unknown session")
    expect_code(lambda: target.call("CloseSession", pb.CloseSessionRequest(session_id=unknown)),
                grpc.StatusCode.NOT_FOUND, "CloseSession of an unknown session")
    expect_code(lambda: target.stream([observe_request(unknown, 0)]), grpc.StatusCode.NOT_FOUND,
                "ObserveStream on an unknown session")


def check_close_session(target):
    created = create_valid(target)
    for step in range(3):
        target.observe(created.session_id, step)
    closed = target.call("CloseSession", pb.CloseSessionRequest(session_id=created.session_id))
    expect(closed.observations == 3, f"CloseSession: observations {closed.observations} after 3 Observe calls")
    expect_code(lambda: target.observe(created.session_id, 3), grpc.StatusCode.NOT_FOUND, "Observe after CloseSession")
    expect_code(lambda: target.call("CloseSession", pb.CloseSessionRequest(session_id=created.session_id)),
                grpc.StatusCode.NOT_FOUND, "a second CloseSession")


def check_observe_stream(target):
    created = create_valid(target)
    requests = [observe_request(created.session_id, step) for step in range(4)]
    requests.append(observe_request(created.session_id, 0, begin_round=True))
    responses = target.stream(requests)
    expect(len(responses) == len(requests), f"ObserveStream: {len(responses)} responses to {len(requests)} requests")
    for request, response in zip(requests, responses):
        check_prediction(target, created, request, response)
    order = [(r.step, r.sequence) for r in responses]
    expect(order == [(0, 0), (1, 1), (2, 2), (3, 3), (0, 4)], f"ObserveStream: (step, sequence) {order}")
    # The session stays open after the client closed its side.
    after = target.observe(created.session_id, 1)
    expect(after.sequence == 5, f"Observe after the stream: sequence {after.sequence}, expected 5")


def check_observe_stream_ends_at_first_error(target):
    created = create_valid(target)
    received = []

    def run():
        requests = [observe_request(created.session_id, 0), observe_request(created.session_id, 1),
                    observe_request(created.session_id, 2, time_s=math.nan), observe_request(created.session_id, 3)]
        for response in target.stub.ObserveStream(iter(requests), timeout=target.timeout, metadata=target.metadata):
            received.append(response)

    expect_code(run, grpc.StatusCode.INVALID_ARGUMENT, "ObserveStream with a NaN time third")
    expect([r.sequence for r in received] == [0, 1],
           f"ObserveStream: {len(received)} responses before the error, expected the 2 earlier ones")


CHECKS = [
    check_list_predictors,
    check_create_session,
    check_create_session_unknown_kind,
    check_create_session_refuses_bad_scenes,
    check_observe_prediction,
    check_observe_horizons,
    check_observe_three_humans,
    check_observe_steps_and_rounds,
    check_observe_refuses_bad_observations,
    check_unknown_session_is_not_found,
    check_close_session,
    check_observe_stream,
    check_observe_stream_ends_at_first_error,
]


def check_name(check):
    return check.__name__[len("check_"):]


def run(address, kind, *, token=None, tls_ca=None, timeout=30.0, checks=None, report=None):
    """Runs `checks` (default CHECKS) against the endpoint; returns [(name, error or None, seconds)].
    `report(name, error, seconds)` is called after each."""
    results = []
    for check in checks or CHECKS:
        start = time.monotonic()
        error = None
        with Target(address, kind, token=token, tls_ca=tls_ca, timeout=timeout) as target:
            try:
                check(target)
            except ComplianceError as e:
                error = str(e)
            except grpc.RpcError as e:
                error = f"unexpected {e.code().name}: {e.details()}"
        seconds = time.monotonic() - start
        results.append((check_name(check), error, seconds))
        if report is not None:
            report(check_name(check), error, seconds)
    return results
