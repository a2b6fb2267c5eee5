"""The DAQ bridge example in dry-run against real rig traffic: the core CLI's replay drives it
through inchworm-robot-zenoh (four processes). Run by bindings/zenoh/ci.sh, which sets
INCHWORM_CLI_BIN to the `inchworm` binary built beside the helper."""

import os
import socket
import subprocess
import sys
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
    writes = [line.split() for line in out.splitlines() if line.startswith("ao ")]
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
