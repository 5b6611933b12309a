"""Stepping a large batch on worker threads: the compiled step releases the GIL, so chunks of
vehicles run side by side on Python threads (one pool per process)."""

from __future__ import annotations

import math
import os
import queue
import threading
import time
from collections.abc import Callable

import numba
import numpy as np

from buv_gym.dynamics import kernel as K
from buv_gym.envs import step as step_module

PARALLEL_MIN_ENVS = 512  # below this, one thread steps all vehicles (threads cost ~50-100 us a step)


def step_chunk(lo: int, hi: int, table: np.ndarray) -> None:
    """``step.task_step`` on vehicles lo..hi-1 (looked up at call time, so tests can replace it)."""
    step: Callable[..., None] = step_module.task_step
    step(lo, hi, table)


class _StepThreads:
    """Worker threads that run chunks of a control step next to the calling thread.

    ``task_step`` releases the GIL (``nogil``), so chunks of vehicles run truly in
    parallel on Python threads. This costs no compilation beyond the serial kernel's
    (numba's parallel loop compiled the whole kernel a second time, 5-9 s), and an idle
    worker blocks on its queue instead of spinning. One pool serves every task in the
    process; each call waits for its own chunks only.
    """

    def __init__(self) -> None:
        self._inboxes: list[queue.SimpleQueue] = []
        self._lock = threading.Lock()
        # the calling thread's share of the blocks relative to one worker's, per (n, threads):
        # a worker starts some 20-50 us late (wake-up, GIL, argument unboxing), so the caller
        # takes a little more, adapted so that all chunks finish together
        self._caller_weight: dict[tuple[int, int], float] = {}

    def _ensure(self, n_workers: int) -> None:
        with self._lock:
            while len(self._inboxes) < n_workers:
                inbox: queue.SimpleQueue = queue.SimpleQueue()
                threading.Thread(target=self._work, args=(inbox,), name="buv-gym-step", daemon=True).start()
                self._inboxes.append(inbox)

    @staticmethod
    def _work(inbox: queue.SimpleQueue) -> None:
        while True:
            lo, hi, table, done = inbox.get()
            try:
                step_chunk(lo, hi, table)
                done.put(time.perf_counter())
            except BaseException as exc:  # handed to the caller, which raises it
                done.put(exc)

    def run(self, n: int, tables: list[np.ndarray]) -> None:
        """Step vehicles 0..n-1 in ``len(tables)`` chunks of whole blocks, one per thread, each on its own
        kernel table (the rows of a :class:`buv_gym.envs.boundary.KernelTable`: one scratch block each).

        Any partition gives the same numbers (each vehicle's arithmetic is independent of
        its chunk), so adapting the chunk sizes does not change results.
        """
        n_chunks = len(tables)
        self._ensure(n_chunks - 1)
        n_blocks = (n + K.LANES - 1) // K.LANES
        key = (n, n_chunks)
        w = self._caller_weight.get(key, 1.0)
        first = min(n_blocks, round(n_blocks * w / (w + n_chunks - 1)))
        rest = n_blocks - first
        bounds = [0] + [min(n, (first + c * rest // (n_chunks - 1)) * K.LANES) for c in range(n_chunks)]
        done: queue.SimpleQueue = queue.SimpleQueue()
        t0 = time.perf_counter()
        for c in range(1, n_chunks):
            self._inboxes[c - 1].put((bounds[c], bounds[c + 1], tables[c], done))
        error: BaseException | None = None
        try:
            step_chunk(bounds[0], bounds[1], tables[0])
        except BaseException as exc:
            error = exc
        t_caller = time.perf_counter() - t0
        t_workers = 0.0
        for _ in range(1, n_chunks):
            result = done.get()
            if isinstance(result, BaseException):
                error = error or result
            else:
                t_workers = max(t_workers, result - t0)
        if error is not None:
            raise error
        if first > 0 and rest > 0 and t_caller > 0.0:
            # damped multiplicative step towards equal finishing times
            self._caller_weight[key] = min(2.0, max(0.5, w * math.sqrt(t_workers / t_caller)))


_THREADS = _StepThreads()


def _forget_threads_after_fork() -> None:
    # a forked child has none of the parent's worker threads: start its own when needed
    global _THREADS
    _THREADS = _StepThreads()


def pool() -> _StepThreads:
    """This process's pool of stepping threads."""
    return _THREADS


os.register_at_fork(after_in_child=_forget_threads_after_fork)


def step_threads() -> int:
    """Threads a large batch is stepped on: ``NUMBA_NUM_THREADS`` (default: the CPUs numba sees)."""
    return max(1, int(getattr(numba.config, "NUMBA_NUM_THREADS", 1)))
