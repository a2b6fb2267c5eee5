"""Seeded evaluation of policies on the inchworm environments, and comparison tables.

``evaluate(policy, env_id, episodes, seed, **options)`` runs ``episodes`` episodes of
``gymnasium.make(env_id, **options)``; episode ``k`` is reset with ``seed + k``, so every
policy evaluated with the same ``seed`` meets the same courses (procedural courses are drawn
from the reset seed). A policy is a callable ``obs -> action`` or anything with SB3's
``predict(obs, deterministic=True) -> (action, state)``.

``write_table(rows, out_dir)`` prints the comparison (with rich when it is installed) and
writes it as ``evaluation.md``, ``evaluation.csv`` and ``evaluation.json``.

Run as a script to compare the scripted baselines::

    python baselines/evaluate.py --episodes 20 --seed 1000 --course procedural --substeps 4

The script's episodes end at the registered time limit (1000 RoofCrawl steps), except on
courses listed in ``COURSE_STEP_LIMITS`` that take longer to finish (``--max-episode-steps``
overrides both).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from typing import Any, Mapping, Optional, Sequence

import gymnasium as gym
import numpy as np

import inchworm

gym.register_envs(inchworm)

#: Columns of the comparison table: (key, header, format).
COLUMNS = [
    ("policy", "policy", "{}"),
    ("mean_return", "mean return", "{:.2f}"),
    ("std_return", "std return", "{:.2f}"),
    ("success_rate", "success", "{:.0%}"),
    ("collision_rate", "collision", "{:.0%}"),
    ("mean_displacement_cm", "disp./step (cm)", "{:.4f}"),
    ("mean_length", "mean length", "{:.1f}"),
]
#: Time limits (steps) of the named courses that cannot be finished in the registered 1000:
#: the paper's step roof is 1.6 m long and the arches that fit under its 0.9 cm part stride
#: about 0.05-0.09 cm, so roof_profile finishes it in 2 174 cycles and roof_aware in 2 833.
COURSE_STEP_LIMITS = {"paper_step": 3000}

#: Shown when some row has it (TargetShape): the mean squared height error at the episode's end.
SHAPE_COLUMN = ("final_shape_error_cm2", "final error (cm²)", "{:.4f}")


class SB3Policy:
    """An SB3 model with frozen ``VecNormalize`` statistics as a ``predict``-able policy.

    ``vecnormalize`` (optional) is a loaded ``VecNormalize``; its observation normalisation is
    applied (``training`` and ``norm_reward`` are switched off), the reward is left raw.
    """

    def __init__(self, model: Any, vecnormalize: Any = None, deterministic: bool = True) -> None:
        self.model = model
        self.vecnormalize = vecnormalize
        self.deterministic = deterministic
        if vecnormalize is not None:
            vecnormalize.training = False
            vecnormalize.norm_reward = False

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        """The model's action for ``obs`` (normalised first when statistics are given)."""
        o = np.asarray(obs, dtype=np.float32)
        if self.vecnormalize is not None:
            o = self.vecnormalize.normalize_obs(o)
        return self.model.predict(o, state, episode_start, deterministic=self.deterministic and deterministic)


def act(policy: Any, obs: np.ndarray) -> np.ndarray:
    """The action of ``policy`` (an SB3-style model or a callable) for one observation."""
    if hasattr(policy, "predict"):
        action, _ = policy.predict(obs, deterministic=True)
    elif callable(policy):
        action = policy(obs)
    else:
        raise TypeError(f"policy must be callable or have predict(), got {type(policy).__name__}")
    return np.asarray(action, dtype=np.float32)


def evaluate(policy: Any, env_id: str, episodes: int, seed: int, *, name: Optional[str] = None, **options: Any) -> dict:
    """Runs ``episodes`` seeded episodes of ``policy`` on ``gymnasium.make(env_id, **options)``.

    Episode ``k`` is reset with ``seed + k``. Returns a dict with ``policy`` (``name``),
    ``episodes``, ``mean_return``, ``std_return``, ``success_rate``, ``collision_rate``,
    ``unstable_rate``, ``mean_displacement_cm`` (displacement per step, averaged over the
    episodes' steps first; NaN for TargetShape), ``mean_length``, ``final_shape_error_cm2``
    (TargetShape's error at the episodes' ends; NaN for the crawling tasks), ``returns`` (one per episode) and ``seconds``.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    env = gym.make(env_id, **options)
    returns, lengths, disp, success, collided, unstable, shape_err = [], [], [], [], [], [], []
    start = time.perf_counter()
    try:
        for k in range(episodes):
            obs, _ = env.reset(seed=seed + k)
            if callable(getattr(policy, "reset", None)):
                policy.reset()  # stateful scripted policies forget the last episode
            total, steps, moved = 0.0, 0, 0.0
            info: dict = {}
            while True:
                obs, reward, terminated, truncated, info = env.step(act(policy, obs))
                total += reward
                steps += 1
                moved += float(info.get("displacement_cm", 0.0))
                if terminated or truncated:
                    break
            returns.append(total)
            lengths.append(steps)
            disp.append(moved / steps if "shape_error_cm2" not in info else math.nan)
            shape_err.append(float(info.get("shape_error_cm2", math.nan)))
            success.append(bool(info.get("success", False)))
            collided.append(bool(info.get("collided", False)))
            unstable.append(bool(info.get("sim_unstable", False)))
    finally:
        env.close()
    r = np.asarray(returns)
    return {
        "policy": name or type(policy).__name__,
        "episodes": episodes,
        "mean_return": float(r.mean()),
        "std_return": float(r.std()),
        "success_rate": float(np.mean(success)),
        "collision_rate": float(np.mean(collided)),
        "unstable_rate": float(np.mean(unstable)),
        "mean_displacement_cm": float(np.mean(disp)),
        "mean_length": float(np.mean(lengths)),
        "final_shape_error_cm2": float(np.mean(shape_err)),
        "returns": [float(x) for x in returns],
        "seconds": time.perf_counter() - start,
    }


def compare(policies: Mapping[str, Any], env_id: str, episodes: int, seed: int, **options: Any) -> list[dict]:
    """``evaluate`` of every named policy on the same seeded episodes."""
    return [evaluate(p, env_id, episodes, seed, name=n, **options) for n, p in policies.items()]


def _columns(rows: Sequence[Mapping[str, Any]]) -> list[tuple[str, str, str]]:
    """The table's columns: ``COLUMNS``, and ``SHAPE_COLUMN`` when some row has a shape error."""
    shape = any(math.isfinite(r.get(SHAPE_COLUMN[0], math.nan)) for r in rows)
    return COLUMNS + [SHAPE_COLUMN] if shape else COLUMNS


def _cells(row: Mapping[str, Any], columns: Sequence[tuple[str, str, str]]) -> list[str]:
    out = []
    for key, _, fmt in columns:
        v = row.get(key, "")
        out.append(fmt.format(v) if not (isinstance(v, float) and math.isnan(v)) else "n/a")
    return out


def markdown_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The rows as a GitHub markdown table."""
    columns = _columns(rows)
    head = [h for _, h, _ in columns]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] + ["---:"] * (len(head) - 1)) + "|"]
    lines += ["| " + " | ".join(_cells(r, columns)) + " |" for r in rows]
    return "\n".join(lines)


def print_table(rows: Sequence[Mapping[str, Any]], title: str = "") -> None:
    """Prints the rows, with rich when it is installed (plain markdown otherwise)."""
    try:
        from rich.console import Console
        from rich.table import Table
    except ImportError:
        print(title)
        print(markdown_table(rows))
        return
    table = Table(title=title or None)
    columns = _columns(rows)
    for i, (_, header, _) in enumerate(columns):
        table.add_column(header, justify="left" if i == 0 else "right")
    for r in rows:
        table.add_row(*_cells(r, columns))
    Console(width=max(120, len(title) + 4)).print(table)


def write_table(rows: Sequence[Mapping[str, Any]], out_dir: str, title: str = "", meta: Optional[dict] = None) -> dict:
    """Prints the table and writes ``evaluation.md``, ``evaluation.csv``, ``evaluation.json``
    into ``out_dir``; ``meta`` (task, options, seeds, ...) goes into the JSON and the markdown.
    Returns the paths written."""
    os.makedirs(out_dir, exist_ok=True)
    print_table(rows, title)
    paths = {ext: os.path.join(out_dir, f"evaluation.{ext}") for ext in ("md", "csv", "json")}
    with open(paths["md"], "w") as f:
        if title:
            f.write(f"## {title}\n\n")
        f.write(markdown_table(rows) + "\n")
        if meta:
            f.write("\n" + "\n".join(f"- {k}: `{json.dumps(v)}`" for k, v in meta.items()) + "\n")
    with open(paths["csv"], "w", newline="") as f:
        keys = [k for k in rows[0] if k != "returns"]
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    with open(paths["json"], "w") as f:
        clean = [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()} for r in rows]
        json.dump({"meta": meta or {}, "rows": clean}, f, indent=2, allow_nan=False)  # NaN -> null
    return paths


def course_value(text: str) -> Any:
    """An argparse type: a course name or roof file, or a JSON object of generator settings."""
    if text.lstrip().startswith("{"):
        try:
            return json.loads(text)
        except json.JSONDecodeError as e:
            raise argparse.ArgumentTypeError(f"not valid JSON: {e}") from None
    return text


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Compares the scripted RoofCrawl baselines on seeded courses."""
    here = os.path.dirname(os.path.abspath(__file__))
    if here not in sys.path:
        sys.path.insert(0, here)
    from scripted import scripted_policies

    p = argparse.ArgumentParser(description=main.__doc__)
    p.add_argument("--episodes", type=int, default=20, help="episodes per policy (default 20)")
    p.add_argument("--seed", type=int, default=1000, help="episode k is reset with seed + k (default 1000)")
    p.add_argument("--course", type=course_value, default="procedural", help="procedural, open, paper_step, a roof file or JSON settings")
    p.add_argument("--substeps", type=int, default=4, help="sub-steps per gait phase (default 4)")
    p.add_argument(
        "--max-episode-steps",
        type=int,
        default=None,
        help=f"time limit of an episode (default: {COURSE_STEP_LIMITS} on those courses, else the registered 1000)",
    )
    p.add_argument("--out", default=None, help="directory for evaluation.{md,csv,json} (default: print only)")
    a = p.parse_args(argv)
    if a.episodes < 1:
        p.error(f"--episodes must be at least 1, got {a.episodes}")
    if not 1 <= a.substeps <= 64:
        p.error(f"--substeps must be in 1..64, got {a.substeps}")
    if a.max_episode_steps is not None and a.max_episode_steps < 1:
        p.error(f"--max-episode-steps must be at least 1, got {a.max_episode_steps}")
    env_id = "inchworm/RoofCrawl-v0"
    options = {"course": a.course, "substeps": a.substeps}
    limit = a.max_episode_steps or (COURSE_STEP_LIMITS.get(a.course) if isinstance(a.course, str) else None)
    if limit is not None:
        options["max_episode_steps"] = limit
    try:
        layout = gym.make(env_id, **options).unwrapped.observation_layout
    except ValueError as e:
        p.error(str(e))
    rows = compare(scripted_policies(layout, seed=a.seed), env_id, a.episodes, a.seed, **options)
    steps = options.get("max_episode_steps", gym.spec(env_id).max_episode_steps)
    title = f"RoofCrawl, course={a.course}, substeps={a.substeps}, {a.episodes} episodes from seed {a.seed}, at most {steps} steps"
    meta = {"env_id": env_id, "options": options, "episodes": a.episodes, "seed": a.seed}
    if a.out:
        write_table(rows, a.out, title, meta)
    else:
        print_table(rows, title)
    return 0


if __name__ == "__main__":
    sys.exit(main())
