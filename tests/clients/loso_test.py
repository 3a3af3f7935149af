"""clients/bench/loso.py: the leave-one-scene-out rule, on its own output, and its argument errors.

Runs the real atom-bench on the real ETH/UCY files (one window per scene, two grid points).
Environment: ATOM_BENCH (atom-bench), ATOM_ETHUCY (the data folder), LOSO (the script).
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

BENCH = os.environ["ATOM_BENCH"]
DATA = os.environ["ATOM_ETHUCY"]
LOSO = os.environ["LOSO"]
TEST = ["eth", "hotel", "univ", "zara1", "zara2"]
TRAIN = ["zara3_trainonly", "uni_examples_trainonly"]


def loso(*args):
    return subprocess.run([sys.executable, LOSO, "--bench", BENCH, "--data", DATA, *args],
                          capture_output=True, text=True, timeout=600)


class LosoTest(unittest.TestCase):
    def test_each_scene_is_chosen_on_the_others_and_scored_on_itself(self):
        with tempfile.TemporaryDirectory() as out:
            done = loso("--out", out, "--grid", "process-sd-vmax=0.03,0.4", "--tune-windows", "1",
                        "--eval-windows", "1")
            self.assertEqual(done.returncode, 0, done.stderr)
            with open(os.path.join(out, "loso.json")) as f:
                result = json.load(f)
            runs = result["tuning_runs"]
            self.assertEqual([r["point"] for r in runs],
                             [{"process-sd-vmax": "0.03"}, {"process-sd-vmax": "0.4"}])
            for row in result["held_out"]:
                others = [s for s in TEST if s != row["scene"]] + TRAIN
                scores = [sum(r["rows"][f"atom/{s}"]["ade"] for s in others) / len(others) for r in runs]
                best = min(range(len(scores)), key=lambda i: (scores[i], i))
                self.assertEqual(row["chosen"], runs[best]["point"], row["scene"])
                self.assertAlmostEqual(row["tuning_mean_ade"], scores[best], places=12)
                chosen_dir = "process-sd-vmax=" + row["chosen"]["process-sd-vmax"]
                with open(os.path.join(out, "eval", chosen_dir, "dataset_metrics.csv")) as f:
                    line = next(l for l in f if l.startswith(row["scene"] + ",atom,"))
                self.assertAlmostEqual(row["atom_ade"], float(line.split(",")[5]), places=9)
            self.assertIn("| **mean** |", open(os.path.join(out, "loso.md")).read())

    def test_bad_arguments_exit_2_naming_them(self):
        with tempfile.TemporaryDirectory() as out:
            for args, word in ((["--grid", "process-sd-vmax"], "NAME=V1"),
                               (["--grid", "process-sd-vmax=0.1,fast"], "'fast'"),
                               ([], "--grid"),
                               (["--grid", "prior-distance=0", "--jobs", "0"], "--jobs")):
                done = loso("--out", out, *args)
                self.assertEqual(done.returncode, 2, (args, done.stderr))
                self.assertIn(word, done.stderr, args)

    def test_a_failing_run_exits_1_with_its_error(self):
        with tempfile.TemporaryDirectory() as out:
            done = loso("--out", out, "--grid", "process-sd-vmax=99", "--tune-windows", "1")
            self.assertEqual(done.returncode, 1, done.stderr)
            self.assertIn("--process-sd-vmax", done.stderr)


if __name__ == "__main__":
    unittest.main()
