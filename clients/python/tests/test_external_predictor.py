"""The external-predictor path: clients/python/examples/external_predictor.py as a real process.

It passes the PredictorService compliance suite, atom-bench drives it in the closed loop with
atomd serving env and planner (--predictor-server), and atom-bridge feeds it a recording; our
tools check predictor names against the server they talk to (ListPredictors), not a built-in list.

Environment (ctest, tests/clients/CMakeLists.txt): ATOM_GYM_ATOMD as for every suite, and
ATOM_GYM_BENCH / ATOM_GYM_BRIDGE, the atom-bench and atom-bridge binaries.
"""

import argparse
import csv
import importlib.util
import json
import math
import os
import pathlib
import re
import select
import signal
import socket
import subprocess
import sys
import time
from concurrent import futures

import grpc
import numpy as np
import pytest

from atom_gym import PredictorClient
from atom_gym.compliance import predictor_service as compliance

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "external_predictor.py"
REPO_ROOT = pathlib.Path(__file__).resolve().parents[3]
KIND = "kalman_cv"


def binary(variable, name):
    path = os.environ.get(variable, str(REPO_ROOT / "build" / "release" / "bin" / name))
    if not os.access(path, os.X_OK):
        pytest.fail(f"{name} not found at {path!r}: build it and/or set {variable}", pytrace=False)
    return path


class External:
    """The example as a child process on a free loopback port."""

    def __init__(self, *args, listen="127.0.0.1:0"):
        self.process = subprocess.Popen([sys.executable, str(EXAMPLE), "--listen", listen, *args],
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=dict(os.environ))
        ready, _, _ = select.select([self.process.stdout], [], [], 30.0)
        line = self.process.stdout.readline().decode() if ready else ""
        match = re.match(r"^external_predictor listening on (\S+:\d+)$", line.strip())
        if not match:
            self.process.kill()
            raise RuntimeError(f"external_predictor did not start: {line!r} {self.process.stderr.read()!r}")
        self.address = match.group(1)

    def stop(self):
        self.process.send_signal(signal.SIGTERM)
        try:
            return self.process.wait(15.0)
        finally:
            if self.process.poll() is None:
                self.process.kill()
            self.process.stdout.close()
            self.process.stderr.close()


@pytest.fixture(scope="module")
def external():
    ext = External()
    yield ext.address
    assert ext.stop() == 0, "external_predictor exited with a failure on SIGTERM"


@pytest.mark.parametrize("check", compliance.CHECKS, ids=compliance.check_name)
def test_the_example_passes_the_compliance_suite(external, check):
    with compliance.Target(external, KIND) as target:
        check(target)


def test_the_compliance_cli_passes_and_fails_honestly(external, address):
    env = dict(os.environ)
    ok = subprocess.run([sys.executable, "-m", "atom_gym.compliance", "--server", external, "--predictor", KIND],
                        capture_output=True, text=True, timeout=120, env=env)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert ok.stdout.count("PASS ") == len(compliance.CHECKS) and "FAIL" not in ok.stdout
    # A kind the endpoint does not offer fails (every check that needs a session), with exit status 1.
    bad = subprocess.run([sys.executable, "-m", "atom_gym.compliance", "--server", address, "--predictor", KIND,
                          "--check", "list_predictors", "--check", "create_session"],
                         capture_output=True, text=True, timeout=120, env=env)
    assert bad.returncode == 1, bad.stdout + bad.stderr
    assert "FAIL kalman_cv list_predictors" in bad.stdout and "FAIL kalman_cv create_session" in bad.stdout


def _broken_example(bug):
    """The example's servicer with one contract bug, served in this process: (server, address)."""
    spec = importlib.util.spec_from_file_location("external_predictor", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)

    class Broken(example.PredictorService):
        def _observe(self, request):
            if bug == "unknown_session_invalid" and self._session(request.session_id) is None:
                return grpc.StatusCode.INVALID_ARGUMENT, "no such session", None
            if bug == "ignores_begin_round":
                request.begin_round = False
            code, message, response = super()._observe(request)
            if bug == "short_trajectory" and response is not None:
                for trajectory in response.prediction.trajectories:
                    del trajectory.xy[-2:]
            return code, message, response

    args = argparse.Namespace(process_noise=0.5, position_sd=0.1, velocity_sd=0.3, max_sessions=64)
    server = grpc.server(futures.ThreadPoolExecutor(max_workers=4))
    example._proto.predictor_pb2_grpc.add_PredictorServiceServicer_to_server(Broken(args), server)
    port = server.add_insecure_port("127.0.0.1:0")
    server.start()
    return server, f"127.0.0.1:{port}"


@pytest.mark.parametrize("bug, caught_by", [
    ("short_trajectory", {"observe_prediction", "observe_horizons", "observe_stream"}),
    ("ignores_begin_round", {"observe_steps_and_rounds", "observe_stream"}),
    ("unknown_session_invalid", {"unknown_session_is_not_found"}),
])
def test_the_compliance_suite_catches_a_broken_endpoint(bug, caught_by):
    server, address = _broken_example(bug)
    try:
        results = compliance.run(address, KIND)
    finally:
        server.stop(None)
    failed = {name for name, error, _ in results if error is not None}
    assert caught_by <= failed, f"{bug}: failed {sorted(failed)}"
    assert {"list_predictors", "create_session"}.isdisjoint(failed), sorted(failed)


def test_list_predictors_describes_the_kind(external):
    with compliance.Target(external, KIND) as target:
        listed = target.listed()
    assert list(listed.kinds) == [KIND]
    info = listed.predictors[0]
    assert (info.kind, info.has_theta, info.robot_is_belief, info.goal_driven) == (KIND, False, False, False)
    assert (info.max_agents, info.max_horizon) == (64, 200)


def test_the_kalman_filter_extrapolates_a_steady_walker_and_smooths_a_noisy_velocity(external):
    client = PredictorClient(external)
    scene = {"agents": [{"kind": "human", "goal": (10.0, 0.0)}, {"kind": "robot", "goal": (0.0, 0.0)}],
             "dt": 0.4, "horizon": 5}
    with client.create_session(KIND, scene) as session:
        for step in range(6):
            t = 0.4 * step
            # The human walks at (1, 0.5) m/s; its measured velocity alternates ±0.4 m/s around it.
            noise = 0.4 if step % 2 else -0.4
            pred = session.observe([[1.0 * t, 0.5 * t], [5.0, 1.0]], [[1.0 + noise, 0.5], [0.0, 0.0]], time=t)
    human = pred.trajectories[0]
    assert human.shape == (6, 2)
    speed = (human[5] - human[0]) / (5 * 0.4)
    assert abs(speed[1] - 0.5) < 0.05, speed
    assert abs(speed[0] - 1.0) < 0.25, f"filtered speed {speed}: the ±0.4 m/s velocity noise was not smoothed"
    assert np.allclose(pred.trajectories[1], [[5.0, 1.0]] * 6, atol=0.05)  # the robot stands still
    client.close()


def test_sigterm_ends_the_example_with_status_zero():
    ext = External()
    client = PredictorClient(ext.address)
    client.create_session(KIND, {"agents": [{"kind": "human", "goal": (1.0, 0.0)}], "dt": 0.4, "horizon": 2})
    client.close()
    start = time.monotonic()
    assert ext.stop() == 0
    assert time.monotonic() - start < 10.0


# ---------------------------------------------------------------------------------------------
# atom-bench and atom-bridge drive it.

def test_atom_bench_runs_the_closed_loop_with_atomd_for_env_and_planner_and_the_example_predicting(
        external, address, tmp_path):
    out = tmp_path / "bench"
    run = subprocess.run([binary("ATOM_GYM_BENCH", "atom-bench"), "--server", address, "--predictor-server", external,
                          "--scenario", "exchange", "--rounds", "2", "--no-plots", "--jobs", "1", "--out", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    with open(out / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["predictor"], r["round"]) for r in rows] == [(KIND, "1"), (KIND, "2")]
    for r in rows:
        assert math.isfinite(float(r["ade"])) and float(r["ade"]) >= 0.0
        assert r["belief_ade"] == "", "kalman_cv's ListPredictors says robot_is_belief = false"
    summary = json.loads((out / "summary.json").read_text())
    assert KIND in json.dumps(summary)
    assert KIND in run.stdout


def test_atom_bench_with_only_a_predictor_server_plays_env_and_planner_in_process(external, tmp_path):
    out = tmp_path / "bench"
    run = subprocess.run([binary("ATOM_GYM_BENCH", "atom-bench"), "--predictor-server", external, "--predictors", KIND,
                          "--scenario", "corridor", "--rounds", "1", "--no-plots", "--out", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    with open(out / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["scenario"], r["predictor"]) for r in rows] == [("corridor", KIND)]
    assert math.isfinite(float(rows[0]["ade"]))


def test_atom_bench_names_the_servers_kinds_for_a_kind_it_lacks(external, address, tmp_path):
    bench = binary("ATOM_GYM_BENCH", "atom-bench")
    common = ["--scenario", "exchange", "--rounds", "1", "--no-plots", "--out", str(tmp_path / "b")]
    lacking = subprocess.run([bench, "--server", address, "--predictors", KIND, *common],
                             capture_output=True, text=True, timeout=120)
    assert lacking.returncode == 2, lacking.stderr
    assert f"unknown predictor '{KIND}'" in lacking.stderr and "atom, game_static, cv, sf" in lacking.stderr
    wrong = subprocess.run([bench, "--server", address, "--predictor-server", external, "--predictors", "atom",
                            *common], capture_output=True, text=True, timeout=120)
    assert wrong.returncode == 2, wrong.stderr
    assert f"the server at {external} offers {KIND}" in wrong.stderr


def _walkers_csv(path):
    """Two people crossing at constant velocity, 10 frames 0.4 s apart: t,id,x,y."""
    with open(path, "w") as f:
        for k in range(10):
            t = 0.4 * k
            f.write(f"{t:.1f},1,{0.8 * t:.4f},0.0\n{t:.1f},2,{6.0 - 1.0 * t:.4f},1.0\n")


def test_atom_bridge_feeds_a_recording_to_the_example(external, tmp_path):
    data = tmp_path / "walkers.csv"
    _walkers_csv(data)
    run = subprocess.run([binary("ATOM_GYM_BRIDGE", "atom-bridge"), "--server", external, "--predictor", KIND,
                          "--input", str(data), "--horizon", "4", "--goal", "1:8,0", "--goal", "2:0,1"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    lines = [json.loads(line) for line in run.stdout.splitlines()]
    assert len(lines) == 10
    assert all(line["predictor"] == KIND for line in lines)
    last = lines[-1]
    by_id = {a["id"]: a for a in last["agents"]}
    assert len(by_id[1]["trajectory"]) == 4
    # Constant velocities (0.8, 0) and (-1, 0) m/s: knot k = now + k·0.4·v, to the filter's precision.
    for agent, velocity in ((1, (0.8, 0.0)), (2, (-1.0, 0.0))):
        a = by_id[agent]
        for k, (x, y) in enumerate(a["trajectory"], start=1):
            assert x == pytest.approx(a["x"] + 0.4 * k * velocity[0], abs=0.05), (agent, k)
            assert y == pytest.approx(a["y"] + 0.4 * k * velocity[1], abs=0.05), (agent, k)


def test_atom_bridge_refuses_a_kind_the_example_lacks_naming_its_kinds(external, tmp_path):
    data = tmp_path / "walkers.csv"
    _walkers_csv(data)
    run = subprocess.run([binary("ATOM_GYM_BRIDGE", "atom-bridge"), "--server", external, "--predictor", "atom",
                          "--input", str(data)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2, run.stderr
    assert f"it offers: {KIND}" in run.stderr
    assert run.stdout == ""


def test_atom_bridge_waits_for_a_predictor_server_that_is_not_up_yet(tmp_path):
    data = tmp_path / "walkers.csv"
    _walkers_csv(data)
    with socket.socket() as probe:  # a port nobody listens on (yet)
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    bridge = subprocess.Popen([binary("ATOM_GYM_BRIDGE", "atom-bridge"), "--server", f"127.0.0.1:{port}",
                               "--predictor", KIND, "--input", str(data), "--timeout", "2"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(1.0)
        assert bridge.poll() is None, "the bridge gave up on a server that is not up yet"
        late = External(listen=f"127.0.0.1:{port}")
        out, err = bridge.communicate(timeout=60)
        assert late.stop() == 0
    finally:
        if bridge.poll() is None:
            bridge.kill()
    assert bridge.returncode == 0, err
    assert "asking again" in err
    lines = [json.loads(line) for line in out.splitlines()]
    assert len(lines) == 10 and all(line["predictor"] == KIND for line in lines)
