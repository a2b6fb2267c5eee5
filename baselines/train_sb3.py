"""Train a stable-baselines3 agent (PPO or SAC) on an inchworm task and compare it with the
scripted baselines on the same seeded courses.

    python baselines/train_sb3.py --task RoofCrawl --algo ppo --timesteps 20000 --substeps 4 --out runs/ppo20k

The agent trains on ``inchworm.sb3.VecEnv`` (episodes reset inside Rust) under ``VecMonitor``
and ``VecNormalize``. Written to ``--out``: ``model.zip``, ``vecnormalize.pkl``,
``episodes.csv`` (the training episodes: timesteps, return, length), ``learning_curve.png``,
and ``evaluation.{md,csv,json}``: the learned policy (deterministic, with the saved
normalisation frozen: ``training=False``, ``norm_reward=False``) against the scripted gaits
(RoofCrawl only) and a random policy, on ``--eval-episodes`` episodes whose reset seeds are
``--eval-seed + k`` (not used in training), with the training options. The table is printed.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
from typing import Any, Optional, Sequence

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

from evaluate import course_value  # noqa: E402  (the sibling module)

TASKS = {"RoofCrawl": "inchworm/RoofCrawl-v0", "Gait": "inchworm/Gait-v0", "TargetShape": "inchworm/TargetShape-v0"}
CRAWL_TASKS = ("RoofCrawl", "Gait")


def positive_int(text: str) -> int:
    """An argparse type: an integer of at least 1."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {v}")
    return v


def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    """The command line, checked: errors exit with status 2 and a message naming the flag."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", choices=sorted(TASKS), default="RoofCrawl", help="task (default RoofCrawl)")
    p.add_argument("--algo", choices=("ppo", "sac"), default="ppo", help="algorithm (default ppo)")
    p.add_argument("--timesteps", type=positive_int, default=20_000, help="training env steps (default 20000)")
    p.add_argument("--num-envs", type=positive_int, default=8, help="parallel environments (default 8)")
    p.add_argument("--seed", type=int, default=0, help="training seed (sub-env i gets seed + i; default 0)")
    p.add_argument("--substeps", type=positive_int, default=None, help="sub-steps per phase, crawling tasks only (default 4)")
    p.add_argument("--action-mode", choices=("voltage", "gait_fraction"), default=None, help="RoofCrawl only: what the learner's actions mean (default voltage; gait_fraction: each entry scales the tallest forward arch, an easier start). The scripted baselines always act in volts")
    p.add_argument("--course", type=course_value, default=None, help="procedural, open, paper_step, a roof file or JSON generator settings (crawling tasks; default: the task's)")
    p.add_argument("--effects", nargs="+", default=None, help="crawling tasks: physical effects acting in the simulator, 'name:param=value' or 'name:param=lo..hi' (drawn per episode: domain randomisation)")
    p.add_argument("--eval-episodes", type=positive_int, default=20, help="evaluation episodes per policy (default 20)")
    p.add_argument("--eval-seed", type=int, default=1_000_000, help="evaluation episode k resets with eval-seed + k (default 1000000)")
    p.add_argument("--out", default=None, help="output directory (default runs/<task>_<algo>_<timesteps>_s<seed>)")
    p.add_argument("--n-steps", type=positive_int, default=256, help="PPO rollout steps per env (default 256)")
    p.add_argument("--batch-size", type=positive_int, default=256, help="minibatch size (default 256)")
    p.add_argument("--learning-rate", type=float, default=3e-4, help="learning rate (default 3e-4)")
    p.add_argument("--gamma", type=float, default=0.99, help="discount (default 0.99)")
    p.add_argument("--gradient-steps", type=int, default=1, help="SAC gradient steps per vector step, -1: one per transition (default 1)")
    p.add_argument("--num-threads", type=positive_int, default=None, help="simulator threads (default: one per core)")
    a = p.parse_args(argv)
    if a.task not in CRAWL_TASKS and (a.substeps is not None or a.course is not None or a.effects):
        p.error(f"--substeps, --course and --effects apply to {' and '.join(CRAWL_TASKS)} only, not {a.task}")
    if not 0.0 < a.learning_rate < 1.0:
        p.error(f"--learning-rate must be in (0, 1), got {a.learning_rate}")
    if a.gradient_steps == 0 or a.gradient_steps < -1:
        p.error(f"--gradient-steps must be -1 or at least 1, got {a.gradient_steps}")
    if not 0.0 < a.gamma <= 1.0:
        p.error(f"--gamma must be in (0, 1], got {a.gamma}")
    if a.action_mode is not None and a.task != "RoofCrawl":
        p.error(f"--action-mode applies to RoofCrawl only, not {a.task}")
    if a.task in CRAWL_TASKS and a.substeps is None:
        a.substeps = 4
    if a.out is None:
        a.out = os.path.join("runs", f"{a.task}_{a.algo}_{a.timesteps}_s{a.seed}")
    return a


def task_options(a: argparse.Namespace) -> dict:
    """The environment options of the run (the same for training and evaluation)."""
    opts: dict = {}
    if a.substeps is not None:
        opts["substeps"] = a.substeps
    if a.course is not None:
        opts["course"] = a.course
    if a.effects:
        opts["effects"] = a.effects
    return opts


class EpisodeLog:
    """An SB3 callback: a tqdm bar over the timesteps, showing the recent mean episode return,
    and the list of finished training episodes ``(timesteps, return, length)``."""

    def __init__(self, total: int) -> None:
        from stable_baselines3.common.callbacks import BaseCallback
        from tqdm import tqdm

        log = self

        class _Callback(BaseCallback):
            def _on_training_start(self) -> None:
                log.bar = tqdm(total=total, unit="step", dynamic_ncols=True, mininterval=0.5)

            def _on_step(self) -> bool:
                for info in self.locals.get("infos", []):
                    if "episode" in info:
                        log.episodes.append((self.num_timesteps, float(info["episode"]["r"]), int(info["episode"]["l"])))
                log.bar.update(self.num_timesteps - log.bar.n)
                if log.episodes:
                    recent = [r for _, r, _ in log.episodes[-20:]]
                    log.bar.set_postfix(episodes=len(log.episodes), ret20=f"{sum(recent) / len(recent):.2f}", refresh=False)
                return True

            def _on_training_end(self) -> None:
                log.bar.close()

        self.episodes: list[tuple[int, float, int]] = []
        self.bar: Any = None
        self.callback = _Callback()


def make_model(a: argparse.Namespace, venv: Any) -> Any:
    """The PPO or SAC model of the run (CPU, MLP policy)."""
    from stable_baselines3 import PPO, SAC

    common = dict(learning_rate=a.learning_rate, gamma=a.gamma, batch_size=a.batch_size, seed=a.seed, device="cpu", verbose=0)
    if a.algo == "ppo":
        return PPO("MlpPolicy", venv, n_steps=a.n_steps, n_epochs=10, gae_lambda=0.95, clip_range=0.2, ent_coef=0.0, **common)
    return SAC("MlpPolicy", venv, buffer_size=max(10_000, a.timesteps), learning_starts=min(1_000, a.timesteps // 4), train_freq=1, gradient_steps=a.gradient_steps, **common)


def planned_steps(a: argparse.Namespace) -> int:
    """The steps SB3 trains for ``--timesteps``: PPO collects whole rollouts of
    ``n_steps × num_envs`` steps, SAC steps all environments at once."""
    chunk = a.n_steps * a.num_envs if a.algo == "ppo" else a.num_envs
    return -(-a.timesteps // chunk) * chunk


def plot_curve(
    episodes: Sequence[tuple[int, float, int]],
    path: str,
    title: str,
    references: Optional[dict] = None,
    learner: Optional[str] = None,
) -> Any:
    """Episode return vs timesteps (points and a moving average), with lines at the
    evaluation mean returns of ``references`` ({name: mean return}). The learner's own
    evaluation (the entry named ``learner``) is drawn solid in the learner's colour and on top,
    the others dashed in other colours beneath, so the learner stays visible where they meet.
    Returns the (saved and closed) figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    learner_color = "tab:blue"
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    others = [(n, v) for n, v in (references or {}).items() if n != learner]
    for (name, value), color in zip(others, ("tab:red", "tab:green", "tab:purple", "tab:orange", "tab:gray", "tab:brown")):
        ax.axhline(value, ls="--", lw=1.2, color=color, zorder=1, label=f"{name} (eval mean {value:.3g})")
    if episodes:
        t = np.array([e[0] for e in episodes], dtype=float)
        r = np.array([e[1] for e in episodes], dtype=float)
        ax.scatter(t, r, s=4, alpha=0.25, color=learner_color, zorder=2, label="training episodes")
        w = max(1, min(50, len(r) // 10))
        smooth = np.convolve(r, np.ones(w) / w, mode="valid")
        ax.plot(t[w - 1 :], smooth, color=learner_color, lw=2, zorder=3, label=f"moving mean ({w} episodes)")
    if learner is not None and learner in (references or {}):
        value = references[learner]
        ax.axhline(value, ls="-", lw=1.8, color="navy", zorder=4, label=f"{learner} (eval mean {value:.3g})")
    ax.set_xlabel("timesteps")
    ax.set_ylabel("episode return")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return fig


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Trains, saves, evaluates; returns the exit status."""
    a = parse_args(argv)
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    import inchworm.sb3
    from evaluate import SB3Policy, compare, write_table
    from scripted import RandomPolicy, scripted_policies

    torch.set_num_threads(1)
    env_id, opts = TASKS[a.task], task_options(a)
    # The learner's options: the task's, plus what its actions mean (the scripted gaits act in volts).
    learner_opts = dict(opts, **({"action_mode": a.action_mode} if a.action_mode else {}))
    try:
        base = inchworm.sb3.VecEnv(a.task, num_envs=a.num_envs, seed=a.seed, num_threads=a.num_threads, **learner_opts)
    except ValueError as e:
        print(f"error: bad environment options {opts}: {e}", file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    venv = VecNormalize(VecMonitor(base), gamma=a.gamma)
    model = make_model(a, venv)
    steps = planned_steps(a)
    log = EpisodeLog(steps)
    print(f"training {a.algo.upper()} on {env_id} {learner_opts} for {steps} steps with {a.num_envs} envs -> {a.out}")
    if steps != a.timesteps:
        unit = f"whole rollouts of {a.n_steps} x {a.num_envs} steps" if a.algo == "ppo" else f"steps of all {a.num_envs} envs"
        print(f"  ({a.timesteps} asked, rounded up to {unit})")
    t0 = time.perf_counter()
    model.learn(total_timesteps=a.timesteps, callback=log.callback)
    train_s = time.perf_counter() - t0
    print(f"trained {model.num_timesteps} steps in {train_s:.1f} s ({model.num_timesteps / train_s:.0f} steps/s), {len(log.episodes)} episodes")

    model_path, norm_path = os.path.join(a.out, "model.zip"), os.path.join(a.out, "vecnormalize.pkl")
    model.save(model_path)
    venv.save(norm_path)
    with open(os.path.join(a.out, "episodes.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["timesteps", "return", "length"])
        w.writerows(log.episodes)

    # Evaluation from the saved files, with the normalisation frozen.
    t1 = time.perf_counter()
    learned = (PPO if a.algo == "ppo" else SAC).load(model_path, device="cpu")
    stats = VecNormalize.load(norm_path, inchworm.sb3.VecEnv(a.task, num_envs=1, **learner_opts))
    name = f"{a.algo}_{a.timesteps}" + (f"_{a.action_mode}" if a.action_mode else "")
    policies: dict[str, Any] = {}
    if a.task == "RoofCrawl":
        policies.update(scripted_policies(base.observation_layout, seed=a.eval_seed))
    else:
        policies["random"] = RandomPolicy(a.eval_seed, base.action_space.shape[0])
    # The same seeded courses for all (the action mode draws nothing).
    rows = compare({name: SB3Policy(learned, stats)}, env_id, a.eval_episodes, a.eval_seed, **learner_opts)
    rows += compare(policies, env_id, a.eval_episodes, a.eval_seed, **opts)
    eval_s = time.perf_counter() - t1
    title = f"{a.task}{' ' + str(opts) if opts else ''}: {a.eval_episodes} episodes, seeds {a.eval_seed}+k"
    meta = {
        "env_id": env_id, "options": opts, "learner_options": learner_opts, "algo": a.algo, "timesteps": int(model.num_timesteps), "num_envs": a.num_envs,
        "seed": a.seed, "eval_seed": a.eval_seed, "eval_episodes": a.eval_episodes, "train_seconds": round(train_s, 1),
        "eval_seconds": round(eval_s, 1), "training_episodes": len(log.episodes),
        "hyperparameters": {"n_steps": a.n_steps, "batch_size": a.batch_size, "learning_rate": a.learning_rate, "gamma": a.gamma},
    }
    write_table(rows, a.out, title, meta)
    refs = {r["policy"]: r["mean_return"] for r in rows}
    curve_title = f"{a.algo.upper()} on {env_id} {learner_opts}, {int(model.num_timesteps)} steps"
    plot_curve(log.episodes, os.path.join(a.out, "learning_curve.png"), curve_title, refs, learner=name)
    print(f"evaluation took {eval_s:.1f} s; wrote {', '.join(sorted(os.listdir(a.out)))} in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
