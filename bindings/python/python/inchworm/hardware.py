"""Replaying policies on a robot (the hardware twin, a Zenoh rig, a recorded session), behind
the safety interlocks, logged.

``replay(policy, robot, course=...)`` runs a stable-baselines3 policy (anything with
``predict(obs, deterministic=True) -> (action, state)``, or a plain callable ``obs -> action``)
on ``RoofCrawl`` over ``robot``, one gait cycle per step. ``robot`` is the twin
(``SimulatedRobot``), ``"zenoh:<id>[@ENDPOINT]"`` — a rig speaking the rig protocol, reached
through the ``inchworm-robot-zenoh`` helper process found on ``PATH`` (``cargo build -p
inchworm-rig``; this package links no Zenoh), exactly as ``inchworm replay --robot zenoh:`` —
or ``"file:LOG.mcap"``, a recorded session played back. The observation is built by the
environment's own Rust code from the robot's measured frames, so the policy sees on the robot
what it saw in training; pass the training ``VecNormalize`` (loaded with
``VecNormalize.load(path, venv)``) as ``vec_normalize`` and its observation normalisation is
applied (``training`` and ``norm_reward`` are switched off)::

    from stable_baselines3 import PPO
    from inchworm.hardware import SimulatedRobot, replay

    model = PPO.load("ppo_roofcrawl.zip")
    result = replay(model, SimulatedRobot(camera_noise_mm=0.1, seed=1), course="paper_step",
                    steps=200, log="session.mcap")
    print(result.distance_cm, result.interventions)

Every command, frame, intervention and fault goes to the MCAP log as it happens
(``inchworm log2csv session.mcap --out DIR`` makes measurements of it for ``inchworm diagnose``).
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Optional, Sequence

import numpy as np

from inchworm._native import NativeReplaySession
from inchworm._options import options_json

__all__ = ["SimulatedRobot", "ReplayResult", "replay"]


@dataclass
class SimulatedRobot:
    """The hardware twin: the crawl simulator with what a rig adds.

    ``effects`` are hidden physical effects (``"hysteresis:width_v=250,weight=0.15"``, any of
    the library, history and clock effects included); the camera has noise per point and on the
    position (mm), latency (ms), dropped and late frames (shares); ``converter_slew_v_per_s``
    limits how fast the converters follow; ``stuck_after`` makes the DAQ stop acknowledging
    after that many samples. All off: the twin equals the simulator.

    ``frame_source`` replaces the camera's direct sampling of the shape (and its noise) by a
    camera of Python's: a callable ``(underside_m, thickness_m, t_s) -> (back_x_m, points_m)``
    given the true world underside ``(n, 2)`` of each frame and returning the measured back end
    and body-frame underside ``(k, 2)``; ``inchworm.vision.RenderedCamera`` renders the frame
    and runs the vision pipeline on it, so a replay runs on vision output.
    """

    seed: int = 0
    effects: Sequence[str] = field(default_factory=list)
    camera_noise_mm: float = 0.0
    position_noise_mm: float = 0.0
    latency_ms: float = 0.0
    drop_frames: float = 0.0
    late_frames: float = 0.0
    converter_slew_v_per_s: Optional[float] = None
    stuck_after: Optional[int] = None
    frame_source: Optional[Callable[[np.ndarray, float, float], Any]] = None

    def to_json(self) -> str:
        """The settings as the Rust core reads them (all but ``frame_source``)."""
        d = asdict(self)
        d.pop("frame_source")
        d["effects"] = list(self.effects)
        return json.dumps({k: v for k, v in d.items() if v is not None})


@dataclass
class ReplayResult:
    """What a replay did: per step observations (the first is the reset's), actions, rewards
    and infos, and the totals."""

    observations: list
    actions: list
    rewards: list
    infos: list
    distance_cm: float
    collisions: int
    interventions: dict
    log: str
    log_records: int


def _policy_function(policy: Any) -> Callable[[np.ndarray], np.ndarray]:
    if hasattr(policy, "predict"):
        return lambda obs: policy.predict(obs, deterministic=True)[0]
    if callable(policy):
        return policy
    raise TypeError(f"policy must have predict(obs, deterministic=True) or be callable, got {type(policy).__name__}")


def _session(robot: Any, options: str, log: str, slew_v_per_s: float, model_effects: list) -> NativeReplaySession:
    """The native session on ``robot`` (the twin, or a robot spec)."""
    if isinstance(robot, SimulatedRobot):
        return NativeReplaySession(options, robot.to_json(), log, slew_v_per_s, robot.frame_source, model_effects)
    if isinstance(robot, str):
        return NativeReplaySession.on_robot(options, robot, log, slew_v_per_s, model_effects)
    raise TypeError(
        "robot must be an inchworm.hardware.SimulatedRobot or a robot spec 'zenoh:<id>[@ENDPOINT]' or "
        f"'file:LOG.mcap', got {type(robot).__name__}"
    )


def replay(
    policy: Any,
    robot: Any,
    course: str = "paper_step",
    steps: int = 100,
    seed: int = 0,
    log: Optional[str] = None,
    vec_normalize: Any = None,
    slew_v_per_s: float = 5000.0,
    progress: bool = False,
    model_effects: Sequence[str] = (),
    **env_options: Any,
) -> ReplayResult:
    """Runs ``policy`` on ``RoofCrawl`` over ``robot`` for up to ``steps`` gait cycles.

    ``env_options`` are the environment's options as in training (``action_mode``,
    ``roof_samples``, ...). Stops early when the episode ends (a collision or the course's
    finish). ``log`` is the MCAP file to write (a temporary file if None). ``model_effects``
    (``"name:param=value"``, e.g. what ``inchworm diagnose`` named) join the model of the
    interlocks' shield. Raises what the robot raises: ``RuntimeError`` for a tripped interlock
    (a stuck DAQ, a rig that died: the fault is latched and the robot sent to 0 V),
    ``ValueError`` for a non-finite action or a bad robot spec, ``ConnectionError`` or
    ``TimeoutError`` for a rig that cannot be reached, ``NotImplementedError`` without the
    ``inchworm-robot-zenoh`` helper.
    """
    act = _policy_function(policy)
    if vec_normalize is not None:
        vec_normalize.training = False
        vec_normalize.norm_reward = False
    if log is None:
        log = os.path.join(tempfile.mkdtemp(prefix="inchworm-replay-"), "session.mcap")
    options = options_json(dict(env_options, course=course))
    session = _session(robot, options, str(log), slew_v_per_s, list(model_effects))
    obs = session.reset(seed)
    result = ReplayResult([obs], [], [], [], 0.0, 0, {}, str(log), 0)
    try:
        for step in range(steps):
            seen = vec_normalize.normalize_obs(obs[None, :])[0] if vec_normalize is not None else obs
            action = np.asarray(act(seen), dtype=np.float32).reshape(-1)
            obs, reward, terminated, info = session.step(action)
            result.observations.append(obs)
            result.actions.append(action)
            result.rewards.append(reward)
            result.infos.append(info)
            result.distance_cm += info.get("displacement_cm", 0.0)
            result.collisions += int(info["collided"])
            if progress:
                print(
                    f"cycle {step + 1:4d}  {info.get('displacement_cm', 0.0):+.3f} cm"
                    f"  clearance {info.get('clearance_cm', float('nan')):.3f} cm"
                    f"  interventions {info['interventions']}",
                    flush=True,
                )
            if terminated:
                break
    finally:
        result.interventions = dict(session.interventions())
        result.log_records = session.log_records()
        session.close()
    return result
