"""Replay trained SB3 runs (``train_sb3.py --out DIR``) on the hardware twin with a hidden effect,
through ``inchworm.hardware.replay`` (the interlocks and the session log included), and print
one row per run: cycles, distance, collisions, the closest approach to the safety line and the
interlocks' interventions.

    python baselines/replay_twin.py runs/ppo runs/ppo_dr --twin-effect precurvature:kappa0_per_m=-0.3 \\
        --camera-noise-mm 0.05 --seed 1 --steps 400

Each run is replayed with the environment options it was trained with (its
``evaluation.json``: course, sub-steps, action mode) and its ``VecNormalize`` statistics.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from typing import Optional, Sequence


def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    """The command line."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", help="output directories of train_sb3.py (model.zip, vecnormalize.pkl, evaluation.json)")
    p.add_argument("--twin-effect", action="append", default=[], help="a hidden effect of the twin, 'name:param=value' (repeatable)")
    p.add_argument("--camera-noise-mm", type=float, default=0.0, help="the twin camera's noise per point and of the position (mm)")
    p.add_argument("--seed", type=int, default=0, help="seed of the twin's camera and of the episode (default 0)")
    p.add_argument("--steps", type=int, default=400, help="gait cycles at most (default 400)")
    return p.parse_args(argv)


def replay_run(run: str, a: argparse.Namespace) -> dict:
    """One run replayed on the twin: its row of the table."""
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import VecNormalize

    import inchworm.sb3
    from inchworm.hardware import SimulatedRobot, replay

    meta = json.load(open(os.path.join(run, "evaluation.json")))["meta"]
    options = dict(meta["learner_options"])
    course = options.pop("course", "paper_step")
    model = (PPO if meta["algo"] == "ppo" else SAC).load(os.path.join(run, "model.zip"), device="cpu")
    stats = VecNormalize.load(os.path.join(run, "vecnormalize.pkl"), inchworm.sb3.VecEnv("RoofCrawl", num_envs=1, **options))
    options.pop("effects", None)  # the twin's effects are the hidden ones, not the training's
    twin = SimulatedRobot(effects=a.twin_effect, camera_noise_mm=a.camera_noise_mm, position_noise_mm=a.camera_noise_mm, seed=a.seed)
    log = os.path.join(tempfile.mkdtemp(prefix="inchworm-replay-twin-"), "session.mcap")
    result = replay(model, twin, course=course, steps=a.steps, seed=a.seed, log=log, vec_normalize=stats, **options)
    clearances = [i["clearance_cm"] for i in result.infos if "clearance_cm" in i and math.isfinite(i["clearance_cm"])]
    return {
        "run": run,
        "trained_with": ", ".join(meta["options"].get("effects", [])) or "no effects",
        "cycles": len(result.actions),
        "distance_mm": 10.0 * result.distance_cm,
        "collisions": result.collisions,
        "closest_mm": 10.0 * min(clearances) if clearances else float("nan"),
        "interventions": result.interventions,
    }


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Replays every run and prints the table; returns the exit status."""
    a = parse_args(argv)
    import torch

    torch.set_num_threads(1)
    print(f"twin: effects {a.twin_effect or 'none'}, camera noise {a.camera_noise_mm} mm, seed {a.seed}, {a.steps} cycles at most")
    print("| run | trained with | cycles | distance (mm) | collisions | closest to the safety line (mm) | interventions |")
    print("|---|---|---:|---:|---:|---:|---|")
    for run in a.runs:
        r = replay_run(run, a)
        counts = ", ".join(f"{k} {v}" for k, v in sorted(r["interventions"].items())) or "none"
        print(f"| {r['run']} | {r['trained_with']} | {r['cycles']} | {r['distance_mm']:.1f} | {r['collisions']} | {r['closest_mm']:+.3f} | {counts} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
