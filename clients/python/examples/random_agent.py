#!/usr/bin/python3
"""A random agent in an AToM Gym environment (Gymnasium loop), against a running atomd.

    ./run serve &                                   # atomd on 127.0.0.1:50051
    /usr/bin/python3 clients/python/examples/random_agent.py --scenario exchange --episodes 3

Each episode is one round of the scenario; the humans' behaviour changes from round to round.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import atom_gym  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--address", default=os.environ.get("ATOM_GYM_ADDRESS", "127.0.0.1:50051"))
    parser.add_argument("--scenario", default="exchange", help="exchange, corridor, doorway or a .textproto path")
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0, help="seeds the first reset and the action sampler")
    parser.add_argument("--token-file", help="file with the server's bearer token")
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error("--episodes must be >= 1")
    token = open(args.token_file).read().strip() if args.token_file else None

    try:
        env = atom_gym.AtomEnv(args.address, args.scenario, token=token)
    except atom_gym.AtomError as e:
        sys.exit(f"random_agent: {e}")
    with env:
        print(f"{env.env_spec.scenario}: {env.num_agents} agents, {env.num_rounds} rounds, dt {env.dt} s, "
              f"observation {env.observation_space.shape}, action {env.action_space.shape}")
        env.action_space.seed(args.seed)
        for episode in range(args.episodes):
            obs, info = env.reset(seed=args.seed if episode == 0 else None)
            total, steps = 0.0, 0
            while True:
                obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
                total += reward
                steps += 1
                if terminated or truncated:
                    break
            end = "reached the goal" if terminated else "truncated"
            print(f"episode {episode} (round {info['round']}): {steps} steps, return {total:.3f}, {end}, "
                  f"{info['round_collisions']} collisions")


if __name__ == "__main__":
    main()
