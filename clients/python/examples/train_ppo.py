#!/usr/bin/python3
"""PPO for the AToM Gym robot over AtomVectorEnv, with an evaluation in the paper's terms.

    ./run train exchange                        # trains, evaluates, prints where the files are
    /usr/bin/python3 clients/python/examples/train_ppo.py --scenario doorway --predictor atom

Algorithm (PPO, Schulman et al. 2017, written here from the paper's equations): N
environments of the scenario step as one batch (AtomVectorEnv, same-step autoreset; every
reset starts the env's next round, so training cycles through all the rounds). Each update
collects T steps per env with a Gaussian policy, computes advantages with GAE(γ, λ), and runs
E epochs of minibatch Adam steps on the clipped surrogate

    L = −E[min(ρ·Â, clip(ρ, 1 ± ε)·Â)] + c_v·E[(V − R)²] − c_e·E[H(π)],   ρ = π(a|s) / π_old(a|s).

Networks: actor and critic are separate MLPs (tanh hidden layers); the actor's mean is
max_speed·tanh(MLP(z)), its standard deviation a state-independent learned vector; the env
receives the sample clipped to the action box (it clips again to the speed disc).
Inputs are normalised in the policy: z = clip((x − μ)/σ, ±10) with a running mean and
variance of the observations seen so far (frozen into the exported weights).

The end of a round is a true end: the observation carries the round, the step and the time,
and a round that runs out of time (its humans' scripts are done) gives no further reward,
so truncation is treated as termination (no bootstrap).

Prediction-augmented observations: --predictor atom (or cv, sf) attaches that predictor to
every sub-env, and each observation row also carries every human's predicted positions over
the next --horizon knots (env/vector_env.h).

Outputs in --out (default out/train/<scenario>[_<predictor>]):
  curve.csv, curve.png   per update: env steps, wall time, mean episode return, success rate
                         (goal reached), collisions per episode of the training episodes, the
                         deterministic policy's success over all rounds (every --eval-every
                         updates), losses, KL, entropy
  policy.json            the deterministic policy (normaliser + actor layers) for atom-bench
                         --planner mlp (clients/bench/mlp_policy.h)
  policy.pt              torch checkpoint (actor, critic, normaliser, args)
  eval/                  atom-bench's outputs for the trained policy, sampling_mpc with atom and
                         cv, and go_to_goal over all rounds; eval.md, the comparison table
                         (aggregated from atom-bench's rounds.jsonl: the metrics are atom-bench's)

The server: --address of a running atomd, or (default) a private atomd started from --atomd.

    train_ppo.py --compare OUT.png LABEL=curve.csv LABEL=curve.csv   # several curves in one figure
"""

import argparse
import csv
import json
import math
import os
import pathlib
import subprocess
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[2]
sys.path.insert(0, str(HERE.parent))

import torch  # noqa: E402
from torch import nn  # noqa: E402

import atom_gym  # noqa: E402
from atom_gym.local_server import LocalServer  # noqa: E402
from atom_gym.vector_env import AtomVectorEnv  # noqa: E402

OBS_CLIP = 10.0
STD_FLOOR = 1e-2  # the normaliser's σ never drops below this (constant features: radii, kinds, goals)


# ---- model ------------------------------------------------------------------------------

class RunningNorm:
    """Running mean and variance of observation rows (Chan et al.'s parallel update, float64)."""

    def __init__(self, size):
        self.mean = np.zeros(size)
        self.var = np.ones(size)
        self.count = 1e-4

    def update(self, rows):
        rows = np.asarray(rows, dtype=np.float64)
        n = rows.shape[0]
        batch_mean, batch_var = rows.mean(axis=0), rows.var(axis=0)
        delta = batch_mean - self.mean
        total = self.count + n
        self.mean = self.mean + delta * n / total
        m2 = self.var * self.count + batch_var * n + delta ** 2 * self.count * n / total
        self.var = m2 / total
        self.count = total

    @property
    def std(self):
        return np.maximum(np.sqrt(self.var), STD_FLOOR)

    def normalise(self, rows):
        z = (np.asarray(rows, dtype=np.float64) - self.mean) / self.std
        return np.clip(z, -OBS_CLIP, OBS_CLIP).astype(np.float32)

    def state(self):
        return {"mean": self.mean.tolist(), "var": self.var.tolist(), "count": self.count}


def mlp(sizes, out_gain):
    layers = []
    for i in range(len(sizes) - 1):
        linear = nn.Linear(sizes[i], sizes[i + 1])
        last = i == len(sizes) - 2
        nn.init.orthogonal_(linear.weight, out_gain if last else math.sqrt(2.0))
        nn.init.zeros_(linear.bias)
        layers.append(linear)
        if not last:
            layers.append(nn.Tanh())
    return nn.Sequential(*layers)


class ActorCritic(nn.Module):
    def __init__(self, obs_size, hidden, action_scale, init_std):
        super().__init__()
        self.actor = mlp([obs_size] + hidden + [2], 0.01)
        self.critic = mlp([obs_size] + hidden + [1], 1.0)
        self.action_scale = float(action_scale)
        self.log_std = nn.Parameter(torch.full((2,), math.log(init_std * action_scale)))

    def mean(self, z):
        return self.action_scale * torch.tanh(self.actor(z))

    def dist(self, z):
        return torch.distributions.Normal(self.mean(z), self.log_std.exp().expand(z.shape[0], 2))

    def value(self, z):
        return self.critic(z).squeeze(-1)


def export_policy(model, norm, path, scenario, predictor, horizon, base_size):
    """The deterministic policy as atom-bench's JSON (clients/bench/mlp_policy.h)."""
    layers = []
    linears = [m for m in model.actor if isinstance(m, nn.Linear)]
    for i, linear in enumerate(linears):
        layers.append({"weight": linear.weight.detach().double().tolist(),
                       "bias": linear.bias.detach().double().tolist(),
                       "activation": "none" if i == len(linears) - 1 else "tanh"})
    doc = {"format": "atom-gym-mlp-policy", "version": 1, "scenario": scenario, "predictor": predictor or "",
           "prediction_horizon": horizon if predictor else 0, "base_observation_size": base_size,
           "input_size": int(norm.mean.shape[0]), "obs_mean": norm.mean.tolist(), "obs_std": norm.std.tolist(),
           "obs_clip": OBS_CLIP, "layers": layers, "action_scale": model.action_scale}
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(doc, allow_nan=False))
    tmp.replace(path)


# ---- rollouts ---------------------------------------------------------------------------

class StaggeredEnvs:
    """G AtomVectorEnvs side by side, group g starting at round ⌊g·R/G⌋, stepped concurrently
    and seen as one batch of N envs. A single vector env's reset applies to every env, so
    its envs would all play the same round at the same time (a batch of one round per update,
    and a policy that forgets the other rounds between updates); staggering the groups puts
    every round in every batch from the start."""

    def __init__(self, address, scenario, num_envs, groups, seed, **kwargs):
        from concurrent.futures import ThreadPoolExecutor
        base, extra = divmod(num_envs, groups)
        self.sizes = [base + (1 if g < extra else 0) for g in range(groups)]
        self.parts = []
        try:
            offset = 0
            for size in self.sizes:
                self.parts.append(AtomVectorEnv(address, scenario, num_envs=size, seed=seed + offset, **kwargs))
                offset += size
        except BaseException:
            self.close()
            raise
        first = self.parts[0]
        self.single_observation_space = first.single_observation_space
        self.single_action_space = first.single_action_space
        self.env_spec = first.env_spec
        self.num_envs = num_envs
        self._pool = ThreadPoolExecutor(max_workers=groups)

    def reset(self, seed):
        rounds = int(self.env_spec.num_rounds)
        groups = len(self.parts)
        obs, offset = [], 0
        for g, part in enumerate(self.parts):
            o, _ = part.reset(seed=seed + offset, options={"round": (g * rounds) // groups})
            obs.append(o)
            offset += self.sizes[g]
        return np.concatenate(obs), {}

    def step(self, actions):
        bounds = np.cumsum([0] + self.sizes)
        results = list(self._pool.map(lambda g: self.parts[g].step(actions[bounds[g]:bounds[g + 1]]),
                                      range(len(self.parts))))
        obs = np.concatenate([r[0] for r in results])
        rewards = np.concatenate([r[1] for r in results])
        term = np.concatenate([r[2] for r in results])
        trunc = np.concatenate([r[3] for r in results])
        infos = {"collisions": np.concatenate([r[4]["collisions"] for r in results])}
        if any("final_info" in r[4] for r in results):
            final = {}
            for key in ("round", "step", "collisions", "reached_goal"):
                final[key] = np.concatenate([r[4]["final_info"][key] if "final_info" in r[4]
                                             else np.zeros(size, dtype=r[4][key].dtype)
                                             for r, size in zip(results, self.sizes)])
            infos["final_info"] = final
        return obs, rewards, term, trunc, infos

    def close(self):
        for part in self.parts:
            part.close()
        if getattr(self, "_pool", None) is not None:
            self._pool.shutdown()

class EpisodeTracker:
    """Per-env return and collision sums; the finished episodes of the current update."""

    def __init__(self, n):
        self.ret = np.zeros(n)
        self.col = np.zeros(n, dtype=np.int64)
        self.finished = []  # (return, reached_goal, collisions, round)

    def step(self, rewards, terminations, truncations, infos):
        ended = np.logical_or(terminations, truncations)
        collisions = np.asarray(infos["collisions"], dtype=np.int64)
        if ended.any():
            final = infos["final_info"]
            collisions = np.where(ended, final["collisions"], collisions)
        self.ret += rewards
        self.col += collisions
        for i in np.flatnonzero(ended):
            final = infos["final_info"]
            self.finished.append((self.ret[i], bool(final["reached_goal"][i]), int(self.col[i]),
                                  int(final["round"][i])))
            self.ret[i] = 0.0
            self.col[i] = 0

    def take(self):
        out, self.finished = self.finished, []
        return out


def greedy_rounds(envs, model, norm, num_rounds, seed):
    """The deterministic policy over every round once (one env, rounds in order):
    [(reached_goal, collisions)] per round."""
    obs, _ = envs.reset(seed=seed, options={"restart": True})
    results, collisions = [], 0
    with torch.no_grad():
        while len(results) < num_rounds:
            action = model.mean(torch.from_numpy(norm.normalise(obs))).numpy()
            obs, _, term, trunc, infos = envs.step(action)
            if term[0] or trunc[0]:
                final = infos["final_info"]
                collisions += int(final["collisions"][0])
                results.append((bool(final["reached_goal"][0]), collisions))
                collisions = 0
            else:
                collisions += int(infos["collisions"][0])
    return results


# ---- PPO --------------------------------------------------------------------------------

def train(args, address, log=print):
    torch.manual_seed(args.seed)
    np.random.seed(args.seed)
    torch.set_num_threads(args.torch_threads)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env_kwargs = dict(autoreset_mode="same_step", client_label="train_ppo")
    if args.predictor:
        env_kwargs.update(predictor=args.predictor, prediction_horizon=args.horizon)
    envs = StaggeredEnvs(address, args.scenario, args.num_envs, max(1, min(args.round_groups, args.num_envs)),
                         args.seed, **env_kwargs)
    greedy_env = AtomVectorEnv(address, args.scenario, num_envs=1, seed=args.seed + 10_000, **env_kwargs)
    try:
        return _train(args, envs, greedy_env, out, log)
    finally:
        envs.close()
        greedy_env.close()


def _train(args, envs, greedy_env, out, log):
    n, T = args.num_envs, args.rollout
    obs_size = envs.single_observation_space.shape[0]
    base_size = int(envs.env_spec.observation_space.shape[0])
    num_rounds = int(envs.env_spec.num_rounds)
    scale = float(np.asarray(envs.single_action_space.high)[0])
    model = ActorCritic(obs_size, args.hidden, scale, args.init_std)
    optimiser = torch.optim.Adam(model.parameters(), lr=args.lr, eps=1e-5)
    norm = RunningNorm(obs_size)
    tracker = EpisodeTracker(n)
    log(f"train_ppo: {args.scenario}{' + ' + args.predictor + ' predictions (H=' + str(args.horizon) + ')' if args.predictor else ''}: "
        f"{n} envs, observation {obs_size}, {num_rounds} rounds, max speed {scale:g} m/s, "
        f"{args.steps} env steps in updates of {n * T}")

    obs_buf = np.zeros((T, n, obs_size), dtype=np.float32)
    act_buf = np.zeros((T, n, 2), dtype=np.float32)
    logp_buf = np.zeros((T, n), dtype=np.float32)
    rew_buf = np.zeros((T, n), dtype=np.float32)
    done_buf = np.zeros((T, n), dtype=np.float32)
    val_buf = np.zeros((T, n), dtype=np.float32)

    raw_obs, _ = envs.reset(seed=args.seed)
    norm.update(raw_obs)
    updates = max(1, args.steps // (n * T))
    rows = []
    fields = ["update", "env_steps", "wall_s", "episodes", "return_mean", "success_rate", "collisions_per_episode",
              "greedy_success_rate", "greedy_collision_free_goal_rate", "policy_loss", "value_loss", "entropy",
              "approx_kl", "clip_fraction", "action_std"]
    start = time.monotonic()
    first_solved = None
    low = np.asarray(envs.single_action_space.low, dtype=np.float32)
    high = np.asarray(envs.single_action_space.high, dtype=np.float32)
    for update in range(1, updates + 1):
        if args.anneal_lr:
            for group in optimiser.param_groups:
                group["lr"] = args.lr * (1.0 - (update - 1) / updates)
        # -- collect
        with torch.no_grad():
            for t in range(T):
                z = norm.normalise(raw_obs)
                zt = torch.from_numpy(z)
                dist = model.dist(zt)
                action = dist.sample()
                obs_buf[t], act_buf[t] = z, action.numpy()
                logp_buf[t] = dist.log_prob(action).sum(-1).numpy()
                val_buf[t] = model.value(zt).numpy()
                raw_obs, rewards, term, trunc, infos = envs.step(np.clip(action.numpy(), low, high))
                tracker.step(rewards, term, trunc, infos)
                rew_buf[t] = rewards * args.reward_scale
                done_buf[t] = np.logical_or(term, trunc)
                norm.update(raw_obs)
            next_value = model.value(torch.from_numpy(norm.normalise(raw_obs))).numpy()
        # -- GAE(γ, λ); done_buf[t] ends the episode after step t
        adv = np.zeros((T, n), dtype=np.float32)
        last = np.zeros(n, dtype=np.float32)
        for t in reversed(range(T)):
            nv = next_value if t == T - 1 else val_buf[t + 1]
            live = 1.0 - done_buf[t]
            delta = rew_buf[t] + args.gamma * nv * live - val_buf[t]
            last = delta + args.gamma * args.gae_lambda * live * last
            adv[t] = last
        ret = adv + val_buf
        # -- optimise
        b_obs = torch.from_numpy(obs_buf.reshape(-1, obs_size))
        b_act = torch.from_numpy(act_buf.reshape(-1, 2))
        b_logp = torch.from_numpy(logp_buf.reshape(-1))
        b_adv = torch.from_numpy(adv.reshape(-1))
        b_ret = torch.from_numpy(ret.reshape(-1))
        batch = n * T
        mb = batch // args.minibatches
        stats = {"policy_loss": [], "value_loss": [], "entropy": [], "approx_kl": [], "clip_fraction": []}
        for _ in range(args.epochs):
            perm = torch.randperm(batch)
            for s in range(0, batch - mb + 1, mb):
                idx = perm[s:s + mb]
                dist = model.dist(b_obs[idx])
                logp = dist.log_prob(b_act[idx]).sum(-1)
                log_ratio = logp - b_logp[idx]
                ratio = log_ratio.exp()
                a = b_adv[idx]
                a = (a - a.mean()) / (a.std() + 1e-8)
                pg_loss = torch.max(-a * ratio, -a * torch.clamp(ratio, 1 - args.clip, 1 + args.clip)).mean()
                v_loss = 0.5 * ((model.value(b_obs[idx]) - b_ret[idx]) ** 2).mean()
                entropy = dist.entropy().sum(-1).mean()
                loss = pg_loss + args.vf_coef * v_loss - args.ent_coef * entropy
                optimiser.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(model.parameters(), args.max_grad_norm)
                optimiser.step()
                with torch.no_grad():
                    stats["policy_loss"].append(pg_loss.item())
                    stats["value_loss"].append(v_loss.item())
                    stats["entropy"].append(entropy.item())
                    stats["approx_kl"].append(((ratio - 1) - log_ratio).mean().item())
                    stats["clip_fraction"].append(((ratio - 1).abs() > args.clip).float().mean().item())
        losses = {k: float(np.mean(v)) for k, v in stats.items()}
        for k in ("policy_loss", "value_loss", "entropy"):
            if not math.isfinite(losses[k]):
                raise RuntimeError(f"train_ppo: {k} is {losses[k]} at update {update}")
        episodes = tracker.take()
        row = {"update": update, "env_steps": update * batch, "wall_s": round(time.monotonic() - start, 2),
               "episodes": len(episodes),
               "return_mean": np.mean([e[0] for e in episodes]) if episodes else float("nan"),
               "success_rate": np.mean([e[1] for e in episodes]) if episodes else float("nan"),
               "collisions_per_episode": np.mean([e[2] for e in episodes]) if episodes else float("nan"),
               "greedy_success_rate": float("nan"), "greedy_collision_free_goal_rate": float("nan"),
               "action_std": float(model.log_std.exp().mean().item()), **losses}
        if update % args.eval_every == 0 or update == updates:
            greedy = greedy_rounds(greedy_env, model, norm, num_rounds, args.seed + 10_000)
            row["greedy_success_rate"] = float(np.mean([g[0] for g in greedy]))
            row["greedy_collision_free_goal_rate"] = float(np.mean([g[0] and g[1] == 0 for g in greedy]))
            if first_solved is None and row["greedy_collision_free_goal_rate"] >= 1.0:
                first_solved = (row["env_steps"], row["wall_s"])
        rows.append(row)
        if update % args.log_every == 0 or update == updates:
            log(f"  update {update}/{updates}  steps {row['env_steps']}  {row['wall_s']:.0f}s  "
                f"return {row['return_mean']:.2f}  success {row['success_rate']:.2f}  "
                f"collisions/ep {row['collisions_per_episode']:.2f}  greedy goal w/o collision "
                f"{row['greedy_collision_free_goal_rate']:.2f}  kl {losses['approx_kl']:.4f}  "
                f"std {row['action_std']:.3f}")
        if args.minutes and time.monotonic() - start > 60 * args.minutes:
            log(f"train_ppo: stopping at the {args.minutes}-minute budget (update {update})")
            if not math.isfinite(row["greedy_success_rate"]):
                greedy = greedy_rounds(greedy_env, model, norm, num_rounds, args.seed + 10_000)
                row["greedy_success_rate"] = float(np.mean([g[0] for g in greedy]))
                row["greedy_collision_free_goal_rate"] = float(np.mean([g[0] and g[1] == 0 for g in greedy]))
            break
    wall = time.monotonic() - start

    with open(out / "curve.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    export_policy(model, norm, out / "policy.json", args.scenario, args.predictor, args.horizon, base_size)
    torch.save({"actor": model.actor.state_dict(), "critic": model.critic.state_dict(),
                "log_std": model.log_std.detach(), "norm": norm.state(), "args": vars(args)}, out / "policy.pt")
    plot_curves([(args.scenario + (f" + {args.predictor} predictions" if args.predictor else ""), rows)],
                out / "curve.png")
    return {"wall_s": wall, "env_steps": rows[-1]["env_steps"], "rows": rows, "first_solved": first_solved}


# ---- plots ------------------------------------------------------------------------------

def read_curve(path):
    with open(path) as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def smooth(values, window=10):
    """Trailing mean over the last `window` updates (NaNs skipped): with the rounds' differing
    lengths, the rounds whose episodes end within one update vary periodically."""
    out = []
    for i in range(len(values)):
        part = [v for v in values[max(0, i - window + 1):i + 1] if math.isfinite(v)]
        out.append(sum(part) / len(part) if part else float("nan"))
    return out


def plot_curves(curves, path):
    """curves: [(label, rows)]: return, success rate and collisions per episode against env steps
    (faint: per update; solid: mean over 10 updates)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2 + 0.2 * len(curves)))
    for c, (label, rows) in enumerate(curves):
        color = f"C{c}"
        x = [r["env_steps"] for r in rows]
        for ax, key in zip(axes, ("return_mean", "success_rate", "collisions_per_episode")):
            y = [r[key] for r in rows]
            ax.plot(x, y, color=color, alpha=0.25, linewidth=0.8)
            ax.plot(x, smooth(y), color=color, label=f"{label}: training episodes", linewidth=1.4)
        gx = [r["env_steps"] for r in rows if math.isfinite(r["greedy_collision_free_goal_rate"])]
        gy = [r["greedy_collision_free_goal_rate"] for r in rows if math.isfinite(r["greedy_collision_free_goal_rate"])]
        axes[1].plot(gx, gy, color=color, linestyle="--", marker=".", markersize=3, linewidth=0.8,
                     label=f"{label}: deterministic policy, all rounds (goal, no collision)")
    for ax, title in zip(axes, ("episode return", "success rate (goal reached)", "collisions per episode")):
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("env steps")
        ax.grid(alpha=0.3)
    axes[1].set_ylim(-0.05, 1.05)
    handles, labels = axes[1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.06 + 0.045 * ((len(labels) + 1) // 2), 1, 1))
    tmp = pathlib.Path(str(path) + ".tmp.png")
    fig.savefig(tmp, dpi=90)
    plt.close(fig)
    tmp.replace(path)


# ---- evaluation through atom-bench ------------------------------------------------------

def run_bench(bench, out_dir, args, extra, log):
    cmd = [bench, "--scenario", args.scenario, "--seeds", str(args.eval_seeds), "--seed", str(args.seed),
           "--jobs", "1", "--no-plots", "--out", str(out_dir)] + extra
    log("  $ " + " ".join(cmd))
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"atom-bench failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    return [json.loads(line) for line in (out_dir / "rounds.jsonl").read_text().splitlines() if line.strip()]


def summarise(rounds):
    """Aggregates atom-bench's per-round metrics (rounds.jsonl) over rounds and seeds."""
    reached = [r["reached_goal"] for r in rounds]
    clean = [r["reached_goal"] and r["collisions"] == 0 for r in rounds]
    ttg = [r["time_to_goal"] for r in rounds if r["reached_goal"]]
    mins = [min(r["min_distance_per_agent"].values()) for r in rounds if r["min_distance_per_agent"]]
    return {"rounds": len(rounds), "goal_no_collision": float(np.mean(clean)), "reached": float(np.mean(reached)),
            "collisions": int(sum(r["collisions"] for r in rounds)),
            "rounds_with_collision": int(sum(r["collisions"] > 0 for r in rounds)),
            "time_to_goal": float(np.mean(ttg)) if ttg else float("nan"),
            "min_dist_mean": float(np.mean(mins)) if mins else float("nan"),
            "min_dist_min": float(np.min(mins)) if mins else float("nan")}


def evaluate(args, policy_json, out, log, baselines=True):
    bench = args.atom_bench
    if not os.access(bench, os.X_OK):
        raise RuntimeError(f"atom-bench not found at {bench!r} (build it, or pass --atom-bench)")
    eval_dir = out / "eval"
    eval_dir.mkdir(parents=True, exist_ok=True)
    label = "ppo (mlp)" + (f" + {args.predictor} obs" if args.predictor else "")
    entries = [(label, args.predictor or "none", run_bench(bench, eval_dir / "mlp", args,
                                                            ["--planner", "mlp", "--mlp-weights", str(policy_json)], log))]
    if baselines:
        mpc = run_bench(bench, eval_dir / "sampling_mpc", args, ["--planner", "sampling_mpc", "--predictors", "atom,cv"],
                        log)
        for p in ("atom", "cv"):
            entries.append(("sampling_mpc", p, [r for r in mpc if r["predictor"] == p]))
        entries.append(("go_to_goal", "none", run_bench(bench, eval_dir / "go_to_goal", args,
                                                         ["--planner", "go_to_goal", "--predictors", "none"], log)))
    lines = [f"Evaluation on `{args.scenario}`: every round, {args.eval_seeds} seed(s) (atom-bench's metrics; "
             "success = goal reached with no robot–human collision; time to goal over the rounds that reached it; "
             "min distance robot–human per round, mean and minimum over rounds)", "",
             "| policy | predictor | rounds | success | goal reached | collisions (rounds with one) | "
             "time to goal [s] | min distance mean / min [m] |",
             "|---|---|---|---|---|---|---|---|"]
    table = {}
    for name, predictor, rounds in entries:
        s = summarise(rounds)
        table[f"{name}/{predictor}"] = s
        ttg = f"{s['time_to_goal']:.2f}" if math.isfinite(s["time_to_goal"]) else "– (never)"
        lines.append(f"| {name} | {predictor} | {s['rounds']} | {100 * s['goal_no_collision']:.0f} % | "
                     f"{100 * s['reached']:.0f} % | {s['collisions']} ({s['rounds_with_collision']}) | "
                     f"{ttg} | {s['min_dist_mean']:.2f} / {s['min_dist_min']:.2f} |")
    text = "\n".join(lines) + "\n"
    (out / "eval.md").write_text(text)
    clean = {k: {f: (None if isinstance(v, float) and not math.isfinite(v) else v) for f, v in s.items()}
             for k, s in table.items()}  # JSON has no NaN
    (out / "eval.json").write_text(json.dumps(clean, indent=2, allow_nan=False) + "\n")
    return text, table


# ---- main -------------------------------------------------------------------------------

def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="exchange", help="exchange, doorway, corridor or a .textproto path")
    p.add_argument("--address", help="a running atomd (host:port); default: start one from --atomd")
    p.add_argument("--atomd", default=os.environ.get("ATOM_GYM_ATOMD", str(REPO / "build/release/bin/atomd")))
    p.add_argument("--atom-bench", default=str(REPO / "build/release/bin/atom-bench"))
    p.add_argument("--out", help="output folder (default out/train/<scenario>[_<predictor>])")
    p.add_argument("--predictor", default="", help="prediction-augmented observations: atom, cv, sf (default none)")
    p.add_argument("--horizon", type=int, default=10, help="predicted knots per human with --predictor")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=300_000, help="env steps (all envs together)")
    p.add_argument("--minutes", type=float, default=20.0, help="stop training after this wall time (0: no limit)")
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--rollout", type=int, default=64, help="steps per env per update")
    p.add_argument("--round-groups", type=int, default=8,
                   help="vector envs starting at staggered rounds (StaggeredEnvs; at most --num-envs)")
    p.add_argument("--epochs", type=int, default=10)
    p.add_argument("--minibatches", type=int, default=4)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--anneal-lr", action=argparse.BooleanOptionalAction, default=True)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--clip", type=float, default=0.2)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--ent-coef", type=float, default=0.0)
    p.add_argument("--max-grad-norm", type=float, default=0.5)
    p.add_argument("--reward-scale", type=float, default=0.1, help="rewards are multiplied by this for learning")
    p.add_argument("--init-std", type=float, default=0.5, help="initial action std, in units of the max speed")
    p.add_argument("--hidden", type=int, nargs="+", default=[64, 64])
    p.add_argument("--torch-threads", type=int, default=1)
    p.add_argument("--eval-every", type=int, default=5, help="updates between deterministic all-round checks")
    p.add_argument("--log-every", type=int, default=5)
    p.add_argument("--eval", action=argparse.BooleanOptionalAction, default=True,
                   help="evaluate with atom-bench after training")
    p.add_argument("--baselines", action=argparse.BooleanOptionalAction, default=True,
                   help="--eval: also run sampling_mpc (atom, cv) and go_to_goal")
    p.add_argument("--eval-seeds", type=int, default=1, help="--eval: atom-bench seeds")
    p.add_argument("--eval-only", action="store_true", help="no training: evaluate --out's policy.json")
    args = p.parse_args(argv)
    if args.num_envs < 1 or args.rollout < 1 or args.steps < 1 or args.minibatches < 1:
        p.error("--num-envs, --rollout, --steps, --minibatches must be >= 1")
    if (args.num_envs * args.rollout) // args.minibatches < 1:
        p.error("--minibatches: more minibatches than samples per update")
    if args.out is None:
        name = pathlib.Path(args.scenario).stem + (f"_{args.predictor}" if args.predictor else "")
        args.out = str(REPO / "out" / "train" / name)
    return args


def compare_main(argv):
    """--compare OUT.png LABEL=CURVE.csv ...: one figure of several learning curves."""
    if len(argv) < 2 or any("=" not in a for a in argv[1:]):
        sys.exit("usage: train_ppo.py --compare OUT.png LABEL=curve.csv [LABEL=curve.csv ...]")
    curves = [(a.rsplit("=", 1)[0], read_curve(a.rsplit("=", 1)[1])) for a in argv[1:]]
    plot_curves(curves, pathlib.Path(argv[0]))
    print(f"wrote {argv[0]}")


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--compare"]:
        return compare_main(argv[1:])
    args = parse_args(argv)
    out = pathlib.Path(args.out)
    if args.eval_only:
        text, _ = evaluate(args, out / "policy.json", out, print, baselines=args.baselines)
        print("\n" + text + f"evaluation: {out / 'eval.md'}, atom-bench outputs in {out / 'eval'}")
        return
    server = None
    address = args.address
    if address is None:
        server = LocalServer(args.atomd, ["--workers", "2"])
        server.start()
        address = server.address
    try:
        result = train(args, address)
    except atom_gym.AtomError as e:
        sys.exit(f"train_ppo: {e}")
    finally:
        if server is not None:
            server.stop()
    print(f"train_ppo: trained {result['env_steps']} env steps in {result['wall_s']:.1f} s wall time"
          + (f"; the deterministic policy first reached every goal without a collision after "
             f"{result['first_solved'][0]} steps ({result['first_solved'][1]:.0f} s)" if result["first_solved"] else ""))
    if args.eval:
        text, _ = evaluate(args, out / "policy.json", out, print, baselines=args.baselines)
        print("\n" + text)
    print(f"learning curve: {out / 'curve.csv'}, {out / 'curve.png'}")
    print(f"weights: {out / 'policy.json'} (atom-bench --planner mlp --mlp-weights ...), {out / 'policy.pt'}")
    if args.eval:
        print(f"evaluation: {out / 'eval.md'}, atom-bench outputs in {out / 'eval'}")


if __name__ == "__main__":
    main()
