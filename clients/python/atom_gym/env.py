"""AtomEnv: an EnvService environment with Gymnasium's interface and rules.

Episodes and rounds. One AtomEnv is one remote environment of a scenario whose scripted
humans change behaviour from round to round (the long-term interaction of the AToM paper).
An episode is one round:

* ``reset()`` (no seed, no options) starts the *next* round (round 0 first; after the last
  round it wraps to round 0 and ``info["wrapped"]`` says so);
* ``reset(seed=s)`` starts a reproducible run: the noise generator is re-seeded with s and
  the round sequence restarts at round 0, so ``reset(seed=s)`` twice gives identical
  episodes bit for bit (Gymnasium's seeding rule);
* ``reset(options={"round": r})`` starts round r, ``options={"restart": True}`` round 0
  (either may be combined with a seed).

``step(action)``: action = robot velocity (vx, vy) in m/s, any finite pair (clipped by the
server to the disc of the robot's speed cap; ``info["action_clipped"]`` says so).
``terminated``: the robot reached its goal (or collided, if the scenario says so);
``truncated``: the round's step limit or the humans' scripts ran out. Stepping after either
raises :class:`~atom_gym.errors.FailedPreconditionError` until the next reset.

Observations are float32 arrays of ``observation_space.shape`` = (3 + 8·N,):
``[round, step, time]`` then per agent ``[px, py, vx, vy, gx, gy, radius, kind]``
(kind 0 robot, 1 human); the exact float64 values are in ``info["positions"]`` /
``info["velocities"]``. ``info`` holds only simulation quantities (no wall-clock times).
"""

import os
import pathlib
import threading
import uuid

import numpy as np

from atom_gym import _proto
from atom_gym import connection as _connection
from atom_gym import errors
from atom_gym import spaces

try:
    import gymnasium as _gymnasium
except ImportError:
    _gymnasium = None

env_pb2 = _proto.env_pb2
predictor_pb2 = _proto.predictor_pb2
scenario_pb2 = _proto.scenario_pb2

_UINT64_MAX = (1 << 64) - 1
_KINDS = {scenario_pb2.AGENT_KIND_ROBOT: "robot", scenario_pb2.AGENT_KIND_HUMAN: "human"}
MAX_RENDER_SIDE = 4096


class _FallbackEnv:
    """The part of gymnasium.Env that AtomEnv relies on, for when gymnasium is absent."""

    metadata = {"render_modes": []}
    render_mode = None
    spec = None
    _np_random = None

    @property
    def np_random(self):
        """The environment's numpy Generator (seeded by reset(seed=...))."""
        if self._np_random is None:
            self._np_random = np.random.default_rng()
        return self._np_random

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._np_random = np.random.default_rng(seed)

    @property
    def unwrapped(self):
        return self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


_EnvBase = _gymnasium.Env if _gymnasium is not None else _FallbackEnv


def _vec(v):
    return np.array([v.x, v.y], dtype=np.float64)


def _check_seed(seed, what="seed"):
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{what}: expected an int in [0, 2**64), got {type(seed).__name__}")
    if not 0 <= int(seed) <= _UINT64_MAX:
        raise ValueError(f"{what}: must lie in [0, 2**64), got {seed}")
    return int(seed)


def _scenario_request(scenario, scenario_text, request):
    """Fills the oneof of a CreateEnvRequest from AtomEnv's scenario arguments."""
    if scenario_text is not None:
        if not isinstance(scenario_text, str):
            raise TypeError("scenario_text: expected a str (protobuf text format)")
        request.scenario_text = scenario_text
    elif isinstance(scenario, scenario_pb2.Scenario):
        request.scenario_message.CopyFrom(scenario)
    elif isinstance(scenario, os.PathLike) or (
            isinstance(scenario, str) and scenario.endswith(".textproto")):
        path = pathlib.Path(scenario)
        try:
            request.scenario_text = path.read_text(encoding="utf-8")
        except OSError as e:
            raise ValueError(f"scenario: cannot read {str(path)!r}: {e.strerror}") from None
    elif isinstance(scenario, str) and scenario:
        request.name = scenario
    else:
        raise ValueError("scenario: expected a built-in name ('exchange', 'corridor', 'doorway'), a "
                         ".textproto path or an atom.v1.Scenario message")


def observation_info(observation):
    """The float64 positions/velocities/goals (N×2) of an atom.v1.Observation, as a dict."""
    n = len(observation.agents)
    positions = np.empty((n, 2))
    velocities = np.empty((n, 2))
    for i, a in enumerate(observation.agents):
        positions[i] = (a.position.x, a.position.y)
        velocities[i] = (a.velocity.x, a.velocity.y)
    return {"round": observation.round, "step": observation.step, "time": observation.time,
            "positions": positions, "velocities": velocities}


def _step_info(proto, observation):
    info = observation_info(observation)
    info.update({
        "command": _vec(proto.command),
        "action_clipped": proto.action_clipped,
        "safety_stop": proto.safety_stop,
        "robot_wall_contact": proto.robot_wall_contact,
        "collisions": [{"step": c.step, "time": c.time, "a": c.a, "b": c.b, "distance": c.distance,
                        "contact": c.contact} for c in proto.collisions],
        "robot_human_collisions": proto.robot_human_collisions,
        "round_collisions": proto.round_collisions,
        "goal_distance": proto.goal_distance,
        "reached_goal": proto.reached_goal,
        "step_limit": proto.step_limit,
        "scripts_done": proto.scripts_done,
        # Per agent: the closest robot approach during the step, at physics-substep resolution
        # (inf for the robot itself).
        "min_robot_distance": np.array(proto.min_robot_distance, dtype=np.float64),
        "humans": [{"model": h.model, "waiting": h.waiting, "finished": h.finished,
                    "script_index": h.script_index} for h in proto.humans],
    })
    return info


def _reset_info(proto, observation):
    info = observation_info(observation)
    info.update({
        "num_rounds": proto.num_rounds,
        "wrapped": proto.wrapped,
        "seed": proto.seed,
        "max_steps": proto.max_steps,
        "label": proto.label,
        "behaviors": list(proto.behaviors),
    })
    info["round"] = proto.round
    return info


class AtomEnv(_EnvBase):
    """A remote AToM Gym environment (EnvService) with Gymnasium's API.

    Args:
        address: "host:port" of atomd, or an :class:`atom_gym.Connection` to share.
        scenario: a built-in scenario name ("exchange", "corridor", "doorway"), a path to a
            ``.textproto`` scenario file (read here, sent inline), or an atom.v1.Scenario.
        scenario_text: an inline scenario in protobuf text format (instead of ``scenario``).
        seed: seed of the first reset that carries none (CreateEnvRequest.seed).
        render_mode: None or "rgb_array" (:meth:`render` returns an H×W×3 uint8 array).
        render_width, render_height: frame size in pixels (height 0 = the map's aspect).
        token: bearer token, if the server requires one.
        tls: False, True (system roots) or an :class:`atom_gym.TlsOptions`.
        timeout: deadline of every call (s).
        client_label: shown in the server's logs.

    Raises:
        AtomError subclasses: e.g. NotFoundError for an unknown scenario name,
        InvalidArgumentError (with line:column) for a bad inline scenario.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(self, address=_connection.DEFAULT_ADDRESS, scenario="exchange", *, scenario_text=None,
                 seed=None, render_mode=None, render_width=640, render_height=0, token=None, tls=False,
                 timeout=_connection.DEFAULT_TIMEOUT, client_label="atom_gym"):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        for name, value, lo in (("render_width", render_width, 1), ("render_height", render_height, 0)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not \
                    lo <= value <= MAX_RENDER_SIDE:
                raise ValueError(f"{name}: expected an int in [{lo}, {MAX_RENDER_SIDE}], got {value!r}")
        # request_id: a retried CreateEnv (call_retrying) finds the env its lost reply created.
        request = env_pb2.CreateEnvRequest(client_label=str(client_label), request_id=uuid.uuid4().hex)
        _scenario_request(scenario, scenario_text, request)
        if seed is not None:
            request.seed = _check_seed(seed)
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self.render_height = int(render_height)
        self._lock = threading.Lock()
        self._closed = True
        self._env_id = ""
        self._conn, self._owns_conn = _connection.resolve(address, token=token, tls=tls, timeout=timeout)
        try:
            response = self._conn.call_retrying("EnvService/CreateEnv", self._conn.env.CreateEnv, request)
        except BaseException:
            if self._owns_conn:
                self._conn.close()
            raise
        self._closed = False
        self._env_id = response.env_id
        self._spec = response.spec
        self.observation_space = spaces.box_from_proto(self._spec.observation_space, "observation_space")
        self.action_space = spaces.box_from_proto(self._spec.action_space, "action_space")
        self.metadata = dict(self.metadata, render_fps=1.0 / self._spec.dt if self._spec.dt > 0 else 1)
        self._observation = None  # atom.v1.Observation of the current knot
        self._step = 0  # the env's step as last answered: StepRequest.expected_step
        self._render_session_id = ""
        self._render_prediction = None

    # ---- description --------------------------------------------------------------------

    @property
    def env_id(self):
        """The server's id of this environment."""
        return self._env_id

    @property
    def env_spec(self):
        """The atom.v1.EnvSpec the server sent (spaces, layout, agents, scene, bounds)."""
        return self._spec

    @property
    def connection(self):
        return self._conn

    @property
    def dt(self):
        """Control period (s)."""
        return self._spec.dt

    @property
    def num_agents(self):
        return len(self._spec.agents)

    @property
    def num_rounds(self):
        return self._spec.num_rounds

    @property
    def robot_index(self):
        """Index of the robot among the agents."""
        return self._spec.robot

    @property
    def agent_kinds(self):
        """"robot" / "human" per agent, scenario order."""
        return [_KINDS.get(a.kind, "unspecified") for a in self._spec.agents]

    def scene(self, horizon=None):
        """An atom.v1.Scene for PredictorClient.create_session (a copy; horizon if given)."""
        scene = predictor_pb2.Scene()
        scene.CopyFrom(self._spec.scene)
        if horizon is not None:
            scene.horizon = int(horizon)
        return scene

    @property
    def last_observation(self):
        """The atom.v1.Observation of the current knot (None before the first reset)."""
        return self._observation

    def joint_state(self):
        """(positions N×2, velocities N×2, time) in float64 at the current knot."""
        if self._observation is None:
            raise errors.FailedPreconditionError("call reset() first", method="AtomEnv.joint_state")
        info = observation_info(self._observation)
        return info["positions"], info["velocities"], info["time"]

    # ---- Gymnasium API ------------------------------------------------------------------

    def reset(self, *, seed=None, options=None):
        """Starts an episode (a round); returns (observation, info). See the module docs."""
        request = env_pb2.ResetRequest(env_id=self._env_id)
        options = {} if options is None else options
        if not isinstance(options, dict):
            raise TypeError(f"options: expected a dict or None, got {type(options).__name__}")
        unknown = set(options) - {"round", "restart"}
        if unknown:
            raise ValueError(f"options: unknown keys {sorted(unknown)} (known: 'round', 'restart')")
        if "round" in options and options["round"] is not None:
            r = options["round"]
            if isinstance(r, bool) or not isinstance(r, (int, np.integer)) or r < 0:
                raise ValueError(f"options['round']: expected an int >= 0, got {r!r}")
            request.options.round = int(r)
        if options.get("restart", False):
            request.options.restart = True
        if seed is not None:
            request.seed = _check_seed(seed)
            if not request.options.HasField("round"):
                request.options.restart = True
        self._check_open("reset")
        super().reset(seed=seed)
        response = self._conn.call("EnvService/Reset", self._conn.env.Reset, request)
        self._observation = response.observation
        self._step = response.step
        return self._flat(response.observation), _reset_info(response.info, response.observation)

    def step(self, action):
        """One control step; returns (observation, reward, terminated, truncated, info)."""
        self._check_open("step")
        try:
            values = np.asarray(action, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError) as e:
            raise errors.InvalidArgumentError(f"action: not numeric ({e})", method="AtomEnv.step") from None
        # expected_step: a step retried after a lost reply is answered again, not applied twice.
        request = env_pb2.StepRequest(env_id=self._env_id, action=values.tolist(), expected_step=self._step)
        response = self._conn.call_retrying("EnvService/Step", self._conn.env.Step, request)
        self._observation = response.observation
        self._step = response.step
        return (self._flat(response.observation), float(response.reward), bool(response.terminated),
                bool(response.truncated), _step_info(response.info, response.observation))

    def render(self):
        """render_mode "rgb_array": the current frame as an H×W×3 uint8 array; None: None."""
        if self.render_mode is None:
            if _gymnasium is not None:
                _gymnasium.logger.warn("render() called without a render_mode (use 'rgb_array')")
            return None
        return self.render_rgb()

    def close(self):
        """Frees the remote environment (and the channel if this env made it). Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        try:
            self._conn.call("EnvService/CloseEnv", self._conn.env.CloseEnv,
                            env_pb2.CloseEnvRequest(env_id=self._env_id))
        except (errors.NotFoundError, errors.UnavailableError, errors.DeadlineExceededError,
                errors.CancelledError):
            pass  # already reclaimed, or the server is gone: nothing left to free
        finally:
            if self._owns_conn:
                self._conn.close()

    @property
    def closed(self):
        return self._closed

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown: nothing to report to
            pass

    # ---- frames -------------------------------------------------------------------------

    def attach_predictor(self, session):
        """Draw the last prediction of a PredictorSession (or session id) in rendered frames;
        None detaches. Predictions set with set_render_prediction take precedence."""
        if session is None:
            self._render_session_id = ""
        else:
            self._render_session_id = session if isinstance(session, str) else session.session_id
        return self

    def set_render_prediction(self, prediction):
        """Draw this :class:`atom_gym.Prediction` (or atom.v1.Prediction) in rendered frames;
        None clears it."""
        if prediction is not None and not isinstance(prediction, predictor_pb2.Prediction):
            prediction = prediction.proto
        self._render_prediction = prediction
        return self

    def _render_request(self, width, height, include_rgb):
        if not hasattr(env_pb2, "RenderRequest") or not hasattr(self._conn.env, "Render"):
            raise errors.UnimplementedError(
                "the generated stubs have no EnvService.Render (rebuild atom_python_stubs)",
                method="EnvService/Render")
        request = env_pb2.RenderRequest(env_id=self._env_id, include_rgb=include_rgb)
        request.options.width = self.render_width if width is None else int(width)
        request.options.height = self.render_height if height is None else int(height)
        request.options.draw_predictions = True
        if self._render_prediction is not None:
            request.prediction.CopyFrom(self._render_prediction)
        elif self._render_session_id:
            request.session_id = self._render_session_id
        return request

    def _render(self, width, height, include_rgb):
        self._check_open("render")
        request = self._render_request(width, height, include_rgb)
        return self._conn.call("EnvService/Render", self._conn.env.Render, request)

    def render_png(self, width=None, height=None):
        """The current frame as PNG bytes (EnvService.Render)."""
        return self._render(width, height, False).png

    def render_rgb(self, width=None, height=None):
        """The current frame as an H×W×3 uint8 array (EnvService.Render with raw RGB).

        Raw RGB is 3·W·H bytes: beyond the server's --max-message-bytes (4 MiB by default,
        about 1024×1024) the call fails with ResourceExhaustedError; render_png is small."""
        response = self._render(width, height, True)
        expected = response.height * response.width * 3
        if len(response.rgb) != expected:
            raise errors.InternalError(f"rgb: {len(response.rgb)} bytes for {response.width}x"
                                       f"{response.height}", method="EnvService/Render")
        return np.frombuffer(response.rgb, dtype=np.uint8).reshape(response.height, response.width, 3).copy()

    # ---- helpers ------------------------------------------------------------------------

    def _check_open(self, what):
        if self._closed:
            raise errors.FailedPreconditionError(f"{what}() on a closed environment", method="AtomEnv")

    def _flat(self, observation):
        obs = np.asarray(observation.flat, dtype=self.observation_space.dtype)
        if obs.shape != self.observation_space.shape:
            raise errors.InternalError(f"observation has shape {obs.shape}, the spec declares "
                                       f"{self.observation_space.shape}", method="AtomEnv")
        return obs

    def __repr__(self):
        state = "closed" if self._closed else self._env_id
        return f"AtomEnv({self._spec.scenario if self._env_id else '?'!s}, {state})"
