"""Snapshots and rollouts from Python: set_state(get_state()) gives identical futures, foreign
or damaged bytes are refused, rollouts branch without touching the environment."""

import gymnasium as gym
import numpy as np
import pytest

from conftest import FAST, rollout_actions


def test_restored_snapshot_has_the_same_future(env_id):
    env = gym.make(env_id, **FAST[env_id]).unwrapped
    env.reset(seed=8)
    actions = rollout_actions(env.action_space, 8, 8, scale=0.4)
    env.step(actions[0])
    state = env.get_state()
    future = []
    for a in actions[1:4]:
        out = env.step(a)
        future.append(out)
        if out[2]:
            break
    twin = gym.make(env_id, **FAST[env_id]).unwrapped
    twin.reset(seed=1234)  # another history
    twin.step(actions[5])
    twin.set_state(state)
    for a, want in zip(actions[1:4], future):
        got = twin.step(a)
        np.testing.assert_array_equal(got[0], want[0])
        assert got[1] == want[1] and got[2] == want[2]


def test_bad_snapshots_raise_value_error():
    env = gym.make("inchworm/TargetShape-v0").unwrapped
    env.reset(seed=0)
    other = gym.make("inchworm/RoofCrawl-v0", substeps=2).unwrapped
    other.reset(seed=0)
    before = env.get_state()
    with pytest.raises(ValueError, match="another task"):
        env.set_state(other.get_state())
    with pytest.raises(ValueError, match="IWSNAP0"):
        env.set_state(b"not a snapshot")
    with pytest.raises(ValueError, match="damaged"):
        env.set_state(before[: len(before) // 3])
    assert env.get_state() == before


def test_rollouts_match_stepping_and_leave_the_env_alone():
    env = gym.make("inchworm/RoofCrawl-v0", substeps=2, course="paper_step").unwrapped
    env.reset(seed=2)
    state = env.get_state()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.8, 0.8, (4, 3, 5)).astype(np.float32)
    obs, rewards, terminated, steps = env.rollouts(state, actions)
    assert obs.shape == (4, 3, env.observation_space.shape[0]) and rewards.shape == (4, 3)
    assert env.get_state() == state
    for b in range(4):
        env.set_state(state)
        for t in range(int(steps[b])):
            o, r, term, _, _ = env.step(actions[b, t])
            np.testing.assert_array_equal(o, obs[b, t])
            assert r == rewards[b, t] and term == terminated[b, t]
    with pytest.raises(ValueError, match="shape"):
        env.rollouts(state, actions[0])


def test_vector_sub_environment_snapshots():
    venv = gym.make_vec("inchworm/TargetShape-v0", num_envs=2, vectorization_mode="vector_entry_point")
    first, _ = venv.reset(seed=3)
    state = venv.get_state(1)
    venv.step(np.zeros((2, 5), dtype=np.float32))
    np.testing.assert_array_equal(venv.set_state(1, state), first[1])
    with pytest.raises(ValueError, match="out of range"):
        venv.get_state(5)
