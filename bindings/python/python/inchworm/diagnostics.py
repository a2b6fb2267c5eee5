"""Model vs measurement from Python, mirroring ``inchworm diagnose`` and ``inchworm synth``.

    from inchworm import diagnostics as dg

    train, test = dg.synthesize("data/", effects=["precurvature:kappa0_per_m=0.3"], noise_mm=0.3)
    d = dg.diagnose(train, test)                 # the JSON structure of FORMAT.md, as a dict
    d["selected"], d["ranking"][0]["params"], d["after"]["test_mse_mm2"]
    dg.plot_errors(d); dg.plot_ranking(d)        # matplotlib helpers

User-defined effects join the ranking and the refit: subclass :class:`Effect`, declare its
parameters and implement ``voltages`` (the voltages the actuators feel, per session) and/or
``cells`` (curvature, stiffness and load of the shape problem's cells), then pass instances as
``extra_effects``. ``scenarios/effects/cross_talk.py`` in the repository is a complete example
(voltage cross-talk between neighbouring actuators, 28 lines)::

    d = dg.diagnose(train, test, extra_effects=[CrossTalk()])
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Optional, Sequence

import numpy as np

from inchworm import _native


@dataclass
class Param:
    """A parameter of an effect: ``prior`` is its physical range (fits are clipped to it),
    ``plausible`` a typical magnitude (the secant step of its signature). A non-empty
    ``grid`` marks a location or shape parameter, screened at those values; otherwise it is a
    magnitude whose 0 means "absent"."""

    name: str
    unit: str
    prior: tuple[float, float]
    plausible: float
    grid: list[float] = field(default_factory=list)


class Effect:
    """Base class of effects written in Python. Override ``voltages`` and/or ``cells``."""

    name: str = ""
    summary: str = ""
    params: list[Param] = []
    confusable_with: list[str] = []
    separating_experiment: str = ""

    def voltages(self, params: np.ndarray, times: np.ndarray, volts: np.ndarray) -> np.ndarray:
        """The voltages the actuators feel for one session's shots: ``volts`` is ``(shots,
        actuators)`` in time order, ``times`` the shots' times (s). Return a float64 array of
        the same shape."""
        return volts

    def cells(self, params, s_mid: np.ndarray, curvature: np.ndarray, stiffness: np.ndarray, load: np.ndarray):
        """Edits one shot's shape problem: per cell (midpoint ``s_mid`` in m), the free
        curvature (1/m), bending stiffness (N·m²) and load (N/m). Return the three arrays."""
        return curvature, stiffness, load

    @property
    def _defines_voltages(self) -> bool:
        return type(self).voltages is not Effect.voltages

    @property
    def _defines_cells(self) -> bool:
        return type(self).cells is not Effect.cells


def _path(p: Any) -> str:
    return os.fspath(p)


def diagnose(
    train: Any,
    test: Any = None,
    *,
    robot: Any = None,
    add: Sequence[str] = (),
    effects: Optional[Sequence[str]] = None,
    extra_effects: Sequence[Effect] = (),
    report: Any = None,
) -> dict:
    """Diagnoses the measurement CSV ``train`` (held-out ``test`` confirms the selection).

    ``add`` forces effects in (names, or ``name:param=value`` starting values, also of
    ``extra_effects``); ``effects`` restricts the library's candidates; ``report`` writes the
    HTML report into that directory. Returns the diagnosis (FORMAT.md's JSON) as a dict."""
    for e in extra_effects:
        if not isinstance(e, Effect):
            raise TypeError(f"extra_effects must be inchworm.diagnostics.Effect instances, got {type(e).__name__}")
    text = _native.diagnose_json(
        _path(train),
        None if test is None else _path(test),
        None if robot is None else _path(robot),
        list(add),
        None if effects is None else list(effects),
        list(extra_effects),
        None if report is None else _path(report),
    )
    return json.loads(text)


def synthesize(
    out: Any,
    effects: Sequence[str] = (),
    *,
    noise_mm: float = 0.3,
    shots: int = 60,
    points: int = 100,
    seed: int = 7,
    robot: Any = None,
    extra_effects: Sequence[Effect] = (),
) -> tuple[str, str]:
    """Writes synthetic ``train.csv`` and ``test.csv`` (a later time block) of the model with
    ``effects`` (``"name:param=value,.."``, names of the library or of ``extra_effects``) into
    ``out``; returns their paths."""
    return _native.synthesize(
        _path(out), list(effects), float(noise_mm), int(shots), int(points), int(seed),
        None if robot is None else _path(robot), list(extra_effects),
    )


def library() -> list[dict]:
    """The effect library: name, summary, parameters (unit, prior, plausible), confusable
    effects and the separating experiment."""
    return json.loads(_native.library_json())


def predict(path: Any, effects: Sequence[str] = (), *, robot: Any = None) -> dict:
    """The model's prediction of every point of a measurement file under ``effects``:
    arrays ``x_mm``, ``y_mm`` (measured), ``model_mm`` and ``shot``."""
    x, y, m, shot = _native.predict(_path(path), list(effects), None if robot is None else _path(robot))
    return {"x_mm": 1e3 * x, "y_mm": 1e3 * y, "model_mm": 1e3 * m, "shot": shot}


def plot_errors(d: dict, ax=None):
    """Before/after bars (train and held-out MSE) with the noise-floor line."""
    import matplotlib.pyplot as plt

    ax = ax or plt.gca()
    labels, values = ["base", "base+α", "after", "after+α"], [
        d["base"]["train_mse_mm2"], d["lms"]["base_plus_lms"]["train_mse_mm2"],
        d["after"]["train_mse_mm2"], d["lms"]["after_plus_lms"]["train_mse_mm2"],
    ]
    if d["base"].get("test_mse_mm2") is not None:
        labels += ["base (held-out)", "after (held-out)"]
        values += [d["base"]["test_mse_mm2"], d["after"]["test_mse_mm2"]]
    ax.bar(labels, values, color="#4a7ab0")
    ax.axhline(d["noise_floor_mm2"], color="#c33", ls="--", label="noise floor")
    ax.set_ylabel("MSE (mm²)")
    ax.legend()
    return ax


def plot_ranking(d: dict, ax=None):
    """ΔBIC of the ranked candidates (more negative is stronger evidence; −10 the threshold)."""
    import matplotlib.pyplot as plt

    ax = ax or plt.gca()
    names = [r["effect"] for r in d["ranking"]]
    ax.barh(names[::-1], [r["delta_bic"] for r in d["ranking"]][::-1], color="#4a7ab0")
    ax.axvline(-10, color="#c33", ls="--", label="ΔBIC = −10")
    ax.set_xlabel("ΔBIC")
    ax.legend()
    return ax
