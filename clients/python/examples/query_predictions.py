#!/usr/bin/python3
"""Queries AToM's predictions while a robot drives an environment, against a running atomd.

    ./run serve &
    /usr/bin/python3 clients/python/examples/query_predictions.py --scenario exchange --rounds 2

Per step it prints the human's predicted position `horizon` steps ahead and θ̂ (the human's
speed limit v_max and preferred distance d, with standard deviations) — watch θ̂ adapt from
round to round. The robot follows the sampling-MPC planner fed with the predictions.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

import atom_gym  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--address", default=os.environ.get("ATOM_GYM_ADDRESS", "127.0.0.1:50051"))
    parser.add_argument("--scenario", default="exchange")
    parser.add_argument("--predictor", default="atom", help="atom, game_static, cv or sf")
    parser.add_argument("--horizon", type=int, default=10)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--token-file")
    args = parser.parse_args()
    token = open(args.token_file).read().strip() if args.token_file else None

    try:
        conn = atom_gym.Connection(args.address, token=token)
        env = atom_gym.AtomEnv(conn, args.scenario)
    except atom_gym.AtomError as e:
        sys.exit(f"query_predictions: {e}")
    with conn, env, atom_gym.PredictorClient(conn).create_session(args.predictor, env.scene(args.horizon)) as session:
        planner = atom_gym.PlannerClient(conn)
        robot = env.robot_index
        goal = env.env_spec.agents[robot].goal
        names = [a.name for a in env.env_spec.agents]
        for round_ in range(args.rounds):
            _, info = env.reset(seed=0 if round_ == 0 else None)
            print(f"--- round {info['round']} ({info['label']})")
            while True:
                prediction = session.observe_env(env)
                parts = []
                for i, traj in prediction.human_trajectories().items():
                    text = f"{names[i]} in {args.horizon} steps at ({traj[-1, 0]:.2f}, {traj[-1, 1]:.2f})"
                    if prediction.theta_mean.size:
                        (v, d), (sv, sd) = prediction.theta[i], prediction.theta_std[i]
                        text += f", v_max {v:.2f}±{sv:.2f} m/s, d {d:.2f}±{sd:.2f} m"
                    parts.append(text)
                print(f"step {prediction.step:3d}: " + "; ".join(parts))
                positions, velocities, _ = env.joint_state()
                plan = planner.plan(positions[robot], velocities[robot], (goal.x, goal.y),
                                    max_speed=env.env_spec.robot_max_speed, dt=env.dt, humans=prediction,
                                    obstacles=env.scene().obstacles, preset=env.env_spec.scenario
                                    if env.env_spec.scenario in ("exchange", "corridor", "doorway") else "")
                _, _, terminated, truncated, info = env.step(plan.velocity.astype(np.float32))
                if terminated or truncated:
                    break
            session.observe_env(env)  # learn from the round's last transition too
            print(f"round over: {'goal reached' if terminated else 'truncated'} after {info['step']} steps")


if __name__ == "__main__":
    main()
