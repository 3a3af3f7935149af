#!/usr/bin/python3
"""Plots of an atom-bench run (paper Figs. 2-4 style), written as PNGs next to the data.

    plots.py OUT_DIR        # reads OUT_DIR/summary.json, rounds.jsonl, episodes.jsonl

rounds_<scenario>.png       per-round ADE, detour and minimum distance per predictor (Fig. 2)
doorway_time_to_goal.png    doorway time-to-goal per round, collision rounds marked (Fig. 3)
trajectories_<scenario>.png AToM's predicted vs actual trajectories, first/middle/last round (Fig. 4)
theta_<scenario>.png        AToM's theta-hat over the run: the human's belief about every agent
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLORS = {"atom": "tab:red", "game_static": "tab:purple", "cv": "tab:blue", "sf": "tab:green", "none": "tab:gray"}


def load_jsonl(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def mean_ci(entry):
    m = entry["mean"]
    ci = entry["ci95"] if entry["ci95"] is not None else 0.0
    return (float("nan") if m is None else m), ci


def plot_rounds(summary, out):
    for scenario, predictors in summary["scenarios"].items():
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
        for name, key, ax in (("ADE [m]", "ade", axes[0]), ("detour [m]", "detour", axes[1]),
                              ("min distance [m]", "min_dist", axes[2])):
            for predictor, p in predictors.items():
                rounds = [r["round"] for r in p["rounds"]]
                values = [mean_ci(r[key]) for r in p["rounds"]]
                m = [v[0] for v in values]
                ci = [v[1] for v in values]
                color = COLORS.get(predictor)
                ax.plot(rounds, m, "o-", label=predictor, color=color)
                ax.fill_between(rounds, [a - b for a, b in zip(m, ci)], [a + b for a, b in zip(m, ci)],
                                color=color, alpha=0.15)
            if key == "min_dist":
                ax.axhline(0.5, color="black", linestyle=":", linewidth=1, label="collision (0.5 m)")
            ax.set_xlabel("round")
            ax.set_ylabel(name)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.suptitle(f"{scenario}: per-round metrics (mean and 95% CI over seeds)")
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"rounds_{scenario}.png"), dpi=110)
        plt.close(fig)


def plot_doorway(summary, out):
    if "doorway" not in summary["scenarios"]:
        return
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for predictor, p in summary["scenarios"]["doorway"].items():
        rounds = [r["round"] for r in p["rounds"]]
        ttg = [mean_ci(r["time_to_goal"])[0] for r in p["rounds"]]
        ax.plot(rounds, ttg, "o-", label=predictor, color=COLORS.get(predictor))
        hit = [(r["round"], t) for r, t in zip(p["rounds"], ttg) if (r["collisions"]["mean"] or 0) > 0]
        if hit:
            ax.plot([h[0] for h in hit], [h[1] for h in hit], "x", color="red", markersize=12, markeredgewidth=3)
    ax.plot([], [], "x", color="red", markersize=10, markeredgewidth=3, label="collision")
    for edge in (5.5, 10.5):
        ax.axvline(edge, color="gray", linewidth=0.8)
    ax.text(3, ax.get_ylim()[1], "conservative", ha="center", va="bottom", fontsize=8)
    ax.text(8, ax.get_ylim()[1], "cooperative", ha="center", va="bottom", fontsize=8)
    ax.text(13, ax.get_ylim()[1], "aggressive", ha="center", va="bottom", fontsize=8)
    ax.set_xlabel("round")
    ax.set_ylabel("time to goal [s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "doorway_time_to_goal.png"), dpi=110)
    plt.close(fig)


def plot_trajectories_and_theta(episodes, out):
    runs = {}
    for e in episodes:
        if e["predictor"] != "atom":
            continue
        key = (e["scenario"], e["seed"])
        runs.setdefault(key, []).append(e)
    done = set()
    for (scenario, seed), steps in sorted(runs.items()):
        if scenario in done:
            continue
        done.add(scenario)
        rounds = sorted({e["round"] for e in steps})
        chosen = [rounds[0], rounds[len(rounds) // 2], rounds[-1]]
        fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
        for ax, r in zip(axes, chosen):
            knots = [e for e in steps if e["round"] == r]
            names = [a["name"] for a in knots[0]["agents"]]
            kinds = [a["kind"] for a in knots[0]["agents"]]
            for i, name in enumerate(names):
                xs = [k["agents"][i]["x"] for k in knots]
                ys = [k["agents"][i]["y"] for k in knots]
                color = "black" if kinds[i] == "robot" else f"C{i}"
                ax.plot(xs, ys, "-", color=color, linewidth=2, label=f"{name} (actual)")
            at = knots[min(1, len(knots) - 1)]  # the paper plots predictions at the second step
            if "prediction" in at:
                for i, traj in enumerate(at["prediction"]["trajectories"]):
                    color = "black" if kinds[i] == "robot" else f"C{i}"
                    label = "human-predicted robot" if kinds[i] == "robot" else f"{names[i]} (predicted)"
                    ax.plot([q[0] for q in traj], [q[1] for q in traj], "--o", color=color, markersize=3,
                            alpha=0.7, label=label)
            ax.set_title(f"round {r}")
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=7)
        fig.suptitle(f"{scenario}: AToM predictions at step 1 vs what happened (seed {seed})")
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"trajectories_{scenario}.png"), dpi=110)
        plt.close(fig)

        # theta-hat over the whole run (every knot), round boundaries marked.
        series = [(e["round"], e["step"], e["prediction"]["theta"], e["prediction"]["theta_sd"])
                  for e in steps if "prediction" in e and "theta" in e["prediction"]]
        if not series:
            continue
        names = [a["name"] for a in steps[0]["agents"]]
        t = list(range(len(series)))
        fig, axes = plt.subplots(1, 2, figsize=(12, 3.6))
        for j, (label, ax) in enumerate(((r"$v_{max}$ [m/s]", axes[0]), ("preferred distance d [m]", axes[1]))):
            for i, name in enumerate(names):
                m = [s[2][2 * i + j] for s in series]
                sd = [s[3][2 * i + j] for s in series]
                ax.plot(t, m, label=name, color="black" if steps[0]["agents"][i]["kind"] == "robot" else f"C{i}")
                ax.fill_between(t, [a - b for a, b in zip(m, sd)], [a + b for a, b in zip(m, sd)], alpha=0.15,
                                color="black" if steps[0]["agents"][i]["kind"] == "robot" else f"C{i}")
            for k in range(1, len(series)):
                if series[k][0] != series[k - 1][0]:
                    ax.axvline(k, color="gray", linewidth=0.5)
            ax.set_xlabel("step (all rounds; grey lines: new round)")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.suptitle(f"{scenario}: the human's belief about every agent (AToM theta-hat, ±1 sd)")
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"theta_{scenario}.png"), dpi=110)
        plt.close(fig)


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = argv[1]
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    plot_rounds(summary, out)
    plot_doorway(summary, out)
    plot_trajectories_and_theta(load_jsonl(os.path.join(out, "episodes.jsonl")), out)
    pngs = sorted(p for p in os.listdir(out) if p.endswith(".png"))
    # Names only: atom-bench has us draw in a staging folder and moves the plots into --out after.
    print(f"plots: {', '.join(pngs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
