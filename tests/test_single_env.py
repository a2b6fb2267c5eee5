"""The single environments against gymnasium's and stable-baselines3's checkers, and their
handling of bad actions, bad options and seeds."""

import subprocess
import sys

import gymnasium as gym
import inchworm
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from conftest import FAST


def test_gymnasium_checker_passes(env_id):
    env = gym.make(env_id, render_mode="rgb_array", **FAST[env_id])
    check_env(env.unwrapped)


def test_sb3_checker_passes(env_id):
    sb3_check_env(gym.make(env_id, **FAST[env_id]), warn=True)


def test_registered_with_time_limits_and_importable_by_module_prefix():
    code = (
        "import gymnasium as gym;"
        "env = gym.make('inchworm:inchworm/TargetShape-v0');"
        "print(env.spec.max_episode_steps)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "20"
    assert gym.spec("inchworm/RoofCrawl-v0").max_episode_steps == 1000


def test_step_types_and_spaces(env_id):
    env = gym.make(env_id, **FAST[env_id])
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    assert info == {}
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
    assert env.observation_space.contains(obs)
    assert {"success", "collided", "sim_unstable"} <= set(info)
    # Only the crawling tasks move; TargetShape reports no displacement rather than a fake 0.
    assert ("displacement_cm" in info) == ("TargetShape" not in env_id)
    assert len(env.unwrapped.observation_labels) == env.observation_space.shape[0]


def test_rgb_frames_are_uint8_pictures(env_id):
    env = gym.make(env_id, render_mode="rgb_array", **FAST[env_id])
    env.reset(seed=1)
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (240, 400, 3)
    # Something besides the background is drawn (the robot, the ground).
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3


@pytest.mark.parametrize(
    "action, error, words",
    [
        ([0.0, np.nan, 0.0, 0.0, 0.0], ValueError, "action[1]"),
        ([0.0, 0.0, 0.0, np.inf, 0.0], ValueError, "action[3]"),
        ([0.0] * 4, ValueError, "shape"),
        ([[0.0] * 5], ValueError, "shape"),
        (np.zeros(5, dtype=np.complex64), TypeError, "dtype"),
        (np.array(["a"] * 5), TypeError, "dtype"),
    ],
)
def test_bad_actions_are_clear_errors(action, error, words):
    env = gym.make("inchworm/TargetShape-v0")
    obs, _ = env.reset(seed=0)
    with pytest.raises(error, match=words.replace("[", r"\[").replace("]", r"\]")):
        env.step(np.asarray(action))
    # Nothing was stepped: a good action still works and the episode goes on.
    obs2, *_ = env.step(np.zeros(5, dtype=np.float32))
    assert np.all(np.isfinite(obs2))


def test_out_of_range_actions_are_clipped_not_rejected():
    env = gym.make("inchworm/TargetShape-v0")
    env.reset(seed=0)
    a, *_ = env.step(np.full(5, 3.0, dtype=np.float32))
    env.reset(seed=0)
    b, *_ = env.step(np.full(5, 1.0, dtype=np.float32))
    assert np.array_equal(a, b)


@pytest.mark.parametrize(
    "options, words",
    [
        ({"substep": 3}, "substep"),
        ({"substeps": 0}, "substeps"),
        ({"loss_weight": float("nan")}, "loss_weight"),
        ({"targets": "paper"}, "targets"),
        ({"course": "no_such_course"}, "no_such_course"),
        ({"course": {"length_m": [0.5, 0.1]}}, "length_m"),
        ({"loss_weight": "heavy"}, "option 'loss_weight'"),
        ({"effects": [1]}, "option 'effects'"),
        ({"effects": "creep:per_decade=0.02"}, "creep"),
        ({"action_mode": "relative"}, "action_mode"),
    ],
)
def test_bad_options_are_clear_errors(options, words):
    with pytest.raises(ValueError, match=words):
        gym.make("inchworm/RoofCrawl-v0", **options)


@pytest.mark.parametrize("option", ["robot", "course"])
def test_missing_files_raise_file_not_found(option):
    with pytest.raises(FileNotFoundError, match="no/such/file.toml"):
        gym.make("inchworm/RoofCrawl-v0", **{option: "no/such/file.toml"})


def test_bad_render_mode_and_reset_options():
    with pytest.raises(ValueError, match="render_mode"):
        gym.make("inchworm/RoofCrawl-v0", render_mode="human3d")
    env = gym.make("inchworm/TargetShape-v0")
    with pytest.raises(ValueError, match="reset options"):
        env.reset(seed=0, options={"start": 3})


def test_seeding_rules():
    env = gym.make("inchworm/RoofCrawl-v0", **FAST["inchworm/RoofCrawl-v0"])
    a, _ = env.reset(seed=5)
    b, _ = env.reset(seed=5)
    assert np.array_equal(a, b)
    firsts = {env.reset(seed=s)[0].tobytes() for s in range(6)}
    assert len(firsts) > 1, "different seeds must draw different courses"
    # Without a seed the stream continues, deterministically after a seeded reset.
    env.reset(seed=5)
    c1, _ = env.reset()
    env.reset(seed=5)
    c2, _ = env.reset()
    assert np.array_equal(c1, c2)
    with pytest.raises((TypeError, ValueError, gym.error.Error)):
        env.reset(seed=-1)


def test_the_true_course_and_camera_view_profiles_are_available():
    env = gym.make("inchworm/RoofCrawl-v0", course="paper_step", substeps=2)
    env.reset(seed=0)
    c = env.unwrapped.course()
    assert c["roof"].shape[1] == 2 and c["roof"].shape[0] >= 4
    assert abs(c["roof"][:, 1].max() - 0.014) < 1e-12 and abs(c["roof"][:, 1].min() - 0.009) < 1e-12
    assert c["front_x"] - c["back_x"] > 0.49 and c["finish_x"] > c["start_x"]
    assert gym.make("inchworm/TargetShape-v0").unwrapped.course() is None
    model = inchworm.Model()
    v = np.array([[520.0, 520.0, -1500.0, 520.0, 520.0]])
    along_s, along_x = model.profiles(v, 41), model.profiles(v, 41, along="x")
    # Same ends and peak; the x grid is shorter (contraction), so its interior points differ.
    assert abs(along_s.max() - along_x.max()) < 2e-5
    assert np.abs(along_s - along_x).max() > 2e-5
    with pytest.raises(ValueError, match="along"):
        model.profiles(v, 41, along="y")


def test_effects_option_changes_the_physics_and_bad_effects_are_named():
    def stride(**kw):
        env = gym.make("inchworm/RoofCrawl-v0", course="open", substeps=2, **kw)
        env.reset(seed=0)
        return env.step(np.array([0.8, 0.8, -1.0, 0.8, 0.8], dtype=np.float32))[4]["displacement_cm"]

    assert stride(effects=["actuator_gain:gain_3=-0.4"]) < 0.9 * stride()
    with pytest.raises(ValueError, match="creep"):
        gym.make("inchworm/RoofCrawl-v0", effects=["creep:per_decade=0.02"])
