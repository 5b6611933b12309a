"""Step-response and actuator metrics, the one implementation every report uses.

Names follow python-control's ``step_info`` (``RiseTime``, ``SettlingTime``,
``Overshoot``, ...), with the same definitions applied to a step from ``y0`` to
``yfinal`` (python-control assumes a step from 0; we shift by ``y0``). A metric
that cannot be computed (a response that never rises, never settles) is NaN, never
an exception. Times in s, depths in m, frequencies in Hz, overshoot in % of the step.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

STEP_INFO_KEYS = (
    "RiseTime",
    "SettlingTime",
    "SettlingMin",
    "SettlingMax",
    "Overshoot",
    "Undershoot",
    "Peak",
    "PeakTime",
    "SteadyStateValue",
)


def step_info(
    t: np.ndarray,
    y: np.ndarray,
    yfinal: float,
    y0: float = 0.0,
    settling_threshold: float = 0.02,
    rise_time_limits: tuple[float, float] = (0.1, 0.9),
) -> dict[str, float]:
    """Step-response characteristics of samples ``y`` at times ``t`` for a step y0 -> yfinal.

    Definitions as python-control's ``step_info`` on ``y - y0`` with
    ``yfinal - y0``: RiseTime between ``rise_time_limits`` of the step; SettlingTime
    the first sample time after which ``|y - yfinal| < settling_threshold * |step|``
    holds to the end (NaN if the last sample is outside); Overshoot and Undershoot
    in % of the step; Peak the largest |y - y0|; values other than times are
    reported in the shifted frame, as python-control does. ``t`` is measured from the
    step.
    """
    t = np.asarray(t, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64) - y0
    inf = float(yfinal - y0)
    out = dict.fromkeys(STEP_INFO_KEYS, math.nan)
    if t.shape != y.shape or t.size == 0 or not math.isfinite(inf) or inf == 0.0:
        return out
    sgn = math.copysign(1.0, inf)
    lower = np.flatnonzero(sgn * (y - rise_time_limits[0] * inf) >= 0)
    upper = np.flatnonzero(sgn * (y - rise_time_limits[1] * inf) >= 0)
    if lower.size and upper.size:
        out["RiseTime"] = float(t[upper[0]] - t[lower[0]])
        tail = y[upper[0] :]
        out["SettlingMin"] = float(min(tail.min(), inf))
        out["SettlingMax"] = float(max(tail.max(), inf))
    outside = np.flatnonzero(np.abs(y / inf - 1.0) >= settling_threshold)
    settled = 0 if outside.size == 0 else outside[-1] + 1
    if settled < t.size:
        out["SettlingTime"] = float(t[settled])
    dy_os = abs((sgn * y).max()) - abs(inf)
    out["Overshoot"] = float(abs(100.0 * dy_os / inf)) if dy_os > 0 else 0.0
    y_us = y[(sgn * y).argmin()]
    out["Undershoot"] = float(-100.0 * y_us / inf) if sgn * y_us < 0 else 0.0
    peak = int(np.abs(y).argmax())
    out["Peak"] = float(abs(y[peak]))
    out["PeakTime"] = float(t[peak])
    out["SteadyStateValue"] = inf
    return out


def error_peaks(y: np.ndarray, yfinal: float, y0: float) -> list[float]:
    """Successive overshoot/undershoot peaks after the first crossing, in % of the step.

    The response is split at its crossings of ``yfinal``; each half-wave's largest
    |y - yfinal| is one peak. The first entry is the first overshoot. Empty when the
    response never crosses.
    """
    step = float(yfinal - y0)
    if step == 0.0:
        return []
    e = (np.asarray(y, dtype=np.float64) - yfinal) / abs(step)
    s = np.sign(e)
    crossings = np.flatnonzero(s[:-1] * s[1:] < 0) + 1
    peaks = []
    bounds = [*crossings.tolist(), e.size]
    for a, b in itertools.pairwise(bounds):
        peaks.append(100.0 * float(np.abs(e[a:b]).max()))
    return peaks


def tracking_errors(t: np.ndarray, y: np.ndarray, setpoint: np.ndarray) -> dict[str, float]:
    """IAE (m s), ITAE (m s^2), RMSE (m) of the depth error over samples at times ``t``.

    ``t`` starts where the integration should start (ITAE weights by ``t - t[0]``).
    """
    t = np.asarray(t, dtype=np.float64)
    e = np.abs(np.asarray(setpoint, dtype=np.float64) - np.asarray(y, dtype=np.float64))
    if t.size < 2:
        return {"IAE": math.nan, "ITAE": math.nan, "RMSE": math.nan}
    dt = float(np.median(np.diff(t)))
    return {
        "IAE": float(e.sum() * dt),
        "ITAE": float(((t - t[0]) * e).sum() * dt),
        "RMSE": float(math.sqrt(np.mean(e**2))),
    }


def steady_state_error(y: np.ndarray, yfinal: float, n_last: int) -> float:
    """Mean of (yfinal - y) over the last ``n_last`` samples (m); sign: > 0 too shallow."""
    y = np.asarray(y, dtype=np.float64)
    if y.size == 0 or n_last < 1:
        return math.nan
    return float(np.mean(yfinal - y[-n_last:]))


def fin_activity(f: np.ndarray, duration: float, f_max: float = 3.0, tol: float = 0.05) -> dict[str, float]:
    """How hard the fins work over a window of ``duration`` s.

    TotalVariation: sum |f(k) - f(k-1)| (Hz). LimitSwitches: transitions between the
    two frequency limits (0 and ``f_max``, within ``tol`` Hz), through intermediate
    values or not; SwitchesPerSecond that count divided by ``duration``.
    FractionAtLimits: share of steps at 0 or ``f_max``. MeanFrequency in Hz.
    """
    f = np.asarray(f, dtype=np.float64)
    if f.size == 0 or duration <= 0:
        return dict.fromkeys(
            ("TotalVariation", "LimitSwitches", "SwitchesPerSecond", "FractionAtLimits", "MeanFrequency"),
            math.nan,
        )
    low = f <= tol
    high = f >= f_max - tol
    state = np.where(low, -1, np.where(high, 1, 0))
    visited = state[state != 0]
    switches = int(np.count_nonzero(np.diff(visited) != 0)) if visited.size > 1 else 0
    return {
        "TotalVariation": float(np.abs(np.diff(f)).sum()),
        "LimitSwitches": float(switches),
        "SwitchesPerSecond": float(switches / duration),
        "FractionAtLimits": float(np.mean(low | high)),
        "MeanFrequency": float(f.mean()),
    }


def settling_times(
    t: np.ndarray, y: np.ndarray, yfinal: float, y0: float, bands: Sequence[float] = (0.02, 0.05, 0.10)
) -> dict[str, float]:
    """SettlingTime for each band, keyed ``SettlingTime2`` (% of the step) and so on."""
    return {
        f"SettlingTime{round(100 * b)}": step_info(t, y, yfinal, y0, settling_threshold=b)["SettlingTime"]
        for b in bands
    }


HOLD_BAND = 0.05  # m: the band of hold quality
SETTLED_FOR = 2.0  # s: inside the band this long counts as settled


def hold_quality(
    t: np.ndarray, y: np.ndarray, setpoint: float, band: float = HOLD_BAND, settled_for: float = SETTLED_FOR,
    hold_fraction: float = 0.5,
) -> dict[str, float]:  # fmt: skip
    """How well a constant ``setpoint`` (m) is held over one segment (times ``t`` s, depths ``y`` m).

    HoldRMSE and HoldPeakToPeak (m): the RMS of the error and the range of the depth over the hold
    window, the last ``hold_fraction`` of the segment. SettledAt (s from the segment's start): the
    first time from which the error stays within +-``band`` for at least ``settled_for`` s (NaN: never).
    TimeOutsideBand (s): the time after SettledAt spent outside +-``band`` (NaN if never settled).
    Each sample counts for one sample interval.
    """
    t = np.asarray(t, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    nan = dict.fromkeys(("HoldRMSE", "HoldPeakToPeak", "SettledAt", "TimeOutsideBand"), math.nan)
    if t.size < 2:
        return nan
    dt = float(np.median(np.diff(t)))
    err = y - setpoint
    h = int((1.0 - hold_fraction) * t.size)
    out = {
        "HoldRMSE": float(np.sqrt(np.mean(err[h:] ** 2))),
        "HoldPeakToPeak": float(np.ptp(y[h:])),
        "SettledAt": math.nan,
        "TimeOutsideBand": math.nan,
    }
    inside = np.abs(err) <= band
    need = max(1, round(settled_for / dt))
    # runs of consecutive samples inside the band: the first that lasts `need` samples
    run = 0
    for k in range(t.size):
        run = run + 1 if inside[k] else 0
        if run >= need:
            start = k - need + 1
            out["SettledAt"] = float(t[start] - t[0])
            out["TimeOutsideBand"] = float(np.count_nonzero(~inside[start:]) * dt)
            break
    return out
