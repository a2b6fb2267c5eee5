"""Type stubs of the Rust extension ``inchworm._native``.

Written by hand and checked against the built extension by ``tests/test_native_stub.py``
(``mypy.stubtest``): a class, method, function or parameter that one has and the other lacks
fails the tests."""

from typing import List, Optional, Sequence, Tuple, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "NativeEnv",
    "NativeVecEnv",
    "Model",
    "TargetShapeController",
    "RoofController",
    "NativeReplaySession",
    "render_camera_frame",
    "camera_setup_json",
    "diagnose_json",
    "synthesize",
    "library_json",
    "predict",
    "forward_gait_states",
    "tallest_arch_voltages_of",
    "__version__",
]

__version__: str

@final
class NativeEnv:
    """One Rust environment of a task (``"RoofCrawl"``, ``"Gait"``, ``"TargetShape"``)."""

    def __new__(cls, task: str, options_json: str) -> "NativeEnv": ...
    @property
    def task(self) -> str: ...
    @property
    def options(self) -> str: ...
    def observation_space(self) -> tuple[list[float], list[float], list[str]]: ...
    def observation_layout_json(self) -> str: ...
    def action_len(self) -> int: ...
    def voltage_limits(self) -> tuple[float, float]: ...
    def reset(self, seed: Optional[int] = None) -> npt.NDArray[np.float32]: ...
    def step(self, action: npt.NDArray[np.float32]) -> tuple[npt.NDArray[np.float32], float, bool, dict]: ...
    def render_rgb(self, width: int = 400, height: int = 240) -> npt.NDArray[np.uint8]: ...
    def copy(self) -> "NativeEnv": ...
    def course(self) -> Optional[Tuple[List[Tuple[float, float]], float, float, float, float]]: ...
    def get_state(self) -> bytes: ...
    def set_state(self, state: bytes) -> npt.NDArray[np.float32]: ...
    def rollouts(
        self, state: bytes, actions: npt.NDArray[np.float32]
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.uintp]]: ...

@final
class NativeVecEnv:
    """N Rust environments of one task stepped in parallel."""

    def __new__(
        cls,
        task: str,
        options_json: str,
        num_envs: int,
        autoreset_mode: str = "NextStep",
        max_episode_steps: Optional[int] = None,
        num_threads: Optional[int] = None,
    ) -> "NativeVecEnv": ...
    @property
    def num_envs(self) -> int: ...
    def observation_space(self) -> tuple[list[float], list[float], list[str]]: ...
    def observation_layout_json(self) -> str: ...
    def action_len(self) -> int: ...
    def reset(
        self, seeds: Optional[list[Optional[int]]] = None, mask: Optional[list[bool]] = None
    ) -> npt.NDArray[np.float32]: ...
    def step(
        self, actions: npt.NDArray[np.float32]
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        Optional[npt.NDArray[np.bool_]],
        Optional[npt.NDArray[np.float32]],
    ]: ...
    def last_outcomes(self) -> dict[str, np.ndarray]: ...
    def render_rgb(self, index: int, width: int = 400, height: int = 240) -> npt.NDArray[np.uint8]: ...
    def get_state(self, index: int) -> bytes: ...
    def set_state(self, index: int, state: bytes) -> npt.NDArray[np.float32]: ...

@final
class Model:
    """Batched queries of the robot's shape model (solved in parallel).

    ``voltages`` is any array-like of numbers in volts (numpy arrays of any integer or float
    dtype, nested lists): shape ``(m, n)`` for m voltage sets of the n actuators, or ``(n,)``
    for one set (m = 1). Heights and lengths are in metres.
    """

    def __new__(cls, robot: Optional[str] = None) -> "Model": ...
    @property
    def actuator_count(self) -> int: ...
    @property
    def length_m(self) -> float: ...
    @property
    def thickness_m(self) -> float: ...
    @property
    def voltage_limits(self) -> tuple[float, float]: ...
    def peak_heights(self, voltages: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The peak height (m) of each voltage set: shape ``(m,)``."""
    def profiles(self, voltages: npt.ArrayLike, samples: int = 21, along: str = "s") -> npt.NDArray[np.float64]:
        """Heights (m) at ``samples`` points along arc length (``along="s"``) or x: ``(m, samples)``."""
    def shape_json(self, voltages: npt.ArrayLike) -> str:
        """``inchworm shape --json`` of one voltage set ``(n,)``."""

@final
class TargetShapeController:
    """The target-shape controller (see ``inchworm.control.TargetShapeController``)."""

    def __new__(cls, method: str, options_json: str) -> "TargetShapeController": ...
    def solve(
        self, x_m: npt.NDArray[np.float64], y_m: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], float, int, float]: ...
    def calibrate(
        self,
        volts: Optional[npt.NDArray[np.float64]] = None,
        xs: Optional[list[list[float]]] = None,
        ys: Optional[list[list[float]]] = None,
        bins: int = 25,
    ) -> None: ...

@final
class RoofController:
    """The roof planner as a policy and a safety shield (see ``inchworm.control.RoofController``)."""

    def __new__(cls, method: str, options_json: str) -> "RoofController": ...
    @property
    def observation_len(self) -> int: ...
    @property
    def interventions(self) -> int: ...
    def act(self, obs: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]: ...
    def shield(
        self, obs: npt.NDArray[np.float32], actions: npt.NDArray[np.float32]
    ) -> tuple[npt.NDArray[np.float32], list[bool]]: ...
    def reset(self, index: Optional[int] = None) -> None: ...
    def last_plan(self, index: int) -> Optional[tuple[list[float], float, Optional[float], float, int, float]]: ...

@final
class NativeReplaySession:
    """A ``RoofCrawl`` session on a robot behind the interlocks and the log (see ``inchworm.hardware``)."""

    def __new__(
        cls,
        options_json: str,
        twin_json: str,
        log_path: str,
        slew_v_per_s: float = 5000.0,
        frame_source: Optional[object] = None,
        model_effects: Sequence[str] = ...,
    ) -> "NativeReplaySession": ...
    @staticmethod
    def on_robot(
        options_json: str,
        robot: str,
        log_path: str,
        slew_v_per_s: float = 5000.0,
        model_effects: Sequence[str] = ...,
    ) -> "NativeReplaySession": ...
    def reset(self, seed: int = 0) -> npt.NDArray[np.float32]: ...
    def step(self, action: npt.NDArray[np.float32]) -> tuple[npt.NDArray[np.float32], float, bool, dict]: ...
    def interventions(self) -> dict[str, int]: ...
    def log_records(self) -> int: ...
    def close(self) -> None: ...

def render_camera_frame(
    underside_m: npt.NDArray[np.float64],
    thickness_m: float,
    roof_m: Optional[npt.NDArray[np.float64]] = None,
    setup_json: str = "{}",
) -> npt.NDArray[np.uint8]:
    """The bench camera's frame ``(H, W, 3)`` of the strip, floor, roof and marks (see ``inchworm.vision``)."""

def camera_setup_json(setup_json: str = "{}") -> str:
    """The camera setup with every default filled in, as JSON."""

def diagnose_json(
    train: str,
    *,
    test: Optional[str] = None,
    robot: Optional[str] = None,
    add: Sequence[str] = ...,
    effects: Optional[Sequence[str]] = None,
    extra: Sequence[object] = ...,
    report: Optional[str] = None,
) -> str:
    """The diagnosis of the measurement file ``train`` as JSON (see ``inchworm.diagnostics.diagnose``)."""

def synthesize(
    out: str,
    *,
    effects: Sequence[str] = ...,
    noise_mm: float = 0.3,
    shots: int = 60,
    points: int = 100,
    seed: int = 7,
    robot: Optional[str] = None,
    extra: Sequence[object] = ...,
) -> tuple[str, str]:
    """Writes synthetic ``train.csv`` and ``test.csv`` into ``out``; returns their paths."""

def library_json() -> str:
    """The effect library as JSON."""

def predict(
    path: str, effects: Sequence[str] = ..., robot: Optional[str] = None
) -> tuple[
    npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.uintp]
]:
    """``(x, y_measured, y_model, shot)`` of every point of a measurement file (m)."""

def forward_gait_states(voltages: list[float]) -> list[list[float]]: ...
def tallest_arch_voltages_of(actuators: int, limits: tuple[float, float]) -> list[float]: ...
