"""Stepping a large batch on worker threads: the compiled step runs without the GIL, so chunks of
vehicles run side by side on Python threads (one pool per process), handed over through atomic
mailboxes in compiled code."""

from __future__ import annotations

import math
import os
import queue
import threading
import time
from collections.abc import Callable

import numba
import numpy as np
from numba import njit

from buv_gym.dynamics import kernel as K
from buv_gym.envs import step as step_module
from buv_gym.envs.atomics import (
    atomic_load,
    atomic_store,
    call_compiled,
    compiled_address,
    cycle_counter,
    int64_table_at,
)

PARALLEL_MIN_ENVS = 512  # below this, one thread steps all vehicles (threads cost ~50-100 us a step)


def step_chunk(lo: int, hi: int, table: np.ndarray) -> None:
    """``step.task_step`` on vehicles lo..hi-1 (looked up at call time, so tests can replace it)."""
    step: Callable[..., None] = step_module.task_step
    step(lo, hi, table)


# A worker's mailbox (int64, one cache line): the caller posts a chunk (its range and kernel table) and
# bumps SEQ; the worker runs it and sets DONE to SEQ, and the cycle counter at its end in T_DONE.
_SEQ, _DONE, _STATE, _LO, _HI, _TADDR, _TLEN, _T_DONE, _STATUS = range(9)
_IDLE, _SERVING = 0, 1
# a worker spins this long for the next chunk before it blocks: back-to-back steps hand their chunks
# over in about a microsecond (a blocked thread's wake-up costs 10-30 us); between steps further apart
# (a policy's forward pass) it blocks after this much of its core's time
SPIN_SECONDS = 100e-6
_give_core_away: Callable[[], None] = getattr(os, "sched_yield", lambda: time.sleep(0))


@njit(cache=True, nogil=True)
def _serve(mailbox: np.ndarray, spin_cycles: int, step: int) -> None:
    """A worker's compiled loop, without the GIL: run each chunk posted to ``mailbox`` (the compiled
    ``task_step`` at address ``step``), and return once none has come for ``spin_cycles`` cycles (after
    saying so in STATE, and looking once more)."""
    atomic_store(mailbox, _STATE, _SERVING)
    last = atomic_load(mailbox, _DONE)
    idle_since = cycle_counter()
    while True:
        seq = atomic_load(mailbox, _SEQ)
        if seq != last:
            table = int64_table_at(mailbox[_TADDR], mailbox[_TLEN])
            mailbox[_STATUS] = call_compiled(step, mailbox[_LO], mailbox[_HI], table)
            mailbox[_T_DONE] = cycle_counter()
            atomic_store(mailbox, _DONE, seq)
            last = seq
            idle_since = cycle_counter()
        elif cycle_counter() - idle_since > spin_cycles:
            atomic_store(mailbox, _STATE, _IDLE)
            if atomic_load(mailbox, _SEQ) == last:  # else a chunk came as it went idle: serve it
                return
            atomic_store(mailbox, _STATE, _SERVING)


@njit(cache=True, nogil=True)
def _post(mailbox: np.ndarray, lo: int, hi: int, table: np.ndarray) -> tuple[int, bool]:
    """Post vehicles lo..hi-1 on ``table``; returns the chunk's number and whether the worker is idle
    (blocked: the caller wakes it)."""
    mailbox[_LO] = lo
    mailbox[_HI] = hi
    mailbox[_TADDR] = table.ctypes.data
    mailbox[_TLEN] = table.size
    seq = mailbox[_SEQ] + 1
    atomic_store(mailbox, _SEQ, seq)
    return seq, atomic_load(mailbox, _STATE) == _IDLE


@njit(cache=True, nogil=True)
def _wait(mailbox: np.ndarray, seq: int, spin_cycles: int) -> int:
    """Wait, without the GIL, up to ``spin_cycles`` cycles for chunk ``seq`` to be done; the cycle counter
    at its end, or -1 if it is not done yet."""
    start = cycle_counter()
    while atomic_load(mailbox, _DONE) != seq:
        if cycle_counter() - start > spin_cycles:
            return -1
    return mailbox[_T_DONE]


def _wait_for(mailbox: np.ndarray, seq: int, spin_cycles: int) -> int:
    """:func:`_wait` until chunk ``seq`` is done, giving the core away between spins: on a machine with
    more busy threads than cores the worker may be waiting for this very core."""
    while (t_done := _wait(mailbox, seq, spin_cycles)) < 0:
        _give_core_away()
    return t_done


@njit(cache=True, nogil=True)
def _give_up(mailbox: np.ndarray) -> None:
    """Mark the posted chunk done (a worker that failed) and the worker idle."""
    mailbox[_T_DONE] = cycle_counter()
    atomic_store(mailbox, _STATE, _IDLE)
    atomic_store(mailbox, _DONE, atomic_load(mailbox, _SEQ))


@njit(cache=True, nogil=True)
def _now() -> int:
    return cycle_counter()


def _cycles_per_second() -> float:
    """The cycle counter's rate, measured over 5 ms (0 if the platform has no counter)."""
    c0, t0 = _now(), time.perf_counter()
    time.sleep(0.005)
    c1, t1 = _now(), time.perf_counter()
    return max(0.0, (c1 - c0) / (t1 - t0))


class _StepThreads:
    """Worker threads that run chunks of a control step next to the calling thread.

    ``task_step`` runs without the GIL, so chunks of vehicles run truly in parallel on Python
    threads. This costs no compilation beyond the serial kernel's (numba's parallel loop compiled
    the whole kernel a second time, 5-9 s). A worker waits for chunks in compiled code
    (:func:`_serve`: atomic loads of its mailbox, no GIL), spinning up to SPIN_SECONDS after each,
    then blocks on its queue until the next chunk wakes it. One pool serves every task in the
    process; calls from several Python threads take turns.
    """

    def __init__(self) -> None:
        self._mailboxes: list[np.ndarray] = []
        self._wakes: list[queue.SimpleQueue] = []
        self._errors: list[BaseException | None] = []
        self._lock = threading.Lock()
        self._spin_cycles = -1  # set when the first worker starts
        self._step_address = 0  # task_step's compiled entry, looked up when the first worker starts
        # the calling thread's share of the blocks relative to one worker's, per (n, threads):
        # adapted so that all chunks finish together
        self._caller_weight: dict[tuple[int, int], float] = {}

    def _ensure(self, n_workers: int) -> None:
        if self._step_address == 0:
            probe = np.zeros(1, dtype=np.int64)
            self._step_address = compiled_address(step_module.task_step, (0, 0, probe))
        if self._spin_cycles < 0:
            rate = _cycles_per_second()
            self._spin_cycles = int(rate * SPIN_SECONDS) if rate > 0 else 0
        while len(self._mailboxes) < n_workers:
            k = len(self._mailboxes)
            self._mailboxes.append(np.zeros(16, dtype=np.int64))
            self._wakes.append(queue.SimpleQueue())
            self._errors.append(None)
            threading.Thread(target=self._work, args=(k,), name="buv-gym-step", daemon=True).start()

    def _work(self, k: int) -> None:
        mailbox, wake = self._mailboxes[k], self._wakes[k]
        while True:
            wake.get()
            try:
                _serve(mailbox, self._spin_cycles, self._step_address)
            except BaseException as exc:  # handed to the caller, which raises it
                self._errors[k] = exc
                _give_up(mailbox)

    def run(self, n: int, tables: list[np.ndarray]) -> None:
        """Step vehicles 0..n-1 in ``len(tables)`` chunks of whole blocks, one per thread, each on its own
        kernel table (the rows of a :class:`buv_gym.envs.boundary.KernelTable`: one scratch block each).

        Any partition gives the same numbers (each vehicle's arithmetic is independent of
        its chunk), so adapting the chunk sizes does not change results.
        """
        with self._lock:
            self._run(n, tables)

    def _run(self, n: int, tables: list[np.ndarray]) -> None:
        n_chunks = len(tables)
        self._ensure(n_chunks - 1)
        n_blocks = (n + K.LANES - 1) // K.LANES
        key = (n, n_chunks)
        w = self._caller_weight.get(key, 1.0)
        first = min(n_blocks, round(n_blocks * w / (w + n_chunks - 1)))
        rest = n_blocks - first
        bounds = [0] + [min(n, (first + c * rest // (n_chunks - 1)) * K.LANES) for c in range(n_chunks)]
        t0 = _now()
        posted = []
        for c in range(1, n_chunks):
            mailbox = self._mailboxes[c - 1]
            seq, idle = _post(mailbox, bounds[c], bounds[c + 1], tables[c])
            if idle:
                self._wakes[c - 1].put(None)
            posted.append(seq)
        error: BaseException | None = None
        try:
            step_chunk(bounds[0], bounds[1], tables[0])
        except BaseException as exc:
            error = exc
        t_caller = _now() - t0
        spin = max(self._spin_cycles // 10, 1)
        t_workers = max(_wait_for(self._mailboxes[c - 1], posted[c - 1], spin) - t0 for c in range(1, n_chunks))
        for c in range(1, n_chunks):
            if self._errors[c - 1] is not None:
                error, self._errors[c - 1] = error or self._errors[c - 1], None
            elif self._mailboxes[c - 1][_STATUS] != 0:
                self._mailboxes[c - 1][_STATUS] = 0
                error = error or RuntimeError("the compiled step failed on a worker thread")
        if error is not None:
            raise error
        if first > 0 and rest > 0 and t_caller > 0 and t_workers > 0:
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
