"""Run a policy through an episode and score it: one code path for PID, SMC and SB3 models.

A *policy* is anything with SB3's ``predict(obs, state, episode_start, deterministic)``;
it may also have ``reset()``, called before each episode, and ``env_overrides``, a mapping of
the env's policy-interface arguments (:data:`buv_gym.envs.config.POLICY_INTERFACE`: the error
integral's band and limit, the fin actions, the control period) that it was trained with. Those
are laid over every case's env kwargs, so that a learned policy observes what it learned on; the
case keeps everything else (physics, currents, noise, setpoints).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from buv_gym import ENV_ID
from buv_gym.envs.config import POLICY_INTERFACE, class_defaults
from buv_gym.envs.layout import INFO_KEYS, REWARD_TERMS
from buv_gym.evaluation import metrics as M

MIN_SEGMENT = 10.0  # s: a constant setpoint held at least this long is a step and a hold

# an episode's recorded quantities: the info's physical ones (the depth error is setpoint - depth; the
# reward's terms are summed in "reward")
TRACE_KEYS = tuple(k for k in INFO_KEYS if k != "depth_error" and k not in REWARD_TERMS)


class Policy(Protocol):
    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


def policy_env_kwargs(policy: Any, env_kwargs: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """A case's env kwargs with the policy's ``env_overrides`` laid over them.

    Raises ValueError when the overrides name anything but the policy interface (a policy does not
    get to change the case's physics, currents or setpoints)."""
    over = getattr(policy, "env_overrides", None) or {}
    if not isinstance(over, Mapping):
        raise ValueError(f"env_overrides must be a mapping of env arguments, got {type(over).__name__}")
    extra = sorted(set(over) - set(POLICY_INTERFACE))
    if extra:
        raise ValueError(
            f"env_overrides may set only the policy interface ({', '.join(POLICY_INTERFACE)}); got {', '.join(extra)}"
        )
    return {**dict(env_kwargs or {}), **over}


def run_episodes(
    policy: Policy,
    n_episodes: int = 1,
    env_kwargs: Mapping[str, Any] | None = None,
    seed: int = 0,
    options: Mapping[str, Any] | None = None,
) -> list[dict[str, np.ndarray]]:
    """``n_episodes`` episodes side by side in the native vector env, episode i seeded ``seed + i``.

    The one evaluation path for PID, SMC and learned policies: the policy gets the
    batch of observations with ``episode_start`` on the first step. Returns, per
    episode, arrays of the info quantities (index 0 = the reset state): the
    :data:`TRACE_KEYS`, ``reward``, ``fin_force_z_mean`` (the cycle-averaged side-fin
    Z force of each step, N) and one-element ``terminated`` / ``truncated``. An
    episode that terminates early ends there. The policy's ``env_overrides`` (its interface, see the
    module's docstring) are laid over ``env_kwargs``.
    """
    kwargs = policy_env_kwargs(policy, env_kwargs)
    venv = gym.make_vec(ENV_ID, num_envs=n_episodes, vectorization_mode="vector_entry_point", **class_defaults(kwargs))
    try:
        obs, info = venv.reset(seed=seed, options=dict(options) if options else None)
        if hasattr(policy, "reset"):
            policy.reset()
        if hasattr(policy, "attach"):  # a planner that reads the true state (baselines.Oracle)
            policy.attach(venv.unwrapped)
        rows = [{k: np.asarray(info[k], dtype=np.float64).copy() for k in TRACE_KEYS}]
        rewards = [np.zeros(n_episodes)]
        length = np.full(n_episodes, -1)
        terminated = np.zeros(n_episodes, dtype=bool)
        truncated = np.zeros(n_episodes, dtype=bool)
        reasons = np.full(n_episodes, "", dtype=object)
        state = None
        start = np.ones(n_episodes, dtype=bool)
        k = 0
        while np.any(length < 0):
            action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
            start = np.zeros(n_episodes, dtype=bool)
            obs, reward, term, trunc, info = venv.step(np.asarray(action).reshape(n_episodes, -1))
            k += 1
            rows.append({key: np.asarray(info[key], dtype=np.float64).copy() for key in TRACE_KEYS})
            rewards.append(np.asarray(reward, dtype=np.float64))
            ended = (term | trunc) & (length < 0)
            length[ended] = k
            terminated |= term & ended
            truncated |= trunc & ended
            for i in np.flatnonzero(term & ended):
                reasons[i] = str(info["termination_reason"][i])
        out = []
        for e in range(n_episodes):
            n = length[e] + 1
            traj = {key: np.array([r[key][e] for r in rows[:n]]) for key in TRACE_KEYS}
            traj["reward"] = np.array([r[e] for r in rewards[:n]])
            # the fins' mean thrust over each period (at rest in the water) along the neutral angle
            traj["fin_force_z_mean"] = traj["fin_thrust_mean"] * np.sin(traj["neutral_angle"])
            traj["fin_force_z_mean"][0] = 0.0
            traj["terminated"] = np.array([terminated[e]])
            traj["termination_reason"] = np.array([reasons[e]], dtype=object)
            traj["truncated"] = np.array([truncated[e]])
            out.append(traj)
        return out
    finally:
        venv.close()


def run_episode(
    policy: Policy,
    env_kwargs: Mapping[str, Any] | None = None,
    seed: int = 0,
    options: Mapping[str, Any] | None = None,
) -> dict[str, np.ndarray]:
    """One episode (see :func:`run_episodes`), seeded as ``gym.make(...).reset(seed=seed)``."""
    return run_episodes(policy, 1, env_kwargs, seed, options)[0]


def setpoint_segments(traj: Mapping[str, np.ndarray]) -> list[tuple[int, int]]:
    """Index ranges [a, b) over which the setpoint is constant (a = first sample of it)."""
    sp = traj["setpoint"]
    change = np.flatnonzero(np.diff(sp) != 0) + 1
    bounds = [0, *change.tolist(), sp.size]
    return [(a, b) for a, b in itertools.pairwise(bounds) if b - a > 1]


def segment_metrics(
    traj: Mapping[str, np.ndarray],
    hold_fraction: float = 0.5,
    ss_window: float = 5.0,
    f_max: float = 3.0,
    min_duration: float = MIN_SEGMENT,
) -> list[dict[str, float]]:
    """Metrics of each constant-setpoint segment (a step from the depth at its start).

    Step-response metrics (python-control names, SettlingTime for 2/5/10 % bands),
    FirstOvershoot and SecondPeak (% of the step), IAE/ITAE/RMSE, SteadyStateError
    over the last ``ss_window`` s, fin activity over the whole segment and over its
    last ``hold_fraction`` (``Hold*``), Z ripple (RMS of the instantaneous minus the
    cycle-averaged fin Z force, N) in the hold part, max |trim| (deg) and the
    horizontal drift of the segment (m), and hold quality (:func:`buv_gym.evaluation.metrics.hold_quality`:
    HoldRMSE, HoldPeakToPeak, SettledAt, TimeOutsideBand). Only segments of at least
    ``min_duration`` s count (a moving setpoint is a run of short segments: tracked, not held).
    """
    t_all = traj["time"]
    dt = float(np.median(np.diff(t_all))) if t_all.size > 1 else math.nan
    out = []
    for a, b in setpoint_segments(traj):
        if (b - a) * dt < min_duration:
            continue
        # sample a is the first observation of the new setpoint; the policy acts on it
        s = a
        t = t_all[s:b] - t_all[s]
        y = traj["depth"][s:b]
        y0 = float(traj["depth"][s])
        yf = float(traj["setpoint"][a])
        info = M.step_info(t, y, yf, y0, settling_threshold=0.02)
        row: dict[str, float] = {
            "StartTime": float(t_all[s]),
            "InitialDepth": y0,
            "Setpoint": yf,
            "Step": yf - y0,
        }
        row.update(info)
        row.update(M.settling_times(t, y, yf, y0))
        peaks = M.error_peaks(y, yf, y0)
        row["FirstOvershoot"] = peaks[0] if peaks else 0.0
        row["SecondPeak"] = peaks[1] if len(peaks) > 1 else 0.0
        row["PeakCount"] = float(len(peaks))
        row.update(M.tracking_errors(t_all[a:b], traj["depth"][a:b], traj["setpoint"][a:b]))
        row["SteadyStateError"] = M.steady_state_error(y, yf, max(1, round(ss_window / dt)))
        # fin activity of the commands (the controller's output; the fins follow through their drive)
        f = traj["fin_command_left"][a:b]
        duration = (b - a) * dt
        row.update(M.fin_activity(f, duration, f_max))
        h = a + int((1.0 - hold_fraction) * (b - a))
        hold = {f"Hold{k}": v for k, v in M.fin_activity(traj["fin_command_left"][h:b], (b - h) * dt, f_max).items()}
        row.update(hold)
        ripple = traj["fin_force_z"][h:b] - traj["fin_force_z_mean"][h:b]
        row["HoldZRipple"] = float(np.sqrt(np.mean(ripple**2)))
        row["HoldZStd"] = float(np.std(traj["fin_force_z"][h:b]))
        row["MaxAbsTrimDeg"] = float(np.degrees(np.abs(traj["trim"][a:b]).max()))
        dx = traj["x"][a:b] - traj["x"][s]
        dy = traj["y"][a:b] - traj["y"][s]
        row["HorizontalDrift"] = float(np.hypot(dx, dy).max())
        row.update(M.hold_quality(t, y, yf, hold_fraction=hold_fraction))
        out.append(row)
    return out


def episode_metrics(traj: Mapping[str, np.ndarray]) -> dict[str, float]:
    """Whole-episode figures: IAE, ITAE, RMSE over the episode, fin effort and activity, drift."""
    t = traj["time"]
    dt = float(np.median(np.diff(t)))
    row = M.tracking_errors(t[1:], traj["depth"][1:], traj["setpoint"][1:])
    f = traj["fin_command_left"][1:]
    row.update(M.fin_activity(f, f.size * dt))
    f_act = traj["fin_frequency_left"][1:]  # effort: what the fins really do
    row["FinEffort"] = float(np.mean((f_act / 3.0) ** 2))
    row["MaxAbsTrimDeg"] = float(np.degrees(np.abs(traj["trim"]).max()))
    row["HorizontalDrift"] = float(np.hypot(traj["x"] - traj["x"][0], traj["y"] - traj["y"][0]).max())
    row["Return"] = float(traj["reward"].sum())
    return row
