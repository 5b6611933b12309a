"""Run a policy through an episode and score it: one code path for PID, SMC and SB3 models.

A *policy* is anything with SB3's ``predict(obs, state, episode_start, deterministic)``;
it may also have ``reset()``, called before each episode.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from buv_gym import ENV_ID
from buv_gym import metrics as M

TRACE_KEYS = (
    "time",
    "depth",
    "setpoint",
    "trim",
    "fin_frequency_left",
    "fin_frequency_right",
    "neutral_angle",
    "fin_force_z",
    "x",
    "y",
    "current_north",
    "current_east",
    "current_down",
)


class Policy(Protocol):
    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


def run_episode(
    policy: Policy,
    env: gym.Env | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    seed: int | None = 0,
    options: Mapping[str, Any] | None = None,
) -> dict[str, np.ndarray]:
    """One episode; returns arrays of the info quantities (index 0 = the reset state).

    Besides :data:`TRACE_KEYS` it holds ``reward``, ``fin_force_z_mean`` (the
    cycle-averaged side-fin Z force of each step, N) and the scalar-like arrays
    ``terminated`` / ``truncated`` of the last step.
    """
    own = env is None
    if env is None:
        env = gym.make(ENV_ID, **dict(env_kwargs or {}))
    try:
        obs, info = env.reset(seed=seed, options=dict(options) if options else None)
        if hasattr(policy, "reset"):
            policy.reset()
        task = env.unwrapped.task  # type: ignore[attr-defined]
        table = task.sim.model.side_thrust
        scale = float(task.sim.envp[0, 2])
        rows = [info]
        rewards = [0.0]
        state = None
        start = np.ones(1, dtype=bool)
        terminated = truncated = False
        while not (terminated or truncated):
            action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
            start = np.zeros(1, dtype=bool)
            obs, reward, terminated, truncated, info = env.step(action)
            rows.append(info)
            rewards.append(float(reward))
        out = {k: np.array([r[k] for r in rows], dtype=np.float64) for k in TRACE_KEYS}
        out["reward"] = np.array(rewards)
        fl, fr = out["fin_frequency_left"], out["fin_frequency_right"]
        out["fin_force_z_mean"] = scale * (table(fl) + table(fr)) * np.sin(out["neutral_angle"])
        out["fin_force_z_mean"][0] = 0.0
        out["terminated"] = np.array([terminated])
        out["truncated"] = np.array([truncated])
        return out
    finally:
        if own:
            env.close()


def setpoint_segments(traj: Mapping[str, np.ndarray]) -> list[tuple[int, int]]:
    """Index ranges [a, b) over which the setpoint is constant (a = first sample of it)."""
    sp = traj["setpoint"]
    change = np.flatnonzero(np.diff(sp) != 0) + 1
    bounds = [0, *change.tolist(), sp.size]
    return [(a, b) for a, b in itertools.pairwise(bounds) if b - a > 1]


def segment_metrics(
    traj: Mapping[str, np.ndarray], hold_fraction: float = 0.5, ss_window: float = 5.0, f_max: float = 3.0
) -> list[dict[str, float]]:
    """Metrics of each constant-setpoint segment (a step from the depth at its start).

    Step-response metrics (python-control names, SettlingTime for 2/5/10 % bands),
    FirstOvershoot and SecondPeak (% of the step), IAE/ITAE/RMSE, SteadyStateError
    over the last ``ss_window`` s, fin activity over the whole segment and over its
    last ``hold_fraction`` (``Hold*``), Z ripple (RMS of the instantaneous minus the
    cycle-averaged fin Z force, N) in the hold part, max |trim| (deg) and the
    horizontal drift of the segment (m).
    """
    t_all = traj["time"]
    dt = float(np.median(np.diff(t_all))) if t_all.size > 1 else math.nan
    out = []
    for a, b in setpoint_segments(traj):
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
        f = traj["fin_frequency_left"][a:b]
        duration = (b - a) * dt
        row.update(M.fin_activity(f, duration, f_max))
        h = a + int((1.0 - hold_fraction) * (b - a))
        hold = {f"Hold{k}": v for k, v in M.fin_activity(traj["fin_frequency_left"][h:b], (b - h) * dt, f_max).items()}
        row.update(hold)
        ripple = traj["fin_force_z"][h:b] - traj["fin_force_z_mean"][h:b]
        row["HoldZRipple"] = float(np.sqrt(np.mean(ripple**2)))
        row["HoldZStd"] = float(np.std(traj["fin_force_z"][h:b]))
        row["MaxAbsTrimDeg"] = float(np.degrees(np.abs(traj["trim"][a:b]).max()))
        dx = traj["x"][a:b] - traj["x"][s]
        dy = traj["y"][a:b] - traj["y"][s]
        row["HorizontalDrift"] = float(np.hypot(dx, dy).max())
        out.append(row)
    return out


def episode_metrics(traj: Mapping[str, np.ndarray]) -> dict[str, float]:
    """Whole-episode figures: IAE, ITAE, RMSE over the episode, fin effort and activity, drift."""
    t = traj["time"]
    dt = float(np.median(np.diff(t)))
    row = M.tracking_errors(t[1:], traj["depth"][1:], traj["setpoint"][1:])
    f = traj["fin_frequency_left"][1:]
    row.update(M.fin_activity(f, f.size * dt))
    row["FinEffort"] = float(np.mean((f / 3.0) ** 2))
    row["MaxAbsTrimDeg"] = float(np.degrees(np.abs(traj["trim"]).max()))
    row["HorizontalDrift"] = float(np.hypot(traj["x"] - traj["x"][0], traj["y"] - traj["y"][0]).max())
    row["Return"] = float(traj["reward"].sum())
    return row
