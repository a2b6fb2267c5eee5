"""Scale-out across hosts (NEEDS ROOT: network namespaces): two ``inchworm-serve`` processes,
each on its own test host (a network namespace with its own address), reach a Zenoh router on
a third, linked by veth pairs; a client on a fourth fans one batch of environments out over both
servers through the router, and its rollout equals the in-process one bit for bit.

Every packet stays inside the namespaces this test makes (10.231.0.0/16 exists only there);
it skips, with the reason, where namespaces cannot be made (not root, no ``ip``, a container
without CAP_SYS_ADMIN)."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from test_remote_support import Server, read_line, require_zenoh, serve_binary

HOSTS = ("router", "rig1", "rig2", "trainer")
# (namespace a, namespace b, subnet): one veth pair per link to the router.
LINKS = (("router", "rig1", "10.231.1"), ("router", "rig2", "10.231.2"), ("router", "trainer", "10.231.3"))
ROUTER = "tcp/10.231.3.1:7447"


def _run(*cmd: str) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True)


def _namespaces_unavailable() -> str:
    if os.geteuid() != 0:
        return "needs root to make network namespaces"
    if shutil.which("ip") is None:
        return "needs the ip command (iproute2)"
    probe = f"iwprobe{os.getpid()}"
    made = _run("ip", "netns", "add", probe)
    _run("ip", "netns", "del", probe)
    return "" if made.returncode == 0 else f"cannot make network namespaces: {made.stderr.strip()}"


class Namespaces:
    """Namespaces ``iw<pid><host>`` linked to the router's by veth pairs."""

    def __init__(self) -> None:
        self.tag = f"iw{os.getpid() % 100000}"
        self.made: list[str] = []
        for host in HOSTS:
            self._ip("netns", "add", self.ns(host))
            self.made.append(self.ns(host))
            self._ip("-n", self.ns(host), "link", "set", "lo", "up")
        for k, (a, b, net) in enumerate(LINKS):
            ea, eb = f"{self.tag}a{k}", f"{self.tag}b{k}"
            self._ip("link", "add", ea, "netns", self.ns(a), "type", "veth", "peer", "name", eb, "netns", self.ns(b))
            for ns, dev, host in ((self.ns(a), ea, 1), (self.ns(b), eb, 2)):
                self._ip("-n", ns, "addr", "add", f"{net}.{host}/24", "dev", dev)
                self._ip("-n", ns, "link", "set", dev, "up")

    def ns(self, host: str) -> str:
        return f"{self.tag}{host}"

    def _ip(self, *args: str) -> None:
        r = _run("ip", *args)
        if r.returncode != 0:
            raise RuntimeError(f"ip {' '.join(args)}: {r.stderr.strip()}")

    def remove(self) -> None:
        for ns in self.made:
            _run("ip", "netns", "del", ns)


def rollout_digest(env) -> str:
    """SHA-256 of a seeded SameStep rollout of 6 RoofCrawl environments (obs, rewards, flags)."""
    h = hashlib.sha256(env.reset(seed=7)[0].tobytes())
    rng = np.random.default_rng(3)
    for _ in range(20):
        obs, rew, term, trunc, _ = env.step((0.8 * rng.uniform(-1, 1, (6, 5))).astype(np.float32))
        for x in (obs, rew, term, trunc):
            h.update(x.tobytes())
    return h.hexdigest()


ENV_OPTIONS = dict(max_episode_steps=5, substeps=2, autoreset_mode="SameStep")

# The trainer, run inside its namespace: the same rollout over the two servers.
_CLIENT = f"""
import json, sys
sys.path.insert(0, {str(os.path.dirname(os.path.abspath(__file__)))!r})
from test_remote_scaleout import ENV_OPTIONS, rollout_digest
from inchworm.remote import RemoteVectorEnv
env = RemoteVectorEnv(sys.argv[1], "RoofCrawl", 6, servers=["rig-1", "rig-2"], network={{"mode": "client"}}, timeout=30.0, **ENV_OPTIONS)
digest = rollout_digest(env)
print(json.dumps({{"digest": digest, "groups": {{g.server: g.num_envs for g in env._native.groups}}}}), flush=True)
env.close()
"""


def test_one_client_fans_a_batch_out_over_servers_on_other_hosts_needs_root():
    reason = _namespaces_unavailable()
    if reason:
        pytest.skip(reason)
    require_zenoh()
    binary = serve_binary()
    remote_cli = os.path.join(os.path.dirname(binary), "inchworm-remote")
    if not os.access(remote_cli, os.X_OK):
        pytest.skip(f"{remote_cli} (the router) is not built")
    hosts = Namespaces()
    procs = []
    try:
        listen = [a for net in ("10.231.1", "10.231.2", "10.231.3") for a in ("--listen", f"tcp/{net}.1:7447")]
        router = subprocess.Popen(["ip", "netns", "exec", hosts.ns("router"), remote_cli, *listen, "router"], stdout=subprocess.PIPE, text=True)
        procs.append(router)
        assert read_line(router, 30).startswith("ready"), "the router did not start"
        for k, rig in ((1, "rig-1"), (2, "rig-2")):
            s = Server(rig, endpoint=f"tcp/10.231.{k}.1:7447", extra=("--mode", "client", "--connect", f"tcp/10.231.{k}.1:7447"), netns=hosts.ns(f"rig{k}"), listen=False)
            procs.append(s.proc)
        client = subprocess.run(["ip", "netns", "exec", hosts.ns("trainer"), sys.executable, "-c", _CLIENT, ROUTER], capture_output=True, text=True, timeout=300)
        assert client.returncode == 0, client.stderr[-3000:]
        result = json.loads(client.stdout.strip().splitlines()[-1])
        print("fanned out:", result)
        assert result["groups"] == {"rig-1": 3, "rig-2": 3}
        local = gym.make_vec("inchworm/RoofCrawl-v0", num_envs=6, vectorization_mode="vector_entry_point", **ENV_OPTIONS)
        assert result["digest"] == rollout_digest(local), "the fanned-out rollout differs from the in-process one"
    finally:
        for p in procs:
            p.kill()
            p.wait()
        hosts.remove()
