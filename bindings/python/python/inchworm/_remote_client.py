"""The client side of ``inchworm.remote``: the Zenoh session (``Client``), a group of remote
environments with the native vector env's interface (``RemoteGroup``), several groups on several
servers as one (``FanOut``), and the exceptions. See ``inchworm.remote`` for the user's view."""

from __future__ import annotations

import itertools
import json
import os
import secrets
import time
from typing import Any, Optional, Sequence, Union

import numpy as np

from inchworm import _wire

NAMESPACE = "inchworm/v1"
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"

_VALUE_CODES = {"invalid_argument", "bad_shape", "bad_dtype", "non_finite", "missing_field", "unexpected_field", "unknown_task", "episode_ended", "malformed", "bad_kind", "payload_too_large"}


class RemoteError(RuntimeError):
    """A failure of a remote call: ``code`` (the server's error code, or ``None``), ``field``
    (what was wrong) and ``server``."""

    def __init__(self, message: str, code: Optional[str] = None, field: Optional[str] = None, server: Optional[str] = None):
        super().__init__(message)
        self.code, self.field, self.server = code, field, server


class RemoteValueError(RemoteError, ValueError):
    """The server refused a value (an option, an action, a seed, a snapshot)."""


class RemoteTimeout(RemoteError, TimeoutError):
    """No reply within the timeout."""


class RemoteUnavailable(RemoteError, ConnectionError):
    """Nobody answered: the server is not running, not reachable, or refused this client."""


class GroupLost(RemoteUnavailable):
    """The server no longer has the group (it restarted, reaped the group, or is stopping)."""


def _server_error(body: dict, server: str) -> RemoteError:
    code, field, message = body.get("code"), body.get("field"), body.get("message", "")
    text = f"server {server}: {code}{f' ({field})' if field else ''}: {message}"
    cls = RemoteValueError if code in _VALUE_CODES else GroupLost if code in ("unknown_group", "shutting_down") else RemoteTimeout if code == "timeout" else RemoteError
    return cls(text, code, field, server)


def zenoh_json(connect: Sequence[str], network: Optional[dict] = None) -> dict:
    """The Zenoh configuration of a client (as the Rust client's ``NetworkSettings``): listen
    nowhere, connect to ``connect``, multicast scouting and gossip off."""
    net = dict(network or {})
    unknown = set(net) - {"mode", "listen", "connect", "multicast_scouting", "lease_ms", "tls", "auth", "access_control", "zenoh"}
    if unknown:
        raise ValueError(f"unknown network settings {sorted(unknown)}")
    link: dict = {"tx": {"lease": int(net.get("lease_ms", 5000)), "keep_alive": 4}}
    if net.get("tls"):
        link["tls"] = {k: v for k, v in net["tls"].items() if v is not None}
    config: dict = {
        "mode": net.get("mode", "peer"),
        "listen": {"endpoints": list(net.get("listen", []))},
        "connect": {"endpoints": list(net.get("connect", connect)), "retry": {"period_init_ms": 250, "period_max_ms": 1000, "period_increase_factor": 2}},
        "scouting": {"multicast": {"enabled": bool(net.get("multicast_scouting", False))}, "gossip": {"enabled": False}},
        "transport": {"link": link},
    }
    if net.get("auth"):
        if (net["auth"].get("user") is None) != (net["auth"].get("password") is None):
            raise ValueError("network auth: user and password go together: give both or neither")
        config["transport"]["auth"] = {"usrpwd": {k: v for k, v in net["auth"].items() if v is not None}}
    if net.get("access_control"):
        config["access_control"] = net["access_control"]
    return config


def _env_network(network: Optional[dict]) -> dict:
    """``network`` with the ``INCHWORM_*`` environment variables applied (as the Rust side)."""
    net = dict(network or {})
    env = os.environ
    if "INCHWORM_MODE" in env:
        net["mode"] = env["INCHWORM_MODE"]
    if "INCHWORM_CONNECT" in env:
        net["connect"] = [e.strip() for e in env["INCHWORM_CONNECT"].split(",") if e.strip()]
    auth = dict(net.get("auth") or {})
    for var, key in (("INCHWORM_USER", "user"), ("INCHWORM_PASSWORD", "password")):
        if var in env:
            auth[key] = env[var]
    if auth:
        net["auth"] = auth
    if "INCHWORM_TLS_ROOT_CA" in env:
        net["tls"] = {**(net.get("tls") or {}), "root_ca_certificate": env["INCHWORM_TLS_ROOT_CA"]}
    return net


class Client:
    """A Zenoh session to inchworm servers, with the client's liveliness token (servers reap
    the groups of a client whose token disappears)."""

    def __init__(self, endpoint: Union[str, Sequence[str], None] = DEFAULT_ENDPOINT, *, network: Optional[dict] = None, timeout: float = 10.0, connect_timeout: float = 10.0) -> None:
        import zenoh

        self._zenoh = zenoh
        connect = [endpoint] if isinstance(endpoint, str) else list(endpoint or [DEFAULT_ENDPOINT])
        net = _env_network(network)
        config = zenoh.Config.from_json5(json.dumps(zenoh_json(connect, net)))
        for key, value in (net.get("zenoh") or {}).items():
            config.insert_json5(key, json.dumps(value))
        for key, value in _env_overrides():
            config.insert_json5(key, value)
        self.endpoint = ", ".join(net.get("connect", connect))
        self.timeout, self.connect_timeout = float(timeout), float(connect_timeout)
        try:
            self._session = zenoh.open(config)
        except zenoh.ZError as e:
            raise RemoteUnavailable(f"cannot open a Zenoh session to {self.endpoint}: {e}") from e
        self.client_id = secrets.randbits(64) or 1
        self._token = self._session.liveliness().declare_token(f"{NAMESPACE}/clients/{self.client_id:016x}")
        self._ids = itertools.count(1)

    def servers(self) -> list[str]:
        """The ids of the servers alive now (by their liveliness tokens), sorted."""
        ids = set()
        for reply in self._session.liveliness().get(f"{NAMESPACE}/*/alive", timeout=self.timeout):
            if reply.ok is not None:
                parts = str(reply.ok.key_expr).split("/")
                if len(parts) == 4 and parts[3] == "alive":
                    ids.add(parts[2])
        return sorted(ids)

    def wait_for_servers(self, count: int = 1) -> list[str]:
        """Waits (up to ``connect_timeout``) until at least ``count`` servers are alive."""
        deadline = time.monotonic() + self.connect_timeout
        while True:
            ids = self.servers()
            if len(ids) >= max(count, 1):
                return ids
            if time.monotonic() >= deadline:
                raise RemoteUnavailable(f"no inchworm server answered at {self.endpoint} within {self.connect_timeout:g} s (found {ids}): is inchworm-serve running there, and are the credentials right?")
            time.sleep(0.05)

    def querier(self, key: str):
        """A Zenoh querier on ``key`` with the client's timeout."""
        z = self._zenoh
        return self._session.declare_querier(key, timeout=self.timeout, consolidation=z.ConsolidationMode.NONE, target=z.QueryTarget.BEST_MATCHING)

    def send(self, querier, server: str, kind: str, group_id: int, num_envs: int, sections: Sequence[bytes], flags: int = 0) -> tuple:
        """Sends one request; returns what ``receive`` needs."""
        rid = next(self._ids)
        payload = _wire.request(kind, rid, group_id, self.client_id, num_envs, sections, flags)
        return (querier, server, kind, rid, time.monotonic(), querier.get(payload=payload))

    def receive(self, pending: tuple) -> dict:
        """The arrays of the reply to a ``send``, or the exception it deserves."""
        querier, server, kind, rid, start, replies = pending
        try:
            reply = replies.recv()
        except self._zenoh.ZError:
            waited, key = time.monotonic() - start, str(querier.key_expr)
            if waited + 0.05 >= self.timeout:
                raise RemoteTimeout(f"no {kind} reply from server {server} within {self.timeout:g} s ({key})") from None
            raise RemoteUnavailable(f"no inchworm server answered on {key}: server {server} is not running, not reachable, restarted (call reset() to reconnect), or refused this client", server=server) from None
        ok = reply.ok
        if ok is not None:
            # One copy into a buffer of our own: the arrays are writable views of it.
            data: Union[bytes, bytearray] = bytearray(ok.payload.to_bytes())
        else:
            data = reply.err.payload.to_bytes()
            if data == b"Timeout":
                raise RemoteTimeout(f"no {kind} reply from server {server} within {self.timeout:g} s ({querier.key_expr})")
        try:
            is_error, _, arrays = _wire.decode_reply(data, kind, rid)
        except (_wire.Garbled, ValueError) as e:
            raise RemoteUnavailable(f"garbled reply from server {server} on {querier.key_expr}: {e}", server=server) from None
        if is_error:
            raise _server_error(arrays.get("meta") or {}, server)
        return arrays

    def call(self, key: str, server: str, kind: str, sections: Sequence[bytes] = (), num_envs: int = 0) -> dict:
        """One request on ``key`` (a fresh querier: for spec and make)."""
        q = self.querier(key)
        try:
            return self.receive(self.send(q, server, kind, 0, num_envs, sections))
        finally:
            q.undeclare()

    def spec(self, server: str) -> dict:
        """The server's spec (tasks, options, spaces, limits, versions)."""
        return self.call(f"{NAMESPACE}/{server}/spec", server, "spec")["meta"]

    def make(self, server: str, task: str, num_envs: int, options: str = "{}", autoreset_mode: str = "NextStep", max_episode_steps: Optional[int] = None, seed: Optional[int] = None) -> "RemoteGroup":
        """A new group of ``num_envs`` environments of ``task`` on ``server``; ``options`` is the
        JSON object of keyword options."""
        body = {"task": task, "num_envs": int(num_envs), "options": json.loads(options), "autoreset_mode": autoreset_mode, "max_episode_steps": max_episode_steps, "seed": seed}
        info = self.call(f"{NAMESPACE}/{server}/make", server, "make", [_wire.json_section(body)], int(num_envs))["meta"]
        return RemoteGroup(self, server, info)

    def close(self) -> None:
        """Closes the session (idempotent)."""
        session, self._session = getattr(self, "_session", None), None
        if session is not None:
            try:
                self._token.undeclare()
                session.close()
            except Exception:  # noqa: BLE001 - closing a dead session must not raise
                pass


def _env_overrides() -> list[tuple[str, str]]:
    """``INCHWORM_ZENOH_OVERRIDE`` (``path/key=json5;…``) as pairs."""
    text = os.environ.get("INCHWORM_ZENOH_OVERRIDE", "")
    pairs = []
    for item in filter(None, (s.strip() for s in text.split(";"))):
        key, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"INCHWORM_ZENOH_OVERRIDE: {item!r} is not key=value")
        pairs.append((key.strip(), value))
    return pairs




_OPS = ("reset", "step", "get_state", "set_state", "render", "outcomes", "close")


class RemoteGroup:
    """A group of environments on one server, with the interface of ``inchworm._native.NativeVecEnv``
    (so ``InchwormVectorEnv`` and the SB3 adapter drive it unchanged). Each method is one query;
    the ``send_*``/``receive_*`` halves let ``FanOut`` keep several servers busy at once."""

    def __init__(self, client: Client, server: str, info: dict) -> None:
        self.client, self.server, self.info = client, server, info
        self.group_id = int(info["group_id"])
        self._n = int(info["num_envs"])
        self._d = len(info["observation_space"]["low"])
        self._a = len(info["action_space"]["low"])
        base = f"{NAMESPACE}/{server}/group/{self.group_id}"
        self._queriers = {op: client.querier(f"{base}/{op}") for op in _OPS}
        #: Ask for the outcomes with every step (they are then cached for ``last_outcomes``).
        self.want_outcomes = False
        self._outcomes: Optional[dict] = None
        self._closed = False

    @property
    def num_envs(self) -> int:
        """Number of environments."""
        return self._n

    def observation_space(self) -> tuple[list, list, list]:
        """``(low, high, labels)`` of one environment's observation box."""
        s = self.info["observation_space"]
        return s["low"], s["high"], s.get("labels", [])

    def action_len(self) -> int:
        """Number of action entries of one environment."""
        return self._a

    def observation_layout_json(self) -> str:
        """The observation's fields as JSON (as ``NativeVecEnv.observation_layout_json``)."""
        return json.dumps(self.info.get("observation_layout") or [])

    def _send(self, op: str, sections: Sequence[bytes] = (), flags: int = 0) -> tuple:
        return self.client.send(self._queriers[op], self.server, op, self.group_id, self._n, sections, flags)

    def send_reset(self, seeds: Optional[Sequence[Optional[int]]], mask: Optional[Sequence[bool]]) -> tuple:
        """Sends a reset (see ``reset``)."""
        sections = []
        if seeds is not None:
            sections.append(_wire.array_section("seeds", _wire.U64, np.array([0 if s is None else s for s in seeds], dtype=np.uint64)))
            sections.append(_wire.array_section("seed_mask", _wire.BOOL, np.array([s is not None for s in seeds])))
        if mask is not None:
            sections.append(_wire.array_section("reset_mask", _wire.BOOL, np.asarray(mask, dtype=bool)))
        return self._send("reset", sections)

    def receive_obs(self, pending: tuple) -> np.ndarray:
        """The observations of a reset or restore."""
        return self.client.receive(pending)["obs"]

    def reset(self, seeds: Optional[Sequence[Optional[int]]] = None, mask: Optional[Sequence[bool]] = None) -> np.ndarray:
        """Resets the environments of ``mask`` (all if None), reseeding those with a seed; returns
        every environment's observation ``(num_envs, obs_len)``."""
        return self.receive_obs(self.send_reset(seeds, mask))

    def send_step(self, actions: np.ndarray) -> tuple:
        """Sends a step (see ``step``)."""
        a = np.ascontiguousarray(actions, dtype=np.float32)
        if a.shape != (self._n, self._a):
            raise ValueError(f"actions must have shape ({self._n}, {self._a}), got {a.shape}")
        return self._send("step", [_wire.section("actions", _wire.F32, a.shape, a.tobytes())], _wire.FLAG_OUTCOMES if self.want_outcomes else 0)

    def receive_step(self, pending: tuple) -> tuple:
        """``(obs, rewards, terminated, truncated, final_mask, final_obs)`` of a step."""
        r = self.client.receive(pending)
        self._outcomes = _wire.outcomes_of(r) if "success" in r else None
        fm = r.get("final_mask")
        return (r["obs"], r["rewards"], r["terminated"], r["truncated"], fm, None if fm is None else r["final_obs"])

    def step(self, actions: np.ndarray) -> tuple:
        """One batched step of float32 ``(num_envs, action_len)`` actions; returns ``(obs, rewards,
        terminated, truncated, final_mask, final_obs)``, the last two None except in SameStep."""
        return self.receive_step(self.send_step(actions))

    def last_outcomes(self) -> dict:
        """What the last step reported per environment (``success``, ``collided``, ``sim_unstable``,
        ``displacement_cm``, ``clearance_cm``, ``shape_error_cm2``, ``max_slope_rad``, ``fidelity``)."""
        if self._outcomes is None:
            r = self.client.receive(self._send("outcomes"))
            self._outcomes = _wire.outcomes_of(r)
        return self._outcomes

    def get_state(self, index: int) -> bytes:
        """A snapshot of environment ``index``."""
        r = self.client.receive(self._send("get_state", [_wire.array_section("index", _wire.U64, np.array([index], dtype=np.uint64))]))
        return r["state"].tobytes()

    def set_state(self, index: int, state: bytes) -> np.ndarray:
        """Restores a snapshot into environment ``index``; returns its observation."""
        idx = _wire.array_section("index", _wire.U64, np.array([index], dtype=np.uint64))
        blob = _wire.section("state", _wire.U8, (len(state),), bytes(state))
        return self.client.receive(self._send("set_state", [idx, blob]))["obs"][0]

    def render_frames(self, indices: Sequence[int], width: int, height: int) -> list[np.ndarray]:
        """``(height, width, 3)`` uint8 frames of the environments ``indices``, one query."""
        idx = _wire.array_section("index", _wire.U64, np.asarray(list(indices), dtype=np.uint64))
        size = _wire.array_section("frame_size", _wire.U32, np.array([width, height], dtype=np.uint32))
        frames = self.client.receive(self._send("render", [idx, size]))["frames"]
        return [f.copy() for f in frames]

    def render_rgb(self, index: int, width: int = 400, height: int = 240) -> np.ndarray:
        """An ``(height, width, 3)`` uint8 frame of environment ``index``."""
        if not 0 <= int(index) < self._n:
            raise IndexError(f"environment {index} does not exist ({self._n} environments)")
        return self.render_frames([index], width, height)[0]

    def close(self) -> None:
        """Closes the group on the server (idempotent; errors of a dead server are ignored)."""
        if self._closed:
            return
        self._closed = True
        try:
            self.client.receive(self._send("close"))
        except RemoteError:
            pass
        for q in self._queriers.values():
            q.undeclare()


class FanOut:
    """Several groups, on one or several servers, as one batch with ``RemoteGroup``'s interface:
    environment ``i`` is row ``i`` of the concatenation. Steps and resets go to every group at
    once and wait for all replies, so servers work in parallel."""

    def __init__(self, groups: Sequence[RemoteGroup]) -> None:
        if not groups:
            raise ValueError("FanOut needs at least one group")
        self.groups = list(groups)
        self._slices, start = [], 0
        for g in self.groups:
            self._slices.append(slice(start, start + g.num_envs))
            start += g.num_envs
        self._n = start
        first = self.groups[0]
        for g in self.groups[1:]:
            if g.observation_space() != first.observation_space() or g.action_len() != first.action_len():
                raise ValueError(f"server {g.server}'s group has other spaces than server {first.server}'s")
        self._last = None

    @property
    def num_envs(self) -> int:
        """Number of environments over all groups."""
        return self._n

    @property
    def want_outcomes(self) -> bool:
        """Ask for the outcomes with every step."""
        return self.groups[0].want_outcomes

    @want_outcomes.setter
    def want_outcomes(self, value: bool) -> None:
        for g in self.groups:
            g.want_outcomes = value

    def observation_space(self) -> tuple[list, list, list]:
        """One environment's observation box."""
        return self.groups[0].observation_space()

    def action_len(self) -> int:
        """Number of action entries of one environment."""
        return self.groups[0].action_len()

    def observation_layout_json(self) -> str:
        """The observation's fields as JSON (the same on every server)."""
        return self.groups[0].observation_layout_json()

    def _locate(self, index: int) -> tuple[RemoteGroup, int]:
        for g, s in zip(self.groups, self._slices):
            if s.start <= index < s.stop:
                return g, index - s.start
        raise IndexError(f"environment {index} does not exist ({self._n} environments)")

    def reset(self, seeds: Optional[Sequence[Optional[int]]] = None, mask: Optional[Sequence[bool]] = None) -> np.ndarray:
        """As ``RemoteGroup.reset``; groups with nothing to reset are not asked."""
        if self._last is None:
            self._last = np.zeros((self._n, len(self.observation_space()[0])), dtype=np.float32)
        pending = []
        for g, s in zip(self.groups, self._slices):
            m = None if mask is None else list(mask[s])
            if m is not None and not any(m):
                continue
            pending.append((g, s, g.send_reset(None if seeds is None else list(seeds[s]), m)))
        for g, s, p in pending:
            self._last[s] = g.receive_obs(p)
        return self._last.copy()

    def step(self, actions: np.ndarray) -> tuple:
        """As ``RemoteGroup.step``, every group at once."""
        a = np.asarray(actions, dtype=np.float32)
        pending = [g.send_step(a[s]) for g, s in zip(self.groups, self._slices)]
        parts = [g.receive_step(p) for g, p in zip(self.groups, pending)]
        obs, rew, term, trunc = (np.concatenate([p[k] for p in parts]) for k in range(4))
        if parts[0][4] is None:
            fm = fo = None
        else:
            fm, fo = np.concatenate([p[4] for p in parts]), np.concatenate([p[5] for p in parts])
        self._last = obs.copy()
        return obs, rew, term, trunc, fm, fo

    def last_outcomes(self) -> dict:
        """The outcomes of every group, concatenated."""
        per = [g.last_outcomes() for g in self.groups]
        out: dict = {k: np.concatenate([p[k] for p in per]) for k in _wire.OUTCOME_KEYS}
        out["fidelity"] = [f for p in per for f in p["fidelity"]]
        return out

    def get_state(self, index: int) -> bytes:
        """A snapshot of environment ``index``."""
        g, i = self._locate(index)
        return g.get_state(i)

    def set_state(self, index: int, state: bytes) -> np.ndarray:
        """Restores a snapshot into environment ``index``."""
        g, i = self._locate(index)
        obs = g.set_state(i, state)
        if self._last is not None:
            self._last[index] = obs
        return obs

    def render_frames(self, indices: Sequence[int], width: int, height: int) -> list[np.ndarray]:
        """Frames of the environments ``indices`` (one query per group concerned)."""
        return [self.render_rgb(i, width, height) for i in indices] if len(self.groups) > 1 else self.groups[0].render_frames(indices, width, height)

    def render_rgb(self, index: int, width: int = 400, height: int = 240) -> np.ndarray:
        """A frame of environment ``index``."""
        g, i = self._locate(index)
        return g.render_rgb(i, width, height)

    def close(self) -> None:
        """Closes every group."""
        for g in self.groups:
            g.close()
