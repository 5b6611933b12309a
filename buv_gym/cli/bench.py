"""``buv-gym bench``: throughput of BUVDepth-v0 against Gymnasium yardsticks, in one run.

Prints medians over repetitions (the machines are shared and noisy: compare the
ratios measured in the same run; each figure's repetitions alternate with its yardstick's):

* BUVDepth-v0 through ``gym.make`` with pre-sampled actions, and Pendulum-v1 likewise;
* the native vector env at N = 1, 64, 1024, 4096 and CartPole-v1's at the same N;
* the wall time of one PID + SMC benchmark suite (``buv-gym benchmark``);
* peak memory (RSS) of a process stepping the vector env at N = 4096;
* PPO training frames per second: the native vector env vs DummyVecEnv with 8 envs.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import buv_gym  # noqa: F401  (registers BUVDepth-v0)
from buv_gym import ENV_ID, MAX_EPISODE_STEPS
from buv_gym.provenance import provenance

VECTOR_SIZES = (1, 64, 1024, 4096)
_TRAIN_NOTE = 'the PPO figures need the train extra (pip install -e ".[train]")'


def has_train_extra() -> bool:
    """Whether the train extra's packages import (the PPO figures need them)."""
    from buv_gym.args import missing_modules
    from training.config import TRAIN_MODULES

    return not missing_modules(TRAIN_MODULES)


EPISODE_STEPS = 2 * MAX_EPISODE_STEPS  # two of the registered task's episodes


def _median_rate(run: Callable[[], int], repeats: int) -> float:
    """Median over ``repeats`` of (steps done by ``run``) / (its wall time)."""
    return _side_by_side({"run": run}, repeats)["run"]


def _side_by_side(runs: dict[str, Callable[[], int]], repeats: int) -> dict[str, float]:
    """Median over ``repeats`` of (steps done) / (wall time) of each of ``runs``, their repetitions taken in
    turn (the order reversed every other round), so that a change of the machine's speed during the
    measurement falls on all of them alike."""
    rates: dict[str, list[float]] = {name: [] for name in runs}
    names = list(runs)
    for r in range(repeats):
        for name in names if r % 2 == 0 else names[::-1]:
            t0 = time.perf_counter()
            n = runs[name]()
            rates[name].append(n / (time.perf_counter() - t0))
    return {name: statistics.median(v) for name, v in rates.items()}


def _single_env_run(env_id: str, steps: int, **kwargs: Any) -> Callable[[], int]:
    """A run of ``steps`` steps of ``gym.make(env_id)`` with pre-sampled actions (resets included)."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    for a in actions[:100]:  # warm-up (compilation, caches)
        env.step(a)

    def run() -> int:
        env.reset(seed=0)
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        return steps

    return run


def single_env_rates(env_ids: tuple[str, ...], steps: int, repeats: int) -> dict[str, float]:
    """Steps per second of ``gym.make(env_id)`` with pre-sampled actions (resets included) for each of
    ``env_ids``, measured side by side (:func:`_side_by_side`)."""
    return _side_by_side({env_id: _single_env_run(env_id, steps) for env_id in env_ids}, repeats)


def _vector_run(venv: Any, steps: int) -> Callable[[], int]:
    """A run of ``steps`` steps of a reset and warmed-up vector env with pre-sampled actions; returns its env-steps."""
    venv.reset(seed=0)
    venv.action_space.seed(0)
    actions = [venv.action_space.sample() for _ in range(min(steps, 64))]
    for a in actions[:5]:
        venv.step(a)

    def run() -> int:
        for k in range(steps):
            venv.step(actions[k % len(actions)])
        return steps * venv.num_envs

    return run


def vector_env_rates(env_ids: tuple[str, ...], n: int, steps: int, repeats: int) -> dict[str, float]:
    """Env-steps per second of the native vector env (``vector_entry_point``) of each of ``env_ids`` at
    ``n`` sub-envs, over runs of ``steps`` steps, measured side by side (:func:`_side_by_side`)."""
    venvs = {env_id: gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point") for env_id in env_ids}
    rates = _side_by_side({env_id: _vector_run(venv, steps) for env_id, venv in venvs.items()}, repeats)
    for venv in venvs.values():
        venv.close()
    return rates


def vector_steps(n: int, quick: bool) -> int:
    """Steps of a run of the vector env at ``n``: ~200k (quick) or ~1M env-steps over four runs, and for
    N > 1 at least NOISE_BLOCK + 16 steps, so that every run holds a refill of the sensor noise (every
    vehicle's, on the same step, every NOISE_BLOCK steps), as a long run of training does."""
    from buv_gym.envs.layout import NOISE_BLOCK

    if n == 1:
        return 5_000 if quick else 20_000
    return max(NOISE_BLOCK + 16, (200_000 if quick else 1_000_000) // (n * 4))


def render_rate(repeats: int) -> float:
    """``rgb_array`` frames per second over a whole 60 s episode (1080 frames, the history growing; a frame
    rendered after every step, as RecordVideo asks for them)."""
    env = gym.make(ENV_ID, render_mode="rgb_array", task=None, scenario="paper")
    action = np.full(1, 0.3, dtype=np.float32)

    def run() -> int:
        env.reset(seed=0)
        env.render()
        for _ in range(1080):
            env.step(action)
            env.render()
        return 1081

    rate = _median_rate(run, repeats)
    env.close()
    return rate


def suite_time(seeds: int = 5) -> float:
    """Wall time (s) of one PID + SMC run of the benchmark suite (no files kept)."""
    import tempfile

    from training.benchmark import run_benchmark

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_benchmark(Path(tmp), models=None, n_seeds=seeds, progress=False)
        return time.perf_counter() - t0


def peak_rss_mb(n: int = 4096, steps: int = 200) -> float:
    """Peak RSS (MiB) of a fresh process that builds the vector env at N and steps it (warm cache)."""
    # VmHWM is this process's own high-water mark; ru_maxrss would include the parent's RSS at fork
    code = (
        "import numpy as np, gymnasium as gym, buv_gym\n"
        f"v = gym.make_vec('{ENV_ID}', num_envs={n}, vectorization_mode='vector_entry_point')\n"
        "v.reset(seed=0)\n"
        f"a = np.zeros(({n}, 1), dtype=np.float32)\n"
        f"for _ in range({steps}): v.step(a)\n"
        "print([l.split()[1] for l in open('/proc/self/status') if l.startswith('VmHWM')][0])\n"
    )
    peaks = []
    for _ in range(2):  # the first run may compile (an empty or stale numba cache), the second may not
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        peaks.append(int(out.stdout.strip().splitlines()[-1]) / 1024.0)
    return min(peaks)


def first_use_seconds() -> dict[str, float]:
    """Compile-and-run time of the first single-env step and of the first threaded vector step.

    Measured in a fresh process with an empty numba cache (``NUMBA_CACHE_DIR`` set to a
    temporary folder), then again with that cache filled; and in a third fresh process with
    another empty cache that only builds and steps the threaded vector env (N = 512), which
    compiles the serial kernel as part of the threaded one.
    """
    import os
    import tempfile

    code = (
        "import time; t0 = time.perf_counter()\n"
        "import numpy as np, gymnasium as gym, buv_gym\n"
        f"e = gym.make('{ENV_ID}'); e.reset(seed=0); e.step(np.zeros(1, dtype=np.float32))\n"
        "t1 = time.perf_counter()\n"
        f"v = gym.make_vec('{ENV_ID}', num_envs=512, vectorization_mode='vector_entry_point')\n"
        "v.reset(seed=0); v.step(np.zeros((512, 1), dtype=np.float32))\n"
        "print(t1 - t0, time.perf_counter() - t1)\n"
    )
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold", "cached"):
            res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
            single, vector = (float(x) for x in res.stdout.split())
            out[f"{label} single env"] = single
            out[f"{label} vector env"] = vector
    vector_only = (
        "import time; t0 = time.perf_counter()\n"
        "import numpy as np, gymnasium as gym, buv_gym\n"
        f"v = gym.make_vec('{ENV_ID}', num_envs=512, vectorization_mode='vector_entry_point')\n"
        "v.reset(seed=0); v.step(np.zeros((512, 1), dtype=np.float32))\n"
        "print(time.perf_counter() - t0)\n"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        res = subprocess.run([sys.executable, "-c", vector_only], capture_output=True, text=True, check=True, env=env)
        out["cold vector env alone"] = float(res.stdout)
    return out


def ppo_fps(kind: str, n_envs: int, timesteps: int) -> float:
    """PPO training frames per second (ppo.yml hyperparameters) on the given vec-env kind."""
    import tempfile

    from training import train as T
    from training.config import resolve_config

    cfg = resolve_config("ppo", 0, timesteps, None, {}, n_envs=n_envs, vec_env=kind, eval_freq=10**9,
                           checkpoint_freq=10**9)  # fmt: skip
    hp = dict(cfg.hyperparams)
    # keep a rollout a fixed size in frames so the kinds do the same learning work
    hp["n_steps"] = max(8, 8192 // n_envs)
    cfg.hyperparams = hp
    with tempfile.TemporaryDirectory() as tmp:
        summary = T.train(cfg, Path(tmp), progress_bar=False)
    return float(summary["fps"])


def step_profile(repeats: int = 5, steps: int = 20_000) -> dict[str, float]:
    """Where a single-env step's time goes (median microseconds per step), and one RHS evaluation (ns).

    Layers, outermost first: ``gym.make`` wrappers (TimeLimit, OrderEnforcing, PassiveEnvChecker)
    around ``BUVDepthEnv.step``, which calls ``DepthTask.step_single`` (the action's check, the compiled
    task step through its bound overload) and builds the observation and info; beside it
    ``DepthTask.step``, the general path (check_action's array, the dispatcher); and ``reset()``.
    """
    from numba import njit

    from buv_gym.dynamics import kernel as K

    env = gym.make(ENV_ID)
    env.reset(seed=0)
    u = env.unwrapped
    task = u.task  # type: ignore[attr-defined]
    a = np.array([0.3], dtype=np.float32)
    a2 = task.check_action(a)

    def per_step(f: Callable[[], Any]) -> float:
        f()
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(steps):
                f()
            times.append((time.perf_counter() - t0) / steps * 1e6)
        env.reset(seed=0)
        return statistics.median(times)

    out = {
        "gym.make step": per_step(lambda: env.step(a)),
        "BUVDepthEnv.step": per_step(lambda: u.step(a)),
        "DepthTask.step_single (the single env's path)": per_step(lambda: task.step_single(a)),
        "DepthTask.step (the general path)": per_step(lambda: task.step(a2)),
        "info dict": per_step(lambda: task.info_single()),
    }
    resets = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(200):
            env.reset()
        resets.append((time.perf_counter() - t0) / 200 * 1e6)
    out["reset (us a reset)"] = statistics.median(resets)
    from buv_gym.envs import step as step_module
    from buv_gym.envs.boundary import KernelTable
    from buv_gym.envs.threads import step_chunk

    sim = task.sim
    # a compiled step of no vehicle: numba's dispatch of the arguments alone, and the bound overload's call
    none = KernelTable({**task.kernel.sources(), "active": np.zeros(1, dtype=np.bool_)}).row()
    out["compiled step call, no vehicle (dispatch)"] = per_step(lambda: step_chunk(0, 0, none))
    args = (0, 0, none)
    entry = step_module.compiled_entry(step_module.task_step, args)
    out["compiled step call, no vehicle (bound overload)"] = per_step(lambda: entry(*args))
    block = np.zeros(K.BLOCK_SIZE)
    vehicles = np.zeros((K.LANES, 12))
    vehicles[:, 2] = 3.0  # submerged
    vehicles[:, 4] = np.linspace(-0.1, 0.1, K.LANES)
    vehicles[:, 6:] = 0.1
    lanes = np.repeat(sim.M_inv[0].reshape(36, 1), K.LANES, axis=1).reshape(1, -1)  # M^-1 in every lane
    tbar = np.full((K.LANES, 2), float(sim.model.side_thrust(2.0)))  # 2 Hz, built up
    K.load_block(block, 0, K.LANES, vehicles, np.zeros((K.LANES, 2)), np.full((K.LANES, 2), 2.0), tbar,
                 np.full((K.LANES, 2), 1.5), np.zeros((K.LANES, 4)), np.repeat(sim.envp[:1], K.LANES, 0),
                 lanes, sim.p)  # fmt: skip
    for i in range(12):
        block[(K.R_XS + i) * K.LANES : (K.R_XS + i + 1) * K.LANES] = block[
            (K.R_X + i) * K.LANES : (K.R_X + i + 1) * K.LANES
        ]

    @njit
    def rhs_loop(n, lanes, S, tail, MRB, MA0, p):
        for _ in range(n):
            K.rhs_block(S, lanes, 0.01, tail, MRB, MA0, p)

    def rhs_ns(lanes: int) -> float:
        """ns per call of the right-hand side on a block of ``lanes`` vehicles."""
        rhs_loop(10, lanes, block, sim.tail, sim.M_RB, sim.M_A0, sim.p)
        ns = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            rhs_loop(50_000, lanes, block, sim.tail, sim.M_RB, sim.M_A0, sim.p)
            ns.append((time.perf_counter() - t0) / 50_000 * 1e9)
        return statistics.median(ns)

    out[f"one RHS evaluation per vehicle, block of {K.LANES} (ns)"] = rhs_ns(K.LANES) / K.LANES
    # the single env's block holds one vehicle: the loop runs one lane, unvectorised
    out["one RHS evaluation, block of 1 (the single env's) (ns)"] = rhs_ns(1)
    out["RHS evaluations per step"] = 4 * sim.n_substeps
    return out


def vector_profile(n: int = 1024, repeats: int = 5, steps: int = 200) -> dict[str, float]:
    """Where a native vector-env step's time goes at ``n`` vehicles (median microseconds per step).

    The full ``step`` (random actions, autoresets included), then the compiled kernel alone on
    the worker threads and on one thread, called directly with the env's arrays (without the noise
    refills of every NOISE_BLOCK steps, which the full step's runs may hold). The rest of the full step
    is Python: action check, bookkeeping, observation cast, infos. Then ``reset()`` of every sub-env
    and of one (``options={"reset_mask": ...}``).
    """
    from buv_gym.dynamics import kernel as K
    from buv_gym.envs import threads
    from buv_gym.envs.boundary import KernelTable

    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    venv.action_space.seed(0)
    actions = [venv.action_space.sample() for _ in range(64)]
    task = venv.unwrapped.task  # type: ignore[attr-defined]
    n_threads_max = max(2, threads.step_threads())
    table = KernelTable({**task.kernel.sources(), "active": np.ones(n, dtype=np.bool_)}, rows=n_threads_max)
    for r in range(n_threads_max):
        table.point("block", np.zeros(K.BLOCK_SIZE), row=r)

    def per_step(f: Callable[[int], Any]) -> float:
        for k in range(5):
            f(k)
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for k in range(steps):
                f(k)
            times.append((time.perf_counter() - t0) / steps * 1e6)
        return statistics.median(times)

    def kernel(k: int, n_threads: int) -> None:
        task.noise_idx[:] = 0  # no noise refill within the kernel's own timing
        if n_threads > 1:
            threads.pool().run(n, [table.row(r) for r in range(n_threads)])
        else:
            threads.step_chunk(0, n, table.row(0))

    out = {"vector env step": per_step(lambda k: venv.step(actions[k % len(actions)]))}
    out[f"kernel on {n_threads_max} threads"] = per_step(lambda k: kernel(k, n_threads_max))
    out["kernel on one thread"] = per_step(lambda k: kernel(k, 1))
    out["kernel on one thread, per vehicle (ns)"] = out["kernel on one thread"] * 1e3 / n
    one = np.zeros(n, dtype=np.bool_)
    one[n // 2] = True
    for label, options, count in ((f"reset of all {n} sub-envs, us a sub-env", None, 3),
                                  ("reset of one sub-env, us", {"reset_mask": one}, 100)):  # fmt: skip
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(count):
                venv.reset(options=options)
            times.append((time.perf_counter() - t0) / count * 1e6 / (n if options is None else 1))
        out[label] = statistics.median(times)
    venv.close()
    return out


def run(quick: bool = False, repeats: int = 5) -> dict[str, Any]:
    steps = 5_000 if quick else 20_000
    res: dict[str, Any] = {"repeats": repeats}
    res["single"] = single_env_rates((ENV_ID, "Pendulum-v1"), steps, repeats)
    res["vector"] = {}
    for n in VECTOR_SIZES:
        res["vector"][n] = vector_env_rates((ENV_ID, "CartPole-v1"), n, vector_steps(n, quick), repeats)
    # over whole episodes from a reset (the default's 1080 steps, twice): the noise refills of every 256
    # steps and the autoresets (each a reset of its vehicle) counted, as a run of training sees them
    res["vector_episodes"] = vector_env_rates((ENV_ID, "CartPole-v1"), 1024, EPISODE_STEPS, 1)
    res["render_fps"] = render_rate(1 if quick else repeats)
    res["suite_seconds"] = suite_time(seeds=1 if quick else 5)
    res["suite_seeds"] = 1 if quick else 5
    res["peak_rss_mb_n4096"] = peak_rss_mb()
    res["first_use_s"] = first_use_seconds()
    ppo_steps = 20_000 if quick else 100_000
    if has_train_extra():
        res["ppo_fps"] = {
            "native x32": ppo_fps("native", 32, ppo_steps),
            "DummyVecEnv x8": ppo_fps("dummy", 8, ppo_steps),
            "SubprocVecEnv x8": ppo_fps("subproc", 8, ppo_steps),
            "DummyVecEnv x32": ppo_fps("dummy", 32, ppo_steps),
        }
    res["profile"] = step_profile(repeats, steps)
    res["vector_profile_n1024"] = vector_profile(1024, repeats, 50 if quick else 200)
    return res


def format_report(res: dict[str, Any]) -> str:
    s = res["single"]
    lines = [
        f"medians over {res['repeats']} repetitions",
        "",
        "| what | BUVDepth-v0 | yardstick | ratio |",
        "|---|---|---|---|",
        f"| single env via gym.make, steps/s | {s['BUVDepth-v0']:,.0f} | Pendulum-v1 {s['Pendulum-v1']:,.0f} | "
        f"{s['BUVDepth-v0'] / s['Pendulum-v1']:.2f} |",
    ]
    for n, v in res["vector"].items():
        lines.append(
            f"| native vector env N={n}, env-steps/s | {v['BUVDepth-v0']:,.0f} | CartPole-v1 {v['CartPole-v1']:,.0f} | "
            f"{v['BUVDepth-v0'] / v['CartPole-v1']:.3f} |"
        )
    ve = res.get("vector_episodes")
    if ve:
        lines.append(
            f"| native vector env N=1024 over two whole episodes ({EPISODE_STEPS:,} steps from a reset: "
            f"autoresets and noise refills included), env-steps/s | {ve['BUVDepth-v0']:,.0f} | "
            f"CartPole-v1 {ve['CartPole-v1']:,.0f} | {ve['BUVDepth-v0'] / ve['CartPole-v1']:.3f} |"
        )
    lines += [
        f"| rgb_array render over a 60 s episode (step + frame), frames/s | {res['render_fps']:,.0f} | "
        f"a video of the episode: {1081 / res['render_fps']:.1f} s | |",
        f"| PID + SMC benchmark suite ({res['suite_seeds']} seeds), s | {res['suite_seconds']:.1f} | | |",
        f"| peak RSS, vector env N=4096 (warm numba cache), MiB | {res['peak_rss_mb_n4096']:.0f} | | |",
        "| first use: import + compile + first step, s (empty numba cache / filled) | "
        f"single env {res['first_use_s']['cold single env']:.1f} / {res['first_use_s']['cached single env']:.1f} | "
        f"+ threaded vector env {res['first_use_s']['cold vector env']:.1f} / "
        f"{res['first_use_s']['cached vector env']:.1f} | |",
        "| first use of the threaded vector env alone (N=512, empty cache), s | "
        f"{res['first_use_s']['cold vector env alone']:.1f} | | |",
    ]
    p = res.get("ppo_fps")
    if p:
        lines += [
            f"| PPO training, frames/s | native x32: {p['native x32']:,.0f} | "
            f"DummyVecEnv x8: {p['DummyVecEnv x8']:,.0f} | {p['native x32'] / p['DummyVecEnv x8']:.2f} |",
            f"| PPO training, frames/s, other setups | SubprocVecEnv x8: {p['SubprocVecEnv x8']:,.0f} | "
            f"DummyVecEnv x32: {p['DummyVecEnv x32']:,.0f} | |",
        ]
    else:
        lines.append(f"| PPO training, frames/s | not measured: {_TRAIN_NOTE} | | |")
    lines += [
        "",
        "single-env step profile (median microseconds per step; each layer includes the ones below it)",
        "",
        "| layer | time |",
        "|---|---|",
    ]
    lines += [f"| {k} | {v:.2f} |" for k, v in res["profile"].items()]
    if "vector_profile_n1024" in res:
        lines += [
            "",
            "native vector env step at N=1024 (median microseconds per step)",
            "",
            "| part | time |",
            "|---|---|",
        ]
        lines += [f"| {k} | {v:.1f} |" for k, v in res["vector_profile_n1024"].items()]
    return "\n".join(lines)


def vector_only(sizes: tuple[int, ...], repeats: int) -> str:
    """The native vector env against CartPole-v1's at ``sizes``, alone in this process."""
    lines = [f"medians over {repeats} repetitions", "", "| N | BUVDepth-v0, env-steps/s | CartPole-v1 | ratio |",
             "|---|---|---|---|"]  # fmt: skip
    for n in sizes:
        rates = vector_env_rates((ENV_ID, "CartPole-v1"), n, vector_steps(n, quick=False), repeats)
        ours, theirs = rates[ENV_ID], rates["CartPole-v1"]
        lines.append(f"| {n} | {ours:,.0f} | {theirs:,.0f} | {ours / theirs:.3f} |")
    return "\n".join(lines)


def _cmd_bench(args: argparse.Namespace) -> int:
    from buv_gym.args import check_out_file
    from buv_gym.envs.task import check_memory
    from buv_gym.errors import UserError

    json_path = check_out_file(args.json, "--json") if args.json else None
    if args.vector_only is not None:
        try:
            sizes = tuple(int(x) for x in args.vector_only.split(","))
        except ValueError:
            raise UserError(f"--vector-only takes sizes like 1024 or 64,1024, got {args.vector_only!r}") from None
        if not sizes or min(sizes) < 1:
            raise UserError(f"--vector-only sizes must be positive, got {args.vector_only!r}")
        for n in sizes:
            try:
                check_memory(n)
            except ValueError as exc:
                raise UserError(f"--vector-only {n}: {exc}") from None
        print(vector_only(sizes, args.repeats))
        return 0
    res = run(quick=args.quick, repeats=args.repeats)
    res["provenance"] = provenance()
    print(format_report(res))
    if json_path is not None:
        tmp = json_path.with_name(json_path.name + ".tmp")
        tmp.write_text(json.dumps(res, indent=2, default=str) + "\n")
        os.replace(tmp, json_path)
    return 0


def register_cli(sub: Any, help_text: str) -> None:
    from buv_gym.args import whole_number

    p = sub.add_parser("bench", help=help_text, description=help_text + " " + _TRAIN_NOTE)
    p.add_argument("--quick", action="store_true", help="fewer steps, about a minute (default: off)")
    p.add_argument(
        "--repeats",
        type=whole_number(1, 1000),
        default=5,
        help="repetitions per figure, the median is reported (default: 5)",
    )
    p.add_argument("--json", default=None, help="also write the figures to this JSON file (default: none)")
    p.add_argument(
        "--vector-only",
        default=None,
        metavar="N[,N...]",
        help="only the native vector env against CartPole-v1's, at these sizes, in a process of its own "
        "(default: off, the full bench)",
    )
    p.set_defaults(func=_cmd_bench)
