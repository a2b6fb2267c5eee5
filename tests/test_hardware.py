"""inchworm.hardware from Python: a policy replayed on the noise-free twin sees exactly what it
saw in the environment; the twin's camera noise and the interlocks show; the log is plain MCAP
that Python's ``mcap`` reader (if installed) or the core reads; bad inputs raise."""

import json

import gymnasium as gym
import numpy as np
import pytest

import inchworm
from inchworm.hardware import ReplayResult, SimulatedRobot, replay


def obs_policy(obs):
    """A deterministic policy of the observation (arches that change with what it sees)."""
    base = np.array([0.6, 0.5, 0.8, 0.5, 0.6], dtype=np.float32)
    return np.clip(base * (0.7 + 0.1 * np.tanh(obs[:5])), -1.0, 1.0)


def test_replay_on_the_noise_free_twin_equals_the_env_rollout(tmp_path):
    env = gym.make("inchworm/RoofCrawl-v0", course="paper_step").unwrapped
    obs, _ = env.reset(seed=0)
    expected = [obs]
    for _ in range(5):
        obs, *_ = env.step(obs_policy(obs))
        expected.append(obs)
    result = replay(obs_policy, SimulatedRobot(), course="paper_step", steps=5, log=str(tmp_path / "s.mcap"))
    assert isinstance(result, ReplayResult) and len(result.observations) == 6
    for a, b in zip(expected, result.observations):
        np.testing.assert_array_equal(a, b)
    assert result.interventions == {}
    assert result.log_records > 5 * 5 * 8 * 2


class PredictOnly:
    """An SB3-like model: predict(obs, deterministic) -> (action, state)."""

    def __init__(self):
        self.calls = 0

    def predict(self, obs, deterministic=False):
        assert deterministic
        self.calls += 1
        return obs_policy(obs), None


def test_an_sb3_style_policy_on_a_noisy_twin_sees_the_noise_and_the_interlocks_act(tmp_path):
    model = PredictOnly()
    clean = replay(model, SimulatedRobot(), steps=3, log=str(tmp_path / "a.mcap"))
    noisy = replay(
        model,
        SimulatedRobot(camera_noise_mm=0.5, position_noise_mm=0.5, seed=3),
        steps=3,
        log=str(tmp_path / "b.mcap"),
        slew_v_per_s=500.0,
    )
    assert model.calls == 6
    assert not np.array_equal(clean.observations[-1], noisy.observations[-1])
    assert noisy.interventions.get("slew", 0) > 0, noisy.interventions


def test_a_stuck_daq_raises_and_bad_settings_are_named(tmp_path):
    with pytest.raises(RuntimeError, match="DAQ"):
        replay(obs_policy, SimulatedRobot(stuck_after=20), steps=3, log=str(tmp_path / "c.mcap"))
    with pytest.raises(ValueError, match="camera_noise_mm"):
        replay(obs_policy, SimulatedRobot(camera_noise_mm=-1.0), steps=1, log=str(tmp_path / "d.mcap"))
    with pytest.raises(ValueError, match="effect"):
        replay(obs_policy, SimulatedRobot(effects=["nonsense:x=1"]), steps=1, log=str(tmp_path / "e.mcap"))
    with pytest.raises(TypeError, match="zenoh:<id>"):
        replay(obs_policy, 42)
    with pytest.raises(ValueError, match="'sim' is not file:LOG.mcap or zenoh:<id>"):
        replay(obs_policy, "sim", steps=1, log=str(tmp_path / "f.mcap"))
    with pytest.raises(ValueError, match="effect"):
        replay(obs_policy, SimulatedRobot(), steps=1, log=str(tmp_path / "g.mcap"), model_effects=["nonsense:x=1"])


def test_a_recorded_session_replays_as_a_robot(tmp_path):
    def arch(obs):
        return np.array([0.6, 0.5, 0.8, 0.5, 0.6], dtype=np.float32)

    recorded = replay(arch, SimulatedRobot(camera_noise_mm=0.1, seed=2), steps=4, log=str(tmp_path / "s.mcap"))
    again = replay(arch, f"file:{tmp_path / 's.mcap'}", steps=4, log=str(tmp_path / "again.mcap"))
    assert len(again.observations) == len(recorded.observations) == 5
    # The log keeps frames in mm as JSON: the same observations up to that round trip.
    for a, b in zip(recorded.observations, again.observations):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-5)
    assert again.distance_cm == pytest.approx(recorded.distance_cm, abs=1e-6)
    # Another policy's first command is not the recorded one: the file robot names it.
    with pytest.raises(RuntimeError, match="ramp 1"):
        replay(lambda obs: -arch(obs), f"file:{tmp_path / 's.mcap'}", steps=1, log=str(tmp_path / "x.mcap"))


def test_the_log_is_plain_mcap_with_json_commands(tmp_path):
    mcap_reader = pytest.importorskip("mcap.reader")
    path = tmp_path / "s.mcap"
    replay(obs_policy, SimulatedRobot(), steps=2, log=str(path))
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f)
        commands = [json.loads(m.data) for _, c, m in reader.iter_messages() if c.topic.endswith("cmd")]
    assert len(commands) >= 2 * 5 * 8
    assert all(len(c["voltages"]) == 5 and "t_s" in c for c in commands)
