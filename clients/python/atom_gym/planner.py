"""PlannerClient: the sampling-MPC robot planner (PlannerService), returning numpy.

    planner = PlannerClient("127.0.0.1:50051")
    plan = planner.plan(robot_position, robot_velocity, goal, max_speed=1.0, dt=1.0,
                        humans=[(path_xy, 0.25)], preset="exchange")
    plan.velocity      # (2,) command for the next dt (m/s)
    plan.trajectory    # (rollout_steps + 1, 2), row 0 = the robot now

``humans`` may also be a :class:`atom_gym.Prediction` (its human trajectories are used, with
``human_radius``). The planner is stateless: the same problem gives the same plan.
"""

import dataclasses

import numpy as np
from google.protobuf import json_format

from atom_gym import _proto
from atom_gym import connection as _connection
from atom_gym import predictor as _predictor

planner_pb2 = _proto.planner_pb2

_STATUS = {planner_pb2.PLAN_STATUS_OK: "ok", planner_pb2.PLAN_STATUS_INFEASIBLE: "infeasible"}


@dataclasses.dataclass
class Plan:
    """A plan (float64 arrays).

    Attributes:
        velocity: (2,) command for the next dt (m/s).
        trajectory: (rollout_steps + 1, 2) planned positions, row 0 = now.
        status: "ok" or "infeasible" (every candidate failed the hard checks; command zero).
        feasible, heading (rad), speed (m/s), heading_index, speed_index (-1: stop).
        cost: {"goal", "social", "wall", "total"}.
        num_candidates, num_feasible, wall_time_s.
        proto: the atom.v1.PlanResponse.
    """
    velocity: np.ndarray
    trajectory: np.ndarray
    status: str
    feasible: bool
    heading: float
    speed: float
    heading_index: int
    speed_index: int
    cost: dict
    num_candidates: int
    num_feasible: int
    wall_time_s: float
    proto: object = dataclasses.field(repr=False, default=None)


def _humans(humans, human_radius):
    if humans is None:
        return []
    if isinstance(humans, _predictor.Prediction):
        return [(traj, human_radius, i) for i, traj in humans.human_trajectories().items()]
    out = []
    for j, h in enumerate(humans):
        if isinstance(h, dict):
            out.append((h["path"], h.get("radius", human_radius), h.get("agent", -1)))
        elif isinstance(h, (tuple, list)) and len(h) in (2, 3) and np.ndim(h[0]) == 2:
            out.append((h[0], h[1], h[2] if len(h) == 3 else -1))
        else:
            out.append((h, human_radius, -1))
    return out


class PlannerClient(_connection.ServiceClient):
    """PlannerService client.

    Args:
        address: "host:port" or a shared :class:`atom_gym.Connection`.
        token, tls, timeout: as for :class:`atom_gym.Connection`.
    """

    def plan(self, robot_position, robot_velocity, goal, *, max_speed, dt, robot_radius=0.25, humans=None,
             human_radius=0.25, obstacles=None, preset="", params=None):
        """One planning problem → Plan.

        Args:
            robot_position, robot_velocity, goal: pairs (m, m/s, m).
            max_speed: speed cap (m/s); dt: seconds per knot.
            humans: a Prediction, or a list of (path K×2, radius[, agent index]) tuples,
                dicts {"path", "radius", "agent"} or bare K×2 paths (radius human_radius).
            obstacles: an atom.v1.Obstacles or a dict (see atom_gym.predictor.obstacles_from_dict),
                e.g. AtomEnv.scene().obstacles.
            preset: "" (library defaults) or a paper preset: "exchange", "corridor", "doorway".
            params: atom.v1.SamplingMpcConfig or a dict in its JSON mapping, applied on top.
        """
        request = planner_pb2.PlanRequest(robot_radius=float(robot_radius), max_speed=float(max_speed),
                                          dt=float(dt), preset=str(preset))
        request.robot.position.CopyFrom(_predictor._xy(robot_position, "robot_position"))
        request.robot.velocity.CopyFrom(_predictor._xy(robot_velocity, "robot_velocity"))
        request.goal.CopyFrom(_predictor._xy(goal, "goal"))
        _predictor.obstacles_from_dict(obstacles, request.obstacles)
        for j, (path, radius, agent) in enumerate(_humans(humans, human_radius)):
            p = np.asarray(path, dtype=np.float64)
            if p.ndim != 2 or p.shape[1] != 2:
                raise ValueError(f"humans[{j}]: path must have shape (K, 2), got {p.shape}")
            h = request.humans.add(radius=float(radius), agent=int(agent))
            h.path_xy.extend(p.reshape(-1).tolist())
        if params is not None:
            if isinstance(params, dict):
                try:
                    json_format.ParseDict(params, request.params)
                except json_format.ParseError as e:
                    raise ValueError(f"params: {e}") from None
            else:
                request.params.CopyFrom(params)
        r = self._conn.call("PlannerService/Plan", self._conn.planner.Plan, request)
        return Plan(velocity=np.array([r.velocity.x, r.velocity.y]),
                    trajectory=np.asarray(r.trajectory_xy, dtype=np.float64).reshape(-1, 2),
                    status=_STATUS.get(r.status, "unspecified"), feasible=r.feasible, heading=r.heading,
                    speed=r.speed, heading_index=r.heading_index, speed_index=r.speed_index,
                    cost={"goal": r.cost.goal, "social": r.cost.social, "wall": r.cost.wall,
                          "total": r.cost.total},
                    num_candidates=r.num_candidates, num_feasible=r.num_feasible, wall_time_s=r.wall_time_s,
                    proto=r)
