"""The remote environments' cost, side by side in one run: batched step latency (p50, p99) and
env-steps/s in-process vs over Zenoh on loopback, with the Rust client and the Python client,
at N = 1, 16, 64, with repeated actions (in the open: no roof, no collision, the simulator
replays its remembered cycle, so the transport, not the physics, is measured) and with random
actions (on the task's default procedural courses); in the same run the bare Zenoh get/reply round trip with the step's own payload
sizes (the transport's floor), and 32 clients stepping at once. The rows of one N (floor,
in-process, remote, both action kinds) are measured interleaved: ten short bursts of each in
turn, so a change of the shared machine's load during the run touches them alike.

    python baselines/bench_remote.py                    # RoofCrawl, 8 sub-steps, 3 s per row
    python baselines/bench_remote.py --seconds 5 --markdown --json out/bench_remote.json

It starts ``inchworm-serve`` and a floor server (``inchworm-remote floor-serve``: a queryable that
answers every query with a reply of the asked size) on free loopback ports, runs the Rust
client's rows (``cargo bench -p inchworm-serve --bench remote``), then the Python client's, and
stops the servers. Release binaries are taken from ``INCHWORM_SERVE_BIN``'s directory or
``$CARGO_TARGET_DIR/release`` (``cargo build --release -p inchworm-serve`` builds them).

Derived columns: ``server / floor`` is what the remote path adds to the bare round trip,
(remote p50 − in-process p50 − floor p50) / floor p50, repeated actions, each client against
its own floor (goal ≤ 20 %); ``remote / in-process`` is the throughput ratio (goal ≥ 80 % at
N = 64, random actions); the last column is the server's own account of the group's steps
(its "group closed" log line): mean µs from the query's arrival to the step's start (decoding,
and for a step handed to the group's thread the hand-over), of the step, and of encoding and
sending the reply, and how many steps ran inline in the network callback.
``--inline-budget-ms 0`` makes the server hand every step to its group's thread (for comparison).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import socket
import subprocess
import re
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

import gymnasium as gym
import numpy as np

import inchworm

gym.register_envs(inchworm)
ROOT = Path(__file__).resolve().parents[1]
ARCH = np.array([1.0, 1.0, -1.0, 1.0, 1.0], dtype=np.float32)


def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=3.0, help="timed seconds per row (default 3)")
    p.add_argument("--ns", default="1,16,64", help="batch sizes (default 1,16,64)")
    p.add_argument("--substeps", type=int, default=8, help="RoofCrawl sub-steps per phase (default 8, the task's)")
    p.add_argument("--clients", type=int, default=32, help="concurrent clients of the crowd row (default 32; 0 skips it)")
    p.add_argument("--no-rust", action="store_true", help="skip the Rust client's rows")
    p.add_argument("--rust-bench", type=Path, help="a built Rust bench executable (default: cargo bench builds and runs it)")
    p.add_argument("--inline-budget-ms", type=float, help="the server's inline budget (default: the server's; 0: every step through the group's thread)")
    p.add_argument("--markdown", action="store_true", help="print a README-ready markdown table")
    p.add_argument("--json", type=Path, help="also write every row as JSON here")
    a = p.parse_args(argv)
    a.ns = [int(x) for x in a.ns.split(",")]
    if not a.seconds > 0 or not 1 <= a.substeps <= 64 or min(a.ns) < 1:
        p.error("--seconds must be positive, --substeps in 1..64, --ns positive")
    return a


def binaries() -> Path:
    """The directory of the release binaries."""
    if os.environ.get("INCHWORM_SERVE_BIN"):
        d = Path(os.environ["INCHWORM_SERVE_BIN"]).parent
    else:
        d = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release"
    for b in ("inchworm-serve", "inchworm-remote"):
        if not (d / b).is_file():
            sys.exit(f"bench_remote: {d / b} is missing: cargo build --release -p inchworm-serve")
    return d


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(cmd: list[str], log: Any = subprocess.DEVNULL) -> subprocess.Popen:
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=log, text=True)
    line = proc.stdout.readline()
    if not line.startswith("ready"):
        proc.kill()
        sys.exit(f"bench_remote: {shlex.join(cmd)} did not start ({line!r})")
    return proc


#: Bursts per probe in an interleaved run, and most calls in one burst.
ROUNDS, BURST_CALLS = 10, 2000


class Probe:
    """One measured operation of an interleaved run: ``step(k)`` and its latencies (s)."""

    def __init__(self, what: str, actions: str, step: Callable[[int], Any]) -> None:
        self.what, self.actions, self.step, self.lat, self.calls = what, actions, step, [], 0

    def burst(self, seconds: float, least: int, timed: bool) -> None:
        start_t, k = time.perf_counter(), 0
        while (time.perf_counter() - start_t < seconds or k < least) and k < BURST_CALLS:
            t = time.perf_counter()
            self.step(self.calls)
            if timed:
                self.lat.append(time.perf_counter() - t)
            self.calls += 1
            k += 1


def interleave(probes: Sequence[Probe], seconds: float) -> None:
    """Runs the probes in turn, ``ROUNDS`` short bursts each (``seconds`` per probe in all, after
    a warm-up of a fifth of that), so a change of the machine's load touches every row alike."""
    for p in probes:
        p.burst(seconds / 5, 5, False)
    for _ in range(ROUNDS):
        for p in probes:
            p.burst(seconds / ROUNDS, 3, True)


def row(what: str, n: int, actions: str, lat: list[float], client: str = "python") -> dict:
    lat = np.asarray(lat)
    return {"client": client, "what": what, "n": n, "actions": actions, "p50_ms": float(np.percentile(lat, 50) * 1e3), "p99_ms": float(np.percentile(lat, 99) * 1e3),
            "mean_ms": float(lat.mean() * 1e3), "env_steps_per_s": 0.0 if what == "floor" else float(n / lat.mean()), "samples": len(lat)}  # fmt: skip


def pools(n: int, seed: int = 0) -> dict[str, list[np.ndarray]]:
    rng = np.random.default_rng(seed)
    return {"repeat": [np.tile(ARCH, (n, 1))], "random": [rng.uniform(-1, 1, (n, 5)).astype(np.float32) for _ in range(64)]}


def course_options(a: argparse.Namespace, actions: str) -> dict:
    """Repeated actions in the open (no roof, no collision: the simulator replays the remembered
    cycle, so the transport is what is measured); random ones on the default courses."""
    return {"substeps": a.substeps, **({"course": "open"} if actions == "repeat" else {})}


def python_rows(a: argparse.Namespace, endpoint: str, server_id: str, floor_ep: str) -> list[dict]:
    import zenoh

    from inchworm import _wire
    from inchworm.remote import RemoteVectorEnv, zenoh_json

    rows = []
    floor = zenoh.open(zenoh.Config.from_json5(json.dumps(zenoh_json([floor_ep]))))
    time.sleep(0.5)
    obs_len = gym.make("inchworm/RoofCrawl-v0").observation_space.shape[0]
    for n in a.ns:
        req = len(_wire.request("step", 1, 1, 1, n, [_wire.section("actions", _wire.F32, (n, 5), bytes(20 * n))]))
        # The reply: header, obs (n, d) f32, rewards (n) f64, two bool (n) flags; 8-byte aligned.
        rep = 40 + 16 + 4 * n * obs_len + (-4 * n * obs_len % 8) + 8 + 8 * n + 2 * (8 + n + (-n % 8))
        q = floor.declare_querier(f"inchworm/floor/{rep}", consolidation=zenoh.ConsolidationMode.NONE)
        payload = bytes(req)
        probes = [Probe("floor", "-", lambda k: q.get(payload=payload).recv().ok.payload.to_bytes())]
        envs, groups = [], {}
        for name, pool in pools(n).items():
            opts = course_options(a, name)
            local = gym.make_vec("inchworm/RoofCrawl-v0", num_envs=n, vectorization_mode="vector_entry_point", **opts)
            far = RemoteVectorEnv(endpoint, "RoofCrawl", n, server=server_id, **opts)
            groups[name] = far._native.group_id
            for what, env in (("in-process", local), ("remote", far)):
                env.reset(seed=0)
                probes.append(Probe(what, name, lambda k, env=env, pool=pool: env.step(pool[k % len(pool)])))
            envs += [local, far]
        interleave(probes, a.seconds)
        for p in probes:
            extra = {"request_bytes": req, "reply_bytes": rep} if p.what == "floor" else {"group": groups[p.actions]} if p.what == "remote" else {}
            rows.append({**row(p.what, n, p.actions, p.lat), **extra})
        q.undeclare()
        for env in envs:
            env.close()
    floor.close()
    return rows


def crowd_row(a: argparse.Namespace, endpoint: str, server_id: str) -> dict:
    """``--clients`` Python clients (threads, one session each) stepping N = 1 at once."""
    from inchworm.remote import RemoteVectorEnv

    envs = [RemoteVectorEnv(endpoint, "RoofCrawl", 1, server=server_id, **course_options(a, "repeat")) for _ in range(a.clients)]
    counts, errors, stop = [0] * len(envs), [], threading.Event()
    barrier = threading.Barrier(len(envs) + 1)

    def run(i: int) -> None:
        env = envs[i]
        env.reset(seed=i)
        barrier.wait()
        while not stop.is_set():
            try:
                env.step(np.tile(ARCH, (1, 1)))
                counts[i] += 1
            except Exception as e:  # noqa: BLE001 - every failure is counted as a lost request
                errors.append(repr(e))
    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(envs))]
    for t in threads:
        t.start()
    barrier.wait()
    t0 = time.perf_counter()
    time.sleep(a.seconds)
    stop.set()
    for t in threads:
        t.join()
    elapsed = time.perf_counter() - t0
    for e in envs:
        e.close()
    return {"client": "python", "what": f"{a.clients} clients", "n": 1, "actions": "repeat", "env_steps_per_s": sum(counts) / elapsed,
            "p50_ms": float("nan"), "p99_ms": float("nan"), "steps": sum(counts), "lost": len(errors), "min_steps_per_client": min(counts)}  # fmt: skip


def rust_rows(a: argparse.Namespace, endpoint: str, server_id: str, floor_ep: str) -> list[dict]:
    args = ["--server", endpoint, "--server-id", server_id, "--floor", floor_ep, "--ns", ",".join(map(str, a.ns)), "--seconds", str(a.seconds), "--substeps", str(a.substeps)]
    cmd = [str(a.rust_bench), *args] if a.rust_bench else ["cargo", "bench", "--quiet", "-p", "inchworm-serve", "--bench", "remote", "--", *args]
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"bench_remote: {shlex.join(cmd)} failed:\n{out.stderr[-2000:]}")
    return [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]


GROUP_CLOSED = re.compile(r"group closed group=(\d+) .*steps=(\d+) inline=(\d+) wait_us=([\d.]+) run_us=([\d.]+) reply_us=([\d.]+)")


def server_times(log: str) -> dict[int, dict]:
    """The server's own account of each group's steps (its "group closed" log lines): steps,
    how many ran inline, and the mean µs from the query's arrival to the step's start (wait),
    of the step (run) and of encoding and sending the reply (reply)."""
    out = {}
    for m in GROUP_CLOSED.finditer(log):
        group, steps, inline = (int(x) for x in m.group(1, 2, 3))
        out[group] = {"server_steps": steps, "server_inline": inline, **{k: float(v) for k, v in zip(("server_wait_us", "server_run_us", "server_reply_us"), m.group(4, 5, 6))}}
    return out


def table(rows: list[dict], markdown: bool) -> str:
    head = ["client", "N", "actions", "what", "p50 ms", "p99 ms", "env-steps/s", "server / floor", "remote / in-process", "server µs wait / run / reply (inline)"]
    get = {(r["client"], r["n"], r["actions"], r["what"]): r for r in rows}
    lines = []
    for r in rows:
        extra = ["", "", ""]
        if "server_steps" in r:
            extra[2] = f"{r['server_wait_us']:.0f} / {r['server_run_us']:.0f} / {r['server_reply_us']:.0f} ({r['server_inline']:,} of {r['server_steps']:,})"
        if r["what"] == "remote":
            inproc, floor = get.get((r["client"], r["n"], r["actions"], "in-process")), get.get((r["client"], r["n"], "-", "floor"))
            if inproc and floor and r["actions"] == "repeat":
                extra[0] = f"{(r['p50_ms'] - inproc['p50_ms'] - floor['p50_ms']) / floor['p50_ms']:+.0%}"
            if inproc:
                extra[1] = f"{r['env_steps_per_s'] / inproc['env_steps_per_s']:.0%}"
        what = r["what"] + (f" (lost {r['lost']} of {r['steps']})" if "lost" in r else "")
        rate = f"{r['env_steps_per_s']:,.0f}" if r["env_steps_per_s"] else ""
        p50 = "" if r["p50_ms"] != r["p50_ms"] else f"{r['p50_ms']:.3f}"
        p99 = "" if r["p99_ms"] != r["p99_ms"] else f"{r['p99_ms']:.3f}"
        lines.append([r["client"], str(r["n"]), r["actions"], what, p50, p99, rate, *extra])
    if markdown:
        return "\n".join(["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + ["| " + " | ".join(l) + " |" for l in lines])
    widths = [max(len(x) for x in col) for col in zip(head, *lines)]
    return "\n".join("  ".join(x.rjust(w) for x, w in zip(l, widths)) for l in [head, *lines])


def main(argv: Optional[Sequence[str]] = None) -> int:
    a = parse_args(argv)
    d = binaries()
    load0 = os.getloadavg()[0]
    endpoint, floor_ep, sid = f"tcp/127.0.0.1:{free_port()}", f"tcp/127.0.0.1:{free_port()}", "bench"
    budget = [] if a.inline_budget_ms is None else ["--inline-budget-ms", str(a.inline_budget_ms)]
    log = tempfile.TemporaryFile("w+")
    server = start([str(d / "inchworm-serve"), "--listen", endpoint, "--id", sid, "--max-groups-per-client", "64", "--max-envs", "4096", *budget], log)
    floor = start([str(d / "inchworm-remote"), "--listen", floor_ep, "floor-serve"])
    try:
        rows = [] if a.no_rust else rust_rows(a, endpoint, sid, floor_ep)
        rows += python_rows(a, endpoint, sid, floor_ep)
        if a.clients:
            rows.append(crowd_row(a, endpoint, sid))
    finally:
        for p in (server, floor):
            p.terminate()
            p.wait()
    log.seek(0)
    times = server_times(log.read())
    for r in rows:
        r.update(times.get(r.get("group", 0), {}))
    load = os.getloadavg()[0]
    print(f"# bench_remote.py {shlex.join(sys.argv[1:])}: RoofCrawl, {a.substeps} sub-steps, {os.cpu_count()} cores, loopback, rows of one N interleaved; load average {load0:.1f} -> {load:.1f}")
    print(table(rows, a.markdown))
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
