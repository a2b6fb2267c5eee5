"""The vision pipeline on frames of the project's own rasteriser: a known profile (the solver's
shape of the paper's arch), a known roof and position, rendered by ``inchworm::render::camera``
with a perspective tilt and a rotation, then blurred, lit unevenly and noised; the pipeline's
underside, back end and roof line are compared with the truth in mm. Also: two-mark
calibration, bad inputs, and a replay on the twin whose camera is the renderer + the pipeline.
"""

import json

import numpy as np
import pytest

import inchworm
from inchworm.hardware import SimulatedRobot, replay
from inchworm.vision import (
    Calibration,
    RenderedCamera,
    camera_setup,
    degrade,
    find_marks,
    measure_frame,
    render_frame,
)

ARCH_V = [300.0, 258.0, -1292.0, 258.0, 300.0]  # the paper's arch under the 1.4 cm roof
BACK_X_M = 0.0437
ROOF_M = np.array([[-0.2, 0.0185], [0.27, 0.0185], [0.27, 0.0160], [0.9, 0.0160]])
# Degradations of a real bench camera: 1.2 px blur, ±30 % lighting, 3 levels of noise.
DEGRADED = dict(blur_px=1.2, noise=3.0, lighting=0.3)
TILTED = dict(tilt=(0.08, -0.05), rotation_deg=1.5)


@pytest.fixture(scope="module")
def truth():
    """The underside (world x, y in m, densely sampled) of the arch and the strip's thickness."""
    model = inchworm.Model()
    span = json.loads(model.shape_json(ARCH_V))["span_cm"] / 100.0
    n = 1201
    heights = model.profiles(ARCH_V, samples=n, along="x")[0]
    underside = np.c_[BACK_X_M + np.linspace(0.0, span, n), heights]
    return underside, model.thickness_m


def errors(frame, truth_underside):
    """Underside errors (mm) at the measured columns, back-end error (mm), roof errors (mm,
    away from the step)."""
    tx, ty = 1e3 * truth_underside[:, 0], 1e3 * truth_underside[:, 1]
    under = frame.underside_mm[:, 1] - np.interp(frame.underside_mm[:, 0], tx, ty)
    roof = frame.roof_mm
    away = np.abs(roof[:, 0] - 270.0) > 3.0
    roof_true = np.where(roof[:, 0] < 270.0, 18.5, 16.0)
    return under, frame.back_x_mm - tx[0], (roof[:, 1] - roof_true)[away], frame.front_x_mm - tx[-1]


def measured(truth, degradation=None, seed=0, **setup_overrides):
    underside, thickness = truth
    setup = camera_setup(**setup_overrides)
    image = render_frame(underside, thickness, ROOF_M, setup)
    if degradation:
        image = degrade(image, seed=seed, **degradation)
    return measure_frame(image, setup, 1e3 * thickness)


def test_a_perfect_frame_gives_the_profile_to_a_few_hundredths_of_a_millimetre(truth):
    frame = measured(truth)
    under, back, roof, front = errors(frame, truth[0])
    assert len(under) > 1500
    assert np.sqrt(np.mean(under**2)) < 0.03 and np.abs(under).max() < 0.08
    assert abs(back) < 0.1 and abs(front) < 0.1
    assert len(roof) > 2000 and np.abs(roof).max() < 0.1
    assert frame.calibration_residual_px < 0.05


@pytest.mark.parametrize("seed", [0, 1])
def test_a_tilted_blurred_noisy_unevenly_lit_frame_stays_within_a_tenth_of_a_millimetre_rms(truth, seed):
    frame = measured(truth, DEGRADED, seed=seed, **TILTED)
    under, back, roof, front = errors(frame, truth[0])
    assert len(under) > 1500
    rms = np.sqrt(np.mean(under**2))
    assert rms < 0.08, f"underside RMS {rms:.3f} mm"
    assert np.abs(under).max() < 0.3
    assert abs(back) < 0.3 and abs(front) < 0.3, (back, front)
    assert len(roof) > 2000
    assert np.sqrt(np.mean(roof**2)) < 0.06 and np.abs(roof).max() < 0.2
    # The profile handed to the hardware: body frame, back end at 0, heights in m.
    profile = frame.profile_m(64)
    assert profile.shape == (64, 2) and profile[0, 0] == 0.0
    tx, ty = truth[0][:, 0] - truth[0][0, 0], truth[0][:, 1]
    assert np.abs(profile[:, 1] - np.interp(profile[:, 0], tx, ty)).max() < 3e-4


def test_ignoring_the_tilt_would_cost_millimetres(truth):
    """The homography matters: a similarity from two of the four marks on the tilted frame
    misplaces the underside by far more than the four-mark pipeline does."""
    underside, thickness = truth
    setup = camera_setup(**TILTED)
    image = render_frame(underside, thickness, ROOF_M, setup)
    pixels = find_marks(image, setup["marks_m"])
    world = 1e3 * np.asarray(setup["marks_m"])
    four = Calibration(world, pixels)
    two = Calibration(world[[0, 2]], pixels[[0, 2]])
    probe = np.array([[BACK_X_M * 1e3 + 250.0, 13.0]])
    truth_pixel = four.pixel(probe)
    assert np.linalg.norm(two.world(truth_pixel) - probe) > 1.0
    assert np.linalg.norm(four.world(truth_pixel) - probe) < 1e-6


def test_two_marks_calibrate_an_untilted_camera(truth):
    underside, thickness = truth
    setup = camera_setup(marks_m=[[-0.035, -0.04], [0.635, -0.04]])
    frame = measure_frame(render_frame(underside, thickness, None, setup), setup, 1e3 * thickness)
    under, back, _, _ = errors(frame, underside)
    assert np.sqrt(np.mean(under**2)) < 0.03 and abs(back) < 0.1
    assert frame.roof_mm.shape == (0, 2)


def test_bad_inputs_are_named(truth):
    underside, thickness = truth
    setup = camera_setup()
    blank = np.full((setup["height_px"], setup["width_px"], 3), 240, np.uint8)
    with pytest.raises(ValueError, match="calibration mark"):
        measure_frame(blank, setup, 0.36)
    no_strip = render_frame(np.array([[2.0, 0.0], [2.5, 0.0]]), thickness, None, setup)
    with pytest.raises(ValueError, match="strip"):
        measure_frame(no_strip, setup, 0.36)
    with pytest.raises(ValueError, match="2 or"):
        Calibration(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="collinear"):
        Calibration(np.c_[np.arange(4.0), np.zeros(4)], np.c_[np.arange(4.0), np.zeros(4)])
    with pytest.raises(ValueError, match="tilt"):
        camera_setup(tilt=(0.9, 0.0))
    with pytest.raises(ValueError, match="thickness"):
        render_frame(underside, -1.0)


def arch_policy(obs):
    """The tallest forward arch (in ``gait_fraction`` actions)."""
    return np.ones(5, dtype=np.float32)


# One gait cycle of 5 phases × 4 sub-steps: at least 21 frames (the reset's included).
REPLAY = dict(steps=1, action_mode="gait_fraction", substeps=4)


def test_a_replay_runs_on_vision_output(tmp_path):
    """The twin's camera replaced by the renderer and the pipeline (tilted, noisy, unevenly
    lit frames): the replay sees what the vision measured and crawls as the exact replay."""
    camera = RenderedCamera(setup=camera_setup(**TILTED), points=48, noise=3.0, lighting=0.3, blur_px=0.0)
    seen = replay(arch_policy, SimulatedRobot(frame_source=camera), log=str(tmp_path / "v.mcap"), **REPLAY)
    exact = replay(arch_policy, SimulatedRobot(), log=str(tmp_path / "e.mcap"), **REPLAY)
    assert len(camera.frames) >= 21
    assert exact.distance_cm > 0.1
    # The measured displacement is the difference of two measured positions (±0.1 mm each).
    assert seen.distance_cm == pytest.approx(exact.distance_cm, abs=0.03)
    assert not np.array_equal(seen.observations[-1], exact.observations[-1])


def test_a_failing_frame_source_stops_the_replay_with_its_error(tmp_path):
    def broken(underside, thickness, t_s):
        raise RuntimeError("lens cap on")

    with pytest.raises(Exception, match="lens cap on"):
        replay(arch_policy, SimulatedRobot(frame_source=broken), log=str(tmp_path / "b.mcap"), **REPLAY)
