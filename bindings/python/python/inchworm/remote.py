"""Remote environments: the native vector environment hosted by ``inchworm-serve`` in another
process or on other hosts, driven over Zenoh (``pip install eclipse-zenoh``)::

    from inchworm.remote import RemoteVectorEnv

    envs = RemoteVectorEnv("tcp/127.0.0.1:7447", "RoofCrawl", num_envs=16, seed=0, substeps=4)
    obs, info = envs.reset()
    obs, rewards, terminated, truncated, info = envs.step(envs.action_space.sample())

``RemoteVectorEnv`` is a ``gymnasium.vector.VectorEnv`` with the spaces, autoreset modes, seeding,
``get_state``/``set_state`` and ``render`` of ``inchworm.vector.InchwormVectorEnv`` (its methods
are inherited; only the sub-environments live elsewhere), and rollouts are bit-identical to the
in-process vector env for the same seeds and actions. Other entry points:

- ``gymnasium.make_vec("inchworm/RoofCrawl-v0", num_envs=16, vectorization_mode="vector_entry_point",
  remote="tcp/127.0.0.1:7447")``;
- ``inchworm.sb3.VecEnv("RoofCrawl", num_envs=16, remote="tcp/127.0.0.1:7447")`` for SB3;
- ``servers=["a", "b"]`` (or ``servers="all"``) fans the ``num_envs`` environments out over
  several servers reached through one endpoint (a Zenoh router): sub-env ``i`` is still seeded
  with ``seed + i``, so the rollout equals the one-server rollout.

Every call has a timeout (``timeout`` seconds) and ends in a result or an exception:
``RemoteValueError`` (also a ``ValueError``) for what the server refused, ``RemoteTimeout``,
``RemoteUnavailable`` (a ``ConnectionError``: nobody answered) and ``GroupLost`` (the server
restarted or reaped the group). ``reset()`` reconnects by itself after a lost server;
``reconnect()`` does it explicitly.

Network settings (``network=`` dict, or ``INCHWORM_*`` environment variables) take the keys of
the server's ``network`` object: ``mode``, ``connect``, ``listen``, ``tls``
(``root_ca_certificate``, …), ``auth`` (``user``, ``password``), ``lease_ms``, ``zenoh`` (raw
Zenoh settings). Defaults: listen nowhere, connect to the given endpoint, multicast off.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Union

from gymnasium.vector import AutoresetMode

from inchworm import ENV_IDS
from inchworm._options import options_json
from inchworm._remote_client import (
    DEFAULT_ENDPOINT,
    Client,
    FanOut,
    GroupLost,
    RemoteError,
    RemoteGroup,
    RemoteTimeout,
    RemoteUnavailable,
    RemoteValueError,
    zenoh_json,
)
from inchworm.envs import FRAME_SIZE
from inchworm.vector import _MODE_NAMES, InchwormVectorEnv, _mode

Servers = Union[None, str, Sequence[str]]


def task_of(task: str) -> tuple[str, Optional[int]]:
    """The task name and registered time limit of ``task`` (a task name or an id)."""
    for env_id, (name, steps) in ENV_IDS.items():
        if task in (env_id, name, env_id.split("/")[-1]):
            return name, steps
    raise ValueError(f"unknown task {task!r}; expected one of {sorted({n for n, _ in ENV_IDS.values()} | set(ENV_IDS))}")


def _split(num_envs: int, parts: int) -> list[int]:
    """``num_envs`` as ``parts`` near-equal counts, larger first (every count ≥ 1)."""
    if parts > num_envs:
        raise ValueError(f"cannot spread {num_envs} environments over {parts} servers")
    base, extra = divmod(num_envs, parts)
    return [base + (k < extra) for k in range(parts)]


def open_group(client: Client, task: str, options: str, num_envs: int, mode: str, max_episode_steps: Optional[int], servers: Servers = None) -> Union[RemoteGroup, FanOut]:
    """Groups for ``num_envs`` environments on ``servers`` (one id, a list, ``"all"``, or None:
    the only server alive), as one ``RemoteGroup`` or a ``FanOut``. Groups made before a
    failure are closed again."""
    if servers is None:
        ids = client.wait_for_servers(1)
        if len(ids) > 1:
            raise ValueError(f"several inchworm servers are alive ({ids}): pass server=ID, servers=[...] or servers='all'")
    elif servers == "all":
        ids = client.wait_for_servers(1)
    else:
        ids = [servers] if isinstance(servers, str) else list(servers)
        alive = client.wait_for_servers(len(ids))
        missing = sorted(set(ids) - set(alive))
        if missing:
            raise RemoteUnavailable(f"servers {missing} are not alive (alive: {alive})")
    groups: list[RemoteGroup] = []
    try:
        for server, n in zip(ids, _split(num_envs, len(ids))):
            groups.append(client.make(server, task, n, options, mode, max_episode_steps))
    except BaseException:
        for g in groups:
            g.close()
        raise
    return groups[0] if len(groups) == 1 else FanOut(groups)


class RemoteVectorEnv(InchwormVectorEnv):
    """``num_envs`` environments of ``task`` hosted by inchworm servers reached at ``endpoint``.

    ``seed`` seeds sub-env i with ``seed + i`` at the first reset that brings no seed;
    ``server`` (or ``servers``: a list or ``"all"``) picks the server(s) — by default the only
    one alive; ``max_episode_steps`` defaults to the task's registered limit; ``network`` holds
    network settings (TLS, credentials, router mode; see the module docs); ``timeout`` bounds
    every call (s). Other keyword options are the task's, as for ``gymnasium.make``.
    """

    def __init__(
        self,
        endpoint: Union[str, Sequence[str], None] = DEFAULT_ENDPOINT,
        task: str = "RoofCrawl",
        num_envs: int = 1,
        seed: Optional[int] = None,
        *,
        server: Optional[str] = None,
        servers: Servers = None,
        max_episode_steps: Union[int, None, str] = "default",
        autoreset_mode: Union[AutoresetMode, str] = AutoresetMode.NEXT_STEP,
        render_mode: Optional[str] = None,
        info: bool = False,
        network: Optional[dict] = None,
        timeout: float = 10.0,
        connect_timeout: float = 10.0,
        **options: Any,
    ) -> None:
        name, default_steps = task_of(task)
        steps = default_steps if max_episode_steps == "default" else max_episode_steps
        if steps is not None and steps < 0:
            steps = None
        mode = _mode(autoreset_mode)
        if render_mode is not None and render_mode != "rgb_array":
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        if server is not None and servers is not None:
            raise ValueError("pass server= or servers=, not both")
        self.task = name
        self._open_args = (name, options_json(options), int(num_envs), _MODE_NAMES[mode], steps, server if server is not None else servers)
        self._client = Client(endpoint, network=network, timeout=timeout, connect_timeout=connect_timeout)
        try:
            native = open_group(self._client, *self._open_args)
        except BaseException:
            self._client.close()
            raise
        self._adopt(native, steps, mode, render_mode, info)
        self._native.want_outcomes = self._info or mode == AutoresetMode.SAME_STEP
        self._first_seed = seed

    def reset(self, *, seed: Union[None, int, Sequence[Optional[int]]] = None, options: Optional[dict] = None):
        """As ``InchwormVectorEnv.reset``. A full reset after the server was lost (restarted,
        stopped, or it reaped the group) reconnects first; pass ``seed`` to make the new
        episodes reproducible."""
        if seed is None and self._first_seed is not None:
            seed = self._first_seed
        self._first_seed = None
        try:
            return super().reset(seed=seed, options=options)
        except RemoteUnavailable:
            if options and "reset_mask" in options:
                raise
            self.reconnect()
            return super().reset(seed=seed, options=options)

    def reconnect(self) -> None:
        """Makes new groups (same task, options and servers) in place of the current ones."""
        try:
            self._native.close()
        except RemoteError:
            pass
        want = self._native.want_outcomes
        self._native = open_group(self._client, *self._open_args)
        self._native.want_outcomes = want

    def render(self):
        """A tuple of ``(H, W, 3)`` uint8 frames (one query per server)."""
        if self.render_mode != "rgb_array":
            return None
        return tuple(self._native.render_frames(range(self.num_envs), *FRAME_SIZE))

    def close_extras(self, **kwargs: Any) -> None:
        """Closes the groups and the session."""
        native, self._native = getattr(self, "_native", None), None
        if native is not None:
            native.close()
        self._client.close()


class _SessionGroup:
    """A group (or fan-out) that owns its client's session: closing it closes both."""

    def __init__(self, group: Union[RemoteGroup, FanOut], client: Client) -> None:
        self._group, self._client = group, client

    def __getattr__(self, name: str) -> Any:
        return getattr(self._group, name)

    def close(self) -> None:
        """Closes the groups, then the session."""
        try:
            self._group.close()
        finally:
            self._client.close()


def open_sb3_group(remote: Union[str, dict], task: str, options: str, num_envs: int, max_episode_steps: Optional[int]) -> _SessionGroup:
    """The SameStep group(s) of ``inchworm.sb3.VecEnv(..., remote=...)``. ``remote`` is an
    endpoint (``"tcp/HOST:7447"``) or a dict with ``endpoint`` and any of ``server``,
    ``servers``, ``network``, ``timeout``, ``connect_timeout``."""
    cfg = {"endpoint": remote} if isinstance(remote, str) else dict(remote)
    unknown = set(cfg) - {"endpoint", "server", "servers", "network", "timeout", "connect_timeout"}
    if unknown:
        raise ValueError(f"unknown remote settings {sorted(unknown)}")
    client = Client(cfg.get("endpoint", DEFAULT_ENDPOINT), network=cfg.get("network"), timeout=cfg.get("timeout", 10.0), connect_timeout=cfg.get("connect_timeout", 10.0))
    try:
        servers = cfg.get("server", cfg.get("servers"))
        return _SessionGroup(open_group(client, task, options, num_envs, "SameStep", max_episode_steps, servers), client)
    except BaseException:
        client.close()
        raise


def _vector_entry(task: str):
    def make(num_envs: int = 1, *, remote: Union[str, Sequence[str], None] = None, server: Optional[str] = None, servers: Servers = None, network: Optional[dict] = None, timeout: float = 10.0, **kwargs: Any):
        if remote is None and server is None and servers is None and network is None:
            import inchworm.vector as vector

            return getattr(vector, f"{task}VectorEnv")(num_envs, **kwargs)
        endpoint = remote if remote is not None else DEFAULT_ENDPOINT
        return RemoteVectorEnv(endpoint, task, num_envs, server=server, servers=servers, network=network, timeout=timeout, **kwargs)

    make.__name__ = make.__qualname__ = f"{task.lower()}_vector_env"
    make.__doc__ = f"The registered vector entry point of inchworm/{task}-v0: the in-process vector env, or with ``remote=ENDPOINT`` (and optionally ``server``/``servers``, ``network``, ``timeout``) a ``RemoteVectorEnv``."
    return make


roofcrawl_vector_env = _vector_entry("RoofCrawl")
gait_vector_env = _vector_entry("Gait")
targetshape_vector_env = _vector_entry("TargetShape")

__all__ = [
    "Client",
    "FanOut",
    "GroupLost",
    "RemoteError",
    "RemoteGroup",
    "RemoteTimeout",
    "RemoteUnavailable",
    "RemoteValueError",
    "RemoteVectorEnv",
    "open_group",
    "open_sb3_group",
    "task_of",
    "zenoh_json",
]
