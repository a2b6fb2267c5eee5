"""inchworm: gymnasium environments of a five-actuator piezoelectric inchworm robot crawling
under roofs, simulated by a quasi-static soft-body model in Rust.

Importing the package registers ``inchworm/RoofCrawl-v0``, ``inchworm/Gait-v0`` and
``inchworm/TargetShape-v0`` (``gymnasium.make("inchworm:inchworm/RoofCrawl-v0")`` imports it
for you)::

    import gymnasium as gym
    import inchworm

    gym.register_envs(inchworm)
    env = gym.make("inchworm/RoofCrawl-v0", course="paper_step")
    envs = gym.make_vec("inchworm/RoofCrawl-v0", num_envs=16, vectorization_mode="vector_entry_point")

``inchworm.sb3.VecEnv`` is the stable-baselines3 vector env over the same core,
``inchworm.Model`` answers batched shape queries (peak heights, profiles) for model-based
control, and ``inchworm.forward_gait_states`` / ``inchworm.tallest_arch_voltages_of`` are the
core's one definition of the forward gait. Every env has ``observation_layout``: the fields
of its observation (names, indices, units, bounds, sample positions).
"""

from __future__ import annotations

import gymnasium as gym

try:
    from inchworm._native import Model, __version__, forward_gait_states, tallest_arch_voltages_of
except ImportError as e:  # pragma: no cover - only without a built extension
    raise ImportError(
        "inchworm's Rust extension (inchworm._native) is not built or not importable: "
        f"{e}. Build it with `./run.sh test` or `cd bindings/python && maturin develop --release` "
        "inside your virtual environment."
    ) from e
from inchworm.envs import GaitEnv, InchwormEnv, RoofCrawlEnv, TargetShapeEnv
from inchworm.vector import GaitVectorEnv, InchwormVectorEnv, RoofCrawlVectorEnv, TargetShapeVectorEnv

#: Registered ids, with their default time limits (steps).
ENV_IDS = {
    "inchworm/RoofCrawl-v0": ("RoofCrawl", 1000),
    "inchworm/Gait-v0": ("Gait", 500),
    "inchworm/TargetShape-v0": ("TargetShape", 20),
}


def _register() -> None:
    for env_id, (task, steps) in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=f"inchworm.envs:{task}Env",
            # The in-process vector env, or with remote=ENDPOINT a RemoteVectorEnv (inchworm.remote).
            vector_entry_point=f"inchworm.remote:{task.lower()}_vector_env",
            max_episode_steps=steps,
        )


_register()

__all__ = [
    "__version__",
    "ENV_IDS",
    "Model",
    "forward_gait_states",
    "tallest_arch_voltages_of",
    "InchwormEnv",
    "RoofCrawlEnv",
    "GaitEnv",
    "TargetShapeEnv",
    "InchwormVectorEnv",
    "RoofCrawlVectorEnv",
    "GaitVectorEnv",
    "TargetShapeVectorEnv",
]
