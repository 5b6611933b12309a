"""The side fins' drive: the neutral angle's trim compensation, the thrust table, and each fin's
frequency slew and induced inflow over a control period (``fin_drive_batch``), before the physics."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from buv_gym.dynamics.fossen import rotation_from_trig, sincos
from buv_gym.dynamics.layout import (
    E_THRUST,
    LANES,
    P_FDYN,
    P_IN2RS,
    P_INCAP,
    P_INMASS,
    P_SLEW,
    P_ST0,
    P_STROKE,
)


@njit(cache=True)
def trim_compensated_angle(theta: float, compensate: bool, step: float) -> float:
    """Side-fin neutral angle delta (rad) that keeps the fin thrust vertical in NED.

    Thrust along (cos delta, 0, sin delta) in body axes points straight down in NED
    when delta = 90 deg + theta (section III). The motor controller sets it in
    ``step`` increments (2 deg in the paper). Without compensation (the paper's
    "notC") the angle stays at 90 deg.
    """
    half_pi = 0.5 * math.pi
    if not compensate:
        return half_pi
    if step > 0.0:
        return half_pi + step * math.floor(theta / step + 0.5)
    return half_pi + theta


@njit(cache=True, inline="always")
def table_lookup(x: float, xs: np.ndarray, ys: np.ndarray) -> float:
    """Linear interpolation in a table with increasing ``xs``, held constant outside it.

    The same as ``np.interp`` for finite x, at a fraction of its cost in compiled code.
    """
    n = xs.shape[0]
    if x <= xs[0]:
        return ys[0]
    if x >= xs[n - 1]:
        return ys[n - 1]
    # guess the interval from the mean spacing, then step to the one with xs[lo] <= x < xs[lo + 1]
    # (the interval a bisection finds; one or no step on a uniform grid)
    lo = min(max(int((x - xs[0]) * ((n - 1) / (xs[n - 1] - xs[0]))), 0), n - 2)
    while xs[lo] > x:
        lo -= 1
    while xs[lo + 1] <= x:
        lo += 1
    hi = lo + 1
    return ys[lo] + (ys[hi] - ys[lo]) / (xs[hi] - xs[lo]) * (x - xs[lo])


INFLOW_SUBSTEPS = 2  # linearly implicit trapezoidal steps of a fin's induced inflow per control period


@njit(cache=True, inline="always", error_model="numpy")
def steady_inflow(t_ss: float, flow: float, two_rho_s: float) -> float:
    """The induced inflow (m/s) through a fin's swept area that carries the thrust ``t_ss`` (N) by
    momentum theory, ``2 rho S v (v + V) = T``, with the flow ``V`` (m/s) past the vehicle."""
    if two_rho_s <= 0.0 or t_ss <= 0.0:
        return 0.0
    return 0.5 * (math.sqrt(flow * flow + 4.0 * t_ss / two_rho_s) - flow)


@njit(cache=True, inline="always", error_model="numpy")
def fin_inflow(t_ss: float, f: float, v: float, flow: float, dt: float, p: np.ndarray) -> tuple[float, float]:
    """One control period of a beating fin's induced inflow ``v`` (m/s) and its mean thrust (N).

    The thrust table holds the steady thrust ``t_ss`` of the fin at rest in the water, with its
    induced inflow ``v_ss`` built up. The fin's blade thrust falls with any excess inflow by the
    inflow law of the thrust (``T (1 - (v - v_ss) / U_0)``, clipped to [0, cap], ``U_0 = 2 A f / St_0``),
    and the inflow builds up by momentum theory with the apparent mass ``m_a`` of the water the
    stroke accelerates: ``m_a dv/dt = T(v) - 2 rho S v (v + V)`` (Pitt-Peters dynamic inflow). It is
    integrated in INFLOW_SUBSTEPS linearly implicit trapezoidal steps (second order, stable at any
    step; the time constant is 0.03-0.1 s). Returns the new ``v`` and the period's mean thrust (trapezoidal).
    """
    return inflow_period(t_ss, f, v, flow, dt, p[P_IN2RS], p[P_ST0], p[P_STROKE], p[P_INCAP], p[P_INMASS])


@njit(cache=True, inline="always", error_model="numpy")
def inflow_period(
    t_ss: float, f: float, v: float, flow: float, dt: float, two_rho_s: float, st0: float, stroke: float, cap: float,
    m_a: float,
) -> tuple[float, float]:  # fmt: skip
    """:func:`fin_inflow` with the constants it reads from ``p`` passed in (P_IN2RS, P_ST0, P_STROKE,
    P_INCAP, P_INMASS): a loop over lanes that calls it reads no array but its own rows, so the compiler
    vectorises it."""
    if two_rho_s <= 0.0 or st0 <= 0.0 or f <= 0.0 or t_ss <= 0.0:
        # no inflow law or no stroke: the thrust is the table's; a stopped fin's jet decays
        if two_rho_s > 0.0 and v > 0.0:
            h = dt / INFLOW_SUBSTEPS
            for _ in range(INFLOW_SUBSTEPS):
                dv = -two_rho_s * v * (v + flow)
                v = max(v + h * dv / (m_a + 0.5 * h * two_rho_s * (2.0 * v + flow)), 0.0)
        return v, t_ss if f > 0.0 else 0.0
    inv_u0 = st0 / (2.0 * stroke * f)
    v_ss = steady_inflow(t_ss, flow, two_rho_s)
    h = dt / INFLOW_SUBSTEPS
    x = 1.0 - (v - v_ss) * inv_u0
    t0 = t_ss * min(max(x, 0.0), cap)
    total = 0.5 * t0
    for k in range(INFLOW_SUBSTEPS):
        x = 1.0 - (v - v_ss) * inv_u0
        t = t_ss * min(max(x, 0.0), cap)
        slope = t_ss * inv_u0 if 0.0 < x < cap else 0.0
        rate = t - two_rho_s * v * (v + flow)
        v = max(v + h * rate / (m_a + 0.5 * h * (slope + two_rho_s * (2.0 * v + flow))), 0.0)
        x = 1.0 - (v - v_ss) * inv_u0
        t = t_ss * min(max(x, 0.0), cap)
        total += t if k < INFLOW_SUBSTEPS - 1 else 0.5 * t
    return v, total / INFLOW_SUBSTEPS


@njit(cache=True, inline="always", error_model="numpy")
def hull_flow(
    phi: float, theta: float, psi: float, u: float, v: float, w: float, vcx: float, vcy: float, vcz: float
) -> float:
    """The hull's speed through the water, |R nu_1 - v_c| (m/s): the flow through the fins' stroke, from
    the attitude (rad), the body velocity (m/s) and the current in NED (m/s)."""
    sphi, cphi = sincos(phi)
    sth, cth = sincos(theta)
    spsi, cpsi = sincos(psi)
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = rotation_from_trig(cphi, sphi, cth, sth, cpsi, spsi)
    dn = R00 * u + R01 * v + R02 * w - vcx
    de = R10 * u + R11 * v + R12 * w - vcy
    dd = R20 * u + R21 * v + R22 * w - vcz
    return math.sqrt(dn * dn + de * de + dd * dd)


@njit(cache=True, error_model="numpy")
def fin_drive_batch(
    lo: int, hi: int, active: np.ndarray, f_cmd: np.ndarray, state: np.ndarray, vc_n: np.ndarray,
    freq: np.ndarray, inflow: np.ndarray, tbar: np.ndarray, envp: np.ndarray, p: np.ndarray,
    f_grid: np.ndarray, t_grid: np.ndarray, dt: float, S: np.ndarray,
) -> None:  # fmt: skip
    """The fin drives of the active vehicles lo..hi-1 for the coming period (``p[P_FDYN]`` = 1).

    The drive moves each fin's frequency towards the command ``f_cmd`` (N, 2) Hz by at most
    ``fin_slew * dt`` (held over the period); the fin's mean thrust then follows its frequency through
    the build-up of its induced inflow (:func:`fin_inflow`). Updates the actual frequencies ``freq``
    (N, 2), the induced inflows ``inflow`` (N, 2) m/s and the mean thrusts at rest in the water
    ``tbar`` (N, 2) N. With ``p[P_FDYN]`` = 0 the command and its steady thrust act at once. ``S`` is a
    scratch buffer of at least 20 LANES values (the kernel's block): for a block of LANES vehicles at a
    time, the flow past each vehicle (its sines and cosines) and each fin's inflow period are computed in
    loops the compiler vectorises, the frequency slew and the thrust table's lookups vehicle by vehicle.
    """
    dynamic = p[P_FDYN] != 0.0
    two_rho_s, st0, stroke, cap, m_a = p[P_IN2RS], p[P_ST0], p[P_STROKE], p[P_INCAP], p[P_INMASS]
    for b in range(lo, hi, LANES):
        nb = min(b + LANES, hi) - b
        if dynamic:
            # the flows in one loop over rows of the block's vehicles (phi, theta, psi, u, v, w and the
            # current, transposed), which the compiler vectorises (its sines and cosines)
            for i in range(6):
                for l in range(nb):
                    S[i * LANES + l] = state[b + l, 3 + i]
            for i in range(3):
                for l in range(nb):
                    S[(6 + i) * LANES + l] = vc_n[b + l, i]
            for l in range(nb):
                S[9 * LANES + l] = hull_flow(
                    S[l], S[LANES + l], S[2 * LANES + l], S[3 * LANES + l], S[4 * LANES + l], S[5 * LANES + l],
                    S[6 * LANES + l], S[7 * LANES + l], S[8 * LANES + l],
                )  # fmt: skip
            # each fin's slewed frequency and its steady thrust (table lookups: vehicle by vehicle), then
            # the period of its induced inflow for the whole block in one loop the compiler vectorises
            # (rows 10-13: frequencies and steady thrusts; 14-15 the inflows, 16-19 the results)
            step = p[P_SLEW] * dt
            for l in range(nb):
                e = b + l
                for k in range(2):
                    f = freq[e, k] + min(max(f_cmd[e, k] - freq[e, k], -step), step)
                    S[(10 + k) * LANES + l] = f
                    S[(12 + k) * LANES + l] = envp[e, E_THRUST] * table_lookup(f, f_grid, t_grid)
                    S[(14 + k) * LANES + l] = inflow[e, k]
            for k in range(2):
                for l in range(nb):
                    v, t = inflow_period(
                        S[(12 + k) * LANES + l], S[(10 + k) * LANES + l], S[(14 + k) * LANES + l], S[9 * LANES + l],
                        dt, two_rho_s, st0, stroke, cap, m_a,
                    )  # fmt: skip
                    S[(16 + k) * LANES + l] = v
                    S[(18 + k) * LANES + l] = t
            for l in range(nb):
                e = b + l
                if active[e]:
                    for k in range(2):
                        freq[e, k] = S[(10 + k) * LANES + l]
                        inflow[e, k] = S[(16 + k) * LANES + l]
                        tbar[e, k] = S[(18 + k) * LANES + l]
        else:
            for l in range(nb):
                e = b + l
                if active[e]:
                    for k in range(2):
                        f = f_cmd[e, k]
                        freq[e, k] = f
                        tbar[e, k] = envp[e, E_THRUST] * table_lookup(f, f_grid, t_grid)


@njit(cache=True, inline="always", error_model="numpy")
def side_fin_wrench(
    r0: float,
    r1: float,
    r2: float,
    thrust: float,
    cdel: float,
    sdel: float,
    u_r: float,
    w_r: float,
    p: float,
    q: float,
    r: float,
    half_rho_cd_s: float,
    inv_u0: float,
    cap: float,
) -> tuple[float, float, float, float, float, float]:
    """One side fin's thrust plus plate drag: (X, Z, K, M, N) about the CG, body axes, and the
    thrust's Z force alone.

    ``thrust`` is the fin's thrust at rest in the water (the table's); it falls linearly with the
    fin's own speed ``V_in`` through the water along the thrust axis, ``thrust * (1 - V_in / U_0)``
    clipped to [0, cap], with ``inv_u0 = 1 / U_0`` (0: no inflow dependence).
    """
    # local flow at the fin, nu_r1 + omega x r_i; v does not enter (the plate normal has no y part)
    vx = u_r + (q * r2 - r * r1)
    vz = w_r + (p * r1 - q * r0)
    v_in = cdel * vx + sdel * vz
    thrust = thrust * min(max(1.0 - v_in * inv_u0, 0.0), cap)
    nx = sdel
    nz = -cdel
    vn = nx * vx + nz * vz
    drag = -half_rho_cd_s * vn * abs(vn)
    fx = thrust * cdel + drag * nx
    fz = thrust * sdel + drag * nz
    return fx, fz, r1 * fz, r2 * fx - r0 * fz, -r1 * fx, thrust * sdel


@njit(cache=True, inline="always", error_model="numpy")
def side_fin_thrust_now(tbar: float, phase: float, ripple: float) -> float:
    """Instantaneous side-fin thrust (N) for mean ``tbar`` at fin phase ``phase``."""
    return tbar * (1.0 + ripple * sincos(2.0 * phase)[1])
