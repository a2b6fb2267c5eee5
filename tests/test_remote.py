"""``inchworm.remote`` against a real ``inchworm-serve`` process: the same rollouts as the
in-process vector env bit for bit in every autoreset mode, gymnasium's and SB3's entry points,
snapshots, frames, typed errors, timeouts, a restarted server, a killed client."""

from __future__ import annotations

import json
import subprocess
import sys
import time
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from test_remote_support import Server, require_zenoh, wait_until

FAST = {"substeps": 2}


@pytest.fixture(scope="module")
def server():
    require_zenoh()
    s = Server("pytest")
    yield s
    s.stop()


def remote(server, num_envs=3, **kwargs):
    from inchworm.remote import RemoteVectorEnv

    return RemoteVectorEnv(server.endpoint, kwargs.pop("task", "RoofCrawl"), num_envs, server=server.id, **{**FAST, **kwargs})


def native(num_envs=3, task="RoofCrawl", **kwargs):
    return gym.make_vec(f"inchworm/{task}-v0", num_envs=num_envs, vectorization_mode="vector_entry_point", **{**FAST, **kwargs})


def assert_same_info(a: dict, b: dict, where: str):
    assert sorted(a) == sorted(b), where
    for k in a:
        if k == "final_obs":
            for x, y in zip(a[k], b[k]):
                assert (x is None and y is None) or np.array_equal(x, y), where
        elif isinstance(a[k], dict):
            assert_same_info(a[k], b[k], f"{where} {k}")
        else:
            np.testing.assert_array_equal(a[k], b[k], err_msg=f"{where} {k}")


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED])
def test_remote_rollouts_are_bit_identical_to_in_process_ones(server, mode):
    kw = dict(autoreset_mode=mode, max_episode_steps=5, info=True)
    r, n = remote(server, **kw), native(**kw)
    o1, _ = r.reset(seed=11)
    o2, _ = n.reset(seed=11)
    assert o1.tobytes() == o2.tobytes() and o1.dtype == np.float32
    rng = np.random.default_rng(5)
    ends = 0
    for t in range(40):
        a = (0.8 * rng.uniform(-1, 1, r.action_space.shape)).astype(np.float32)
        s1, s2 = r.step(a), n.step(a)
        for x, y, name in zip(s1[:4], s2[:4], ("obs", "rewards", "terminated", "truncated")):
            assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), f"{mode} step {t}: {name}"
            # Views of the reply's one copy, writable and contiguous as the native env's arrays.
            assert x.flags.writeable == y.flags.writeable and x.flags.c_contiguous, f"{mode} step {t}: {name}"
        assert_same_info(s1[4], s2[4], f"{mode} step {t}")
        done = s1[2] | s1[3]
        ends += int(done.sum())
        if mode == AutoresetMode.DISABLED and done.any():
            m1, _ = r.reset(options={"reset_mask": done})
            m2, _ = n.reset(options={"reset_mask": done})
            assert m1.tobytes() == m2.tobytes(), f"{mode} step {t}: masked reset"
    assert ends >= 10, f"only {ends} episode ends"
    r.close()


def test_make_vec_and_the_seed_argument_reach_the_server(server):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make_vec("inchworm/TargetShape-v0", num_envs=2, vectorization_mode="vector_entry_point", remote=server.endpoint, server=server.id, targets="paper")
    from inchworm.remote import RemoteVectorEnv

    assert isinstance(env, RemoteVectorEnv) and isinstance(env, gym.vector.VectorEnv)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert env.max_episode_steps == gym.spec("inchworm/TargetShape-v0").max_episode_steps
    local = native(2, "TargetShape", targets="paper")
    assert env.single_observation_space == local.single_observation_space
    assert env.observation_space == local.observation_space and env.action_space == local.action_space
    assert env.observation_labels == local.observation_labels and env.observation_layout == local.observation_layout
    seeded = remote(server, 2, task="TargetShape", seed=4, targets="paper")
    assert seeded.reset()[0].tobytes() == local.reset(seed=4)[0].tobytes()
    env.close()
    seeded.close()


def test_snapshots_and_frames_match_the_in_process_env(server):
    r, n = remote(server, 2, render_mode="rgb_array"), native(2, render_mode="rgb_array")
    r.reset(seed=2)
    n.reset(seed=2)
    a = np.full(r.action_space.shape, 0.3, dtype=np.float32)
    r.step(a)
    n.step(a)
    state = r.get_state(1)
    assert state == n.get_state(1)
    r.step(a)
    n.step(a)
    assert r.set_state(1, state).tobytes() == n.set_state(1, state).tobytes()
    frames, local = r.render(), n.render()
    assert isinstance(frames, tuple) and len(frames) == 2
    for f, g in zip(frames, local):
        assert f.shape == (240, 400, 3) and f.dtype == np.uint8 and np.array_equal(f, g)
    with pytest.raises(ValueError, match="snapshot"):
        r.set_state(0, b"IWSNAP03 damaged")
    r.close()


def test_bad_inputs_raise_value_errors_naming_the_field(server):
    from inchworm.remote import RemoteValueError

    with pytest.raises(ValueError, match="substeps"):
        remote(server, 1, substeps=999)
    with pytest.raises(ValueError, match="targets"):
        remote(server, 1, targets="paper")
    with pytest.raises(ValueError, match="unknown task"):
        remote(server, 1, task="Nope")
    r = remote(server, 2)
    r.reset(seed=0)
    bad = np.zeros(r.action_space.shape, dtype=np.float32)
    bad[1, 3] = np.nan
    with pytest.raises(RemoteValueError, match=r"actions\[1\]\[3\]") as e:
        r.step(bad)
    assert e.value.code == "non_finite" and e.value.field == "actions[1][3]"
    with pytest.raises(ValueError, match="shape"):
        r.step(np.zeros((3, 5), dtype=np.float32))
    r.step(np.zeros(r.action_space.shape, dtype=np.float32))  # still serving
    r.close()


def test_sb3_trains_over_the_remote_server(server):
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import PPO
    from inchworm.sb3 import VecEnv

    torch.set_num_threads(1)
    far = VecEnv("RoofCrawl", num_envs=2, seed=3, max_episode_steps=4, remote={"endpoint": server.endpoint, "server": server.id}, **FAST)
    near = VecEnv("RoofCrawl", num_envs=2, seed=3, max_episode_steps=4, **FAST)
    assert far.reset().tobytes() == near.reset().tobytes()
    rng = np.random.default_rng(1)
    for _ in range(10):
        a = rng.uniform(-0.7, 0.7, (2, 5)).astype(np.float32)
        (o1, r1, d1, i1), (o2, r2, d2, i2) = far.step(a), near.step(a)
        assert o1.tobytes() == o2.tobytes() and r1.tobytes() == r2.tobytes() and (d1 == d2).all()
        for x, y in zip(i1, i2):
            assert x.keys() == y.keys()
            if "terminal_observation" in x:
                assert np.array_equal(x["terminal_observation"], y["terminal_observation"])
    PPO("MlpPolicy", far, n_steps=32, batch_size=32, n_epochs=1, seed=0).learn(64)
    far.close()


def test_a_restarted_server_raises_a_clear_error_and_reset_reconnects():
    require_zenoh()
    from inchworm.remote import RemoteUnavailable

    s = Server("phoenix-py")
    r = remote(s, 2, timeout=5.0)
    r.reset(seed=1)
    s.stop()
    t = time.monotonic()
    with pytest.raises(RemoteUnavailable):
        r.step(np.zeros(r.action_space.shape, dtype=np.float32))
    assert time.monotonic() - t < 5.0
    s2 = Server("phoenix-py", endpoint=s.endpoint)
    try:
        obs, _ = r.reset(seed=1)  # reconnects: a new group on the new server
        assert obs.tobytes() == native(2).reset(seed=1)[0].tobytes()
        r.step(np.zeros(r.action_space.shape, dtype=np.float32))
        r.close()
    finally:
        s2.stop()


def test_calls_time_out_with_a_clear_exception():
    zenoh = require_zenoh()
    from inchworm.remote import Client, RemoteTimeout, zenoh_json
    from test_remote_support import free_port

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    config = zenoh_json([], {"listen": [endpoint]})
    mute = zenoh.open(zenoh.Config.from_json5(json.dumps(config)))
    held = []
    q = mute.declare_queryable("inchworm/v1/mute/**", held.append)
    try:
        c = Client(endpoint, timeout=0.6)
        time.sleep(0.5)
        t = time.monotonic()
        with pytest.raises(RemoteTimeout, match="within 0.6 s"):
            c.spec("mute")
        assert time.monotonic() - t < 3.0
        c.close()
    finally:
        held.clear()
        q.undeclare()
        mute.close()


_VICTIM = """
import sys, time
from inchworm.remote import RemoteVectorEnv
env = RemoteVectorEnv(sys.argv[1], "TargetShape", 2, server=sys.argv[2], targets="paper")
env.reset(seed=0)
print(env._native.group_id, flush=True)
time.sleep(600)
"""


def test_the_groups_of_a_killed_python_client_are_reaped(server):
    from inchworm.remote import Client, RemoteGroup, RemoteError

    victim = subprocess.Popen([sys.executable, "-c", _VICTIM, server.endpoint, server.id], stdout=subprocess.PIPE, text=True)
    try:
        group_id = int(victim.stdout.readline())
    except ValueError:
        victim.kill()
        pytest.fail("the victim did not make its group")
    stranger = Client(server.endpoint)
    info = {"group_id": group_id, "num_envs": 2, "observation_space": {"low": [0.0], "high": [1.0]}, "action_space": {"low": [0.0] * 5, "high": [1.0] * 5}}
    probe = RemoteGroup(stranger, server.id, info)

    def code():
        try:
            probe.reset()
        except RemoteError as e:
            return e.code
        return None

    assert code() == "not_owner"
    victim.kill()  # SIGKILL
    victim.wait()
    took = wait_until(lambda: code() == "unknown_group", 8.0, "the killed client's group reaped")
    print(f"reaped {took:.2f} s after kill -9")
    stranger.close()


def test_default_client_settings_stay_on_loopback_without_multicast():
    from inchworm.remote import DEFAULT_ENDPOINT, zenoh_json

    c = zenoh_json([DEFAULT_ENDPOINT])
    assert c["listen"]["endpoints"] == [] and c["connect"]["endpoints"] == ["tcp/127.0.0.1:7447"]
    assert c["scouting"]["multicast"]["enabled"] is False and c["scouting"]["gossip"]["enabled"] is False
    with pytest.raises(ValueError, match="unknown network settings"):
        zenoh_json([DEFAULT_ENDPOINT], {"multicast": True})
