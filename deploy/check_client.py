#!/usr/bin/python3
"""Small gRPC clients of deploy/image-check.sh (atom_gym's Connection and the raw stubs).

  check_client.py call   --address A [--token-file F] [--ca PEM --server-name N] --expect CODE
      ListScenarios, then (when it is OK) CreateEnv exchange, Reset, one Step and CloseEnv.
      Exit 0 if the first call's status is CODE (OK, UNAUTHENTICATED, ...) and, for OK, the
      rest succeed too.
  check_client.py stream --address A --steps N --interval S --ready-file F
      CreateEnv exchange, Reset, then one StepStream of up to N steps (fewer if the episode
      ends), S seconds apart. Writes F after the first response, so that the caller can stop the
      server mid-stream. Every response must be complete and in order (step k+1 after step k,
      an observation with every agent, finite reward); exit 0 if the stream ended cleanly.
      Prints the number of responses and the time of the last one (Unix seconds).
"""

import argparse
import math
import os
import queue
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "clients", "python"))

import grpc  # noqa: E402

import atom_gym  # noqa: E402
from atom_gym import _proto  # noqa: E402


def connect(args):
    token = open(args.token_file).read().strip() if args.token_file else None
    tls = atom_gym.TlsOptions(root_certificates=args.ca, server_name=args.server_name) if args.ca else False
    return atom_gym.Connection(args.address, token=token, tls=tls, timeout=args.timeout)


def call(args):
    env_pb2 = _proto.env_pb2
    with connect(args) as conn:
        try:
            scenarios = conn.env.ListScenarios(env_pb2.ListScenariosRequest(), timeout=args.timeout,
                                               metadata=conn.metadata)
            code = grpc.StatusCode.OK
        except grpc.RpcError as e:
            code = e.code()
            print(f"ListScenarios: {code.name}: {e.details()}")
        if code.name != args.expect:
            sys.exit(f"check_client: ListScenarios returned {code.name}, expected {args.expect}")
        if code != grpc.StatusCode.OK:
            return
        names = [s.name for s in scenarios.scenarios]
        created = conn.call("CreateEnv", conn.env.CreateEnv, env_pb2.CreateEnvRequest(name="exchange"))
        conn.call("Reset", conn.env.Reset, env_pb2.ResetRequest(env_id=created.env_id, seed=0))
        step = conn.call("Step", conn.env.Step, env_pb2.StepRequest(env_id=created.env_id, action=[0.1, 0.0]))
        conn.call("CloseEnv", conn.env.CloseEnv, env_pb2.CloseEnvRequest(env_id=created.env_id))
        print(f"ListScenarios: OK {names}; CreateEnv/Reset/Step/CloseEnv: OK (step {step.step})")


def stream(args):
    env_pb2 = _proto.env_pb2
    with connect(args) as conn:
        created = conn.call("CreateEnv", conn.env.CreateEnv, env_pb2.CreateEnvRequest(name="exchange"))
        env_id = created.env_id
        agents = len(created.spec.agents) or None
        conn.call("Reset", conn.env.Reset, env_pb2.ResetRequest(env_id=env_id, seed=0))

        # One request per response: the next one is sent after the previous answer arrived.
        pending = queue.Queue()
        done = object()

        def requests():
            while True:
                item = pending.get()
                if item is done:
                    return
                yield item

        responses = conn.env.StepStream(requests(), metadata=conn.metadata)
        count, last_time, expected_step, problems = 0, None, 1, []
        pending.put(env_pb2.StepRequest(env_id=env_id, action=[0.0, 0.0]))
        try:
            for response in responses:
                count += 1
                last_time = time.time()
                if response.env_id != env_id:
                    problems.append(f"response {count}: env_id {response.env_id!r}")
                if response.step != expected_step:
                    problems.append(f"response {count}: step {response.step}, expected {expected_step}")
                expected_step = response.step + 1
                if not response.HasField("observation") or not response.observation.agents:
                    problems.append(f"response {count}: no observation")
                elif agents is not None and len(response.observation.agents) != agents:
                    problems.append(f"response {count}: {len(response.observation.agents)} agents, expected {agents}")
                if not math.isfinite(response.reward):
                    problems.append(f"response {count}: reward {response.reward}")
                if count == 1:
                    with open(args.ready_file, "w") as f:
                        f.write(f"{last_time}\n")
                if count >= args.steps or response.terminated or response.truncated:
                    pending.put(done)
                    continue
                time.sleep(args.interval)
                pending.put(env_pb2.StepRequest(env_id=env_id, action=[0.0, 0.0]))
        except grpc.RpcError as e:
            problems.append(f"stream broke after {count} responses: {e.code().name}: {e.details()}")
        print(f"stream: {count} responses, last at {last_time:.3f}")
        if problems:
            sys.exit("check_client: " + "; ".join(problems[:5]))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    for name in ("call", "stream"):
        p = sub.add_parser(name)
        p.add_argument("--address", required=True)
        p.add_argument("--token-file")
        p.add_argument("--ca", help="TLS: the CA certificate (PEM) to verify the server with")
        p.add_argument("--server-name", help="TLS: the name in the server's certificate")
        p.add_argument("--timeout", type=float, default=30.0)
        if name == "call":
            p.add_argument("--expect", default="OK")
        else:
            p.add_argument("--steps", type=int, default=150)
            p.add_argument("--interval", type=float, default=0.2)
            p.add_argument("--ready-file", required=True)
    args = parser.parse_args()
    call(args) if args.command == "call" else stream(args)


if __name__ == "__main__":
    main()
