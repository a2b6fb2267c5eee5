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


def test_forcing_the_python_effect_in(crosstalk_data, tmp_path):
    d = dg.diagnose(
        *crosstalk_data, add=["cross_talk"], effects=[], extra_effects=[CrossTalk()], report=tmp_path / "report"
    )
    assert d["forced"] == ["cross_talk"] and d["after"]["train_mse_mm2"] < 1.2 * d["noise_floor_mm2"]
    # Reported like a selected effect, marked forced: the fitted value, its error, the refit's ΔBIC.
    assert d["selected"] == [] and len(d["fitted"]) == 1
    fitted = d["fitted"][0]
    assert fitted["effect"] == "cross_talk" and fitted["forced"] is True
    assert fitted["params"]["leak"] == pytest.approx(0.05, rel=0.05)
    assert 0 < fitted["std_errors"]["leak"] < 0.005 and fitted["delta_bic"] < -10
    assert fitted["delta_bic_linear"] is None  # not screened
    html = (tmp_path / "report" / "index.html").read_text()
    assert "<tr><td>forced</td><td>cross_talk</td><td>leak = 0.05" in html


class LocatedGain(dg.Effect):
    """A gain error on one actuator, the actuator a location parameter (grid 0, 2, 4): records
    the parameters of every call, so a test sees where a fit starts."""

    name = "located_gain"
    params = [dg.Param("gain", "1", prior=(-0.5, 0.5), plausible=0.1), dg.Param("actuator", "1", (0.0, 4.0), 2.0, grid=[0.0, 2.0, 4.0])]

    def __init__(self):
        self.calls = []

    def voltages(self, params, times, volts):
        self.calls.append(list(params))
        out = volts.copy()
        out[:, int(round(params[1]))] *= 1.0 + params[0]
        return out


@pytest.mark.parametrize(
    "spec, start",
    [
        ("located_gain:gain=0.1,actuator=0", [0.1, 0.0]),  # an explicit 0 is kept
        ("located_gain:gain=0.1", [0.1, 2.0]),  # an omitted location starts at its plausible value
        ("located_gain", [0.0, 2.0]),  # an omitted magnitude is 0 (absent)
        ("located_gain:actuator=4,gain=-0.2", [-0.2, 4.0]),
    ],
)
def test_forced_effects_start_where_the_spec_says(tmp_path, spec, start):
    train, _ = dg.synthesize(tmp_path, [], shots=4, seed=1)
    effect = LocatedGain()
    dg.diagnose(train, add=[spec], effects=[], extra_effects=[effect])
    assert effect.calls[0] == start


@pytest.mark.parametrize(
    "spec, words",
    [
        ("located_gain:gain=x", "effect spec 'located_gain:gain=x': at column 19: 'x' is not a number"),
        ("located_gain:gain=1..0", "at column 19: the range 1..0 is reversed"),
        ("located_gain:gain=0..1", "'gain' is a range"),
        ("located_gain:width=1", r"has no parameter 'width' \(its parameters are: gain, actuator\)"),
        ("gravity", r"there is no effect 'gravity' \(the effects are: located_gain, actuator_gain,"),
    ],
)
def test_bad_specs_are_the_cores_errors(tmp_path, spec, words):
    train, _ = dg.synthesize(tmp_path, [], shots=4, seed=1)
    with pytest.raises(ValueError, match=words):
        dg.diagnose(train, add=[spec], effects=[], extra_effects=[LocatedGain()])
    with pytest.raises(ValueError, match=words):
        dg.synthesize(tmp_path / "s", [spec], shots=4, extra_effects=[LocatedGain()])


def test_native_functions_refuse_unknown_keywords(tmp_path):
    from inchworm import _native

    with pytest.raises(TypeError, match="synthesize\\(\\) got an unexpected keyword argument 'noise'"):
        _native.synthesize(str(tmp_path), noise=0.1)
    with pytest.raises(TypeError, match="argument 'shots'"):
        _native.synthesize(str(tmp_path), shots="many")


def test_predict_and_plots(tmp_path):
    train, _ = dg.synthesize(tmp_path, [], shots=6, seed=2)
    p = dg.predict(train)
    assert p["x_mm"].shape == p["model_mm"].shape and np.all(np.isfinite(p["model_mm"]))
    assert np.mean((p["y_mm"] - p["model_mm"]) ** 2) < 0.2  # null data: the noise (0.09 mm²)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = dg.diagnose(train)
    errors = dg.plot_errors(d, save=tmp_path / "errors.png")
    ranking = dg.plot_ranking(d, save=tmp_path / "ranking.png")
    # Each plot has its own figure and one axes, and both were written.
    assert errors is not ranking and len(errors.axes) == 1 and len(ranking.axes) == 1
    assert (tmp_path / "errors.png").stat().st_size > 1000 and (tmp_path / "ranking.png").stat().st_size > 1000
    assert len(errors.axes[0].collections[0].get_offsets()) == 4  # base, base+α, after, after+α
    assert [p.get_width() for p in ranking.axes[0].patches] == [r["delta_bic"] for r in d["ranking"]][::-1]
    # On a caller's axes, the plot draws there.
    fig, ax = plt.subplots()
    assert dg.plot_errors(d, ax=ax) is fig
    plt.close("all")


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
