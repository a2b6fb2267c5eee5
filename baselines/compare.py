"""Learned against model-based control on RoofCrawl: one command, one table, two pictures.

    python baselines/compare.py --quick                 # a few minutes on 2 cores
    python baselines/compare.py --train --out runs/compare   # PPO and SAC over 3 seeds, with and without DR
    python baselines/compare.py --runs runs/ppo_a runs/ppo_b  # learned policies of train_sb3.py

Policies: random; the scripted gaits of ``scripted.py``; the model-based roof controller of
``inchworm.control`` (gradient planner one cycle and three cycles ahead, and Bayesian
optimisation in the full run), also with the twin's effect added to its model (what a diagnosis
that found the effect buys back); learned policies (``--runs`` directories of ``train_sb3.py``,
or ``--train``: PPO and SAC over 3 seeds, with and without domain randomisation), with and
without the model-based safety shield; the roof-blind maximum gait behind the shield.

Courses: the paper's step roof, the slanted and sinusoidal scenario roofs, held-out procedural
courses, and a **twin**: procedural courses on a robot whose middle actuators bend
``TWIN_GAIN`` more than the controllers' model says (an effect the model does not have).

Metrics, the same for every policy: success (course finished without a collision), collision
rate, mean displacement per cycle, the closest approach to the safety line (minimum over the
episodes), compute per decision (wall clock of ``predict``), and shield interventions.
Writes ``compare.{md,json}``, ``compare_bars.png`` (displacement and collisions per course) and
``step_roof_speed.png`` (the model-based controller's speed against position on the paper's
step roof, like the paper's figure) into ``--out`` (default ``runs/compare``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Sequence

import gymnasium as gym
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import inchworm  # noqa: E402
from inchworm.control import RoofController, SafetyShield  # noqa: E402

gym.register_envs(inchworm)

ENV_ID = "inchworm/RoofCrawl-v0"
ROOFS = os.path.join(HERE, "..", "scenarios", "roofs")
#: The twin's hidden effect: the middle actuators bend 15 % more than modelled.
TWIN_GAIN = 0.15
TWIN_EFFECT = f"actuator_gain:gain_2={TWIN_GAIN},gain_3={TWIN_GAIN},gain_4={TWIN_GAIN}"
#: Domain randomisation of the learned policies trained with it: that gain error drawn per episode.
DR_EFFECT = "actuator_gain:gain_2=-0.2..0.2,gain_3=-0.2..0.2,gain_4=-0.2..0.2"

COLUMNS = [
    ("policy", "policy", "{}"),
    ("success_rate", "success", "{:.0%}"),
    ("collision_rate", "collisions", "{:.0%}"),
    ("displacement_cm", "disp./cycle (cm)", "{:.4f}"),
    ("spread_cm", "± seeds", "{:.4f}"),
    ("min_clearance_mm", "min clearance (mm)", "{:.2f}"),
    ("ms_per_decision", "ms/decision", "{:.2f}"),
    ("intervention_rate", "shield", "{:.0%}"),
]


@dataclass
class Suite:
    """A set of courses: their environment options, episodes and first reset seed."""

    name: str
    options: dict
    episodes: int
    seed: int
    #: Effects the robot has that the controllers' model lacks.
    hidden: list = field(default_factory=list)


@dataclass
class Entry:
    """A policy of the comparison: ``make(suite)`` builds it (one per seed for learned ones)."""

    name: str
    make: Callable[[Suite], list]
    #: What the policy's actions mean (``voltage`` or ``gait_fraction``).
    action_mode: str = "voltage"
    #: Learned rows: the spread over the training seeds is reported.
    learned: bool = False


def suites(quick: bool, substeps: int, max_cycles: int) -> list[Suite]:
    """The fixed held-out suite: step, slanted, sinusoidal, procedural, and the twin."""
    n = 3 if quick else 10
    base = {"substeps": substeps, "max_episode_steps": max_cycles}
    roof = lambda f: os.path.abspath(os.path.join(ROOFS, f))  # noqa: E731
    return [
        Suite("step", dict(base, course="paper_step"), 1, 0),
        Suite("slanted", dict(base, course=roof("slanted.toml")), 1, 0),
        Suite("sinusoidal", dict(base, course=roof("sinusoidal.toml")), 1, 0),
        Suite("procedural", dict(base, course="procedural"), n, 2_000_000),
        Suite("twin", dict(base, course="procedural", effects=[TWIN_EFFECT]), n, 2_000_000, [TWIN_EFFECT]),
    ]


class Timed:
    """A policy whose ``predict`` calls are timed."""

    def __init__(self, policy: Any) -> None:
        self.policy = policy
        self.seconds = 0.0
        self.calls = 0

    def act(self, obs: np.ndarray) -> np.ndarray:
        t = time.perf_counter()
        if hasattr(self.policy, "predict"):
            action, _ = self.policy.predict(obs, deterministic=True)
        else:
            action = self.policy(obs)
        self.seconds += time.perf_counter() - t
        self.calls += 1
        return np.asarray(action, dtype=np.float32)


def run_episode(env: Any, policy: Timed, seed: int, trace: Optional[list] = None) -> dict:
    """One episode; returns its metrics (and appends ``(distance cm, cm/cycle)`` to ``trace``)."""
    obs, _ = env.reset(seed=seed)
    if callable(getattr(policy.policy, "reset", None)):
        policy.policy.reset()
    cycles, moved, closest, info = 0, 0.0, math.inf, {}
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        cycles += 1
        step = float(info.get("displacement_cm", 0.0))
        moved += step
        closest = min(closest, float(info.get("clearance_cm", math.inf)))
        if trace is not None:
            trace.append((moved, step))
        if terminated or truncated:
            break
    return {
        "success": bool(info.get("success", False)),
        "collided": bool(info.get("collided", False)),
        "displacement_cm": moved / cycles,
        "min_clearance_mm": 10.0 * closest,
        "cycles": cycles,
    }


def evaluate(entry: Entry, suite: Suite, bar: Any) -> Optional[dict]:
    """The entry's row on the suite (learned entries: every seed's model, metrics averaged);
    ``None`` if the entry has no policy for the suite."""
    options = dict(suite.options, action_mode=entry.action_mode)
    per_seed, seconds, calls, interventions = [], 0.0, 0, 0
    for policy in entry.make(suite):
        env = gym.make(ENV_ID, **options)
        timed = Timed(policy)
        episodes = [run_episode(env, timed, suite.seed + k) for k in range(suite.episodes)]
        env.close()
        bar.update(1)
        per_seed.append(episodes)
        seconds, calls = seconds + timed.seconds, calls + timed.calls
        interventions += getattr(policy, "interventions", 0)
    flat = [e for eps in per_seed for e in eps]
    if not flat:
        return None
    disp_per_seed = [np.mean([e["displacement_cm"] for e in eps]) for eps in per_seed]
    return {
        "course": suite.name,
        "policy": entry.name,
        "episodes": len(flat),
        "success_rate": float(np.mean([e["success"] for e in flat])),
        "collision_rate": float(np.mean([e["collided"] for e in flat])),
        "displacement_cm": float(np.mean(disp_per_seed)),
        "spread_cm": float(np.std(disp_per_seed)) if entry.learned and len(per_seed) > 1 else math.nan,
        "min_clearance_mm": float(min(e["min_clearance_mm"] for e in flat)),
        "ms_per_decision": 1e3 * seconds / max(calls, 1),
        "intervention_rate": interventions / max(calls, 1) if interventions or "shield" in entry.name else math.nan,
    }


def planner(suite: Suite, mode: str = "voltage", **options: Any) -> RoofController:
    """The model-based controller with the suite's observation options."""
    return RoofController(substeps=suite.options["substeps"], action_mode=mode, **options)


def entries(quick: bool, learned: dict[str, list[tuple[Any, str]]]) -> list[Entry]:
    """Every policy of the comparison; ``learned`` maps a name to its ``(policy, action_mode)`` per seed."""
    from scripted import MaxGait, RandomPolicy, scripted_policies

    def layout(suite: Suite) -> Any:
        return gym.make(ENV_ID, **suite.options).unwrapped.observation_layout

    out = [
        Entry("random", lambda s: [RandomPolicy(s.seed, 5)]),
        Entry("max gait (roof-blind)", lambda s: [MaxGait()]),
        Entry("roof_profile (scripted)", lambda s: [scripted_policies(layout(s), seed=s.seed)["roof_profile"]]),
        Entry("model-based, gradient", lambda s: [planner(s)]),
        Entry("model-based, 3 cycles ahead", lambda s: [planner(s, horizon_cycles=3)]),
        # Only where there is something to diagnose (elsewhere it is the row above).
        Entry("model-based + diagnosed effect", lambda s: [planner(s, model_effects=s.hidden)] if s.hidden else []),
        Entry("max gait + shield", lambda s: [SafetyShield(MaxGait(), substeps=s.options["substeps"])]),
    ]
    if not quick:
        out.insert(4, Entry("model-based, BO", lambda s: [planner(s, method="bo")]))
    for name, seeds in learned.items():
        mode = seeds[0][1]
        out.append(Entry(name, lambda s, seeds=seeds: [p for p, _ in seeds], mode, learned=True))
        shielded = lambda s, seeds=seeds, mode=mode: [  # noqa: E731
            SafetyShield(p, substeps=s.options["substeps"], action_mode=mode) for p, _ in seeds
        ]
        out.append(Entry(f"{name} + shield", shielded, mode, learned=True))
    return out


def seed_groups(paths: Sequence[str]) -> dict[str, list[str]]:
    """``train_sb3.py`` run directories grouped into one row per method: directories whose names
    differ only in a trailing ``_s<seed>`` are seeds of one method (its row reports their spread)."""
    groups: dict[str, list[str]] = {}
    for path in paths:
        name = re.sub(r"_s\d+$", "", os.path.basename(os.path.normpath(path)))
        groups.setdefault(name, []).append(path)
    return {(f"{n} ({len(p)} seeds)" if len(p) > 1 else n): p for n, p in groups.items()}


def load_run(path: str) -> tuple[Any, str]:
    """The learned policy of a ``train_sb3.py`` output directory and its action mode."""
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import VecNormalize

    from evaluate import SB3Policy

    with open(os.path.join(path, "evaluation.json")) as f:
        meta = json.load(f)["meta"]
    options = meta.get("learner_options", {})
    algo = PPO if meta.get("algo", "ppo") == "ppo" else SAC
    model = algo.load(os.path.join(path, "model.zip"), device="cpu")
    stats = VecNormalize.load(os.path.join(path, "vecnormalize.pkl"), inchworm.sb3.VecEnv("RoofCrawl", num_envs=1, **options))
    return SB3Policy(model, stats), options.get("action_mode", "voltage")


def train_runs(out: str, quick: bool, substeps: int) -> dict[str, list[str]]:
    """Trains the learned policies (gait-fraction actions) with ``train_sb3.py``: quick, PPO, one
    seed of 20k steps without randomisation; else PPO and SAC, 3 seeds of 100k steps each, with
    and without domain randomisation."""
    steps, seeds = (20_000, [0]) if quick else (100_000, [0, 1, 2])
    dr = ["--effects", DR_EFFECT]
    variants = {"ppo": []} if quick else {"ppo": [], "ppo + DR": dr, "sac": [], "sac + DR": dr}
    runs: dict[str, list[str]] = {}
    for name, extra in variants.items():
        algo = name.split(" ")[0]
        for seed in seeds:
            tag = name.replace(" + ", "_")
            path = os.path.join(out, "train", f"{tag}_{steps}_s{seed}")
            if not os.path.exists(os.path.join(path, "evaluation.json")):
                cmd = [sys.executable, os.path.join(HERE, "train_sb3.py"), "--algo", algo, "--action-mode", "gait_fraction",
                       "--timesteps", str(steps), "--seed", str(seed), "--substeps", str(substeps), "--eval-episodes", "3",
                       "--out", path, *extra]
                print("$", " ".join(cmd), flush=True)
                subprocess.run(cmd, check=True)
            runs.setdefault(f"{name} ({steps // 1000}k, {len(seeds)} seed{'s' if len(seeds) > 1 else ''})", []).append(path)
    return runs


def plateaus(trace: Sequence[tuple[float, float]], hold: int = 20) -> list[tuple[float, float, float]]:
    """The speeds held for at least ``hold`` cycles of a trace: ``(from cm, to cm, cm/cycle)``."""
    out, start = [], 0
    for i in range(1, len(trace) + 1):
        if i == len(trace) or abs(trace[i][1] - trace[start][1]) > 5e-4:
            if i - start >= hold:
                out.append((round(trace[start][0], 1), round(trace[i - 1][0], 1), round(trace[start][1], 4)))
            start = i
    return out


def markdown(rows: Sequence[dict]) -> str:
    """The rows as one markdown table per course."""
    lines = []
    for course in dict.fromkeys(r["course"] for r in rows):
        lines += [f"\n### {course}\n", "| " + " | ".join(h for _, h, _ in COLUMNS) + " |", "|---" + "|---:" * (len(COLUMNS) - 1) + "|"]
        for r in (r for r in rows if r["course"] == course):
            cells = [("n/a" if isinstance(r[k], float) and not math.isfinite(r[k]) else f.format(r[k])) for k, _, f in COLUMNS]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines).lstrip()


def plots(rows: Sequence[dict], trace: list, out: str) -> list[str]:
    """``compare_bars.png`` and ``step_roof_speed.png``; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    courses = list(dict.fromkeys(r["course"] for r in rows))
    names = list(dict.fromkeys(r["policy"] for r in rows))
    fig, axes = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    width = 0.8 / len(names)
    for i, name in enumerate(names):
        xs = [c + (i - len(names) / 2 + 0.5) * width for c in range(len(courses))]
        by = {r["course"]: r for r in rows if r["policy"] == name}
        axes[0].bar(xs, [by[c]["displacement_cm"] if c in by else 0 for c in courses], width, label=name)
        axes[1].bar(xs, [by[c]["collision_rate"] if c in by else 0 for c in courses], width)
    axes[0].set_ylabel("displacement per cycle (cm)")
    axes[1].set_ylabel("collision rate")
    axes[1].set_xticks(range(len(courses)), courses)
    axes[0].legend(fontsize=7, ncol=3)
    fig.suptitle("RoofCrawl: learned vs model-based vs scripted")
    fig.tight_layout()
    paths = [os.path.join(out, "compare_bars.png"), os.path.join(out, "step_roof_speed.png")]
    fig.savefig(paths[0], dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    if trace:
        d, v = zip(*trace)
        ax.plot(d, v, lw=1)
    ax.set_xlabel("distance crawled (cm)")
    ax.set_ylabel("speed (cm/cycle)")
    ax.set_title("Model-based roof controller on the paper's step roof")
    fig.tight_layout()
    fig.savefig(paths[1], dpi=110)
    plt.close(fig)
    return paths


def parse_args(argv: Optional[Sequence[str]]) -> argparse.Namespace:
    """The command line."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="3 procedural episodes, 400-cycle episodes, no BO row")
    p.add_argument("--runs", nargs="*", default=[], help="train_sb3.py output directories (learned policies; directories named alike but for a trailing _s<seed> make one row, with their spread)")
    p.add_argument("--train", action="store_true", help="train with train_sb3.py first (quick: PPO, 1 seed x 20k; else PPO and SAC, 3 seeds x 100k, with and without DR)")
    p.add_argument("--substeps", type=int, default=4, help="sub-steps per gait phase of the environments and planners (default 4)")
    p.add_argument("--max-cycles", type=int, default=None, help="cycles per episode at most (default 400 quick, 1500 full)")
    p.add_argument("--figure-cycles", type=int, default=6000, help="cycles at most of the step-roof figure's episode (default 6000: to the finish)")
    p.add_argument("--out", default=os.path.join("runs", "compare"), help="output directory (default runs/compare)")
    a = p.parse_args(argv)
    if not 1 <= a.substeps <= 64:
        p.error(f"--substeps must be in 1..64, got {a.substeps}")
    a.max_cycles = a.max_cycles or (400 if a.quick else 1500)
    if a.max_cycles < 1 or a.figure_cycles < 1:
        p.error(f"--max-cycles and --figure-cycles must be at least 1, got {a.max_cycles} and {a.figure_cycles}")
    return a


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Runs the comparison; returns the exit status."""
    a = parse_args(argv)
    from tqdm import tqdm

    os.makedirs(a.out, exist_ok=True)
    learned: dict[str, list[tuple[Any, str]]] = {}
    if a.runs or a.train:
        import torch

        import inchworm.sb3  # noqa: F401  (load_run needs it)

        torch.set_num_threads(1)
        groups = seed_groups(a.runs)
        if a.train:
            groups.update(train_runs(a.out, a.quick, a.substeps))
        learned = {name: [load_run(p) for p in paths] for name, paths in groups.items()}
    all_suites = suites(a.quick, a.substeps, a.max_cycles)
    all_entries = entries(a.quick, learned)
    total = sum(len(e.make(s)) for s in all_suites for e in all_entries)
    rows, started = [], time.perf_counter()
    with tqdm(total=total, unit="run", dynamic_ncols=True) as bar:
        for suite in all_suites:
            for entry in all_entries:
                bar.set_description(f"{suite.name}: {entry.name}")
                row = evaluate(entry, suite, bar)
                if row is not None:
                    rows.append(row)
    # The paper's figure: the controller's speed along the whole step roof (to its finish).
    trace: list = []
    step = all_suites[0]
    env = gym.make(ENV_ID, **dict(step.options, max_episode_steps=a.figure_cycles))
    run_episode(env, Timed(planner(step)), step.seed, trace)
    env.close()
    table = markdown(rows)
    print(table)
    speeds = plateaus(trace)
    print("step roof, model-based controller: speed plateaus (from cm, to cm, cm/cycle):", speeds)
    meta = {"step_roof_plateaus": speeds, "quick": a.quick, "substeps": a.substeps, "max_cycles": a.max_cycles, "twin_effect": TWIN_EFFECT,
            "runs": a.runs, "seconds": round(time.perf_counter() - started, 1)}
    with open(os.path.join(a.out, "compare.md"), "w") as f:
        f.write(table + "\n\n" + "\n".join(f"- {k}: `{json.dumps(v)}`" for k, v in meta.items()) + "\n")
    with open(os.path.join(a.out, "compare.json"), "w") as f:
        clean = [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()} for r in rows]
        json.dump({"meta": meta, "rows": clean}, f, indent=2)
    paths = plots(rows, trace, a.out)
    print(f"wrote compare.md, compare.json, {', '.join(os.path.basename(p) for p in paths)} in {a.out} ({meta['seconds']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
