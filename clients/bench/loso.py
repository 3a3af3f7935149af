#!/usr/bin/python3
"""Leave-one-scene-out choice of AToM's dataset parameters on ETH/UCY, and the held-out result.

For each test scene s of ETH, HOTEL, UNIV, ZARA1, ZARA2, a grid point is chosen on the *other*
four test scenes plus the two train-only recordings (zara3, uni_examples): the point with the
lowest mean ADE over those six (ties: the first in grid order). Scene s's own numbers never
take part in its choice. Then s is evaluated with its point, and CV on the same windows.

  loso.py --bench build/release/bin/atom-bench --data ../shared/data/ethucy --out out/loso \\
          --grid process-sd-vmax=0.03,0.1,0.2,0.3 --grid prior-distance=0,0.8 \\
          --tune-windows 30 --eval-windows 0

--grid NAME=V1,V2,...: an atom-bench flag and its values; several --grid flags span their
product. --tune-windows / --eval-windows: atom-bench --max-windows of the choosing runs and of
the held-out runs (0: the full test sets). AToM runs with the heading goal (no oracle).

Writes loso.json (every run's rows, the choices, the held-out table) and loso.md (the table)
into --out, and prints the table. Exit 0, also when the goal is not met; 2 on bad arguments, 1
if a run fails.
"""
import argparse
import csv
import itertools
import json
import os
import subprocess
import sys

TEST_SCENES = ["eth", "hotel", "univ", "zara1", "zara2"]
TRAIN_SCENES = ["zara3_trainonly", "uni_examples_trainonly"]


def parse_grid(items):
    grid = []
    for item in items:
        name, sep, values = item.partition("=")
        if not sep or not name or not values:
            raise ValueError(f"--grid {item!r}: expected NAME=V1,V2,...")
        parsed = []
        for v in values.split(","):
            try:
                float(v)
            except ValueError:
                raise ValueError(f"--grid {item!r}: {v!r} is not a number") from None
            parsed.append(v)
        grid.append((name, parsed))
    return grid


def points(grid):
    names = [n for n, _ in grid]
    return [dict(zip(names, combo)) for combo in itertools.product(*[v for _, v in grid])]


def label(point):
    return "_".join(f"{k}={v}" for k, v in point.items()) or "defaults"


def run_bench(args, out_dir, predictors, windows, point, train):
    cmd = [args.bench, "--dataset", args.data, "--predictors", predictors, "--goals", "heading",
           "--max-windows", str(windows), "--jobs", str(args.jobs), "--out", out_dir, "--no-plots"]
    for k, v in point.items():
        cmd += [f"--{k}", v]
    if train:
        cmd.append("--train-scenes")
    print("  $", " ".join(cmd), file=sys.stderr, flush=True)
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"atom-bench exited {done.returncode}: {done.stderr.strip()[-500:]}")
    rows = {}
    with open(os.path.join(out_dir, "dataset_metrics.csv"), newline="") as f:
        for r in csv.DictReader(f):
            rows[(r["predictor"], r["scene"])] = {"ade": float(r["ade"]), "fde": float(r["fde"]),
                                                  "windows": int(r["windows"]), "samples": int(r["samples"])}
    return rows


def choose(tuned, held_out):
    """The index of the tuning run with the lowest mean ADE over every scene but held_out (ties:
    the first), and that mean."""
    others = [s for s in TEST_SCENES if s != held_out] + TRAIN_SCENES
    best, best_score = None, None
    for i, rows in enumerate(tuned):
        score = sum(rows[("atom", s)]["ade"] for s in others) / len(others)
        if best_score is None or score < best_score:
            best, best_score = i, score
    return best, best_score


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bench", required=True)
    parser.add_argument("--data", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--grid", action="append", default=[])
    parser.add_argument("--tune-windows", type=int, default=30)
    parser.add_argument("--eval-windows", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    try:
        grid = parse_grid(args.grid)
    except ValueError as e:
        print(f"loso.py: {e}", file=sys.stderr)
        return 2
    if not grid:
        print("loso.py: give at least one --grid NAME=V1,V2,...", file=sys.stderr)
        return 2
    if args.tune_windows < 0 or args.eval_windows < 0 or args.jobs < 1:
        print("loso.py: --tune-windows and --eval-windows must be >= 0, --jobs >= 1", file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    grid_points = points(grid)

    try:
        print(f"choosing: {len(grid_points)} grid points, {args.tune_windows or 'all'} windows per scene",
              file=sys.stderr)
        tuned = [run_bench(args, os.path.join(args.out, "tune", label(p)), "atom", args.tune_windows, p, True)
                 for p in grid_points]
        choices = {s: choose(tuned, s) for s in TEST_SCENES}
        print(f"held-out runs: {args.eval_windows or 'all'} windows per scene", file=sys.stderr)
        evaluated = {}
        for i in sorted({i for i, _ in choices.values()}):
            evaluated[i] = run_bench(args, os.path.join(args.out, "eval", label(grid_points[i])), "atom",
                                     args.eval_windows, grid_points[i], False)
        cv = run_bench(args, os.path.join(args.out, "eval", "cv"), "cv", args.eval_windows, {}, False)
    except RuntimeError as e:
        print(f"loso.py: {e}", file=sys.stderr)
        return 1

    table = []
    for s in TEST_SCENES:
        i, score = choices[s]
        a, c = evaluated[i][("atom", s)], cv[("cv", s)]
        table.append({"scene": s, "chosen": grid_points[i], "tuning_mean_ade": score, "windows": a["windows"],
                      "samples": a["samples"], "atom_ade": a["ade"], "atom_fde": a["fde"], "cv_ade": c["ade"],
                      "cv_fde": c["fde"]})
    mean = {k: sum(r[k] for r in table) / len(table) for k in ("atom_ade", "atom_fde", "cv_ade", "cv_fde")}
    goal = {
        "mean_ade_5pct_below_cv": mean["atom_ade"] <= 0.95 * mean["cv_ade"],
        "mean_fde_below_cv": mean["atom_fde"] < mean["cv_fde"],
        "no_scene_5pct_worse": all(r["atom_ade"] <= 1.05 * r["cv_ade"] for r in table),
    }

    names = [n for n, _ in grid]
    lines = ["| scene | chosen (" + ", ".join(f"`--{n}`" for n in names) + ") | samples | atom ADE / FDE | "
             "cv ADE / FDE | ADE vs cv |", "| --- | --- | --- | --- | --- | --- |"]
    for r in table:
        lines.append(f"| {r['scene']} | {', '.join(r['chosen'][n] for n in names)} | {r['samples']} | "
                     f"{r['atom_ade']:.3f} / {r['atom_fde']:.3f} | {r['cv_ade']:.3f} / {r['cv_fde']:.3f} | "
                     f"{100 * (r['atom_ade'] / r['cv_ade'] - 1):+.1f} % |")
    lines.append(f"| **mean** | | | **{mean['atom_ade']:.3f} / {mean['atom_fde']:.3f}** | "
                 f"{mean['cv_ade']:.3f} / {mean['cv_fde']:.3f} | "
                 f"{100 * (mean['atom_ade'] / mean['cv_ade'] - 1):+.1f} % |")
    lines.append("")
    lines.append("goal: " + ", ".join(f"{k} {'yes' if v else 'NO'}" for k, v in goal.items()))
    text = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, "loso.md"), "w") as f:
        f.write(text)
    with open(os.path.join(args.out, "loso.json"), "w") as f:
        json.dump({"grid": {n: v for n, v in grid}, "tune_windows": args.tune_windows,
                   "eval_windows": args.eval_windows, "test_scenes": TEST_SCENES, "train_scenes": TRAIN_SCENES,
                   "tuning_runs": [{"point": p, "rows": {f"{k[0]}/{k[1]}": v for k, v in tuned[i].items()}}
                                   for i, p in enumerate(grid_points)],
                   "held_out": table, "mean": mean, "goal": goal}, f, indent=1)
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
