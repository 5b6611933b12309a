"""Shared machinery of the classical depth controllers: the SB3 ``predict`` interface."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from buv_gym.dynamics.simulator import MAX_FIN_FREQUENCY
from buv_gym.envs.task import OBS_NAMES

DEPTH_ERROR = OBS_NAMES.index("depth_error")


def check_gain(name: str, value: Any, positive: bool = False) -> float:
    """A finite gain >= 0 (> 0 when ``positive``), else a ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if positive and v <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if v < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


class DepthController:
    """A discrete depth controller acting once per env step (1/18 s in the paper).

    Subclasses implement :meth:`_frequency` from the error e(k) and its memory.
    Works on one observation (shape (10,)) or a batch (N, 10) from the vector env,
    with one controller state per env; ``episode_start`` (N,) resets the envs that
    start a new episode, as SB3's ``evaluate_policy`` passes it. Controllers never
    own an env.
    """

    def __init__(self, action_dim: int = 1) -> None:
        if action_dim not in (1, 2):
            raise ValueError(f"action_dim must be 1 (common fins) or 2 (independent fins), got {action_dim!r}")
        self.action_dim = action_dim
        self._n = 0
        self._prev_error = np.zeros(0)
        self._error_sum = np.zeros(0)
        self._started = np.zeros(0, dtype=bool)
        self.last_frequency = np.zeros(0)

    def reset(self) -> None:
        """Forget all memory (error sum, previous error)."""
        self._n = 0

    def _ensure(self, n: int) -> None:
        if n != self._n:
            self._n = n
            self._prev_error = np.zeros(n)
            self._error_sum = np.zeros(n)
            self._started = np.zeros(n, dtype=bool)
            self.last_frequency = np.zeros(n)

    def _frequency(self, e: np.ndarray, de: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """Action(s) in [-1, 1] for observation(s); ``state`` is unused (memory is internal)."""
        try:
            obs = np.asarray(observation, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"observation must be an array of numbers: {exc}") from None
        single = obs.ndim == 1
        batch = obs[None, :] if single else obs
        if batch.ndim != 2 or batch.shape[1] != len(OBS_NAMES):
            raise ValueError(
                f"observation must have shape ({len(OBS_NAMES)},) or (N, {len(OBS_NAMES)}), got {obs.shape}"
            )
        if not np.all(np.isfinite(batch)):
            raise ValueError("observation must be finite (BUVDepth-v0 never returns NaN or inf)")
        n = batch.shape[0]
        starts = None
        if episode_start is not None:
            starts = np.asarray(episode_start, dtype=bool).reshape(-1)
            if starts.size == 1 and n > 1:
                starts = np.repeat(starts, n)
            if starts.size != n:
                raise ValueError(f"episode_start must hold 1 or {n} flags, got {starts.size}")
        self._ensure(n)
        if starts is not None:
            self._started[starts] = False
        e = batch[:, DEPTH_ERROR]
        # first step of an episode: no previous error, so no derivative kick
        prev = np.where(self._started, self._prev_error, e)
        self._error_sum = np.where(self._started, self._error_sum, 0.0)
        de = e - prev
        f = np.clip(self._frequency(e, de), 0.0, MAX_FIN_FREQUENCY)
        self._prev_error = e.copy()
        self._started[:] = True
        self.last_frequency = f
        a = (2.0 * f / MAX_FIN_FREQUENCY - 1.0).astype(np.float32)
        actions = np.repeat(a[:, None], self.action_dim, axis=1)
        return (actions[0] if single else actions), None
