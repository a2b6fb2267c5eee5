"""Environment throughput: env-steps per second of the inchworm environments, natively and
through gymnasium's and stable-baselines3's vector APIs, in one run.

    python baselines/bench_env.py                       # RoofCrawl, 8 sub-steps, 2 s each
    python baselines/bench_env.py --seconds 5 --markdown
    python baselines/bench_env.py --actions repeat      # every env repeats one action
    python baselines/bench_env.py --fidelity small_slope  # the shape model (default: the task's)

Every measurement steps random actions from a seeded generator (``--seed``) on the task's
default courses, after a warm-up, for ``--seconds``; with ``--actions repeat`` every env
repeats the tallest forward arch (+1, +1, −1, +1, +1), as a scripted or converged policy
does, so the simulator takes the repeated cycles from its memory. ``--fidelity`` picks the
crawling tasks' shape model (``small_slope``, ``exact`` or ``auto``; README "Fidelity at large
slopes"): run it once per fidelity to compare their cost. Ended episodes reset as each API does
(gymnasium's NextStep autoreset steps are not counted as steps, as in
``gymnasium.utils.performance.benchmark_vector_step``, which times the gymnasium vector envs).
Rows: the Rust core's batched step (``NativeVecEnv.step``) at N = 16 with 1 and 2 threads;
the Python single env (``gymnasium.make`` and a step loop); the native ``VectorEnv`` at N = 1,
16, 64; ``SyncVectorEnv`` and ``AsyncVectorEnv`` over the single env; and the SB3 adapter.
Ratios follow the table; its last column (this process's CPU seconds per wall second,
all threads) shows whether the cores were free (close to the thread count) or shared with other
work. ``AsyncVectorEnv`` runs first and forks its workers before any
simulator thread pool exists.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import platform
import shlex
import sys
import time
from functools import partial
from typing import Any, Callable, Optional, Sequence

import gymnasium as gym
import numpy as np
from gymnasium.utils.performance import benchmark_vector_step

import inchworm

gym.register_envs(inchworm)

TASKS = {"RoofCrawl": "inchworm/RoofCrawl-v0", "Gait": "inchworm/Gait-v0", "TargetShape": "inchworm/TargetShape-v0"}


def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    """The command line, checked (errors exit with status 2 and say which flag is wrong)."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", choices=sorted(TASKS), default="RoofCrawl", help="task (default RoofCrawl)")
    p.add_argument("--substeps", type=int, default=None, help="sub-steps per phase, crawling tasks (default: the task's, 8)")
    p.add_argument("--seconds", type=float, default=2.0, help="timed seconds per measurement (default 2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the actions and the environments (default 0)")
    p.add_argument("--actions", choices=["random", "repeat"], default="random",
                   help="random actions (default), or one action repeated by every env")
    p.add_argument("--fidelity", choices=["small_slope", "exact", "auto"], default=None,
                   help="shape model of the crawling tasks (default: the task's)")
    p.add_argument("--no-async", action="store_true", help="skip AsyncVectorEnv (its 16 worker processes)")
    p.add_argument("--markdown", action="store_true", help="print a README-ready markdown table")
    a = p.parse_args(argv)
    if not a.seconds > 0:
        p.error(f"--seconds must be positive, got {a.seconds}")
    if a.fidelity is not None and a.task == "TargetShape":
        p.error("--fidelity applies to RoofCrawl and Gait only")
    if a.substeps is not None:
        if a.task == "TargetShape":
            p.error("--substeps applies to RoofCrawl and Gait only")
        if not 1 <= a.substeps <= 64:
            p.error(f"--substeps must be in 1..64, got {a.substeps}")
    return a


def timed(step: Callable[[int], int], seconds: float, warmup: float) -> float:
    """Calls ``step(k)`` (it returns the env-steps it made) for ``warmup`` then ``seconds``
    seconds; returns env-steps per second over the timed part."""
    end = time.perf_counter() + warmup
    k = 0
    while time.perf_counter() < end:
        step(k)
        k += 1
    steps, start = 0, time.perf_counter()
    while True:
        steps += step(k)
        k += 1
        now = time.perf_counter()
        if now - start >= seconds:
            return steps / (now - start)


def with_cpu(measure: Callable[[], float]) -> tuple[float, float]:
    """``measure()`` and this process's CPU time per wall second during it (all threads): near
    the thread count when the cores were free, lower when other work held them."""
    wall, cpu = time.perf_counter(), time.process_time()
    rate = measure()
    return rate, (time.process_time() - cpu) / (time.perf_counter() - wall)


#: The action every env repeats with ``--actions repeat``: RoofCrawl's tallest forward arch.
REPEATED_ACTION = np.array([1.0, 1.0, -1.0, 1.0, 1.0], dtype=np.float32)


def action_pool(rng: np.random.Generator, n: int, dim: int, size: int = 64, repeat: bool = False) -> list[np.ndarray]:
    """``size`` random action batches ``(n, dim)`` in [-1, 1] (float32), reused cyclically; or,
    with ``repeat``, one batch of :data:`REPEATED_ACTION` (cut or padded with zeros to ``dim``)."""
    if repeat:
        row = np.zeros(dim, dtype=np.float32)
        k = min(dim, REPEATED_ACTION.size)
        row[:k] = REPEATED_ACTION[:k]
        return [np.tile(row, (n, 1))]
    return [rng.uniform(-1.0, 1.0, (n, dim)).astype(np.float32) for _ in range(size)]


def bench_native(native: Any, pool: list[np.ndarray], seconds: float, warmup: float) -> float:
    """``NativeVecEnv.step`` alone (NextStep autoreset: a sub-env's reset step is not counted)."""
    done = np.zeros(pool[0].shape[0], dtype=bool)

    def step(k: int) -> int:
        nonlocal done
        _, _, term, trunc, _, _ = native.step(pool[k % len(pool)])
        counted = int((~done).sum())
        done = term | trunc
        return counted

    return timed(step, seconds, warmup)


def bench_single(env: gym.Env, pool: list[np.ndarray], seconds: float, warmup: float, seed: int) -> float:
    """``gymnasium.make``'s env in a step loop, reset when an episode ends."""
    env.reset(seed=seed)

    def step(k: int) -> int:
        _, _, term, trunc, _ = env.step(pool[k % len(pool)][0])
        if term or trunc:
            env.reset()
        return 1

    return timed(step, seconds, warmup)


def bench_vector(env: gym.vector.VectorEnv, seconds: float, warmup: float, seed: int,
                 repeat: Optional[np.ndarray] = None) -> float:
    """A gymnasium vector env with ``benchmark_vector_step`` (seeded ``action_space.sample()``),
    after a warm-up of ``warmup`` seconds; or, given a ``repeat`` batch, a loop stepping it (every
    sub-env step counts)."""
    env.action_space.seed(seed)
    env.reset(seed=seed)
    if repeat is not None:
        def step(k: int) -> int:
            env.step(repeat)
            return env.num_envs

        return timed(step, seconds, warmup)
    end = time.perf_counter() + warmup
    while time.perf_counter() < end:
        env.step(env.action_space.sample())
    return benchmark_vector_step(env, target_duration=seconds, seed=seed)


def bench_sb3(venv: Any, pool: list[np.ndarray], seconds: float, warmup: float) -> float:
    """The SB3 adapter's ``step`` (episodes reset inside Rust; every step counts)."""
    venv.reset()

    def step(k: int) -> int:
        venv.step(pool[k % len(pool)])
        return venv.num_envs

    return timed(step, seconds, warmup)


class _TimedNative:
    """Stands in for a vector env's ``_native``: times its ``step`` calls, forwards the rest."""

    def __init__(self, native: Any) -> None:
        self.native, self.seconds = native, 0.0

    def step(self, actions: np.ndarray) -> Any:
        """``native.step(actions)``, timed."""
        start = time.perf_counter()
        out = self.native.step(actions)
        self.seconds += time.perf_counter() - start
        return out

    def __getattr__(self, name: str) -> Any:
        return getattr(self.native, name)


def python_overhead(env: Any, pool: list[np.ndarray], seconds: float, warmup: float) -> tuple[float, float]:
    """Seconds per batched step through the Python ``VectorEnv.step``, and of it inside
    ``_native.step`` (timed within the same calls, so the simulator's variance cancels)."""
    env.reset(seed=0)
    native = env._native
    timer = _TimedNative(native)
    env._native = timer
    try:
        n, end = 0, time.perf_counter() + warmup
        while time.perf_counter() < end:  # warm-up
            env.step(pool[n % len(pool)])
            n += 1
        timer.seconds, n, start = 0.0, 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            env.step(pool[n % len(pool)])
            n += 1
        total = time.perf_counter() - start
    finally:
        env._native = native
    return total / n, timer.seconds / n


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Runs every measurement and prints the table and ratios."""
    a = parse_args(argv)
    env_id = TASKS[a.task]
    opts: dict = {} if a.substeps is None else {"substeps": a.substeps}
    if a.fidelity is not None:
        opts["fidelity"] = a.fidelity
    warm = min(0.5, a.seconds / 2)
    rng = np.random.default_rng(a.seed)
    try:
        probe = gym.make(env_id, **opts)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    dim = probe.action_space.shape[0]
    repeat = a.actions == "repeat"

    def repeated(n: int) -> Optional[np.ndarray]:
        return action_pool(rng, n, dim, repeat=True)[0] if repeat else None
    rows: list[tuple[str, int, str, float, Optional[float]]] = []

    def vec(n: int, threads: Optional[int]) -> Any:
        return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", num_threads=threads, **opts)

    if not a.no_async:  # first: fork the workers before any Rust thread pool exists
        ctx = "fork" if "fork" in multiprocessing.get_all_start_methods() else None
        for n in (16, 2):
            env = gym.vector.AsyncVectorEnv([partial(gym.make, env_id, **opts) for _ in range(n)], context=ctx)
            rate = bench_vector(env, a.seconds, warm, a.seed, repeated(n))  # the work is in the workers: no CPU share
            rows.append((f"gymnasium AsyncVectorEnv ({n} worker processes)", n, "-", rate, None))
            env.close()
    pool1 = action_pool(rng, 1, dim, repeat=repeat)
    rows.append(("Python single env (gym.make, step loop)", 1, "-", *with_cpu(lambda: bench_single(probe, pool1, a.seconds, warm, a.seed))))
    env = gym.vector.SyncVectorEnv([partial(gym.make, env_id, **opts) for _ in range(16)])
    rows.append(("gymnasium SyncVectorEnv", 16, "-", *with_cpu(lambda: bench_vector(env, a.seconds, warm, a.seed, repeated(16)))))
    env.close()
    native_rate = {}
    for threads in (1, 2):
        env = vec(16, threads)
        env.reset(seed=a.seed)
        pool = action_pool(rng, 16, dim, repeat=repeat)
        native_rate[threads], share = with_cpu(lambda: bench_native(env.unwrapped._native, pool, a.seconds, warm))
        rows.append(("Rust core batched step (NativeVecEnv.step)", 16, str(threads), native_rate[threads], share))
    vec_rate = {}
    for n in (1, 16, 64):
        env = vec(n, None)
        vec_rate[n], share = with_cpu(lambda: bench_vector(env, a.seconds, warm, a.seed, repeated(n)))
        rows.append(("native VectorEnv (gym.make_vec vector_entry_point)", n, "cores", vec_rate[n], share))
    import inchworm.sb3  # imports torch: after the forks

    venv = inchworm.sb3.VecEnv(a.task, num_envs=16, seed=a.seed, **opts)
    pool = action_pool(rng, 16, dim, repeat=repeat)
    rows.append(("SB3 adapter (inchworm.sb3.VecEnv)", 16, "cores", *with_cpu(lambda: bench_sb3(venv, pool, a.seconds, warm))))
    py_s, nat_s = python_overhead(vec(16, None), action_pool(rng, 16, dim, repeat=repeat), a.seconds, warm)

    cores = os.cpu_count()
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"
    print("command: " + " ".join(shlex.quote(x) for x in [os.path.basename(sys.executable), *sys.argv]))
    print(f"machine: {cores} cores ({platform.processor() or platform.machine()}), {platform.system()} {platform.release()}, "
          f"Python {platform.python_version()}, inchworm {inchworm.__version__}, load average {load}")
    actions = "every env repeating " + str(REPEATED_ACTION.tolist()) if repeat else f"random actions seeded with {a.seed}"
    print(f"task: {env_id} {opts or '(defaults)'}; {a.seconds:g} s per measurement after {warm:g} s warm-up; {actions}")
    print()
    header = ("what", "N", "threads", "env-steps/s", "µs per batched step", "CPU s per s")
    body = [(w, str(n), t, f"{r:,.0f}", f"{1e6 * n / r:,.0f}", "-" if c is None else f"{c:.2f}") for w, n, t, r, c in rows]
    if a.markdown:
        print("| " + " | ".join(header) + " |")
        print("|---|---:|---:|---:|---:|---:|")
        for b in body:
            print("| " + " | ".join(b) + " |")
    else:
        widths = [max(len(x[i]) for x in [header, *body]) for i in range(len(header))]
        for line in [header, *body]:
            print("  ".join(x.ljust(w) if i == 0 else x.rjust(w) for i, (x, w) in enumerate(zip(line, widths))))
    print()
    rate = {w + str(n): r for w, n, _, r, _ in rows}
    print(f"2-thread scaling of the Rust core at N=16: {native_rate[2] / native_rate[1]:.2f}x")
    print(f"native VectorEnv N=16 vs SyncVectorEnv N=16: {vec_rate[16] / rate['gymnasium SyncVectorEnv16']:.1f}x")
    if not a.no_async:
        best_async = max(r for w, _, _, r, _ in rows if w.startswith("gymnasium Async"))
        print(f"native VectorEnv N=16 vs AsyncVectorEnv N=16: {vec_rate[16] / rate['gymnasium AsyncVectorEnv (16 worker processes)16']:.1f}x"
              f" (vs the faster Async configuration: {vec_rate[16] / best_async:.1f}x)")
    print(f"Python overhead of a 16-env batched step: {1e6 * py_s:.0f} µs through VectorEnv.step, {1e6 * nat_s:.0f} µs of it "
          f"in _native.step: {1e6 * (py_s - nat_s):.0f} µs = {100 * (py_s - nat_s) / py_s:.2f}% of the Python step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
