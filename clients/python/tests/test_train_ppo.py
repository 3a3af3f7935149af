"""The PPO example (clients/python/examples/train_ppo.py) end to end against a real atomd: a
few hundred seeded steps, finite losses, the files written, the exported policy equal to the
torch actor, and (when atom-bench is built) the exported policy in atom-bench's closed loop."""

import importlib.util
import json
import math
import os
import pathlib

import numpy as np
import pytest

import torch  # python3-torch is a dependency (deploy/install-deps.sh): never skipped

from conftest import REPO_ROOT, atomd_path  # noqa: E402

EXAMPLE = REPO_ROOT / "clients" / "python" / "examples" / "train_ppo.py"
# atom-bench sits next to atomd (both in the build's bin/, part of ALL).
BENCH = pathlib.Path(os.environ.get("ATOM_GYM_BENCH", pathlib.Path(atomd_path()).parent / "atom-bench"))


def load_example():
    spec = importlib.util.spec_from_file_location("train_ppo", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def smoke_args(ppo, out, *extra):
    return ppo.parse_args(["--scenario", "exchange", "--out", str(out), "--seed", "3", "--steps", "384",
                           "--num-envs", "4", "--rollout", "32", "--epochs", "2", "--minibatches", "2",
                           "--eval-every", "2", "--log-every", "1", "--minutes", "0", *extra])


def test_training_runs_end_to_end_and_writes_its_files(address, tmp_path):
    ppo = load_example()
    args = smoke_args(ppo, tmp_path)
    lines = []
    result = ppo.train(args, address, log=lines.append)
    assert result["env_steps"] == 384 and len(result["rows"]) == 3
    for row in result["rows"]:
        for key in ("policy_loss", "value_loss", "entropy", "approx_kl"):
            assert math.isfinite(row[key]), (key, row)
    assert result["rows"][-1]["episodes"] + result["rows"][0]["episodes"] >= 1, "exchange rounds last ~20 steps"
    for name in ("curve.csv", "curve.png", "policy.json", "policy.pt"):
        assert (tmp_path / name).stat().st_size > 0, name
    curve = ppo.read_curve(tmp_path / "curve.csv")
    assert [r["env_steps"] for r in curve] == [128, 256, 384]
    assert math.isfinite(curve[-1]["greedy_success_rate"])
    assert (tmp_path / "curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    # The export is the torch actor's deterministic action.
    doc = json.loads((tmp_path / "policy.json").read_text())
    assert doc["format"] == "atom-gym-mlp-policy" and doc["input_size"] == 19 and doc["scenario"] == "exchange"
    checkpoint = torch.load(tmp_path / "policy.pt")
    model = ppo.ActorCritic(19, args.hidden, doc["action_scale"], args.init_std)
    model.actor.load_state_dict(checkpoint["actor"])
    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 3.0, size=(5, 19))
    z = np.clip((x - np.array(doc["obs_mean"])) / np.array(doc["obs_std"]), -doc["obs_clip"], doc["obs_clip"])
    with torch.no_grad():
        expected = model.mean(torch.tensor(z, dtype=torch.float32)).numpy()
    h = z
    for layer in doc["layers"]:
        h = np.array(layer["weight"]) @ h.T
        h = h.T + np.array(layer["bias"])
        h = np.tanh(h) if layer["activation"] == "tanh" else h
    np.testing.assert_allclose(doc["action_scale"] * np.tanh(h), expected, atol=1e-5)

    # Seeded: the same run gives the same curve.
    again = ppo.train(smoke_args(ppo, tmp_path / "again"), address, log=lambda s: None)
    assert [r["return_mean"] for r in again["rows"]] == [r["return_mean"] for r in result["rows"]]


def test_prediction_augmented_observations(address, tmp_path):
    ppo = load_example()
    args = smoke_args(ppo, tmp_path, "--predictor", "cv", "--horizon", "3", "--steps", "128", "--no-eval")
    result = ppo.train(args, address, log=lambda s: None)
    assert math.isfinite(result["rows"][-1]["policy_loss"])
    doc = json.loads((tmp_path / "policy.json").read_text())
    assert (doc["predictor"], doc["prediction_horizon"], doc["input_size"]) == ("cv", 3, 19 + 2 * 3)


def test_the_exported_policy_runs_in_atom_bench(address, tmp_path):
    assert os.access(BENCH, os.X_OK), f"atom-bench not built at {BENCH} (build it; or set ATOM_GYM_BENCH)"
    ppo = load_example()
    args = smoke_args(ppo, tmp_path, "--steps", "128", "--atom-bench", str(BENCH))
    ppo.train(args, address, log=lambda s: None)
    text, table = ppo.evaluate(args, tmp_path / "policy.json", tmp_path, log=lambda s: None, baselines=False)
    assert table["ppo (mlp)/none"]["rounds"] == 8
    assert "| ppo (mlp) | none | 8 |" in text
    assert (tmp_path / "eval" / "mlp" / "metrics.csv").is_file()
