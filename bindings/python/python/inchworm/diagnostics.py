"""Model vs measurement from Python, mirroring ``inchworm diagnose`` and ``inchworm synth``.

    from inchworm import diagnostics as dg

    train, test = dg.synthesize("data/", effects=["precurvature:kappa0_per_m=0.3"], noise_mm=0.3)
    d = dg.diagnose(train, test)                 # the JSON structure of FORMAT.md, as a dict
    d["selected"], d["ranking"][0]["params"], d["after"]["test_mse_mm2"]
    dg.plot_errors(d, save="errors.png"); dg.plot_ranking(d, save="ranking.png")  # figures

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
    ``extra_effects``; an omitted magnitude starts at 0, an omitted location at its plausible
    value, a written value, 0 included, is kept); they are refit and reported in ``fitted``
    with ``"forced": True``. ``effects`` restricts the library's candidates; ``report`` writes
    the HTML report into that directory. Returns the diagnosis (FORMAT.md's JSON) as a dict."""
    for e in extra_effects:
        if not isinstance(e, Effect):
            raise TypeError(f"extra_effects must be inchworm.diagnostics.Effect instances, got {type(e).__name__}")
    text = _native.diagnose_json(
        _path(train),
        test=None if test is None else _path(test),
        robot=None if robot is None else _path(robot),
        add=list(add),
        effects=None if effects is None else list(effects),
        extra=list(extra_effects),
        report=None if report is None else _path(report),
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
        _path(out),
        effects=list(effects),
        noise_mm=float(noise_mm),
        shots=int(shots),
        points=int(points),
        seed=int(seed),
        robot=None if robot is None else _path(robot),
        extra=list(extra_effects),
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


def _figure(ax, size):
    """``(figure, axes)``: a new figure of ``size`` inches, or the figure of ``ax``."""
    import matplotlib.pyplot as plt

    if ax is not None:
        return ax.figure, ax
    fig, ax = plt.subplots(figsize=size, layout="constrained")
    return fig, ax


def _finish(fig, save: Any):
    """Saves ``fig`` to ``save`` (a path, any format matplotlib knows) if given; returns it."""
    if save is not None:
        fig.savefig(_path(save), dpi=120)
    return fig


def plot_errors(d: dict, ax=None, save: Any = None):
    """The mean squared errors of the base model and of the model with the selected effects
    (train, with the background calibration α, and held-out), against the noise floor.

    One row per model on a log axis, the value written beside each dot. Draws on ``ax`` if
    given, else on a new figure; saves it to ``save`` (a path) if given. Returns the figure
    (in a script, ``fig.savefig(...)`` or ``save=`` writes it; ``plt.show()`` shows it)."""
    rows = [
        ("base", d["base"]["train_mse_mm2"]),
        ("base + α", d["lms"]["base_plus_lms"]["train_mse_mm2"]),
        ("after", d["after"]["train_mse_mm2"]),
        ("after + α", d["lms"]["after_plus_lms"]["train_mse_mm2"]),
    ]
    if d["base"].get("test_mse_mm2") is not None and d["after"].get("test_mse_mm2") is not None:
        rows += [("base, held-out", d["base"]["test_mse_mm2"]), ("after, held-out", d["after"]["test_mse_mm2"])]
    fig, ax = _figure(ax, (6.4, 3.6))
    y = list(range(len(rows)))[::-1]
    colors = ["#999999" if name.startswith("base") else "#0072B2" for name, _ in rows]
    values = [v for _, v in rows]
    ax.scatter(values, y, c=colors, s=40, zorder=3)
    for v, yy in zip(values, y):
        ax.annotate(f"{v:.3g}", (v, yy), xytext=(7, 0), textcoords="offset points", va="center", fontsize=9)
    floor = d["noise_floor_mm2"]
    ax.axvline(floor, color="#cc3333", ls="--", lw=1.2, label=f"noise floor {floor:.3g} mm²")
    ax.set_xscale("log")
    ax.set_yticks(y, [name for name, _ in rows])
    ax.set_ylim(-0.6, len(rows) - 0.4)
    # Room for the value labels right of the largest dot.
    lo, hi = min(values + [floor]), max(values + [floor])
    ax.set_xlim(lo / 1.6, hi * 3.0)
    ax.set_xlabel("mean squared error (mm², log scale)")
    ax.set_title("Model error against the noise floor (α: linear background calibration)", fontsize=10)
    ax.grid(axis="x", which="both", alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return _finish(fig, save)


def plot_ranking(d: dict, ax=None, save: Any = None):
    """ΔBIC of the ranked candidate effects (more negative is stronger evidence; the dashed
    line is the selection threshold −10), strongest at the top.

    Draws on ``ax`` if given, else on a new figure; saves it to ``save`` (a path) if given.
    Returns the figure."""
    ranking = d["ranking"]
    fig, ax = _figure(ax, (6.4, 0.8 + 0.35 * max(len(ranking), 1)))
    names = [r["effect"] for r in ranking][::-1]
    values = [r["delta_bic"] for r in ranking][::-1]
    colors = ["#0072B2" if r["effect"] in d.get("selected", []) else "#999999" for r in ranking][::-1]
    ax.barh(names, values, color=colors)
    ax.axvline(-10, color="#cc3333", ls="--", lw=1.2, label="selection threshold ΔBIC = −10")
    ax.axvline(0, color="#444444", lw=0.8)
    ax.set_xlabel("ΔBIC (negative: the effect explains the data better)")
    ax.set_title("Ranked candidate effects (blue: selected)", fontsize=10)
    ax.grid(axis="x", alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return _finish(fig, save)
