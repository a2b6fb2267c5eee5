"""Single environments: ``gymnasium.Env`` subclasses holding a Rust environment.

Made by ``gymnasium.make("inchworm/RoofCrawl-v0")`` and friends (which add a ``TimeLimit``),
or directly, e.g. ``RoofCrawlEnv(course="paper_step", render_mode="rgb_array")``. Keyword
options are the task's (see each class); unknown or inapplicable ones raise ``ValueError``.
"""

from __future__ import annotations

import json
from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from inchworm._native import NativeEnv
from inchworm._options import options_json

#: Frame size of ``render()`` (width, height) in pixels.
FRAME_SIZE = (400, 240)

#: The largest seed gymnasium's seeding accepts that Rust's u64 also holds.
_SEED_LIMIT = 2**63


def as_action(action: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as a C-contiguous float32 array of ``shape``, or a clear error.

    Real numbers of any dtype are accepted (float64 policies are common); complex, bool,
    object and string arrays are a ``TypeError``, a wrong shape a ``ValueError``. NaN and
    infinite entries are rejected by the Rust core (``ValueError`` naming the entry).
    """
    a = np.asarray(action)
    if a.dtype.kind not in "fiu":
        raise TypeError(f"action must be an array of real numbers, got dtype {a.dtype}")
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float32)


def observation_box(low: list[float], high: list[float]) -> spaces.Box:
    """The float32 observation box of a Rust environment."""
    return spaces.Box(np.asarray(low, dtype=np.float32), np.asarray(high, dtype=np.float32), dtype=np.float32)


def seed_value(seed: Any, what: str = "seed") -> int:
    """A seed as the non-negative int Rust takes, or a clear error."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{what} must be an int or None, got {type(seed).__name__}")
    if not 0 <= int(seed) < 2**64:
        raise ValueError(f"{what} must be in [0, 2**64), got {seed}")
    return int(seed)


class InchwormEnv(gym.Env):
    """A Rust environment of one of the tasks (``task``); see the task classes below."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    task: str = ""

    def __init__(self, render_mode: Optional[str] = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self._native = NativeEnv(self.task, options_json(options))
        low, high, labels = self._native.observation_space()
        self.observation_space = observation_box(low, high)
        #: What each observation entry is, e.g. ``"safety_line_cm[3]"``.
        self.observation_labels: list[str] = labels
        #: The observation's fields in order (name, start, len, unit, low, high, description,
        #: positions: where each entry samples, ``{"floor_x": [...]}`` m from the back end or
        #: ``{"arc_length": [...]}`` m along the strip); the one description of the layout.
        self.observation_layout: list[dict] = json.loads(self._native.observation_layout_json())
        n = self._native.action_len()
        self.action_space = spaces.Box(-1.0, 1.0, (n,), dtype=np.float32)
        #: The voltages (V) that actions −1 and +1 map to (0 is 0 V).
        self.voltage_limits: tuple[float, float] = self._native.voltage_limits()
        self._seeded = False

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """Starts an episode. ``seed`` reseeds the Rust random stream (and ``np_random``);
        without it the stream continues (or, at the first reset, is drawn from
        ``np_random``). No reset options are defined; unknown ones are an error."""
        super().reset(seed=seed)
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}: {type(self).__name__} takes none")
        if seed is not None:
            rust_seed: Optional[int] = seed_value(seed)
        elif not self._seeded:
            rust_seed = int(self.np_random.integers(_SEED_LIMIT))
        else:
            rust_seed = None
        self._seeded = True
        obs = self._native.reset(rust_seed)
        return obs, {}

    def step(self, action: Any):
        """One step; returns ``(obs, reward, terminated, truncated, info)`` with a Python float
        reward, Python bools and ``info`` holding ``success``, ``collided``, ``sim_unstable``,
        ``displacement_cm``, ``max_slope_rad`` (the step's largest slope) with ``fidelity``
        (``"small_slope"`` or ``"exact"``: the model of the step's steepest shape; both absent
        after a solver failure) and, where they apply, ``clearance_cm`` and ``shape_error_cm2``.
        ``truncated`` is always False here: the time limit is ``gymnasium.make``'s ``TimeLimit``."""
        a = as_action(action, self.action_space.shape)
        obs, reward, terminated, info = self._native.step(a)
        return obs, float(reward), bool(terminated), False, info

    def get_state(self) -> bytes:
        """A snapshot of everything that determines the future (simulator, course, random
        stream, episode flags) as bytes; ``set_state`` restores it bit-exactly."""
        return self._native.get_state()

    def set_state(self, state: bytes) -> np.ndarray:
        """Restores a ``get_state`` snapshot of an environment of the same task and options;
        returns its observation. Foreign or damaged bytes raise ``ValueError`` and change
        nothing. (A ``TimeLimit`` wrapper keeps its own step count.)"""
        obs = self._native.set_state(bytes(state))
        self._seeded = True
        return obs

    def rollouts(self, state: bytes, actions: Any):
        """Rolls out action sequences ``(branches, horizon, 5)`` from the snapshot ``state`` in
        parallel, leaving this environment untouched. Returns ``(obs (branches, horizon,
        obs_len), rewards (branches, horizon), terminated (branches, horizon), steps
        (branches,))``; a branch stops at termination (its later rows repeat the last
        observation with reward 0)."""
        a = np.asarray(actions)
        if a.ndim != 3:
            raise ValueError(f"actions must have shape (branches, horizon, {self.action_space.shape[0]}), got {a.shape}")
        a = as_action(a, (a.shape[0], a.shape[1], *self.action_space.shape))
        return self._native.rollouts(bytes(state), a)

    def course(self) -> Optional[dict]:
        """The true course of a crawling task (what the observation samples), in world metres:
        ``roof`` (an (k, 2) array of roof vertices ``x, y``; empty with no roof), ``start_x``,
        ``finish_x`` and the robot's ``back_x`` and ``front_x``. None for TargetShape."""
        c = self._native.course()
        if c is None:
            return None
        roof, start, finish, back, front = c
        return {
            "roof": np.asarray(roof, dtype=np.float64).reshape(-1, 2),
            "start_x": start,
            "finish_x": finish,
            "back_x": back,
            "front_x": front,
        }

    def render(self):
        """An ``(H, W, 3)`` uint8 frame in ``rgb_array`` mode (None without a render mode)."""
        if self.render_mode == "rgb_array":
            return self._native.render_rgb(*FRAME_SIZE)
        return None

    def close(self) -> None:
        """Nothing to release; safe to call more than once."""


class RoofCrawlEnv(InchwormEnv):
    """Crawl a roof course, one gait cycle per step.

    The robot runs the forward gait — flat → (V1,0,0,0,0) → (V1,V2,V3,V4,0) → (0,V2,V3,V4,V5)
    → (0,0,0,0,V5) → flat, each phase ramped in ``substeps`` sub-steps with contact and
    friction anchoring re-evaluated at each (a sub-step inside which the contact that sticks
    switches is bisected, so the displacement is accurate to about a micrometre) — with the
    arch voltages the action sets.

    - **Action**: ``Box(-1, 1, (5,), float32)``, V1…V5 of the cycle; 0 is 0 V, +1 the highest
      and −1 the lowest command voltage (+500 V and −1500 V for the default robot). With
      ``action_mode="gait_fraction"`` each entry ``a`` is instead the fraction ``(a + 1)/2`` of
      the tallest forward arch's voltage of its actuator (−1 flat, +1 the tallest arch): every
      action is a forward gait, an easier start for exploration.
    - **Observation** (float32, bounded): the roof's safety line at ``roof_samples`` (24) points
      from the back end to ``lookahead`` (0.5) robot lengths ahead of the front end, each the
      lowest height over its cell, in cm clipped to [0, 3] (3 = no roof); the previous action (5); the last cycle's
      displacement (cm, ±1); its clearance to the safety line (cm, [−1, 3]); progress (0…1).
    - **Reward**: ``d/d₀ − w·max(d,0)/d₀·min(L, L_cap)/L_cap`` when clear of the safety line,
      with ``d`` the displacement per cycle and ``L`` the paper's roof loss restricted to usable
      headroom: the room under the safety line left unused that the robot's tallest arch could
      have filled (0 with no roof overhead). Standing still earns 0; wasted headroom costs at
      most the share ``w`` of the stride. ``−P − Δy_max/L₀`` on a collision. Defaults
      ``d₀ = 0.25 cm``, ``w = 0.5``, ``L_cap = 0.5 cm``, ``L₀ = 0.1 cm``, ``P = 10`` (options
      ``displacement_scale_cm``, ``loss_weight``, ``loss_cap_cm``, ``loss_scale_cm``,
      ``collision_penalty``).
    - **Termination**: a collision at any sub-step; the back end passing the course's finish
      (``info["success"]``); a failure of the shape solver (``info["sim_unstable"]``).
    - **Truncation**: ``max_episode_steps`` (1000 with ``gymnasium.make``; the roof_profile
      heuristic finishes procedural courses in 320 cycles on average). The paper's step roof is
      1.6 m long and the arches that fit under its 0.9 cm part stride about 0.09 cm, so
      finishing it takes 2 174 cycles of roof_profile (2 833 of roof_aware): pass
      ``max_episode_steps=3000``.
    - **Options**: ``course`` (``"procedural"`` (default), ``"open"``, ``"paper_step"``, a roof
      file, or a dict of generator settings), ``robot`` (a robot file), ``effects`` (physical
      effects of the library, a list or one string, such as
      ``["precurvature:kappa0_per_m=0.3"]``; a value written ``lo..hi`` is drawn at every
      reset — domain randomisation), ``action_mode`` (``"voltage"`` or ``"gait_fraction"``),
      ``substeps`` (8), ``fidelity`` (``"small_slope"`` (default), ``"exact"``: the
      geometrically exact elastica at every sub-step, or ``"auto"``: exact where the slope
      reaches 0.12 rad; README "Fidelity at large slopes"),
      ``tie`` (0.05), ``margin_mm`` (1), ``roof_samples``, ``lookahead`` and the reward options.
    """

    task = "RoofCrawl"


class GaitEnv(InchwormEnv):
    """Discover inchworm locomotion, one quasi-static phase per step.

    Each step ramps the actuators from their voltages to the ones the action names, with
    contact and friction anchoring re-evaluated at every sub-step (bisected where the contact
    that sticks switches).

    - **Action**: ``Box(-1, 1, (5,), float32)``, the next voltages; 0 is 0 V.
    - **Observation** (float32, bounded): the current voltages in action units (5); the
      profile's heights at ``profile_samples`` (11) points along the strip (cm, [0, 5]); the
      last phase's displacement of the back and the front end (cm, ±1); the roof's safety line
      as in RoofCrawl (24); progress (0…1).
    - **Reward**: as RoofCrawl with ``d`` the displacement of the body's middle in the phase and
      ``d₀ = 0.05 cm``.
    - **Termination**: collision; the back end passing the course's finish (success); solver
      failure (``sim_unstable``).
    - **Truncation**: ``max_episode_steps`` (500 with ``gymnasium.make``).
    - **Options**: as RoofCrawl, with ``course`` defaulting to ``"open"``, plus
      ``profile_samples``.
    """

    task = "Gait"


class TargetShapeEnv(InchwormEnv):
    """The paper's shape task: find the voltages that give a target profile.

    - **Action**: ``Box(-1, 1, (5,), float32)``, the five voltages; 0 is 0 V.
    - **Observation** (float32, bounded): the target's heights at ``profile_samples`` (21)
      points along the strip (cm, [0, 5]); the current heights there; the current voltages in
      action units (5); the current mean squared height error (cm², [0, 10]).
    - **Reward**: ``−e/e₀``, ``e`` the mean squared height error (cm²), ``e₀ =
      error_scale_cm2`` (0.1).
    - **Termination**: ``e ≤ success_error_cm2`` (0.001 cm², RMS 0.3 mm; success) or solver
      failure (``sim_unstable``).
    - **Truncation**: ``max_episode_steps`` (20 with ``gymnasium.make``).
    - **Options**: ``targets`` (``"paper"``: the five arched states of the paper's forward gait
      at (300, 258, −1292, 258, 300) V; ``"random"``: shapes of random voltages within the
      limits; ``"mixed"``, the default), ``profile_samples``, ``success_error_cm2``,
      ``error_scale_cm2``, ``robot``.
    """

    task = "TargetShape"
