"""``inchworm.hardware.replay`` on a Zenoh rig, across real process boundaries: the extension
(which links no Zenoh) starts the ``inchworm-robot-zenoh`` helper, which drives an
``inchworm-rig-sim`` process — three processes, as for ``inchworm replay --robot zenoh:``.
Replay over the rig equals replay on the in-process twin; a rig killed with SIGKILL mid-replay
stops it with a latched, logged fault within a bounded time; a missing rig, a bad spec and a
missing helper are clear errors.

The rig's binaries are taken from ``INCHWORM_RIG_BIN_DIR`` (``bindings/zenoh/ci.sh`` sets it to
its zenoh-ci build, with ``INCHWORM_RIG_REQUIRED=1``, which turns the skips into failures);
without it these tests skip."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from inchworm.hardware import SimulatedRobot, replay
from test_hardware import obs_policy
from test_remote_support import free_port, read_line

#: Seconds a dead rig may take to stop a replay: the liveliness token's loss ends the helper's
#: wait at once; its ack (3 s) and frame (2 s) timeouts bound a rig that hangs instead.
DEAD_RIG_BOUND_S = 6.0


@pytest.fixture
def rig_bin(monkeypatch) -> Path:
    """The directory of the rig's binaries, put first on ``PATH`` (where the helper is found)."""
    where = os.environ.get("INCHWORM_RIG_BIN_DIR")
    missing = [n for n in ("inchworm-rig-sim", "inchworm-robot-zenoh") if not where or not (Path(where) / n).is_file()]
    if missing:
        reason = f"{', '.join(missing)} not in INCHWORM_RIG_BIN_DIR={where!r} (bindings/zenoh/ci.sh builds them)"
        if os.environ.get("INCHWORM_RIG_REQUIRED") == "1":
            pytest.fail(f"rig tests required but {reason}")
        pytest.skip(reason)
    monkeypatch.setenv("PATH", f"{where}{os.pathsep}{os.environ.get('PATH', '')}")
    monkeypatch.delenv("INCHWORM_CONNECT", raising=False)
    return Path(where)


class Rig:
    """An ``inchworm-rig-sim`` process on a free loopback port (killed by ``kill``)."""

    def __init__(self, bin_dir: Path, rig_id: str, *extra: str) -> None:
        self.id = rig_id
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        cmd = [str(bin_dir / "inchworm-rig-sim"), "--listen", self.endpoint, "--id", rig_id, *extra]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        ready = read_line(self.proc, 60.0)
        if ready != f"ready {self.endpoint}":
            self.kill()
            raise RuntimeError(f"inchworm-rig-sim did not start: {ready!r}")

    @property
    def spec(self) -> str:
        return f"zenoh:{self.id}@{self.endpoint}"

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(timeout=20)


def crawling_policy(obs):
    """Forward gaits of ~75 % of the tallest arch that change with what the policy sees."""
    return np.clip(0.75 + 0.05 * np.tanh(obs[:5]), -1.0, 1.0).astype(np.float32)


def test_replay_on_a_zenoh_rig_equals_replay_on_the_in_process_twin(rig_bin, tmp_path):
    rig = Rig(rig_bin, "pybench")
    gaits = dict(course="paper_step", steps=8, action_mode="gait_fraction")
    try:
        remote = replay(crawling_policy, rig.spec, log=str(tmp_path / "rig.mcap"), **gaits)
    finally:
        rig.kill()
    local = replay(crawling_policy, SimulatedRobot(), log=str(tmp_path / "twin.mcap"), **gaits)
    assert len(remote.observations) == len(local.observations) == 9
    # The rig's frames cross as 64 resampled points (the plant boundary passes a profile), so
    # the observation's shape entries and the reward differ by round-off; motion is the twin's.
    for k, (r, l) in enumerate(zip(remote.observations, local.observations)):
        np.testing.assert_allclose(r, l, rtol=0, atol=1e-4, err_msg=f"observation {k}")
    for r, l in zip(remote.actions, local.actions):
        np.testing.assert_allclose(r, l, rtol=0, atol=1e-5)
    np.testing.assert_allclose(remote.rewards, local.rewards, rtol=0, atol=1e-5)
    assert remote.distance_cm == pytest.approx(local.distance_cm, abs=1e-6) and local.distance_cm > 0.5
    assert remote.collisions == local.collisions == 0
    assert remote.interventions == local.interventions
    assert remote.log_records > 8 * 5 * 8


def logged_faults(path: Path) -> list:
    """The fault interventions of a session log (plain MCAP, JSON messages)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        messages = [(c.topic, json.loads(m.data)) for _, c, m in make_reader(f).iter_messages()]
    return [m for topic, m in messages if topic.endswith("intervention") and m.get("kind") == "fault"]


def test_a_rig_killed_mid_replay_latches_a_fault_within_a_bounded_time(rig_bin, tmp_path):
    rig = Rig(rig_bin, "pydoomed")
    calls: list[int] = []
    killed_at: list[float] = []

    def policy(obs):
        calls.append(1)
        if len(calls) == 4:  # three cycles ran on the rig; the fourth's ramp finds it dead
            rig.kill()
            killed_at.append(time.monotonic())
        return obs_policy(obs)

    log = tmp_path / "doomed.mcap"
    with pytest.raises(RuntimeError, match="fault") as failure:
        replay(policy, rig.spec, steps=40, log=str(log))
    waited = time.monotonic() - killed_at[0]
    assert "rig pydoomed" in str(failure.value), failure.value
    assert waited < DEAD_RIG_BOUND_S, f"the dead rig stopped the replay after {waited:.2f} s"
    faults = logged_faults(log)
    assert len(faults) == 1 and "rig pydoomed" in faults[0]["detail"], faults
    print(f"the replay stopped {waited:.3f} s after the kill: {failure.value}")


def test_a_missing_rig_a_bad_spec_and_a_missing_helper_are_clear_errors(rig_bin, tmp_path, monkeypatch):
    nobody = f"zenoh:nobody@tcp/127.0.0.1:{free_port()}"
    with pytest.raises((ConnectionError, TimeoutError), match="rig nobody"):
        replay(obs_policy, nobody, steps=1, log=str(tmp_path / "a.mcap"))
    with pytest.raises(ValueError, match="zenoh:<id>"):
        replay(obs_policy, "zenoh:", steps=1, log=str(tmp_path / "b.mcap"))
    monkeypatch.setenv("PATH", "")
    with pytest.raises(NotImplementedError, match="inchworm-robot-zenoh.*PATH"):
        replay(obs_policy, "zenoh:bench", steps=1, log=str(tmp_path / "c.mcap"))
