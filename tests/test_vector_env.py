"""The threaded step of large vector envs: same numbers as one thread, errors reach the caller."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import buv_gym  # noqa: F401  (registers BUVDepth-v0)
from buv_gym.envs import task as task_module
from buv_gym.envs import threads as threads_module


def test_threaded_step_equals_one_thread(monkeypatch):
    """A batch large enough to be stepped on several threads gives bit-identical results to one thread."""
    kw = dict(current_speed=None, depth_noise_std=0.01, buoyancy_margin_range=(10.0, 14.0), scenario="random_steps")
    n = task_module.PARALLEL_MIN_ENVS + 37  # not a multiple of the block width
    runs = []
    for threads in (1, 3):
        monkeypatch.setattr(task_module, "step_threads", lambda threads=threads: threads)
        venv = gym.make_vec("BUVDepth-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)
        obs, _ = venv.reset(seed=11)
        rng = np.random.default_rng(5)
        out = [obs]
        for _ in range(60):
            obs, rew, term, trunc, info = venv.step(rng.uniform(-1, 1, (n, 1)).astype(np.float32))
            out += [term[:, None], trunc[:, None]]
            out += [obs, rew[:, None], info["depth"][:, None], info["fin_force_z"][:, None]]
        runs.append(np.concatenate(out, axis=1))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_an_error_on_a_worker_thread_reaches_the_caller(monkeypatch):
    calls = []

    def failing_serve(mailbox, spin_cycles, step):
        raise RuntimeError("worker failed")

    monkeypatch.setattr(threads_module, "_serve", failing_serve)
    monkeypatch.setattr(threads_module, "step_chunk", lambda lo, hi, table: calls.append((lo, hi)))
    pool = threads_module._StepThreads()  # a pool of its own: its workers run the failing loop
    tables = [np.empty(1, dtype=np.int64) for _ in range(2)]
    with pytest.raises(RuntimeError, match="worker failed"):
        pool.run(64, tables)
    assert calls == [(0, 32)]  # the caller stepped its chunk; the worker's error came back, none hangs
    with pytest.raises(RuntimeError, match="worker failed"):  # and again: the worker is ready for the next
        pool.run(64, tables)


def test_a_worker_that_went_idle_is_woken_and_gives_the_same_numbers(monkeypatch):
    """Steps further apart than a worker's spin (it blocks, the next step wakes it) and steps back to back
    (it spins) give the same numbers; no step waits for a chunk that was never run."""
    import time

    n = task_module.PARALLEL_MIN_ENVS
    monkeypatch.setattr(task_module, "step_threads", lambda: 2)
    runs = []
    for pause in (0.0, 5 * threads_module.SPIN_SECONDS):
        venv = gym.make_vec("BUVDepth-v0", num_envs=n, vectorization_mode="vector_entry_point")
        venv.reset(seed=2)
        out = []
        for k in range(30):
            if pause:
                time.sleep(pause)
            obs, *_ = venv.step(np.full((n, 1), 0.2 if k % 2 else -0.1, dtype=np.float32))
            out.append(obs)
        runs.append(np.concatenate(out))
    np.testing.assert_array_equal(runs[0], runs[1])


def _step_threaded_in_child(conn):
    venv = gym.make_vec("BUVDepth-v0", num_envs=task_module.PARALLEL_MIN_ENVS, vectorization_mode="vector_entry_point")
    venv.reset(seed=3)
    obs, *_ = venv.step(np.zeros((task_module.PARALLEL_MIN_ENVS, 1), dtype=np.float32))
    conn.send(float(obs.sum()))


def test_threaded_step_works_in_a_forked_child():
    """A child forked after the parent stepped on worker threads starts its own (no deadlock)."""
    import multiprocessing as mp

    n = task_module.PARALLEL_MIN_ENVS
    venv = gym.make_vec("BUVDepth-v0", num_envs=n, vectorization_mode="vector_entry_point")
    venv.reset(seed=3)
    expected = float(venv.step(np.zeros((n, 1), dtype=np.float32))[0].sum())
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_step_threaded_in_child, args=(child,))
    proc.start()
    assert parent.poll(120), "the forked child did not finish its threaded step"
    assert parent.recv() == expected
    proc.join(10)


def test_infos_handed_out_are_not_overwritten_later():
    venv = gym.make_vec("BUVDepth-v0", num_envs=5, vectorization_mode="vector_entry_point", max_episode_steps=3)
    venv.reset(seed=1)
    _, _, _, _, info = venv.step(np.ones((5, 1), dtype=np.float32))
    kept = {k: np.array(v, copy=True) for k, v in info.items() if isinstance(v, np.ndarray) and v.dtype != object}
    for _ in range(4):  # steps, a truncation and its autoreset
        venv.step(-np.ones((5, 1), dtype=np.float32))
    venv.reset(seed=2)
    for k, v in kept.items():
        np.testing.assert_array_equal(info[k], v, err_msg=k)
