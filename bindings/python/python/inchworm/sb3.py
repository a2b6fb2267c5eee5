"""A stable-baselines3 ``VecEnv`` over the native vector environment.

Episodes reset inside Rust on the step that ends them (SameStep), so there is no extra
``reset(ids)`` round trip; ``infos[i]`` of an ended episode carries ``terminal_observation``
and ``TimeLimit.truncated`` as SB3 expects::

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
    from inchworm.sb3 import VecEnv

    venv = VecNormalize(VecMonitor(VecEnv("RoofCrawl", num_envs=8, seed=0)))
    PPO("MlpPolicy", venv).learn(100_000)

For evaluation, load the normalisation with ``VecNormalize.load(path, venv)`` and set
``training = False`` and ``norm_reward = False``. On 2-core machines call
``torch.set_num_threads(1)`` so the policy does not fight the simulator for the cores.
"""

from __future__ import annotations

import json
from typing import Any, Optional, Sequence, Union

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv as _SB3VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

from inchworm import ENV_IDS
from inchworm._native import NativeVecEnv
from inchworm._options import options_json
from inchworm.envs import FRAME_SIZE, as_action, observation_box


def _task_of(task: str) -> tuple[str, Optional[int]]:
    """The task name and default time limit of ``task`` (a task name or a registered id)."""
    for env_id, (name, steps) in ENV_IDS.items():
        if task in (env_id, name, env_id.split("/")[-1]):
            return name, steps
    names = sorted({n for n, _ in ENV_IDS.values()} | set(ENV_IDS))
    raise ValueError(f"unknown task {task!r}; expected one of {names}")


class VecEnv(_SB3VecEnv):
    """``num_envs`` Rust environments of ``task`` (``"RoofCrawl"``, ``"Gait"``,
    ``"TargetShape"`` or a registered id) for stable-baselines3.

    ``max_episode_steps`` defaults to the registered limit (None for no limit); ``seed`` seeds
    sub-env i with ``seed + i`` at the first reset; ``num_threads`` sets the simulator's worker
    threads (default: one per core); ``remote="tcp/HOST:7447"`` runs the environments on an
    ``inchworm-serve`` server instead (see ``inchworm.remote.open_sb3_group``); other keyword
    options are the task's.
    """

    def __init__(
        self,
        task: str = "RoofCrawl",
        num_envs: int = 1,
        *,
        max_episode_steps: Union[int, None, str] = "default",
        seed: Optional[int] = None,
        num_threads: Optional[int] = None,
        render_mode: Optional[str] = None,
        remote: Any = None,
        **options: Any,
    ) -> None:
        name, default_steps = _task_of(task)
        steps = default_steps if max_episode_steps == "default" else max_episode_steps
        if render_mode is not None and render_mode != "rgb_array":
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        self.task = name
        self.max_episode_steps = steps
        self.render_mode = render_mode
        if remote is None:
            self._native = NativeVecEnv(name, options_json(options), int(num_envs), "SameStep", steps, num_threads)
        else:  # environments on inchworm servers: an endpoint, or a dict of remote settings
            from inchworm.remote import open_sb3_group

            self._native = open_sb3_group(remote, name, options_json(options), int(num_envs), steps)
        low, high, self.observation_labels = self._native.observation_space()
        #: The observation's fields in order (see ``inchworm.envs.RoofCrawlEnv.observation_layout``).
        self.observation_layout: list[dict] = json.loads(self._native.observation_layout_json())
        action_space = spaces.Box(-1.0, 1.0, (self._native.action_len(),), dtype=np.float32)
        self._actions: Optional[np.ndarray] = None
        super().__init__(int(num_envs), observation_box(low, high), action_space)
        if seed is not None:
            self.seed(seed)

    # --- the VecEnv interface ------------------------------------------------------------

    def reset(self) -> np.ndarray:
        """Resets every sub-environment with the seeds given by ``seed()`` (once)."""
        if any(self._options):
            raise ValueError(f"reset options are not supported, got {self._options}")
        seeds = [None if s is None else int(s) for s in self._seeds]
        obs = self._native.reset(seeds if any(s is not None for s in seeds) else None, None)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Stores the actions of the next ``step_wait``."""
        self._actions = as_action(actions, (self.num_envs, *self.action_space.shape))

    def step_wait(self):
        """Steps in Rust; ended episodes reset there at once."""
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        obs, rewards, terminated, truncated, final_mask, final_obs = self._native.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = final_obs[i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        """Closes remote groups (nothing to release in-process)."""
        if hasattr(self._native, "close"):
            self._native.close()

    def get_images(self) -> Sequence[Optional[np.ndarray]]:
        """One ``(H, W, 3)`` uint8 frame per sub-environment (for ``VecVideoRecorder``)."""
        return [self._native.render_rgb(i, *FRAME_SIZE) for i in range(self.num_envs)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """An attribute shared by the sub-environments (``render_mode``, ``task``, …)."""
        if attr_name.startswith("_") or not hasattr(self, attr_name):
            raise AttributeError(f"the {self.__class__.__name__} sub-environments have no attribute {attr_name!r}")
        return [getattr(self, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Attributes of the Rust environments cannot be set; options are given at construction."""
        raise AttributeError(f"cannot set {attr_name!r}: make a new VecEnv with the option instead")

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any) -> list[Any]:
        """Calls a method of this adapter once per selected sub-environment."""
        method = getattr(self, method_name, None)
        if method_name.startswith("_") or not callable(method):
            raise AttributeError(f"the {self.__class__.__name__} sub-environments have no method {method_name!r}")
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """The Rust environments are never wrapped."""
        return [False for _ in self._get_indices(indices)]
