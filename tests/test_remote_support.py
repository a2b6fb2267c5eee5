"""Support of the remote-environment tests (no tests here): find the ``inchworm-serve`` binary, start
servers on free loopback ports, and skip (with the reason) where the server or the Zenoh
client is not available — unless ``INCHWORM_REMOTE_REQUIRED=1`` (``bindings/zenoh/ci.sh``
sets it), which turns the skips into failures."""

from __future__ import annotations

import os
import socket
import subprocess
import threading
import time
from pathlib import Path
from typing import Optional

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _unavailable(reason: str):
    if os.environ.get("INCHWORM_REMOTE_REQUIRED") == "1":
        pytest.fail(f"remote tests required but {reason}")
    pytest.skip(reason)


def require_zenoh():
    """The ``zenoh`` module, or a skip."""
    try:
        import zenoh  # noqa: F401
    except ImportError:
        _unavailable("eclipse-zenoh is not installed (pip install -r requirements-dev.txt)")
    return zenoh


def serve_binary() -> str:
    """The server binary: ``INCHWORM_SERVE_BIN``, or the newest one in a target directory."""
    explicit = os.environ.get("INCHWORM_SERVE_BIN")
    if explicit:
        if not os.access(explicit, os.X_OK):
            _unavailable(f"INCHWORM_SERVE_BIN={explicit} is not an executable")
        return explicit
    dirs = [os.environ.get("CARGO_TARGET_DIR"), str(ROOT / "target")]
    found = [p for d in dirs if d for p in (Path(d) / "debug" / "inchworm-serve", Path(d) / "release" / "inchworm-serve") if p.is_file()]
    if not found:
        _unavailable("inchworm-serve is not built (bindings/zenoh/ci.sh builds it and runs these tests)")
    return str(max(found, key=lambda p: p.stat().st_mtime))


def free_port() -> int:
    """A loopback TCP port nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """An ``inchworm-serve`` process (stopped by ``stop``), its endpoint and id."""

    def __init__(self, server_id: str, endpoint: Optional[str] = None, extra: tuple = (), netns: Optional[str] = None, listen: bool = True, wait: float = 60.0) -> None:
        self.id = server_id
        self.endpoint = endpoint or f"tcp/127.0.0.1:{free_port()}"
        cmd = [serve_binary(), "--id", server_id, *extra]
        if listen:
            cmd += ["--listen", self.endpoint]
        if netns:
            cmd = ["ip", "netns", "exec", netns, *cmd]
        env = {k: v for k, v in os.environ.items() if not k.startswith("INCHWORM_")}
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
        self.ready = read_line(self.proc, wait)
        if not self.ready.startswith("ready "):
            self.stop()
            raise RuntimeError(f"inchworm-serve did not start: {self.ready!r}")

    def stop(self, sig: Optional[int] = None) -> Optional[int]:
        """Stops the process (SIGKILL unless ``sig``); returns its exit code."""
        if self.proc.poll() is None:
            if sig is None:
                self.proc.kill()
            else:
                self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait()


def read_line(proc: subprocess.Popen, timeout: float) -> str:
    """One line of ``proc``'s stdout within ``timeout`` seconds ('' on timeout or exit)."""
    out: list[str] = []
    t = threading.Thread(target=lambda: out.append(proc.stdout.readline()), daemon=True)
    t.start()
    t.join(timeout)
    return out[0].strip() if out else ""


def wait_until(predicate, timeout: float, what: str, period: float = 0.1) -> float:
    """Waits until ``predicate()`` is true; returns the seconds it took (fails after ``timeout``)."""
    start = time.monotonic()
    while not predicate():
        if time.monotonic() - start > timeout:
            pytest.fail(f"{what}: not within {timeout} s")
        time.sleep(period)
    return time.monotonic() - start
