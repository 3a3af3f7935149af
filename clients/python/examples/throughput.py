#!/usr/bin/python3
"""Env-steps per second of AtomEnv (one env) and AtomVectorEnv (N envs) against one atomd.

    /usr/bin/python3 clients/python/examples/throughput.py                 # starts its own atomd
    /usr/bin/python3 clients/python/examples/throughput.py --address 127.0.0.1:50051 --envs 1,16,64,256

Without --address it starts build/release/bin/atomd (or --atomd PATH) on a free loopback port.
Every configuration runs for --seconds, the configurations alternate --repeats times, and the
table shows the medians: env-steps/s (a batch step of N envs counts N) and the ratio to
AtomEnv. Actions are zeros or uniform random velocities (--actions); episodes that end are
reset (AtomEnv: reset(); AtomVectorEnv: its autoreset). --profile prints a cProfile of the
largest vector run's client side.

The CPU columns say where the time goes, independent of other load on the machine: this
process's CPU time (the client: Python, numpy, gRPC's threads) and, when the server was
started here, atomd's (from /proc), per env-step in microseconds.
"""

import argparse
import cProfile
import os
import pathlib
import pstats
import statistics
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import numpy as np  # noqa: E402

from atom_gym import AtomEnv, AtomVectorEnv  # noqa: E402
from atom_gym.local_server import LocalServer  # noqa: E402

REPO = HERE.parents[2]
_TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def server_cpu(pid):
    """CPU seconds (user + system) of a process so far, None if unknown."""
    if pid is None:
        return None
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / _TICK
    except (OSError, IndexError, ValueError):
        return None


class Meter:
    """Wall, client CPU and server CPU over a run."""

    def __init__(self, server_pid):
        self.pid = server_pid

    def start(self):
        self.t0, self.c0, self.s0 = time.perf_counter(), time.process_time(), server_cpu(self.pid)

    def stop(self, env_steps):
        wall = time.perf_counter() - self.t0
        client = time.process_time() - self.c0
        s1 = server_cpu(self.pid)
        server = None if s1 is None or self.s0 is None else s1 - self.s0
        return (env_steps / wall, client / env_steps * 1e6,
                None if server is None else server / env_steps * 1e6)


def run_single(address, scenario, seconds, actions, seed, meter):
    rng = np.random.default_rng(seed)
    with AtomEnv(address, scenario) as env:
        env.reset(seed=seed)
        steps, start = 0, time.perf_counter()
        end = start + seconds
        meter.start()
        zero = np.zeros(2, dtype=np.float32)
        while True:
            a = zero if actions == "zero" else rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
            _, _, terminated, truncated, _ = env.step(a)
            steps += 1
            if terminated or truncated:
                env.reset()
            if steps % 16 == 0 and time.perf_counter() >= end:
                break
        return meter.stop(steps)


def run_vector(address, scenario, num_envs, seconds, actions, seed, transport, threads, meter, profile=None):
    rng = np.random.default_rng(seed)
    with AtomVectorEnv(address, scenario, num_envs=num_envs, transport=transport, threads=threads) as envs:
        envs.reset(seed=seed)
        zero = np.zeros((num_envs, 2), dtype=np.float32)
        for _ in range(3):  # warm-up: the stream opens, the envs allocate
            envs.step(zero)
        if profile is not None:
            profile.enable()
        steps, start = 0, time.perf_counter()
        end = start + seconds
        meter.start()
        while True:
            a = zero if actions == "zero" else rng.uniform(-1.0, 1.0, size=(num_envs, 2)).astype(np.float32)
            envs.step(a)
            steps += 1
            if steps % 8 == 0 and time.perf_counter() >= end:
                break
        result = meter.stop(steps * num_envs)
        if profile is not None:
            profile.disable()
        return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--address", help="host:port of a running atomd (default: start one)")
    parser.add_argument("--atomd", default=str(REPO / "build" / "release" / "bin" / "atomd"),
                        help="the atomd binary to start when no --address is given")
    parser.add_argument("--atomd-args", default="", help="extra atomd flags when it is started here")
    parser.add_argument("--scenario", default="exchange", help="a built-in scenario name")
    parser.add_argument("--envs", default="1,16,64", help="comma-separated N of the AtomVectorEnv runs")
    parser.add_argument("--seconds", type=float, default=2.0, help="per configuration and repeat")
    parser.add_argument("--repeats", type=int, default=3, help="alternating rounds over the configurations")
    parser.add_argument("--actions", choices=("zero", "random"), default="random")
    parser.add_argument("--transport", choices=("stream", "unary", "both"), default="stream")
    parser.add_argument("--threads", default="0",
                        help="comma-separated threads per vector env on the server (0 = its default, 1)")
    parser.add_argument("--seed", type=int, default=0, help="reset seed and random-action seed")
    parser.add_argument("--profile", action="store_true", help="cProfile the largest vector run")
    args = parser.parse_args()
    sizes = [int(s) for s in args.envs.split(",") if s.strip()]
    thread_counts = [int(s) for s in args.threads.split(",") if s.strip()]
    transports = ("stream", "unary") if args.transport == "both" else (args.transport,)

    server = None
    address = args.address
    if address is None:
        extra = args.atomd_args.split()
        if max(sizes) > 256 and "--max-vector-envs" not in extra:
            extra += ["--max-vector-envs", str(max(sizes))]
        if max(sizes) > 256 and "--max-envs" not in extra:
            extra += ["--max-envs", str(max(sizes) + 16)]
        server = LocalServer(args.atomd, extra).start()
        address = server.address
    configs = [("AtomEnv", 1, None, None)] + [("AtomVectorEnv", n, t, k) for k in thread_counts for t in transports
                                              for n in sizes]
    results = {c: [] for c in configs}
    meter = Meter(server.process.pid if server is not None else None)
    profile = cProfile.Profile() if args.profile else None
    largest = ("AtomVectorEnv", max(sizes), transports[0], thread_counts[0])
    try:
        for r in range(args.repeats):
            for config in configs:
                kind, n, transport, threads = config
                if kind == "AtomEnv":
                    result = run_single(address, args.scenario, args.seconds, args.actions, args.seed, meter)
                else:
                    result = run_vector(address, args.scenario, n, args.seconds, args.actions, args.seed, transport,
                                        threads, meter, profile if config == largest and r == 0 else None)
                results[config].append(result)
                print(f"  repeat {r + 1}/{args.repeats} {kind:13s} N={n:<4d} {transport or '':6s} "
                      f"threads={threads if threads is not None else '-'} "
                      f"{result[0]:12,.0f} env-steps/s", file=sys.stderr, flush=True)
    finally:
        if server is not None:
            server.stop()

    def median(config, k):
        values = [r[k] for r in results[config] if r[k] is not None]
        return statistics.median(values) if values else None

    base = median(configs[0], 0)
    print(f"\nscenario {args.scenario}, {args.actions} actions, {args.repeats} × {args.seconds:g} s, medians; "
          f"server {'started here' if server else address}, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.1f}")
    print(f"| {'client':<14} | {'N':>4} | {'transport':<9} | {'threads':>7} | {'env-steps/s':>12} | {'× AtomEnv':>9} "
          f"| {'client CPU µs/env-step':>22} | {'server CPU µs/env-step':>22} |")
    print(f"|{'-' * 16}|{'-' * 5}:|{'-' * 11}|{'-' * 8}:|{'-' * 13}:|{'-' * 10}:|{'-' * 23}:|{'-' * 23}:|")
    for config in configs:
        kind, n, transport, threads = config
        rate, client, srv = median(config, 0), median(config, 1), median(config, 2)
        srv_text = "n/a" if srv is None else f"{srv:.1f}"
        print(f"| {kind:<14} | {n:>4} | {transport or 'unary':<9} | {'-' if threads is None else threads:>7} "
              f"| {rate:>12,.0f} | {rate / base:>8.1f}× "
              f"| {client:>22.1f} | {srv_text:>22} |")
    if profile is not None:
        print(f"\ncProfile of {largest[0]} N={largest[1]} ({largest[2]}, threads={largest[3]}), first repeat, "
              "by own time:")
        pstats.Stats(profile, stream=sys.stdout).sort_stats("tottime").print_stats(15)


if __name__ == "__main__":
    main()
