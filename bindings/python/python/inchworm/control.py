"""Model-based control, the design paper's controllers on this project's model.

    from inchworm.control import TargetShapeController, RoofController

    ctl = TargetShapeController(method="gradient")       # or method="bo" (Bayesian optimisation)
    volts = ctl.solve(x_m, y_m)                           # numpy (5,), V
    ctl.last_solution                                     # {"mse_m2", "evaluations", "seconds"}

    env = gymnasium.make("inchworm/RoofCrawl-v0", course="paper_step")
    policy = RoofController()                             # same observation options as the env
    obs, _ = env.reset(seed=0); policy.reset()
    action, _ = policy.predict(obs, deterministic=True)   # an SB3-style policy

``TargetShapeController`` finds the voltages whose model shape best matches a target profile
sampled at ``x_m`` (metres along the floor from the back end, the camera view) with heights
``y_m`` (metres), within the command limits (or ``lower_v``/``upper_v``): bounded Gauss–Newton
on the solver's exact sensitivities (``method="gradient"``) or Bayesian optimisation
(``method="bo"``, 100 model evaluations by default). ``calibrate`` fits the paper's background
calibration ``ŷ = ỹ + α(x)ᵀV`` from reference measurements.

``SafetyShield(policy)`` puts any SB3-style policy (a learned one) behind the model: each
proposed action's coming cycle is simulated under the observed safety line, and a predicted
collision replaces it by the ``RoofController``'s action (``interventions`` counts them).

``RoofController`` plans each gait cycle's arch from a ``RoofCrawl`` observation: the safety
line it reports becomes a conservative staircase and the arch is the tallest of the paper's
family (outer actuators at 300 V, the middle three a fraction of (300, −1500, 300) V) whose
simulated cycle stays clear of it at every sub-step. Pass the environment's observation options
(``roof_samples``, ``lookahead``, ``action_mode``, ``substeps``, ``robot``) if they differ from
the defaults; ``model_effects`` (effect specs) adds effects to the planner's model (e.g. the
ones a diagnosis found).
"""

from __future__ import annotations

import json
from typing import Any, Optional

import numpy as np

from inchworm import _native

__all__ = ["TargetShapeController", "RoofController", "SafetyShield"]


def _options_json(options: dict[str, Any]) -> str:
    def plain(v: Any) -> Any:
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, (tuple, list)):
            return [plain(x) for x in v]
        if isinstance(v, np.generic):
            return v.item()
        return v

    return json.dumps({k: plain(v) for k, v in options.items()})


class TargetShapeController:
    """The target-shape controller: ``solve(x_m, y_m)`` returns the voltages (numpy (5,), V).

    Options: ``robot`` (a robot file), ``lower_v``/``upper_v`` (bounds per actuator); for
    ``method="gradient"`` ``max_starts`` (6), ``max_iterations`` (40), ``accept_mse_m2``
    (1e-12); for ``method="bo"`` ``evaluations`` (100), ``initial`` (10), ``candidates``
    (2000), ``seed`` (0). Unknown options raise ``ValueError``.
    """

    def __init__(self, method: str = "gradient", **options: Any) -> None:
        self.method = method
        self._native = _native.TargetShapeController(method, _options_json(options))
        #: ``{"mse_m2", "evaluations", "seconds"}`` of the last solve.
        self.last_solution: Optional[dict[str, float]] = None

    def solve(self, x_m: Any, y_m: Any) -> np.ndarray:
        """The voltages (V) whose model shape comes closest to heights ``y_m`` (m) at ``x_m``
        (m from the back end). Both 1-D, of one length ≥ 2, finite; ``x_m`` on the robot."""
        x = _profile("x_m", x_m)
        y = _profile("y_m", y_m)
        if x.shape != y.shape:
            raise ValueError(f"x_m and y_m must have one length, got {x.shape[0]} and {y.shape[0]}")
        volts, mse, evaluations, seconds = self._native.solve(x, y)
        self.last_solution = {"mse_m2": mse, "evaluations": evaluations, "seconds": seconds}
        return volts

    def calibrate(self, volts: Any = None, xs: Any = None, ys: Any = None, bins: int = 25) -> None:
        """Prior calibration from reference measurements: ``volts`` (m × 5, V) and per
        reference the measured profile ``xs[i]``, ``ys[i]`` (m). ``calibrate()`` removes it."""
        if volts is None and xs is None and ys is None:
            self._native.calibrate(None, None, None, bins)
            return
        if volts is None or xs is None or ys is None:
            raise ValueError("calibrate needs volts, xs and ys together (or none of them)")
        v = np.ascontiguousarray(np.atleast_2d(np.asarray(volts, dtype=np.float64)))
        self._native.calibrate(v, [list(map(float, x)) for x in xs], [list(map(float, y)) for y in ys], bins)


def _profile(name: str, values: Any) -> np.ndarray:
    a = np.ascontiguousarray(np.asarray(values, dtype=np.float64))
    if a.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {a.shape}")
    return a


class RoofController:
    """The roof planner as an SB3-style policy for ``inchworm/RoofCrawl-v0`` observations.

    ``predict(obs)`` takes one observation or a batch (one planner per row, warm-started from
    its last decision) and returns ``(action, None)``; ``reset()`` forgets the decisions (call
    it when an episode starts; ``predict(..., episode_start=...)`` does it per row).
    Options: ``method`` ("gradient" or "bo"), the environment's ``robot``, ``roof_samples``
    (24), ``lookahead`` (0.5), ``action_mode`` ("voltage"), ``substeps`` (8); the planner's
    ``tolerance_mm`` (0.05), ``max_evaluations`` (12), ``outer_v`` (300), ``middle_v``
    ((300, −1500, 300)), ``model_effects`` (effect specs the planner's model includes),
    ``horizon_cycles`` (1: plan the next cycle; 2–8: the receding-horizon planner, which
    branches the simulator over that many cycles and may take a lower arch now to crawl
    further over them) and ``horizon_branches`` (4 first arches compared); for BO
    ``evaluations`` (12), ``initial``, ``candidates``, ``seed``.
    """

    def __init__(self, method: str = "gradient", **options: Any) -> None:
        self.method = method
        self._native = _native.RoofController(method, _options_json(options))

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """The action(s) for ``observation``: shape (5,) for one observation, (n, 5) for n."""
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        batch = np.ascontiguousarray(obs.reshape(1, -1) if single else obs)
        if batch.ndim != 2:
            raise ValueError(f"observation must be 1-D or 2-D, got shape {obs.shape}")
        if episode_start is not None:
            for i, start in enumerate(np.asarray(episode_start, dtype=bool).reshape(-1)):
                if start:
                    self._native.reset(i)
        actions = self._native.act(batch)
        return (actions[0] if single else actions), None

    def reset(self) -> None:
        """Forgets every environment's last decision."""
        self._native.reset(None)

    def last_plan(self, index: int = 0) -> Optional[dict[str, Any]]:
        """Environment ``index``'s last plan: ``volts``, ``theta``, predicted ``clearance_m``
        (None without a roof over the body), ``displacement_m``, simulated ``cycles`` and
        ``horizon_displacement_m`` (predicted over the planner's horizon; ``displacement_m``
        one cycle ahead)."""
        plan = self._native.last_plan(index)
        if plan is None:
            return None
        volts, theta, clearance, displacement, cycles, horizon = plan
        return {
            "volts": np.asarray(volts),
            "theta": theta,
            "clearance_m": clearance,
            "displacement_m": displacement,
            "cycles": cycles,
            "horizon_displacement_m": horizon,
        }


class SafetyShield:
    """An SB3-style policy behind the model-based safety shield.

    ``predict(obs)`` asks ``policy`` for its action, then the shield's planner simulates the
    coming cycle of that action under the observed safety line; a predicted collision
    replaces the action by the planner's own. ``interventions`` counts the replacements,
    ``decisions`` the actions checked. Options are those of ``RoofController`` (the
    environment's observation options must match).
    """

    def __init__(self, policy: Any, method: str = "gradient", **options: Any) -> None:
        self.policy = policy
        self.controller = RoofController(method=method, **options)
        self.decisions = 0

    @property
    def interventions(self) -> int:
        """Actions replaced so far."""
        return self.controller._native.interventions

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The checked action(s) for ``observation``, and the inner policy's state."""
        action, state = self.policy.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        batch = np.ascontiguousarray(obs.reshape(1, -1) if single else obs)
        actions = np.ascontiguousarray(np.asarray(action, dtype=np.float32).reshape(batch.shape[0], -1))
        if episode_start is not None:
            for i, start in enumerate(np.asarray(episode_start, dtype=bool).reshape(-1)):
                if start:
                    self.controller._native.reset(i)
        checked, _ = self.controller._native.shield(batch, actions)
        self.decisions += batch.shape[0]
        return (checked[0] if single else checked), state

    def reset(self) -> None:
        """Forgets the planners' last decisions (and the inner policy's, if it has ``reset``)."""
        self.controller.reset()
        if hasattr(self.policy, "reset"):
            self.policy.reset()
