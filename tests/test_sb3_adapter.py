"""The stable-baselines3 adapter: PPO runs and SAC learns through it, it agrees with DummyVecEnv
over the single environment, and it works under VecMonitor and VecNormalize."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

from inchworm.sb3 import VecEnv

torch.set_num_threads(1)


def test_ppo_learns_on_roof_crawl_without_error():
    venv = VecNormalize(VecMonitor(VecEnv("RoofCrawl", num_envs=4, seed=0, substeps=2)))
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=256, n_epochs=2, seed=0, device="cpu")
    model.learn(2048)
    assert model.num_timesteps >= 2048
    # Episodes ended (collisions, finishes) and VecMonitor reported them to the logger.
    assert len(model.ep_info_buffer) > 0
    assert all(np.isfinite(info["r"]) for info in model.ep_info_buffer)


def _reward_per_step(policy) -> float:
    """Mean reward per step of ``policy`` (deterministic) over 20 episodes of 5 steps towards
    the paper's five shapes, from the same seeds for every policy."""
    env = VecEnv("TargetShape", num_envs=1, seed=100, targets="paper", max_episode_steps=5)
    rewards, lengths = evaluate_policy(
        policy, env, n_eval_episodes=20, deterministic=True, return_episode_rewards=True, warn=False
    )
    return float(np.sum(rewards) / np.sum(lengths))


class _RandomVoltages:
    """Uniform random actions, as a policy for ``evaluate_policy``."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic=False):
        return self.rng.uniform(-1, 1, (obs.shape[0], 5)).astype(np.float32), None


def test_sac_learns_the_paper_shapes_through_the_adapter():
    """SAC trained through the adapter for 4 000 steps (8 environments, 500 updates) on
    TargetShape's five paper shapes at least halves the per-step shape error (reward −e/e₀) of
    its untrained self and of random voltages. Measured: −0.2 and −0.5 per step (seeds 0, 1)
    against −2.3 untrained and −5.2 random, 15–60 s; with learning_rate=0 it stays at −2.3 and
    the test fails."""
    venv = VecEnv("TargetShape", num_envs=8, seed=1, targets="paper", max_episode_steps=5)
    model = SAC(
        "MlpPolicy",
        venv,
        learning_rate=1e-3,
        learning_starts=100,
        batch_size=128,
        policy_kwargs={"net_arch": [64, 64]},
        seed=0,
        device="cpu",
    )
    untrained = _reward_per_step(model)
    random = _reward_per_step(_RandomVoltages(0))
    model.learn(4000)
    assert model.num_timesteps >= 4000
    trained = _reward_per_step(model)
    assert trained > 0.5 * max(untrained, random), f"trained {trained:.3f}, untrained {untrained:.3f}, random {random:.3f}"


def test_done_infos_follow_sb3s_contract():
    venv = VecEnv("TargetShape", num_envs=3, seed=2, max_episode_steps=3)
    obs = venv.reset()
    for t in range(3):
        obs, rewards, dones, infos = venv.step(np.zeros((3, 5), dtype=np.float32))
        assert rewards.dtype == np.float32 and dones.dtype == np.bool_
    assert dones.all()
    for info in infos:
        assert info["TimeLimit.truncated"] is True
        assert info["terminal_observation"].shape == venv.observation_space.shape
    # The returned observation is already the next episode's first one.
    assert not np.array_equal(obs[0], infos[0]["terminal_observation"])


def test_evaluation_matches_dummy_vec_env():
    model = PPO("MlpPolicy", VecEnv("TargetShape", num_envs=1), seed=0, device="cpu")
    lengths = []
    for env in (
        VecEnv("TargetShape", num_envs=1, seed=4),
        DummyVecEnv([lambda: gym.make("inchworm/TargetShape-v0")]),
    ):
        env.seed(4)
        _, ep_lengths = evaluate_policy(model, env, n_eval_episodes=4, deterministic=True, return_episode_rewards=True)
        lengths.append(ep_lengths)
    assert lengths[0] == lengths[1]


def test_vec_normalize_round_trips(tmp_path):
    venv = VecNormalize(VecEnv("TargetShape", num_envs=2, seed=0))
    venv.reset()
    for _ in range(10):
        venv.step(np.random.default_rng(0).uniform(-1, 1, (2, 5)).astype(np.float32))
    path = tmp_path / "vecnormalize.pkl"
    venv.save(path)
    loaded = VecNormalize.load(path, VecEnv("TargetShape", num_envs=2, seed=0))
    np.testing.assert_allclose(loaded.obs_rms.mean, venv.obs_rms.mean)
    loaded.training, loaded.norm_reward = False, False


def test_images_attrs_and_seeds():
    venv = VecEnv("RoofCrawl", num_envs=2, render_mode="rgb_array", substeps=2)
    venv.seed(5)
    first = venv.reset()
    venv.seed(5)
    assert np.array_equal(first, venv.reset())
    images = venv.get_images()
    assert len(images) == 2 and images[0].shape == (240, 400, 3)
    assert venv.get_attr("render_mode") == ["rgb_array", "rgb_array"]
    assert venv.env_is_wrapped(gym.Wrapper) == [False, False]
    with pytest.raises(AttributeError):
        venv.get_attr("no_such_attribute")
    with pytest.raises(ValueError, match="unknown task"):
        VecEnv("Swim")
