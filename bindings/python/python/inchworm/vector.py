"""The native vector environment: a ``gymnasium.vector.VectorEnv`` over N Rust environments
stepped in parallel (rayon threads, GIL released), made by
``gymnasium.make_vec("inchworm/RoofCrawl-v0", num_envs=N, vectorization_mode="vector_entry_point")``.

It behaves as ``SyncVectorEnv`` over the single environment with the same ``autoreset_mode``
and time limit: sub-env ``i`` is seeded with ``seed + i``, results are bit-identical for any
``num_threads``, and the NextStep, SameStep and Disabled autoreset modes follow gymnasium's
rules (``reset(options={"reset_mask": mask})`` included). ``info`` is empty by default (pass
``info=True`` for per-step arrays of the single environment's info keys); in SameStep mode it
carries ``final_obs``/``final_info`` with their masks, as ``SyncVectorEnv`` does.
"""

from __future__ import annotations

import json
from typing import Any, Optional, Sequence, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from inchworm._native import NativeVecEnv
from inchworm._options import options_json
from inchworm.envs import FRAME_SIZE, InchwormEnv, as_action, observation_box, seed_value

_MODE_NAMES = {AutoresetMode.NEXT_STEP: "NextStep", AutoresetMode.SAME_STEP: "SameStep", AutoresetMode.DISABLED: "Disabled"}


def _mode(mode: Union[AutoresetMode, str]) -> AutoresetMode:
    if isinstance(mode, AutoresetMode):
        return mode
    try:
        return AutoresetMode(mode)
    except ValueError:
        raise ValueError(f"autoreset_mode must be an AutoresetMode or one of {[m.value for m in AutoresetMode]}, got {mode!r}") from None


def check_reset_mask(mask: Any, num_envs: int) -> np.ndarray:
    """gymnasium's checks of ``options["reset_mask"]``, with its messages."""
    if not isinstance(mask, np.ndarray):
        raise TypeError(f"`options['reset_mask']` must be a numpy array, got {type(mask)}")
    if mask.shape != (num_envs,):
        raise ValueError(f"`options['reset_mask']` must have shape `({num_envs},)`, got {mask.shape}")
    if mask.dtype != np.bool_:
        raise TypeError(f"`options['reset_mask']` must have `dtype=np.bool_`, got {mask.dtype}")
    if not np.any(mask):
        raise ValueError(f"`options['reset_mask']` must contain a boolean array with at least one True value, got reset_mask={mask}")
    return mask


def seeds_for(seed: Union[None, int, Sequence[Optional[int]]], num_envs: int) -> Optional[list[Optional[int]]]:
    """Per-environment seeds: ``seed + i`` for an int, the list itself (checked), or None."""
    if seed is None:
        return None
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
        base = seed_value(seed)
        return [base + i for i in range(num_envs)]
    seeds = list(seed)
    if len(seeds) != num_envs:
        raise ValueError(f"If seeds are passed as a list the length must match num_envs={num_envs} but got length={len(seeds)}.")
    return [None if s is None else seed_value(s, f"seed[{i}]") for i, s in enumerate(seeds)]


class InchwormVectorEnv(gym.vector.VectorEnv):
    """N Rust environments of one task, stepped in parallel. See the module docstring."""

    task: str = ""
    single_env_class: type = InchwormEnv

    def __init__(
        self,
        num_envs: int = 1,
        *,
        max_episode_steps: Optional[int] = None,
        autoreset_mode: Union[AutoresetMode, str] = AutoresetMode.NEXT_STEP,
        render_mode: Optional[str] = None,
        num_threads: Optional[int] = None,
        info: bool = False,
        **options: Any,
    ) -> None:
        mode = _mode(autoreset_mode)
        if render_mode is not None and render_mode != "rgb_array":
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        if max_episode_steps is not None and max_episode_steps < 0:
            max_episode_steps = None  # gymnasium's -1: no limit
        native = NativeVecEnv(self.task, options_json(options), int(num_envs), _MODE_NAMES[mode], max_episode_steps, num_threads)
        self._adopt(native, max_episode_steps, mode, render_mode, info)

    def _adopt(self, native: Any, max_episode_steps: Optional[int], mode: AutoresetMode, render_mode: Optional[str], info: bool) -> None:
        """Takes ``native`` (a ``NativeVecEnv``, or anything with its interface, such as the
        remote groups of ``inchworm.remote``) as the sub-environments: spaces and metadata."""
        self._native = native
        self.num_envs = int(native.num_envs)
        self.render_mode = render_mode
        self.max_episode_steps = max_episode_steps
        self.metadata = {"render_modes": ["rgb_array"], "render_fps": InchwormEnv.metadata["render_fps"], "autoreset_mode": mode}
        low, high, labels = self._native.observation_space()
        self.single_observation_space = observation_box(low, high)
        self.single_action_space = spaces.Box(-1.0, 1.0, (self._native.action_len(),), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        #: What each observation entry is.
        self.observation_labels: list[str] = labels
        #: The observation's fields in order (name, start, len, unit, low, high, description,
        #: positions: where each entry samples, ``{"floor_x": [...]}`` m from the back end or
        #: ``{"arc_length": [...]}`` m along the strip); the one description of the layout.
        self.observation_layout: list[dict] = json.loads(self._native.observation_layout_json())
        self._info = bool(info)
        self._mode = mode

    def reset(self, *, seed: Union[None, int, Sequence[Optional[int]]] = None, options: Optional[dict] = None):
        """Resets all sub-environments (or those of ``options["reset_mask"]``); ``seed`` as
        SyncVectorEnv: an int seeds sub-env i with ``seed + i``, a list per sub-env."""
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            super().reset(seed=int(seed))
        seeds = seeds_for(seed, self.num_envs)
        mask = None
        if options:
            options = dict(options)
            if "reset_mask" in options:
                mask = check_reset_mask(options.pop("reset_mask"), self.num_envs)
            if options:
                raise ValueError(f"unknown reset options {sorted(options)}")
        obs = self._native.reset(seeds, None if mask is None else mask.tolist())
        return obs, {}

    def step(self, actions: Any):
        """Steps every sub-environment; returns batched ``(obs, rewards, terminations,
        truncations, infos)``."""
        a = as_action(actions, self.action_space.shape)
        obs, rewards, terminated, truncated, final_mask, final_obs = self._native.step(a)
        infos: dict[str, Any] = {}
        if self._info:
            infos = self._outcome_info(np.ones(self.num_envs, dtype=bool))
        if final_mask is not None:
            fo = np.empty(self.num_envs, dtype=object)
            for i in np.flatnonzero(final_mask):
                fo[i] = final_obs[i]
            infos["final_obs"] = fo
            infos["_final_obs"] = final_mask
            infos["final_info"] = self._outcome_info(final_mask)
            infos["_final_info"] = final_mask
        return obs, rewards, terminated, truncated, infos

    def _outcome_info(self, mask: np.ndarray) -> dict[str, Any]:
        """The single environment's info keys as batched arrays with ``_key`` masks."""
        out: dict[str, Any] = {}
        outcomes = self._native.last_outcomes()
        for key, values in outcomes.items():
            values = np.asarray(values)
            if key == "fidelity":
                # Reported with the slope it belongs to (none after a solver failure).
                present = mask & ~np.isnan(outcomes["max_slope_rad"])
            else:
                present = mask & ~np.isnan(values) if values.dtype.kind == "f" else mask
            if present.any():
                out[key] = values
                out["_" + key] = present
        return out

    def render(self):
        """A tuple of ``(H, W, 3)`` uint8 frames, one per sub-environment (None without a
        render mode)."""
        if self.render_mode != "rgb_array":
            return None
        return tuple(self._native.render_rgb(i, *FRAME_SIZE) for i in range(self.num_envs))

    def get_state(self, index: int) -> bytes:
        """A snapshot of sub-environment ``index`` (see ``InchwormEnv.get_state``)."""
        return self._native.get_state(int(index))

    def set_state(self, index: int, state: bytes) -> np.ndarray:
        """Restores a snapshot into sub-environment ``index``; returns its observation. If the
        snapshot's episode had ended, the sub-environment autoresets on the next step
        (NextStep) or needs a masked reset (Disabled)."""
        return self._native.set_state(int(index), bytes(state))

    def get_attr(self, name: str) -> tuple:
        """An attribute of the sub-environments (they share every attribute of this class),
        for parity with SyncVectorEnv."""
        if name.startswith("_") or not hasattr(self, name):
            raise AttributeError(f"{type(self).__name__} sub-environments have no attribute {name!r}")
        return tuple(getattr(self, name) for _ in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release."""


class RoofCrawlVectorEnv(InchwormVectorEnv):
    """The native vector env of ``inchworm/RoofCrawl-v0`` (see ``inchworm.envs.RoofCrawlEnv``)."""

    task = "RoofCrawl"


class GaitVectorEnv(InchwormVectorEnv):
    """The native vector env of ``inchworm/Gait-v0`` (see ``inchworm.envs.GaitEnv``)."""

    task = "Gait"


class TargetShapeVectorEnv(InchwormVectorEnv):
    """The native vector env of ``inchworm/TargetShape-v0`` (see ``inchworm.envs.TargetShapeEnv``)."""

    task = "TargetShape"
