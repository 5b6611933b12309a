"""Where the native vector env's step at N = 1024 spends its time, part by part.

    python scripts/vector_step_parts.py

Prints, per vehicle on one thread (ns): the fin drive, the physics (load, RK4 with its 8 right-hand
sides, store) and the whole compiled step (the rest: actuation and sensing), each timed in compiled
loops over the env's own arrays after 50 steps (the noise blocks' cursor reset between repetitions,
so no refill is timed); then the step's Python alone (us a step: the vector env's ``step`` with the
kernel's threads replaced by a no-op); then NumPy's and the kernel's draws of the sensor noise blocks.
Medians of repetitions; one process, so compare the parts with each other.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from numba import njit

import buv_gym  # noqa: F401  (registers BUVDepth-v0)
from buv_gym.dynamics import kernel as K
from buv_gym.envs import step as S
from buv_gym.envs import threads
from buv_gym.envs.boundary import field
from buv_gym.envs.noise import draw_blocks

N = 1024


@njit
def _drive(table: np.ndarray, n: int, reps: int, with_drive: bool) -> None:
    active, f_cmd, state, vc = field(table, "active"), field(table, "f_cmd"), field(table, "state"), field(table, "vc")
    freq, lag, tbar, envp, p = (
        field(table, "freq"),
        field(table, "lag"),
        field(table, "tbar"),
        field(table, "envp"),
        field(table, "p"),
    )
    f_grid, t_grid, dt, block = (
        field(table, "f_grid"),
        field(table, "t_grid"),
        field(table, "dt"),
        field(table, "block"),
    )
    lag0, freq0 = lag.copy(), freq.copy()
    for _ in range(reps):
        lag[:] = lag0
        freq[:] = freq0
        if with_drive:
            K.fin_drive_batch(0, n, active, f_cmd, state, vc, freq, lag, tbar, envp, p, f_grid, t_grid, dt, block)


@njit
def _physics(table: np.ndarray, n: int, reps: int, with_physics: bool) -> None:
    active, state, phase, freq = (
        field(table, "active"),
        field(table, "state"),
        field(table, "phase"),
        field(table, "freq"),
    )
    tbar, delta, vc, envp = field(table, "tbar"), field(table, "delta"), field(table, "vc"), field(table, "envp")
    M_lanes, tail, M_RB, M_A0, p = (
        field(table, "M_lanes"), field(table, "tail"), field(table, "M_RB"), field(table, "M_A0"), field(table, "p")
    )  # fmt: skip
    dt, n_sub, fin_z, block = field(table, "dt"), field(table, "n_sub"), field(table, "fin_z"), field(table, "block")
    state0, phase0 = state.copy(), phase.copy()
    for _ in range(reps):
        st, ph = state0.copy(), phase0.copy()
        if with_physics:
            K.step_batch(0, n, active, st, ph, freq, tbar, delta, vc, envp, M_lanes, tail, M_RB, M_A0, p, dt, n_sub,
                         fin_z, block)  # fmt: skip


def _ns_per_vehicle(run: Callable[[int], None], reps: int = 200) -> float:
    run(2)
    out = []
    for _ in range(7):
        t0 = time.perf_counter()
        run(reps)
        out.append((time.perf_counter() - t0) / reps / N * 1e9)
    return statistics.median(out)


def main() -> None:
    venv = gym.make_vec("BUVDepth-v0", num_envs=N, vectorization_mode="vector_entry_point", max_episode_steps=10**9)
    venv.reset(seed=0)
    venv.action_space.seed(0)
    actions = [venv.action_space.sample() for _ in range(64)]
    for k in range(50):
        venv.step(actions[k % 64])
    task = venv.unwrapped.task  # type: ignore[attr-defined]
    # the step's own info arrays (padded rows, as the step writes them)
    info, info_prev = task._new_info(), task._new_info()
    info[...] = task.info
    info_prev[...] = task.info
    task.kernel.point("info", info)
    task.kernel.point("info_prev", info_prev)
    table = task.kernel.row(0)
    cursor = task.noise_idx.copy()

    def whole(reps: int) -> None:
        for _ in range(reps):
            task.noise_idx[:] = cursor
            S.task_step(0, N, table)

    drive = _ns_per_vehicle(lambda r: _drive(table, N, r, True)) - _ns_per_vehicle(lambda r: _drive(table, N, r, False))
    physics = _ns_per_vehicle(lambda r: _physics(table, N, r, True)) - _ns_per_vehicle(
        lambda r: _physics(table, N, r, False)
    )
    step = _ns_per_vehicle(whole)
    print(f"compiled step, ns a vehicle on one thread: {step:.1f}")
    print(f"  fin drive {drive:.1f}, physics {physics:.1f}, the rest (actuation, sensing) {step - drive - physics:.1f}")
    task.kernel.point("info", task.info)

    pool = threads.pool()
    run = pool.run
    pool.run = lambda n, tables: None  # type: ignore[method-assign]
    try:
        for k in range(20):
            venv.step(actions[k % 64])
        t0 = time.perf_counter()
        for k in range(500):
            venv.step(actions[k % 64])
        print(f"the step's Python alone (kernel skipped), us a step: {(time.perf_counter() - t0) / 500 * 1e6:.1f}")
    finally:
        pool.run = run  # type: ignore[method-assign]

    rngs = [np.random.default_rng(s) for s in range(N)]
    blocks = np.zeros_like(task.noise)
    t0 = time.perf_counter()
    for e in range(N):
        rngs[e].standard_normal(out=blocks[e])
    numpy_ms = (time.perf_counter() - t0) * 1e3
    idx = np.arange(N)
    draw_blocks(idx, task.rngs.table, blocks, np.zeros(N, dtype=np.int64), np.arange(3))  # compiled before timing
    t0 = time.perf_counter()
    draw_blocks(idx, task.rngs.table, blocks, np.zeros(N, dtype=np.int64), np.arange(3))
    ours_ms = (time.perf_counter() - t0) * 1e3
    print(
        f"noise blocks of {N} vehicles ({blocks[0].size} values each), ms: numpy {numpy_ms:.2f}, compiled {ours_ms:.2f}"
    )
    venv.close()


if __name__ == "__main__":
    main()
