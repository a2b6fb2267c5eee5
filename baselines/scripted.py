"""Scripted baseline policies of the ``inchworm/RoofCrawl-v0`` task.

Every policy here can be used in two ways, so evaluation code treats them like an SB3 model:

- as a callable: ``action = policy(obs)``;
- SB3-style: ``action, state = policy.predict(obs, deterministic=True)`` (``state`` is None).

``obs`` may be one observation ``(obs_dim,)`` or a batch ``(n, obs_dim)``; the action has the
matching shape ``(5,)`` or ``(n, 5)`` (float32, inside ``Box(-1, 1)``).

Policies:

- :class:`MaxGait`: the fixed maximum forward gait, action ``(1, 1, -1, 1, 1)`` =
  ``(500, 500, -1500, 500, 500) V`` on the default robot. It ignores the roof, so it collides
  under any roof lower than its arch (1.67-1.69 cm peak + 0.036 cm strip).
- :class:`RoofAwareGait`: the same gait with the arch scaled down to fit under the roof (rule
  below). RoofCrawl only: the Gait and TargetShape tasks have other observations and actions.
- :class:`RoofProfileGait`: the same scaling, with the scale fitted to the roof along the
  whole body profile instead of the body's lowest roof point (less conservative), and a memory
  of the roof seen earlier in the episode (the observation's samples are 3.3 cm apart).
- :class:`RandomPolicy`: uniform random actions from a seeded generator (a reference floor).
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

import inchworm

#: The action of the maximum forward gait: V1, V2, V4, V5 at the highest and V3 at the
#: lowest command voltage (+500 V and -1500 V for the default robot): the core's tallest arch
#: in action units.
MAX_GAIT_ACTION = np.array(inchworm.tallest_arch_voltages_of(5, (-1.0, 1.0)), dtype=np.float32)

#: The observation layout's field of the roof's safety line.
SAFETY_FIELD = "safety_line_cm"


def layout_field(layout: Sequence[dict], name: str) -> dict:
    """The field ``name`` of an observation layout (``env.observation_layout``)."""
    for field in layout:
        if field["name"] == name:
            return field
    names = ", ".join(f["name"] for f in layout)
    raise ValueError(f"the observation has no field {name!r} (it has {names})")


def layout_columns(layout: Sequence[dict], name: str) -> np.ndarray:
    """The observation columns of field ``name``."""
    f = layout_field(layout, name)
    return np.arange(f["start"], f["start"] + f["len"])


def layout_of(env: Any) -> list[dict]:
    """The observation layout of a gymnasium env or vector env, or an SB3 ``inchworm.sb3.VecEnv``."""
    layout = getattr(env, "observation_layout", None)
    if layout is None:
        layout = getattr(env.unwrapped, "observation_layout")
    return layout


class ScriptedPolicy:
    """Base class: ``__call__`` and SB3-style ``predict`` over :meth:`act`."""

    def reset(self, rows: Optional[np.ndarray] = None) -> None:
        """Called at the start of an episode; memoryless policies ignore it."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The actions ``(n, 5)`` of a batch of observations ``(n, obs_dim)``."""
        raise NotImplementedError

    def __call__(self, obs: Any) -> np.ndarray:
        """The action of one observation (or the actions of a batch)."""
        o = np.asarray(obs, dtype=np.float32)
        if o.ndim not in (1, 2):
            raise ValueError(f"observation must be 1-D or a 2-D batch, got shape {o.shape}")
        a = self.act(np.atleast_2d(o)).astype(np.float32)
        return a[0] if o.ndim == 1 else a

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        """SB3's ``predict`` signature: returns ``(action, None)``."""
        return self(obs), None


class MaxGait(ScriptedPolicy):
    """The maximum forward gait that ignores the roof: always ``(1, 1, -1, 1, 1)``."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The same action for every observation."""
        return np.tile(MAX_GAIT_ACTION, (obs.shape[0], 1))


class RandomPolicy(ScriptedPolicy):
    """Uniform random actions in ``[-1, 1]^5`` from a generator seeded with ``seed``."""

    def __init__(self, seed: int = 0, action_dim: int = 5) -> None:
        self.rng = np.random.default_rng(seed)
        self.action_dim = action_dim

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Fresh random actions, one row per observation."""
        return self.rng.uniform(-1.0, 1.0, (obs.shape[0], self.action_dim))


def gait_cycle_voltages(scale: np.ndarray, vmax: np.ndarray, ramp_points: int = 5) -> np.ndarray:
    """Every state of the forward gait's cycle at arch voltages ``scale * vmax``.

    The cycle flat -> (V1,0,0,0,0) -> (V1,V2,V3,V4,0) -> (0,V2,V3,V4,V5) -> (0,0,0,0,V5) -> flat
    ramps linearly between its states; each of the five ramps is sampled at ``ramp_points``
    points (ends included). The ramp between the two arched states arches slightly higher
    than either end. Returns ``(len(scale), 5 * ramp_points, 5)`` voltages (V).
    """
    states = inchworm.forward_gait_states([1.0] * 5)
    on = np.array(states + states[:1], dtype=np.float64)  # which actuators each state drives
    t = np.linspace(0.0, 1.0, ramp_points)[:, None]
    pattern = np.concatenate([(1.0 - t) * a + t * b for a, b in zip(on[:-1], on[1:])])
    return np.asarray(scale, dtype=np.float64)[:, None, None] * vmax[None, None, :] * pattern[None, :, :]


def gap_floor(line: np.ndarray, no_roof_cm: float) -> np.ndarray:
    """A lower estimate of the safety line between each two neighbouring samples.

    ``line`` is ``(n, K)`` safety-line samples (cm); returns ``(n, K-1)``: the lower of the two
    samples, except where the roof starts or ends between them (one sample reads
    ``no_roof_cm``): there the roof's slope over the neighbouring gap is continued into the
    gap, since a descending roof that ends between samples ends lower than the last sample.
    """
    a, b = line[:, :-1], line[:, 1:]
    roof = line < no_roof_cm
    floor = np.minimum(a, b)
    drop_before = np.zeros_like(a)  # line[j-1] - line[j], over the gap before gap j
    drop_before[:, 1:] = np.where(roof[:, :-2] & roof[:, 1:-1], line[:, :-2] - line[:, 1:-1], 0.0)
    rise_after = np.zeros_like(a)  # line[j+2] - line[j+1], over the gap after gap j
    rise_after[:, :-1] = np.where(roof[:, 1:-1] & roof[:, 2:], line[:, 2:] - line[:, 1:-1], 0.0)
    floor = np.where(roof[:, :-1] & ~roof[:, 1:], a - np.maximum(drop_before, 0.0), floor)
    return np.where(~roof[:, :-1] & roof[:, 1:], b - np.maximum(rise_after, 0.0), floor)


def _flat(v: np.ndarray) -> np.ndarray:
    """``v`` as the C-contiguous float64 ``(m, 5)`` rows that ``inchworm.Model`` takes."""
    return np.ascontiguousarray(v.reshape(-1, v.shape[-1]), dtype=np.float64)


class RoofAwareGait(ScriptedPolicy):
    """The forward gait with its arch scaled to fit under the roof (RoofCrawl only).

    **Rule.** The action is ``s * (1, 1, -1, 1, 1)``, the maximum arch scaled by ``s`` in [0, 1].
    At every step the policy reads the lowest safety-line height ``h`` (cm; the roof minus the
    environment's 1 mm margin) over the body and ``ahead_cm`` in front of it from the
    observation (the samples there, and where the roof starts or ends between two samples its
    slope continued, see :func:`gap_floor`), and picks the largest ``s`` with

        peak(s) + thickness + extra_margin_cm <= h,

    where ``peak(s)`` is the model's highest point (``inchworm.Model.peak_heights``) over the
    gait's arched states ``(V1,V2,V3,V4,0)``, ``(0,V2,V3,V4,V5)``, the ramp between them (it
    arches 0.02 cm higher) and the cycle's other states (:func:`gait_cycle_voltages`).
    ``peak(s)`` is computed once on a grid of ``grid`` scales and inverted by linear
    interpolation (it rises monotonically with ``s``). With no roof in view (3 cm) the gait is
    the maximum one; under a roof too low for any arch it is ``s = 0`` (the robot stays flat
    and stops). The whole body is checked, not just where the arch is, which is conservative:
    the arch could go higher where only the low ends of the strip are under a low roof.

    ``layout`` is the environment's ``observation_layout`` (the safety-line samples' columns,
    their x and the no-roof clip come from it); ``robot`` is its robot file.
    ``cycle_voltages`` (every gait state at every grid scale, ``(grid, 25, 5)`` V) is kept for
    :class:`RoofProfileGait`.
    """

    def __init__(
        self,
        layout: Sequence[dict],
        robot: Optional[str] = None,
        *,
        ahead_cm: float = 3.0,
        extra_margin_cm: float = 0.05,
        grid: int = 101,
    ) -> None:
        try:
            safety = layout_field(layout, SAFETY_FIELD)
        except ValueError as e:
            raise ValueError(f"{type(self).__name__} needs a RoofCrawl observation: {e}") from None
        if grid < 2:
            raise ValueError(f"grid must be at least 2, got {grid}")
        model = inchworm.Model(robot)
        lo, hi = model.voltage_limits
        #: The maximum arch (V): +1 -> highest, -1 -> lowest command voltage.
        self.vmax = np.array(inchworm.tallest_arch_voltages_of(model.actuator_count, (lo, hi)), dtype=np.float64)
        self.length_cm = 100.0 * model.length_m
        self.thickness_cm = 100.0 * model.thickness_m
        self.extra_margin_cm = float(extra_margin_cm)
        #: What the observation reads where no roof is overhead (cm).
        self.no_roof_cm = float(safety["high"])
        #: Observation columns of the safety-line samples, and the samples' x (cm from the back end).
        self.sample_columns = layout_columns(layout, SAFETY_FIELD)
        self.sample_x_cm = 100.0 * np.asarray(safety["positions"]["floor_x"], dtype=np.float64)
        #: The gaps between samples that start over the body or less than ``ahead_cm`` ahead.
        self.gaps = self.sample_x_cm[:-1] <= self.length_cm + ahead_cm
        self.model = model
        self.scales = np.linspace(0.0, 1.0, grid)
        self.cycle_voltages = gait_cycle_voltages(self.scales, self.vmax)
        peaks_m = model.peak_heights(_flat(self.cycle_voltages)).reshape(grid, -1).max(axis=1)
        #: The highest point (cm, top surface included) of the gait at each scale of ``scales``.
        self.top_cm = np.maximum.accumulate(100.0 * peaks_m + self.thickness_cm)

    def scale_for(self, safety_cm: np.ndarray) -> np.ndarray:
        """The largest arch scale whose top stays ``extra_margin_cm`` below ``safety_cm``."""
        room = np.asarray(safety_cm, dtype=np.float64) - self.extra_margin_cm
        return np.interp(room, self.top_cm, self.scales, left=0.0, right=1.0)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """``scale * (1, 1, -1, 1, 1)`` with the scale fitted to each observation's roof."""
        line = obs[:, self.sample_columns].astype(np.float64)
        lowest = gap_floor(line, self.no_roof_cm)[:, self.gaps].min(axis=1)
        return self.scale_for(lowest)[:, None] * MAX_GAIT_ACTION[None, :]

    @classmethod
    def for_env(cls, env: Any, **kwargs: Any) -> "RoofAwareGait":
        """A policy for ``env`` (a gymnasium env or vector env, or an SB3 ``inchworm.sb3.VecEnv``)."""
        return cls(layout_of(env), **kwargs)


class RoofProfileGait(RoofAwareGait):
    """:class:`RoofAwareGait` that fits the body's whole profile under the roof, not just its
    peak under the roof's lowest point, and remembers the roof it has seen (RoofCrawl only).

    **Rule.** For every grid scale ``s`` the model's profiles (``inchworm.Model.profiles``) of
    every state of the gait cycle give the envelope ``E_s(x)``: the highest the strip's top
    gets at ``x`` (cm from the back end, on a ``dx_cm`` grid; arc length stands in for ``x``,
    off by at most the 0.3 cm contraction) during the cycle, widened by ``slack_cm`` either
    way for the cycle's motion. The roof at ``x`` is taken as the lowest of

    - :func:`gap_floor` of the two samples around ``x`` (the lower one, or the roof's slope
      continued where it starts or ends between them), and
    - with ``memory`` on, every sample seen earlier in the episode within ``dx_cm`` of that
      point of the course (positions from summing ``last_displacement_cm``), which catches
      notches and curved roof ends narrower than the 3.3 cm sample spacing.

    The action is ``s * (1, 1, -1, 1, 1)`` with the largest ``s`` such that, for it and every
    smaller grid scale, ``E_s + extra_margin_cm`` stays below that roof everywhere along the
    body. So the arch rises where only the strip's low ends are under a low roof. The memory
    is cleared by :meth:`reset`, by ``predict(..., episode_start=...)``, and when an
    observation looks like a reset (progress, displacement and previous action all 0).
    """

    def __init__(
        self,
        layout: Sequence[dict],
        robot: Optional[str] = None,
        *,
        slack_cm: float = 1.0,
        dx_cm: float = 0.25,
        memory: bool = True,
        profile_samples: int = 201,
        **kwargs: Any,
    ) -> None:
        super().__init__(layout, robot, **kwargs)
        names = {f["name"] for f in layout}
        grid = len(self.scales)
        heights = 100.0 * self.model.profiles(_flat(self.cycle_voltages), samples=profile_samples)
        envelope = heights.reshape(grid, -1, profile_samples).max(axis=1) + self.thickness_cm
        u = np.linspace(0.0, self.length_cm, profile_samples)
        self.dx_cm = float(dx_cm)
        #: Points (cm from the back end) where the body is checked against the roof.
        self.x_cm = np.arange(0.0, self.length_cm + slack_cm + 1e-9, dx_cm)
        near = np.abs(u[None, :] - self.x_cm[:, None]) <= slack_cm
        #: Highest top (cm) of the strip near each of ``x_cm`` during the cycle, per scale.
        self.top_at_cm = np.where(near[None, :, :], envelope[:, None, :], -np.inf).max(axis=2)
        spacing = self.sample_x_cm[1] - self.sample_x_cm[0]
        self._gap_of_x = np.clip((self.x_cm / spacing).astype(int), 0, len(self.sample_x_cm) - 2)
        self.memory = bool(memory) and {"last_displacement_cm", "progress", "previous_action"} <= names
        if self.memory:
            self._disp_col = layout_field(layout, "last_displacement_cm")["start"]
            self._progress_col = layout_field(layout, "progress")["start"]
            self._prev_cols = layout_columns(layout, "previous_action")
        self._maps: list[dict[int, float]] = []
        self._pos_cm = np.zeros(0)

    def reset(self, rows: Optional[np.ndarray] = None) -> None:
        """Forgets the roof seen so far (of every row of the batch, or of ``rows``)."""
        if rows is None:
            self._maps, self._pos_cm = [], np.zeros(0)
            return
        for i in np.flatnonzero(rows):
            if i < len(self._maps):
                self._maps[i], self._pos_cm[i] = {}, 0.0

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True):
        """SB3's ``predict``: ``episode_start`` (per row) clears those rows' memory first."""
        if episode_start is not None:
            self.reset(np.atleast_1d(np.asarray(episode_start, dtype=bool)))
        return self(obs), None

    def _remembered(self, obs: np.ndarray) -> np.ndarray:
        """Updates the roof memory with ``obs`` and returns its lowest roof near each ``x_cm``."""
        n = obs.shape[0]
        if len(self._maps) != n:
            self._maps, self._pos_cm = [{} for _ in range(n)], np.zeros(n)
        fresh = (obs[:, self._progress_col] == 0) & (obs[:, self._disp_col] == 0) & (obs[:, self._prev_cols] == 0).all(axis=1)
        self.reset(fresh)
        self._pos_cm += np.where(fresh, 0.0, obs[:, self._disp_col])
        out = np.full((n, len(self.x_cm)), np.inf)
        line = obs[:, self.sample_columns]
        for i in range(n):
            seen = self._maps[i]
            for c, h in zip(np.rint((self._pos_cm[i] + self.sample_x_cm) / self.dx_cm).astype(int), line[i]):
                if h < self.no_roof_cm and h < seen.get(c, np.inf):
                    seen[c] = float(h)
            cells = np.rint((self._pos_cm[i] + self.x_cm) / self.dx_cm).astype(int)
            for k, c in enumerate(cells):
                out[i, k] = min(seen.get(c - 1, np.inf), seen.get(c, np.inf), seen.get(c + 1, np.inf))
        return out

    def act(self, obs: np.ndarray) -> np.ndarray:
        """``scale * (1, 1, -1, 1, 1)`` with the largest scale whose profile fits the roof."""
        line = obs[:, self.sample_columns].astype(np.float64)
        roof = gap_floor(line, self.no_roof_cm)[:, self._gap_of_x]
        if self.memory:
            roof = np.minimum(roof, self._remembered(obs))
        fits = (self.top_at_cm[None, :, :] <= roof[:, None, :] - self.extra_margin_cm).all(axis=2)
        last = np.cumprod(fits, axis=1).sum(axis=1) - 1
        scale = self.scales[np.maximum(last, 0)]
        return scale[:, None] * MAX_GAIT_ACTION[None, :]


def scripted_policies(layout: Sequence[dict], seed: int = 0, robot: Optional[str] = None) -> dict[str, ScriptedPolicy]:
    """The scripted RoofCrawl baselines by name: ``max_gait``, ``roof_aware``,
    ``roof_profile`` and ``random`` (seeded with ``seed``), for an observation ``layout``."""
    return {
        "max_gait": MaxGait(),
        "roof_aware": RoofAwareGait(layout, robot),
        "roof_profile": RoofProfileGait(layout, robot),
        "random": RandomPolicy(seed),
    }
