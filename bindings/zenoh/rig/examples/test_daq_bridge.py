"""The DAQ bridge example in dry-run against real rig traffic: the core CLI's replay drives it
through inchworm-robot-zenoh (four processes). Run by bindings/zenoh/ci.sh, which sets
INCHWORM_CLI_BIN to the `inchworm` binary built beside the helper."""

import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

BRIDGE = Path(__file__).with_name("daq_bridge.py")
GAIN = 200.0


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def cli():
    path = os.environ.get("INCHWORM_CLI_BIN")
    if not path:
        pytest.fail("INCHWORM_CLI_BIN must name the inchworm binary (bindings/zenoh/ci.sh sets it)")
    return path


def test_the_dry_run_bridge_writes_every_ramp_sample_scaled_to_the_gain(cli, tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    bridge = subprocess.Popen(
        [sys.executable, str(BRIDGE), "--id", "dry", "--listen", endpoint, "--gain", str(GAIN), "--dry-run"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )
    try:
        assert bridge.stdout.readline().strip() == f"ready {endpoint}"
        replay = subprocess.run(
            [cli, "replay", "--robot", f"zenoh:dry@{endpoint}", "--cycles", "2", "--log", str(tmp_path / "s.mcap")],
            capture_output=True, text=True, timeout=120,
        )
        assert replay.returncode == 0, replay.stderr
        assert "replayed 2 cycles" in replay.stdout
    finally:
        bridge.stdin.close()  # the bridge stops when its input closes
        out = bridge.stdout.read()
        bridge.wait(timeout=30)
    # Commands' writes (a replay that ends at non-zero voltages is followed by the safe stop's).
    writes = [line.split() for line in out.splitlines() if line.startswith("ao ") and not line.startswith("ao safe")]
    by_command = {}
    for _, seq, k, *volts in writes:
        by_command.setdefault(int(seq), []).append((int(k), [float(v) for v in volts]))
    commands = sorted(c for c in by_command if c > 0)
    assert len(commands) >= 8, f"two gait cycles of ramps: {commands}"
    previous = by_command[0][-1][1]  # the reset's write: 0 V
    for c in commands:
        samples = by_command[c]
        n = len(samples)
        assert [k for k, _ in samples] == list(range(1, n + 1))
        end = samples[-1][1]
        for k, volts in samples:
            expected = [p + k / n * (e - p) for p, e in zip(previous, end)]
            assert volts == pytest.approx(expected, abs=2e-6), f"command {c} sample {k}"
            assert all(abs(v) <= 10.0 for v in volts)
        previous = end
    # The planner's tallest arch, 900 V, reaches the DAQ as 900 / gain volts.
    assert max(max(v) for s in by_command.values() for _, v in s) == pytest.approx(900.0 / GAIN, abs=1e-6)



def test_the_dry_run_bridge_ramps_to_0_v_when_the_replay_is_killed(cli, tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    bridge = subprocess.Popen(
        [sys.executable, str(BRIDGE), "--id", "orphan", "--listen", endpoint, "--gain", str(GAIN), "--dry-run",
         "--controller-timeout-s", "10"],  # long: the loss of the token, not the silence, must stop it
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )
    lines = queue.Queue()
    replay = None
    try:
        assert bridge.stdout.readline().strip() == f"ready {endpoint}"
        threading.Thread(target=lambda: [lines.put(line) for line in bridge.stdout], daemon=True).start()
        replay = subprocess.Popen(
            [cli, "replay", "--robot", f"zenoh:orphan@{endpoint}", "--cycles", "400", "--log", str(tmp_path / "s.mcap")],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        held = [0.0] * 5
        for _ in range(50):  # freeze the replay until the bridge holds non-zero outputs
            time.sleep(0.3)
            replay.send_signal(signal.SIGSTOP)
            time.sleep(0.3)
            while not lines.empty():
                line = lines.get()
                if line.startswith("ao "):
                    held = [float(v) for v in line.split()[3:]]
            if any(v != 0.0 for v in held):
                break
            replay.send_signal(signal.SIGCONT)
        assert any(v != 0.0 for v in held), "the replay drove the outputs"
        replay.kill()  # SIGKILL of the CLI: its helper sees its pipe close and leaves
        replay.wait(timeout=30)
        safe, fault = [], None
        while fault is None:
            line = lines.get(timeout=20)
            if line.startswith("ao safe"):
                safe.append([float(v) for v in line.split()[3:]])
            elif line.startswith("fault"):
                fault = line
    finally:
        if replay and replay.poll() is None:
            replay.kill()
        bridge.stdin.close()
        bridge.wait(timeout=30)
    assert "controller.liveliness" in fault and "to 0 V" in fault, fault
    assert safe and safe[-1] == [0.0] * 5, safe
    # From the held outputs down, each write at most the slew (5000 V/s over a 20 Hz period) apart.
    step = 5000.0 / 20.0 / GAIN
    for before, after in zip([held] + safe, safe):
        assert all(abs(a) <= abs(b) + 1e-9 and abs(a - b) <= step + 1e-6 for a, b in zip(after, before)), (before, after)
