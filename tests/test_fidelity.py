"""The crawl's fidelity from Python: the ``fidelity`` option reaches the simulator through
gymnasium.make, the native vector env and the SB3 adapter, and every step reports its largest
slope and the model that produced it."""

import gymnasium as gym
import numpy as np
import pytest

from inchworm.sb3 import VecEnv

#: The large arch a PPO policy found on Gait-v0 (issue 16), as actions: 0.75 rad.
LARGE_ARCH_V = np.array([-950.0, -1500.0, -1430.0, -1290.0, -1380.0])
LARGE_ARCH = (LARGE_ARCH_V / 1500.0).astype(np.float32)


@pytest.mark.parametrize("fidelity, expected", [("small_slope", "small_slope"), ("auto", "exact"), ("exact", "exact")])
def test_single_env_flags_the_large_arch(fidelity, expected):
    env = gym.make("inchworm/Gait-v0", fidelity=fidelity, substeps=2)
    env.reset(seed=0)
    _, _, _, _, info = env.step(LARGE_ARCH)
    assert info["max_slope_rad"] > 0.7
    assert info["fidelity"] == expected


def test_auto_is_small_slope_on_gentle_steps_and_exact_on_steep_ones():
    env = gym.make("inchworm/Gait-v0", fidelity="auto", substeps=2)
    env.reset(seed=0)
    _, _, _, _, gentle = env.step(np.full(5, 0.05, dtype=np.float32))
    assert gentle["max_slope_rad"] < 0.12 and gentle["fidelity"] == "small_slope"
    _, _, _, _, steep = env.step(LARGE_ARCH)
    assert steep["fidelity"] == "exact"


def test_vector_env_reports_slopes_and_fidelity_per_sub_environment():
    envs = gym.make_vec(
        "inchworm/Gait-v0", num_envs=2, vectorization_mode="vector_entry_point", info=True, fidelity="auto", substeps=2
    )
    envs.reset(seed=0)
    actions = np.stack([np.full(5, 0.05, dtype=np.float32), LARGE_ARCH])
    _, _, _, _, infos = envs.step(actions)
    assert infos["_max_slope_rad"].all() and infos["_fidelity"].all()
    assert infos["max_slope_rad"][0] < 0.12 < 0.7 < infos["max_slope_rad"][1]
    assert list(infos["fidelity"]) == ["small_slope", "exact"]


def test_sb3_adapter_takes_the_option():
    obs = {}
    for fidelity in ("small_slope", "exact"):
        venv = VecEnv("Gait", num_envs=1, seed=3, fidelity=fidelity, substeps=2)
        venv.reset()
        obs[fidelity], *_ = venv.step(LARGE_ARCH[None, :])
    # The Gait observation holds the profile's heights: the exact arch is another shape.
    assert np.abs(obs["exact"] - obs["small_slope"]).max() > 0.05


def test_snapshots_restore_auto_bit_exactly():
    rng = np.random.default_rng(4)
    single = gym.make("inchworm/Gait-v0", fidelity="auto", substeps=2).unwrapped
    single.reset(seed=5)
    single.step(LARGE_ARCH)
    saved = single.get_state()
    assert saved[:8] == b"IWSNAP06"
    actions = [rng.uniform(-1, 1, 5).astype(np.float32) for _ in range(3)]
    want = [single.step(a) for a in actions]
    single.set_state(saved)
    for a, (obs, reward, *_rest, info) in zip(actions, want):
        got = single.step(a)
        np.testing.assert_array_equal(got[0], obs)
        assert got[1] == reward and got[4] == info


def test_a_bad_fidelity_is_named():
    with pytest.raises(ValueError, match="fidelity"):
        gym.make("inchworm/RoofCrawl-v0", fidelity="precise")
