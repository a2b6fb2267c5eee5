"""The diagnostics from Python: the same answers as the CLI, user-defined effects that join
the ranking, an out-of-library effect flagged as unexplained, and malformed files."""

import importlib.util
import json
import pathlib

import numpy as np
import pytest

from inchworm import diagnostics as dg


def _load_example():
    """The documented cross-talk example of ``scenarios/effects`` (the test runs it as shipped)."""
    path = pathlib.Path(__file__).resolve().parents[1] / "scenarios" / "effects" / "cross_talk.py"
    spec = importlib.util.spec_from_file_location("cross_talk_example", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.CrossTalk


CrossTalk = _load_example()


@pytest.fixture(scope="module")
def crosstalk_data(tmp_path_factory):
    out = tmp_path_factory.mktemp("crosstalk")
    return dg.synthesize(out, ["cross_talk:leak=0.05"], extra_effects=[CrossTalk()], seed=3)


def test_library_lists_the_canonical_effects():
    names = {e["name"] for e in dg.library()}
    assert {"actuator_gain", "precurvature", "camera", "hysteresis", "large_deflection", "adhesion", "drift"} <= names
    assert all(p["unit"] and p["prior"][0] < p["prior"][1] for e in dg.library() for p in e["params"])


def test_an_in_library_effect_is_named(tmp_path):
    train, test = dg.synthesize(tmp_path, ["precurvature:kappa0_per_m=0.3"], seed=5)
    d = dg.diagnose(train, test)
    assert d["selected"] == ["precurvature"] and not d["unexplained_structure"]
    assert d["ranking"][0]["params"]["kappa0_per_m"] == pytest.approx(0.3, rel=0.05)
    assert d["after"]["test_mse_mm2"] <= 1.5 * d["noise_floor_mm2"]
    assert set(d) >= {"noise_floor_mm2", "base", "ranking", "selected", "after", "unexplained_structure"}


def test_out_of_library_effect_is_unexplained_without_a_confident_label(crosstalk_data):
    d = dg.diagnose(*crosstalk_data)
    assert d["unexplained_structure"] is True
    assert d["selected"] == [], f"confident wrong label {d['selected']}"


def test_the_python_effect_explains_it_down_to_the_noise(crosstalk_data):
    d = dg.diagnose(*crosstalk_data, extra_effects=[CrossTalk()])
    assert d["selected"] == ["cross_talk"]
    assert d["fitted"][0]["params"]["leak"] == pytest.approx(0.05, rel=0.05)
    assert d["after"]["test_mse_mm2"] <= 1.5 * d["noise_floor_mm2"]
    assert not d["unexplained_structure"]


def test_forcing_the_python_effect_in(crosstalk_data):
    d = dg.diagnose(*crosstalk_data, add=["cross_talk"], effects=[], extra_effects=[CrossTalk()])
    assert d["forced"] == ["cross_talk"] and d["after"]["train_mse_mm2"] < 1.2 * d["noise_floor_mm2"]


def test_predict_and_plots(tmp_path):
    train, _ = dg.synthesize(tmp_path, [], shots=6, seed=2)
    p = dg.predict(train)
    assert p["x_mm"].shape == p["model_mm"].shape and np.all(np.isfinite(p["model_mm"]))
    assert np.mean((p["y_mm"] - p["model_mm"]) ** 2) < 0.2  # null data: the noise (0.09 mm²)
    import matplotlib

    matplotlib.use("Agg")
    d = dg.diagnose(train)
    dg.plot_errors(d)
    dg.plot_ranking(d)


@pytest.mark.parametrize(
    "text, words",
    [
        ("session,shot,time_s,v1,v2,v3,v4,x_mm,y_mm\nA,1,0,0,0,0,0,0,0\n", "'v5' is missing"),
        ("session,shot,time_s,v1,v2,v3,v4,v5,x_mm,y_mm\nA,1,0,0,0,x,0,0,0,0\n", "line 2, column 6"),
        ("session,shot,time_s,v1,v2,v3,v4,v5,x_mm,y_mm\nA,1,5,0,0,0,0,0,0,0\nA,2,4,0,0,0,0,0,0,0\n", "backwards"),
    ],
)
def test_malformed_files_are_clear_errors(tmp_path, text, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=words):
        dg.diagnose(path)


def test_bad_user_effects_are_clear_errors(tmp_path):
    train, _ = dg.synthesize(tmp_path, [], shots=4, seed=1)

    class Broken(CrossTalk):
        name = "broken"

        def voltages(self, params, times, volts):
            return volts[:, :2]

    with pytest.raises(ValueError, match="broken"):
        dg.diagnose(train, add=["broken"], effects=[], extra_effects=[Broken()])
    with pytest.raises(TypeError):
        dg.diagnose(train, extra_effects=[object()])
