"""The one physics kernel: 6-DOF Fossen dynamics of the fin-driven vehicle, batch-first.

``step_batch`` advances N vehicles by one control period with fixed-step RK4
substeps. The single env calls it with N = 1 and the vector env with N; there is no
other implementation of these equations.

Equation of motion (Fossen, eq. (1) of the paper, with Coriolis and current)::

    M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau
    eta_dot = J(eta) nu,      nu_r = nu - nu_c,   nu_c = [R^T v_c, 0]

The current v_c (NED, m/s) is held constant over a control period, so
nu_c_dot = [-omega x (R^T v_c), 0] and M nu_dot = tau - ... + M_A nu_c_dot.

Fin propulsion (eqs. (3)-(16)), all in body axes at the CG:

* side fin i in {left, right}: thrust T_i(t) = s * Tbar(f_i) * (1 + a cos 2 phi_i(t))
  along (cos delta_i, 0, sin delta_i), applied at the fin pivot r_i (eqs. 12-15;
  delta = 90 deg is straight down in body axes). phi_i advances at 2 pi f_i; the
  quasi-steady law T ~ (fin speed)^2 ~ cos^2 phi gives the ripple at twice the fin
  frequency, with mean Tbar (``a`` = 1, or 0 for cycle-averaged thrust).
* fin plate drag (the paper's X_d, N_d brake, eq. 16): the fin membrane, normal
  n_i = (sin delta_i, 0, -cos delta_i), sees the local relative flow
  v_i = nu_r1 + omega x r_i and resists it with -1/2 rho Cd S (n.v)|n.v| n.
* tail fin (eqs. 9-11): cycle-averaged thrust T_t along (cos beta, sin beta, 0)
  at the tail-fin point.

Free surface: buoyancy scales with the submerged fraction of the hull's circular
cross-section at the depth of the hull axis (through the CB), which floats the
vehicle at the surface instead of letting it fly out. Waterplane pitch stiffness,
waves and the surface's effect on added mass and drag are not modelled.

State layout: ``x = [x, y, z, phi, theta, psi, u, v, w, p, q, r]`` (eta, nu).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from buv_gym.dynamics.fossen import coriolis_times_nu, euler_rates, restoring_from_trig, rotation_from_trig_into

# Layout of the packed constant vector ``p`` (see ``pack_constants``).
P_RHO = 0
P_HULL_R = 1
P_DLIN = 2  # 6 values
P_DQUAD = 8  # 6 values
P_RB = 14  # 3
P_RG = 17  # 3
P_FIN_L = 20  # 3
P_FIN_R = 23  # 3
P_TAIL = 26  # 3
P_FIN_AREA = 29
P_FIN_CD = 30
P_RIPPLE = 31
P_SURFACE = 32
N_CONST = 33

# Layout of the per-env scalars ``envp``.
E_W = 0
E_B = 1
E_THRUST = 2
N_ENVP = 3

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def submerged_fraction(depth_axis: float, radius: float) -> float:
    """Submerged area fraction of a horizontal circular section (0..1).

    ``depth_axis`` is the depth of the section's centre (m, positive down).
    """
    c = -depth_axis / radius
    if c <= -1.0:
        return 1.0
    if c >= 1.0:
        return 0.0
    return (math.acos(c) - c * math.sqrt(1.0 - c * c)) / math.pi


@njit(cache=True, inline="always")
def _side_fin_wrench(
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
) -> tuple[float, float, float, float, float]:
    """One side fin's thrust plus plate drag: (X, Z, K, M, N) about the CG, body axes."""
    # local flow at the fin, nu_r1 + omega x r_i; v does not enter (the plate normal has no y part)
    vx = u_r + (q * r2 - r * r1)
    vz = w_r + (p * r1 - q * r0)
    nx = sdel
    nz = -cdel
    vn = nx * vx + nz * vz
    drag = -half_rho_cd_s * vn * abs(vn)
    fx = thrust * cdel + drag * nx
    fz = thrust * sdel + drag * nz
    return fx, fz, r1 * fz, r2 * fx - r0 * fz, -r1 * fx


@njit(cache=True)
def rhs(
    x: np.ndarray,
    t_off: float,
    phase: np.ndarray,
    freq: np.ndarray,
    tbar: np.ndarray,
    cdel: np.ndarray,
    sdel: np.ndarray,
    tail: np.ndarray,
    vc_n: np.ndarray,
    envp: np.ndarray,
    M_RB: np.ndarray,
    M_A: np.ndarray,
    M_inv: np.ndarray,
    p: np.ndarray,
    R: np.ndarray,
    dx: np.ndarray,
) -> None:
    """Time derivative ``dx`` (12) of the state ``x`` at ``t_off`` s into the control period.

    ``phase`` (2, rad) are the side-fin phases at the start of the period, ``freq``
    (2, Hz) their frequencies, ``tbar`` (2, N) their mean thrusts, ``cdel``/``sdel``
    cos/sin of their neutral angles; ``tail`` = [mean thrust N, cos beta, sin beta];
    ``vc_n`` (3) the current in NED (m/s); ``envp`` the per-env [W, B, thrust scale].
    ``R`` (3x3) is scratch. Written with scalars: no array is created on this path.
    """
    cphi, sphi = math.cos(x[3]), math.sin(x[3])
    cth, sth = math.cos(x[4]), math.sin(x[4])
    cpsi, spsi = math.cos(x[5]), math.sin(x[5])
    rotation_from_trig_into(cphi, sphi, cth, sth, cpsi, spsi, R)
    u, v, w, pr, qr, rr = x[6], x[7], x[8], x[9], x[10], x[11]
    # current in body axes, R^T v_c, and the velocity relative to the water
    ucb = R[0, 0] * vc_n[0] + R[1, 0] * vc_n[1] + R[2, 0] * vc_n[2]
    vcb = R[0, 1] * vc_n[0] + R[1, 1] * vc_n[1] + R[2, 1] * vc_n[2]
    wcb = R[0, 2] * vc_n[0] + R[1, 2] * vc_n[1] + R[2, 2] * vc_n[2]
    ur, vr, wr = u - ucb, v - vcb, w - wcb

    # --- propulsion tau (body axes, about the CG) ---
    half_rho_cd_s = 0.5 * p[P_RHO] * p[P_FIN_CD] * p[P_FIN_AREA]
    ripple = p[P_RIPPLE]
    t0 = t1 = t2 = t3 = t4 = t5 = 0.0
    for k in range(2):
        base = P_FIN_L if k == 0 else P_FIN_R
        thrust = tbar[k] * (1.0 + ripple * math.cos(2.0 * (phase[k] + TWO_PI * freq[k] * t_off)))
        fx, fz, mx, my, mz = _side_fin_wrench(
            p[base], p[base + 1], p[base + 2], thrust, cdel[k], sdel[k], ur, wr, pr, qr, rr, half_rho_cd_s
        )
        t0 += fx
        t2 += fz
        t3 += mx
        t4 += my
        t5 += mz
    if tail[0] != 0.0:
        fx = tail[0] * tail[1]
        fy = tail[0] * tail[2]
        tx, ty, tz = p[P_TAIL], p[P_TAIL + 1], p[P_TAIL + 2]
        t0 += fx
        t1 += fy
        t3 += -tz * fy
        t4 += tz * fx
        t5 += tx * fy - ty * fx

    # --- restoring, with buoyancy reduced as the hull leaves the water ---
    W = envp[E_W]
    B = envp[E_B]
    xb, yb, zb = p[P_RB], p[P_RB + 1], p[P_RB + 2]
    if p[P_SURFACE] != 0.0:
        depth_cb = x[2] + R[2, 0] * xb + R[2, 1] * yb + R[2, 2] * zb
        B = B * submerged_fraction(depth_cb, p[P_HULL_R])
    g = restoring_from_trig(W, B, cphi, sphi, cth, sth, p[P_RG], p[P_RG + 1], p[P_RG + 2], xb, yb, zb)
    crb = coriolis_times_nu(M_RB, u, v, w, pr, qr, rr)
    ca = coriolis_times_nu(M_A, ur, vr, wr, pr, qr, rr)
    # nu_c_dot = -omega x nu_c (the current is constant in NED over the period)
    ax = -(qr * wcb - rr * vcb)
    ay = -(rr * ucb - pr * wcb)
    az = -(pr * vcb - qr * ucb)
    # tau - C_RB(nu) nu - C_A(nu_r) nu_r - D(nu_r) nu_r - g + M_A nu_c_dot, written out per DOF
    # (a loop over tuples with a runtime index costs more than the arithmetic here)
    dl = P_DLIN
    dq = P_DQUAD
    f0 = t0 - crb[0] - ca[0] - (p[dl] + p[dq] * abs(ur)) * ur - g[0]
    f1 = t1 - crb[1] - ca[1] - (p[dl + 1] + p[dq + 1] * abs(vr)) * vr - g[1]
    f2 = t2 - crb[2] - ca[2] - (p[dl + 2] + p[dq + 2] * abs(wr)) * wr - g[2]
    f3 = t3 - crb[3] - ca[3] - (p[dl + 3] + p[dq + 3] * abs(pr)) * pr - g[3]
    f4 = t4 - crb[4] - ca[4] - (p[dl + 4] + p[dq + 4] * abs(qr)) * qr - g[4]
    f5 = t5 - crb[5] - ca[5] - (p[dl + 5] + p[dq + 5] * abs(rr)) * rr - g[5]
    f0 += M_A[0, 0] * ax + M_A[0, 1] * ay + M_A[0, 2] * az
    f1 += M_A[1, 0] * ax + M_A[1, 1] * ay + M_A[1, 2] * az
    f2 += M_A[2, 0] * ax + M_A[2, 1] * ay + M_A[2, 2] * az
    f3 += M_A[3, 0] * ax + M_A[3, 1] * ay + M_A[3, 2] * az
    f4 += M_A[4, 0] * ax + M_A[4, 1] * ay + M_A[4, 2] * az
    f5 += M_A[5, 0] * ax + M_A[5, 1] * ay + M_A[5, 2] * az
    # nu_dot = M^-1 (...)
    for j in range(6):
        dx[6 + j] = (
            M_inv[j, 0] * f0
            + M_inv[j, 1] * f1
            + M_inv[j, 2] * f2
            + M_inv[j, 3] * f3
            + M_inv[j, 4] * f4
            + M_inv[j, 5] * f5
        )

    # --- kinematics: eta_dot = J(eta) nu
    dx[0] = R[0, 0] * u + R[0, 1] * v + R[0, 2] * w
    dx[1] = R[1, 0] * u + R[1, 1] * v + R[1, 2] * w
    dx[2] = R[2, 0] * u + R[2, 1] * v + R[2, 2] * w
    e0, e1, e2 = euler_rates(cphi, sphi, cth, sth, pr, qr, rr)
    dx[3] = e0
    dx[4] = e1
    dx[5] = e2


@njit(cache=True)
def side_fin_thrust_now(tbar: float, phase: float, ripple: float) -> float:
    """Instantaneous side-fin thrust (N) for mean ``tbar`` at fin phase ``phase``."""
    return tbar * (1.0 + ripple * math.cos(2.0 * phase))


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


@njit(cache=True)
def integrate_one(
    x: np.ndarray,
    phase: np.ndarray,
    freq: np.ndarray,
    delta: np.ndarray,
    tail: np.ndarray,
    vc: np.ndarray,
    envp: np.ndarray,
    M_RB: np.ndarray,
    M_A: np.ndarray,
    M_inv: np.ndarray,
    p: np.ndarray,
    f_grid: np.ndarray,
    t_grid: np.ndarray,
    dt: float,
    n_sub: int,
    scratch: np.ndarray,
    R: np.ndarray,
) -> float:
    """Advance one vehicle's state ``x`` (12) and fin ``phase`` (2) by ``dt`` s in place.

    ``freq`` (2, Hz) and ``delta`` (2, rad) are the side fins' frequencies and neutral
    angles, ``tail`` = [mean tail thrust N, cos beta, sin beta], ``vc`` the current
    (3, NED, m/s), ``envp`` [W, B, thrust scale]. ``scratch`` (8, 12) and ``R`` (3, 3)
    are scratch space. Integration: ``n_sub`` classical RK4
    substeps; the inputs are held over the period and the fin phase advances exactly.
    Returns the body-axis Z force (N) of both side fins' thrust at the end (eq. 5).
    """
    h = dt / n_sub
    k1 = scratch[0]
    k2 = scratch[1]
    k3 = scratch[2]
    k4 = scratch[3]
    xs = scratch[4]
    tbar = scratch[5, 0:2]
    cdel = scratch[5, 2:4]
    sdel = scratch[5, 4:6]
    for k in range(2):
        tbar[k] = envp[E_THRUST] * np.interp(freq[k], f_grid, t_grid)
        cdel[k] = math.cos(delta[k])
        sdel[k] = math.sin(delta[k])
    for s in range(n_sub):
        t0 = s * h
        rhs(x, t0, phase, freq, tbar, cdel, sdel, tail, vc, envp, M_RB, M_A, M_inv, p, R, k1)
        for i in range(12):
            xs[i] = x[i] + 0.5 * h * k1[i]
        rhs(xs, t0 + 0.5 * h, phase, freq, tbar, cdel, sdel, tail, vc, envp, M_RB, M_A, M_inv, p, R, k2)
        for i in range(12):
            xs[i] = x[i] + 0.5 * h * k2[i]
        rhs(xs, t0 + 0.5 * h, phase, freq, tbar, cdel, sdel, tail, vc, envp, M_RB, M_A, M_inv, p, R, k3)
        for i in range(12):
            xs[i] = x[i] + h * k3[i]
        rhs(xs, t0 + h, phase, freq, tbar, cdel, sdel, tail, vc, envp, M_RB, M_A, M_inv, p, R, k4)
        for i in range(12):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    ripple = p[P_RIPPLE]
    fz = 0.0
    for k in range(2):
        phase[k] = (phase[k] + TWO_PI * freq[k] * dt) % TWO_PI
        fz += side_fin_thrust_now(tbar[k], phase[k], ripple) * sdel[k]
    return fz


@njit(cache=True)
def step_batch(
    state: np.ndarray,
    phase: np.ndarray,
    freq: np.ndarray,
    delta: np.ndarray,
    tail: np.ndarray,
    vc_n: np.ndarray,
    envp: np.ndarray,
    M_RB: np.ndarray,
    M_A: np.ndarray,
    M_inv: np.ndarray,
    p: np.ndarray,
    f_grid: np.ndarray,
    t_grid: np.ndarray,
    dt: float,
    n_sub: int,
    fin_force_z: np.ndarray,
) -> None:
    """Advance N vehicles by one control period, in place (see :func:`integrate_one`).

    Shapes: ``state`` (N, 12), ``phase``/``freq``/``delta`` (N, 2), ``vc_n`` (N, 3),
    ``envp`` (N, 3), ``M_A``/``M_inv`` (N, 6, 6), ``fin_force_z`` (N,) output.
    """
    scratch = np.empty((8, 12))
    R = np.empty((3, 3))
    for e in range(state.shape[0]):
        fin_force_z[e] = integrate_one(
            state[e],
            phase[e],
            freq[e],
            delta[e],
            tail,
            vc_n[e],
            envp[e],
            M_RB,
            M_A[e],
            M_inv[e],
            p,
            f_grid,
            t_grid,
            dt,
            n_sub,
            scratch,
            R,
        )
