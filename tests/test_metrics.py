"""Step-response metrics: hand-computed cases and python-control's step_info."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from buv_gym.evaluation import metrics as M


def first_order(t, tau, y0, yf):
    return yf + (y0 - yf) * np.exp(-t / tau)


def test_first_order_step_hand_computed():
    t = np.arange(0, 30, 0.001)
    y = first_order(t, 2.0, 0.0, 1.0)
    info = M.step_info(t, y, 1.0)
    assert info["RiseTime"] == pytest.approx(2.0 * math.log(9), abs=2e-3)  # 10 -> 90 %
    assert info["SettlingTime"] == pytest.approx(2.0 * math.log(50), abs=2e-3)  # 2 % band
    assert info["Overshoot"] == 0.0 and info["Undershoot"] == 0.0
    assert M.step_info(t, y, 1.0, settling_threshold=0.1)["SettlingTime"] == pytest.approx(2.0 * math.log(10), abs=2e-3)


def test_step_from_nonzero_initial_value_and_downwards():
    """A step 2 -> 1 m is the mirror of 0 -> 1: same times, overshoot measured downwards."""
    t = np.arange(0, 30, 0.01)
    up = first_order(t, 1.5, 0.0, 1.0)
    down = first_order(t, 1.5, 2.0, 1.0)
    a, b = M.step_info(t, up, 1.0), M.step_info(t, down, 1.0, y0=2.0)
    for k in ("RiseTime", "SettlingTime", "Overshoot"):
        assert a[k] == pytest.approx(b[k])


def test_second_order_overshoot_hand_computed():
    zeta, wn = 0.3, 2.0
    t = np.arange(0, 40, 0.0005)
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    info = M.step_info(t, y, 1.0)
    assert info["Overshoot"] == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-4)
    assert info["PeakTime"] == pytest.approx(math.pi / wd, abs=1e-3)
    peaks = M.error_peaks(y, 1.0, 0.0)
    assert peaks[0] == pytest.approx(info["Overshoot"], rel=1e-4)
    assert all(b < a for a, b in itertools.pairwise(peaks))


@pytest.mark.parametrize("seed", range(4))
def test_matches_python_control_step_info(seed):
    control = pytest.importorskip("control")
    rng = np.random.default_rng(seed)
    t = np.arange(0, 40, 1 / 18)
    zeta, wn, y0, yf = rng.uniform(0.2, 1.2), rng.uniform(0.5, 2.0), rng.uniform(-1, 3), rng.uniform(-2, 5)
    sys = control.tf([wn**2], [1, 2 * zeta * wn, wn**2])
    _, resp = control.step_response(sys, t)
    y = y0 + (yf - y0) * resp
    ours = M.step_info(t, y, yf, y0, settling_threshold=0.05)
    ref = control.step_info(y - y0, t, yfinal=yf - y0, SettlingTimeThreshold=0.05)
    for key in M.STEP_INFO_KEYS:
        assert ours[key] == pytest.approx(ref[key], rel=1e-9, abs=1e-12), key


def test_uncomputable_metrics_are_nan_not_errors():
    t = np.arange(0, 10, 0.1)
    flat = np.zeros_like(t)
    info = M.step_info(t, flat, 1.0)
    assert math.isnan(info["RiseTime"]) and math.isnan(info["SettlingTime"])
    assert all(math.isnan(v) for v in M.step_info(t, flat, 0.0).values())
    assert all(math.isnan(v) for v in M.step_info(t[:0], flat[:0], 1.0).values())
    assert math.isnan(M.fin_activity(np.array([]), 1.0)["TotalVariation"])
    assert math.isnan(M.tracking_errors(t[:1], flat[:1], flat[:1])["IAE"])


def test_tracking_errors_hand_computed():
    t = np.arange(0, 10, 0.5)
    y = np.zeros_like(t)
    sp = np.full_like(t, 2.0)
    e = M.tracking_errors(t, y, sp)
    assert e["IAE"] == pytest.approx(2.0 * 0.5 * t.size)
    assert e["RMSE"] == pytest.approx(2.0)
    assert e["ITAE"] == pytest.approx(2.0 * 0.5 * t.sum())


def test_fin_activity_counts_limit_switches():
    f = np.array([0, 3, 3, 0, 1.5, 3, 2, 0, 0, 3.0])
    a = M.fin_activity(f, duration=2.0)
    assert a["LimitSwitches"] == 5  # 0>3, 3>0, 0>3 (via 1.5), 3>0 (via 2), 0>3
    assert a["SwitchesPerSecond"] == 2.5
    assert a["TotalVariation"] == pytest.approx(3 + 0 + 3 + 1.5 + 1.5 + 1 + 2 + 0 + 3)
    assert a["FractionAtLimits"] == pytest.approx(0.8)
    assert M.fin_activity(np.full(10, 1.4), 1.0)["LimitSwitches"] == 0


def test_settling_time_nan_when_still_outside_at_the_end():
    t = np.arange(0, 5, 0.1)
    y = np.minimum(t / 10, 1)
    assert math.isnan(M.step_info(t, y, 1.0)["SettlingTime"])


def test_hold_quality_by_hand():
    from buv_gym.evaluation.metrics import hold_quality

    t = np.arange(0, 20.0, 0.5)  # 40 samples, 0.5 s apart
    y = np.full(40, 2.0)
    y[:6] = [3.0, 2.6, 2.3, 2.1, 2.04, 2.02]  # enters the 5 cm band at sample 4 (t = 2 s)
    y[20] = 2.08  # one excursion after settling (0.5 s outside)
    y[30:32] = [1.9, 2.1]  # two more (1 s), inside the hold window (the last 20 samples)
    q = hold_quality(t, y, 2.0)
    assert q["SettledAt"] == 2.0
    assert q["TimeOutsideBand"] == 1.5
    hold = y[20:] - 2.0
    assert q["HoldRMSE"] == pytest.approx(np.sqrt(np.mean(hold**2)))
    assert q["HoldPeakToPeak"] == pytest.approx(0.2)
    # never inside the band for 2 s: not settled
    q = hold_quality(t, 2.0 + 0.1 * np.sin(t * 3), 2.0)
    assert math.isnan(q["SettledAt"]) and math.isnan(q["TimeOutsideBand"])
    assert q["HoldPeakToPeak"] == pytest.approx(np.ptp(0.1 * np.sin(t[20:] * 3)))
