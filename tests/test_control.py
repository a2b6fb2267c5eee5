"""inchworm.control from Python: the target-shape controller recovers a reachable shape with
either solver, the roof controller drives RoofCrawl-v0 as an SB3-style policy without a
collision, the safety shield keeps a collision-seeking policy clear, the comparison script
runs, and bad inputs raise clear errors."""

import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import inchworm
from inchworm.control import RoofController, SafetyShield, TargetShapeController

PAPER_ARCH = [300.0, 258.0, -1292.0, 258.0, 300.0]


def camera_profile(volts, samples=41):
    """A reachable target: the model's shape of ``volts`` seen by the camera (m)."""
    model = inchworm.Model()
    y = model.profiles(np.array([volts], dtype=np.float64), samples=samples, along="x")[0]
    span = 0.01 * json.loads(model.shape_json(list(volts)))["span_cm"]
    return np.linspace(0.0, span, samples), y


def test_gradient_controller_recovers_the_paper_arch():
    x, y = camera_profile(PAPER_ARCH)
    ctl = TargetShapeController(method="gradient")
    volts = ctl.solve(x, y)
    assert volts.shape == (5,) and volts.dtype == np.float64
    np.testing.assert_allclose(volts, PAPER_ARCH, atol=1.0)
    assert ctl.last_solution["mse_m2"] < 1e-12
    assert 0 < ctl.last_solution["evaluations"] < 60


def test_bo_controller_runs_its_budget_and_gets_close():
    x, y = camera_profile(PAPER_ARCH)
    ctl = TargetShapeController(method="bo", evaluations=40, initial=10, candidates=500, seed=3)
    volts = ctl.solve(x, y)
    assert volts.shape == (5,)
    assert ctl.last_solution["evaluations"] == 40
    flat_mse = float(np.mean(y**2))
    assert ctl.last_solution["mse_m2"] < 0.2 * flat_mse


def test_bounds_and_calibration():
    x, y = camera_profile(PAPER_ARCH)
    ctl = TargetShapeController(lower_v=[-1500, -1500, -1000, -1500, -1500])
    volts = ctl.solve(x, y)
    assert volts[2] >= -1000.0
    # A calibration fitted to a constant 0.5 mm offset per volt pattern changes the answer.
    free = TargetShapeController()
    v0 = free.solve(x, y)
    free.calibrate(np.array([PAPER_ARCH]), [x], [y + 5e-4])
    v1 = free.solve(x, y)
    assert np.max(np.abs(v1 - v0)) > 1.0
    free.calibrate()
    np.testing.assert_allclose(free.solve(x, y), v0, atol=1e-6)


def test_bad_targets_raise_clear_errors():
    ctl = TargetShapeController()
    x = np.linspace(0.0, 0.49, 11)
    with pytest.raises(ValueError, match=r"y\[3\]"):
        ctl.solve(x, np.where(np.arange(11) == 3, np.nan, 0.0))
    with pytest.raises(ValueError, match="one length"):
        ctl.solve(x, np.zeros(10))
    with pytest.raises(ValueError, match=r"x\[9\]: 0.54 m is not a position on the robot"):
        ctl.solve(np.linspace(0.0, 0.6, 11), np.zeros(11))
    with pytest.raises(ValueError, match="1-D"):
        ctl.solve(np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="above upper"):
        TargetShapeController(lower_v=[0.0] * 5, upper_v=[-1.0] * 5)
    with pytest.raises(ValueError, match="command limits"):
        TargetShapeController(upper_v=[900.0] * 5)
    with pytest.raises(ValueError, match="expected 5"):
        TargetShapeController(lower_v=[0.0] * 4)
    with pytest.raises(ValueError, match="unknown option"):
        TargetShapeController(evaluatoins=10)
    with pytest.raises(ValueError, match="'gradient' or 'bo'"):
        TargetShapeController(method="newton")
    with pytest.raises(ValueError, match="budget"):
        TargetShapeController(method="bo", evaluations=1)


def test_roof_controller_drives_roofcrawl_without_collisions():
    env = gym.make("inchworm/RoofCrawl-v0", course="paper_step")
    policy = RoofController()
    obs, _ = env.reset(seed=0)
    policy.reset()
    travelled = 0.0
    for _ in range(300):
        action, state = policy.predict(obs, deterministic=True)
        assert state is None and action.shape == (5,) and action.dtype == np.float32
        assert env.action_space.contains(action)
        obs, reward, terminated, truncated, info = env.step(action)
        assert not info["collided"], info
        travelled += info["displacement_cm"]
        assert not terminated
    assert travelled > 30.0  # cm: through the open stretch and under the high part
    plan = policy.last_plan()
    assert plan["clearance_m"] is not None and 0.0 < plan["clearance_m"] < 2e-3


def test_the_receding_horizon_controller_is_safe_and_predicts_at_least_its_first_cycle():
    env = gym.make("inchworm/RoofCrawl-v0", course="paper_step")
    policy = RoofController(horizon_cycles=2)
    obs, _ = env.reset(seed=0)
    for _ in range(40):
        action, _ = policy.predict(obs)
        obs, _, terminated, _, info = env.step(action)
        assert not info["collided"] and not terminated, info
        plan = policy.last_plan()
        assert plan["horizon_displacement_m"] > plan["displacement_m"] > 0.0


def test_roof_controller_batches_and_resets_per_row():
    env = gym.make("inchworm/RoofCrawl-v0", course="paper_step")
    obs, _ = env.reset(seed=0)
    policy = RoofController()
    single, _ = policy.predict(obs)
    batch, _ = policy.predict(np.stack([obs, obs]), episode_start=[True, True])
    assert batch.shape == (2, 5)
    np.testing.assert_allclose(batch[0], single)
    np.testing.assert_allclose(batch[1], single)


def test_roof_controller_bad_observations_and_options():
    policy = RoofController()
    with pytest.raises(ValueError, match="shape"):
        policy.predict(np.zeros(31, dtype=np.float32))
    obs = np.full(32, 3.0, dtype=np.float32)
    obs[5] = np.nan
    with pytest.raises(ValueError, match=r"observation\[5\]"):
        policy.predict(obs)
    with pytest.raises(ValueError, match="unknown option"):
        RoofController(margin=1.0)
    with pytest.raises(ValueError, match="action_mode"):
        RoofController(action_mode="torque")
    with pytest.raises(ValueError, match="middle_v"):
        RoofController(middle_v=[1.0, 2.0])
    with pytest.raises(ValueError, match="horizon_cycles"):
        RoofController(horizon_cycles=0)
    with pytest.raises(ValueError, match="horizon_branches"):
        RoofController(horizon_cycles=2, horizon_branches=1)
    # A matching layout for a non-default environment works.
    env = gym.make("inchworm/RoofCrawl-v0", course="paper_step", roof_samples=12, action_mode="gait_fraction")
    obs, _ = env.reset(seed=0)
    action, _ = RoofController(roof_samples=12, action_mode="gait_fraction").predict(obs)
    assert env.action_space.contains(action)


class Tallest:
    """A collision-seeking policy: the tallest arch every cycle, whatever the roof."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.array([1.0, 1.0, -1.0, 1.0, 1.0], dtype=np.float32), state


def crawl(policy, course, cycles=250):
    env = gym.make("inchworm/RoofCrawl-v0", course=course)
    obs, _ = env.reset(seed=0)
    policy.reset() if hasattr(policy, "reset") else None
    moved = 0.0
    for _ in range(cycles):
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        moved += info["displacement_cm"]
        if terminated or truncated:
            break
    return info["collided"], moved


@pytest.mark.parametrize("course", ["paper_step", "sinusoidal"])
def test_the_shield_keeps_a_collision_seeking_policy_clear(course):
    if course != "paper_step":
        course = str(Path(__file__).parent.parent / "scenarios" / "roofs" / f"{course}.toml")
    collided, _ = crawl(Tallest(), course)
    assert collided
    shield = SafetyShield(Tallest())
    collided, moved = crawl(shield, course)
    assert not collided and moved > 5.0
    assert 0 < shield.interventions < shield.decisions


def test_the_shield_checks_its_inputs():
    shield = SafetyShield(Tallest())
    with pytest.raises(ValueError, match="shape"):
        shield.predict(np.zeros(31, dtype=np.float32))


def test_compare_quick_writes_the_table(tmp_path):
    sys.path.insert(0, str(Path(__file__).parent.parent / "baselines"))
    import compare

    assert compare.main(["--quick", "--max-cycles", "15", "--figure-cycles", "15", "--out", str(tmp_path)]) == 0
    rows = json.loads((tmp_path / "compare.json").read_text())["rows"]
    courses = {r["course"] for r in rows}
    assert courses == {"step", "slanted", "sinusoidal", "procedural", "twin"}
    by = {(r["course"], r["policy"]): r for r in rows}
    assert by[("step", "model-based, gradient")]["collision_rate"] == 0.0
    assert by[("step", "max gait + shield")]["intervention_rate"] is not None
    assert (tmp_path / "compare_bars.png").stat().st_size > 1000
    assert "| policy |" in (tmp_path / "compare.md").read_text()
