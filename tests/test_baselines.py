"""Tests of the baselines/ scripts: scripted policies, seeded evaluation, the SB3 training
script and the throughput benchmark (the scripts run in subprocesses with tiny budgets)."""

import json
import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import inchworm  # noqa: F401  (registers the environments)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BASELINES = os.path.join(ROOT, "baselines")
sys.path.insert(0, BASELINES)

from evaluate import evaluate, markdown_table, write_table  # noqa: E402
from scripted import (  # noqa: E402
    MAX_GAIT_ACTION,
    MaxGait,
    RandomPolicy,
    RoofAwareGait,
    RoofProfileGait,
    gap_floor,
    scripted_policies,
)

ROOF = "inchworm/RoofCrawl-v0"


@pytest.fixture(scope="module")
def layout():
    """RoofCrawl's observation layout."""
    return gym.make(ROOF, substeps=2).unwrapped.observation_layout


@pytest.fixture(scope="module")
def policies(layout):
    """The scripted baselines by name."""
    return scripted_policies(layout, seed=3)


def reset_observations(n, **options):
    """A RoofCrawl env (substeps 2) and its first observations of seeds 100..100+n-1."""
    env = gym.make(ROOF, substeps=2, **options)
    return env, np.stack([env.reset(seed=100 + k)[0] for k in range(n)])


def test_scripted_actions_are_valid_single_and_batched(policies):
    env, obs = reset_observations(8)
    for name, policy in policies.items():
        for o in obs:
            a = policy(o)
            assert a.shape == (5,) and a.dtype == np.float32, name
            assert env.action_space.contains(a), (name, a)
            b, state = policy.predict(o, deterministic=True)
            assert state is None and b.shape == (5,)
        batch = policy(obs)
        assert batch.shape == (8, 5) and np.all(np.abs(batch) <= 1.0), name
    with pytest.raises(ValueError):
        policies["max_gait"](np.zeros((2, 2, 32), dtype=np.float32))


def test_max_gait_is_the_full_gait_and_random_is_seeded():
    assert np.array_equal(MaxGait()(np.zeros(32)), [1, 1, -1, 1, 1])
    a = RandomPolicy(seed=5)(np.zeros((3, 32)))
    b = RandomPolicy(seed=5)(np.zeros((3, 32)))
    assert np.array_equal(a, b) and len(np.unique(a)) == a.size


def test_roof_aware_scale_follows_the_roof(layout):
    policy = RoofAwareGait(layout)
    # The maximum arch tops out above the paper's 1.3 cm safety line (1.69 cm + 0.036 cm strip).
    assert 1.6 < policy.top_cm[-1] < 1.9 and np.all(np.diff(policy.top_cm) >= 0)
    scales = policy.scale_for(np.array([3.0, 1.3, 0.8, 0.01]))
    assert scales[0] == 1.0 and 0.5 < scales[1] < 0.9 and 0.3 < scales[2] < scales[1] and scales[3] == 0.0
    top_at = np.interp(scales[1], policy.scales, policy.top_cm)
    assert top_at == pytest.approx(1.3 - policy.extra_margin_cm, abs=1e-3)
    _, open_obs = reset_observations(1, course="open")
    assert np.allclose(policy(open_obs[0]), MAX_GAIT_ACTION)
    _, step_obs = reset_observations(1, course="paper_step")
    # The paper's roof starts 5 cm ahead of the front end, but between two samples (52 and 55
    # cm) that could be within ahead_cm (3 cm): the gait is already scaled. A roof seen only
    # from 58.7 cm on (samples 18+) is out of reach: full gait.
    assert np.allclose(policy(step_obs[0]), scales[1] * MAX_GAIT_ACTION, atol=1e-6)
    far = step_obs[0].copy()
    far[:18] = 3.0
    assert np.allclose(policy(far), MAX_GAIT_ACTION)
    under = step_obs[0].copy()
    under[:24] = 1.3
    a = policy(under)
    assert np.allclose(a / a[0], MAX_GAIT_ACTION) and a[0] == pytest.approx(scales[1], abs=1e-6)


def test_gap_floor_continues_a_roof_that_ends_between_samples():
    line = np.array([[1.4, 1.3, 1.2, 3.0, 3.0, 1.0, 1.1, 1.2]])
    floor = gap_floor(line, 3.0)
    assert floor.shape == (1, 7)
    assert floor[0, 2] == pytest.approx(1.1)  # descends 0.1 per gap: ends lower than 1.2
    assert floor[0, 3] == 3.0  # no roof on either side
    assert floor[0, 4] == pytest.approx(0.9)  # rises 0.1 per gap: started lower than 1.0
    assert floor[0, 0] == pytest.approx(1.3)


def test_roof_profile_memory_resets_with_the_episode(layout):
    policy = RoofProfileGait(layout)
    env, _ = reset_observations(1, course="paper_step")
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step(policy(obs))
    roof_samples = int((obs[:24] < 3.0).sum())
    assert len(policy._maps[0]) > roof_samples > 0, "the roof seen before should be remembered"
    # Positions are summed when the policy reads an observation: 4 strides before the 5th step.
    assert policy._pos_cm[0] == pytest.approx(4 * obs[29], rel=1e-4)
    policy.predict(obs, episode_start=np.array([True]))
    assert len(policy._maps[0]) == roof_samples  # forgotten, then this observation remembered
    obs, _ = env.reset(seed=1)
    policy(obs)  # a reset observation is recognised without being told
    assert len(policy._maps[0]) == int((obs[:24] < 3.0).sum()) and policy._pos_cm[0] == 0.0


def test_paper_step_roof_aware_collides_less_than_max_gait(layout):
    opts = dict(course="paper_step", substeps=2)
    max_gait = evaluate(MaxGait(), ROOF, 2, seed=7, name="max", **opts)
    aware = evaluate(RoofAwareGait(layout), ROOF, 2, seed=7, name="aware", **opts)
    profile = evaluate(RoofProfileGait(layout), ROOF, 2, seed=7, name="profile", **opts)
    # MaxGait ignores the roof: its 1.7 cm arch hits the 1.3 cm safety line within ~100 cycles.
    assert max_gait["collision_rate"] == 1.0 and max_gait["mean_length"] < 150
    assert aware["collision_rate"] <= max_gait["collision_rate"]
    assert aware["collision_rate"] == 0.0 and profile["collision_rate"] == 0.0
    # At 2 sub-steps per phase the low arches stride < 0.1 cm: both run to the 1000-step limit.
    assert aware["mean_length"] == 1000 and 0.05 < aware["mean_displacement_cm"] < max_gait["mean_displacement_cm"]
    # Crashing early never pays: the safe heuristics out-earn the gait that collides.
    assert aware["mean_return"] > max_gait["mean_return"]
    # Fitting the whole profile arches higher than fitting the peak under the lowest roof point.
    assert profile["mean_displacement_cm"] > aware["mean_displacement_cm"]
    assert profile["mean_return"] > aware["mean_return"]


def test_evaluate_is_seeded_and_writes_tables(tmp_path):
    a = evaluate(MaxGait(), ROOF, 3, seed=11, substeps=2)
    b = evaluate(MaxGait(), ROOF, 3, seed=11, substeps=2)
    c = evaluate(MaxGait(), ROOF, 3, seed=12, substeps=2)
    assert a["returns"] == b["returns"] and a["returns"][1:] == c["returns"][:2]
    assert len(set(a["returns"])) == 3, "episodes k use different courses"
    assert a["mean_return"] == pytest.approx(np.mean(a["returns"]))
    with pytest.raises(ValueError):
        evaluate(MaxGait(), ROOF, 0, seed=0)
    paths = write_table([a, c], str(tmp_path), "t", {"k": 1})
    rows = json.load(open(paths["json"]))["rows"]
    assert [r["returns"] for r in rows] == [a["returns"], c["returns"]]
    assert markdown_table([a]).count("\n") == 2 and "| MaxGait |" in open(paths["md"]).read()
    assert open(paths["csv"]).readline().startswith("policy,episodes,mean_return")


def run_script(*args, timeout=240):
    """Runs a Python script from the repository root; returns the completed process."""
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def test_train_sb3_end_to_end(tmp_path):
    out = tmp_path / "run"
    r = run_script(os.path.join(BASELINES, "train_sb3.py"), "--timesteps", "512", "--num-envs", "2", "--substeps", "2",
                   "--eval-episodes", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    for name in ("model.zip", "vecnormalize.pkl", "learning_curve.png", "evaluation.md", "evaluation.json", "episodes.csv"):
        assert (out / name).stat().st_size > 0, name
    assert (out / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    result = json.load(open(out / "evaluation.json"))
    names = [row["policy"] for row in result["rows"]]
    assert names == ["ppo_512", "max_gait", "roof_aware", "roof_profile", "random"]
    assert all(row["episodes"] == 2 for row in result["rows"])
    assert result["meta"]["timesteps"] >= 512 and result["meta"]["options"] == {"substeps": 2}
    assert "ppo_512" in r.stdout and "mean return" in r.stdout
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from inchworm.sb3 import VecEnv

    model = PPO.load(out / "model.zip", device="cpu")
    stats = VecNormalize.load(str(out / "vecnormalize.pkl"), VecEnv("RoofCrawl", num_envs=1, substeps=2))
    assert model.observation_space.shape == (32,) and stats.obs_rms.count > 500
    # Replayed on the noise-free twin with its statistics, the model acts as in the env.
    from inchworm.hardware import SimulatedRobot, replay

    result = replay(model, SimulatedRobot(), course="paper_step", steps=3, vec_normalize=stats, substeps=2,
                    log=str(tmp_path / "replay.mcap"))
    env = gym.make("inchworm/RoofCrawl-v0", course="paper_step", substeps=2).unwrapped
    obs, _ = env.reset(seed=0)
    assert len(result.actions) == 3
    for k, action in enumerate(result.actions):
        np.testing.assert_array_equal(result.observations[k], obs)
        expected = model.predict(stats.normalize_obs(obs[None, :])[0], deterministic=True)[0]
        np.testing.assert_array_equal(action, expected)
        obs, *_ = env.step(action)


def test_learning_curve_draws_the_learner_last_and_distinct(tmp_path):
    import argparse

    from train_sb3 import planned_steps, plot_curve

    episodes = [(100 * k, -1.0 + 0.01 * k, 10) for k in range(1, 60)]
    refs = {"ppo_5000_gait_fraction": 0.501, "max_gait": 0.5, "random": -2.0}
    fig = plot_curve(episodes, str(tmp_path / "c.png"), "PPO on RoofCrawl {'action_mode': 'gait_fraction'}", refs,
                     learner="ppo_5000_gait_fraction")
    assert (tmp_path / "c.png").stat().st_size > 1000
    ax = fig.axes[0]
    learner = [line for line in ax.get_lines() if line.get_label().startswith("ppo_5000")]
    others = [line for line in ax.get_lines() if line.get_label().startswith(("max_gait", "random"))]
    assert len(learner) == 1 and len(others) == 2
    # On top of the nearly equal max_gait line, solid, and in a colour of its own.
    assert all(learner[0].get_zorder() > o.get_zorder() for o in others)
    assert learner[0].get_linestyle() == "-" and all(o.get_linestyle() == "--" for o in others)
    assert all(learner[0].get_color() != o.get_color() for o in others)
    assert "gait_fraction" in ax.get_title()
    # SB3 trains whole PPO rollouts (n_steps x envs) and whole SAC vector steps.
    run = argparse.Namespace(timesteps=50_000, n_steps=256, num_envs=8, algo="ppo")
    assert planned_steps(run) == 51_200
    assert planned_steps(argparse.Namespace(timesteps=51_200, n_steps=256, num_envs=8, algo="ppo")) == 51_200
    assert planned_steps(argparse.Namespace(timesteps=50_001, n_steps=256, num_envs=8, algo="sac")) == 50_008


@pytest.mark.parametrize(
    "args, message",
    [
        (["--timesteps", "0"], "--timesteps"),
        (["--task", "TargetShape", "--substeps", "2"], "--substeps"),
        (["--algo", "dqn"], "--algo"),
        (["--course", "{bad json"], "--course"),
    ],
)
def test_train_sb3_rejects_bad_arguments(args, message):
    r = run_script(os.path.join(BASELINES, "train_sb3.py"), *args, timeout=60)
    assert r.returncode == 2 and message in r.stderr, r.stderr


def test_train_sb3_reports_bad_environment_options(tmp_path):
    r = run_script(os.path.join(BASELINES, "train_sb3.py"), "--course", "no_such_course", "--out", str(tmp_path), timeout=120)
    assert r.returncode == 2 and "no_such_course" in r.stderr


def test_bench_env_runs():
    r = run_script(os.path.join(BASELINES, "bench_env.py"), "--seconds", "0.2", "--substeps", "2", timeout=180)
    assert r.returncode == 0, r.stderr[-2000:]
    out = r.stdout
    assert "command:" in out and "cores" in out
    for what in ("AsyncVectorEnv", "SyncVectorEnv", "Python single env", "NativeVecEnv.step", "SB3 adapter", "2-thread scaling", "Python overhead"):
        assert what in out, what
    rates = [float(line.split()[-2].replace(",", "")) for line in out.splitlines() if "VectorEnv (gym.make_vec" in line]
    assert len(rates) == 3 and all(x > 0 for x in rates)
    r = run_script(os.path.join(BASELINES, "bench_env.py"), "--seconds", "0", timeout=60)
    assert r.returncode == 2 and "--seconds" in r.stderr


def test_bench_env_repeats_one_action():
    r = run_script(os.path.join(BASELINES, "bench_env.py"), "--seconds", "0.1", "--substeps", "2", "--no-async", "--actions", "repeat", timeout=180)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "every env repeating [1.0, 1.0, -1.0, 1.0, 1.0]" in r.stdout
    rates = [float(line.split()[-2].replace(",", "")) for line in r.stdout.splitlines() if "VectorEnv (gym.make_vec" in line]
    assert len(rates) == 3 and all(x > 0 for x in rates)


def test_bench_env_reports_the_fidelity_it_measured():
    for fidelity in ("small_slope", "auto"):
        r = run_script(os.path.join(BASELINES, "bench_env.py"), "--seconds", "0.1", "--substeps", "2", "--no-async",
                       "--fidelity", fidelity, timeout=240)
        assert r.returncode == 0, r.stderr[-2000:]
        assert f"'fidelity': '{fidelity}'" in r.stdout
    r = run_script(os.path.join(BASELINES, "bench_env.py"), "--task", "TargetShape", "--fidelity", "exact", timeout=60)
    assert r.returncode == 2 and "--fidelity" in r.stderr
