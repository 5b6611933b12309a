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

from buv_gym.dynamics.fossen import coriolis_times_nu_into, restoring_into, rotation_zyx_into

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


@njit(cache=True)
def _side_fin_wrench(
    r0: float,
    r1: float,
    r2: float,
    thrust: float,
    cdel: float,
    sdel: float,
    u_r: float,
    v_r: float,
    w_r: float,
    p: float,
    q: float,
    r: float,
    half_rho_cd_s: float,
    tau: np.ndarray,
) -> None:
    """Add one side fin's thrust and plate drag (force and moment about the CG) to tau."""
    # local flow at the fin: nu_r1 + omega x r_i
    # v_r does not enter: the plate normal has no y component
    vx = u_r + (q * r2 - r * r1)
    vz = w_r + (p * r1 - q * r0)
    nx = sdel
    nz = -cdel
    vn = nx * vx + nz * vz
    drag = -half_rho_cd_s * vn * abs(vn)
    fx = thrust * cdel + drag * nx
    fz = thrust * sdel + drag * nz
    tau[0] += fx
    tau[2] += fz
    tau[3] += r1 * fz
    tau[4] += r2 * fx - r0 * fz
    tau[5] += -r1 * fx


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
    work: np.ndarray,
    dx: np.ndarray,
) -> None:
    """Time derivative ``dx`` (12) of the state ``x`` at ``t_off`` s into the control period.

    ``phase`` (2, rad) are the side-fin phases at the start of the period, ``freq``
    (2, Hz) their frequencies, ``tbar`` (2, N) their mean thrusts, ``cdel``/``sdel``
    cos/sin of their neutral angles; ``tail`` = [mean thrust N, cos beta, sin beta];
    ``vc_n`` (3) the current in NED (m/s); ``envp`` the per-env [W, B, thrust scale].
    ``R`` (3x3) and ``work`` (5x6) are scratch.
    """
    phi, theta, psi = x[3], x[4], x[5]
    rotation_zyx_into(phi, theta, psi, R)
    nu = work[0]
    nur = work[1]
    tau = work[2]
    tmp = work[3]
    g = work[4]
    for i in range(6):
        nu[i] = x[6 + i]
    # current in body axes: R^T v_c
    ucb = R[0, 0] * vc_n[0] + R[1, 0] * vc_n[1] + R[2, 0] * vc_n[2]
    vcb = R[0, 1] * vc_n[0] + R[1, 1] * vc_n[1] + R[2, 1] * vc_n[2]
    wcb = R[0, 2] * vc_n[0] + R[1, 2] * vc_n[1] + R[2, 2] * vc_n[2]
    nur[0] = nu[0] - ucb
    nur[1] = nu[1] - vcb
    nur[2] = nu[2] - wcb
    nur[3] = nu[3]
    nur[4] = nu[4]
    nur[5] = nu[5]
    pr, qr, rr = nu[3], nu[4], nu[5]

    # --- propulsion tau (body axes, about the CG) ---
    for i in range(6):
        tau[i] = 0.0
    half_rho_cd_s = 0.5 * p[P_RHO] * p[P_FIN_CD] * p[P_FIN_AREA]
    ripple = p[P_RIPPLE]
    for k in range(2):
        ph = phase[k] + TWO_PI * freq[k] * t_off
        thrust = tbar[k] * (1.0 + ripple * math.cos(2.0 * ph))
        base = P_FIN_L if k == 0 else P_FIN_R
        _side_fin_wrench(
            p[base],
            p[base + 1],
            p[base + 2],
            thrust,
            cdel[k],
            sdel[k],
            nur[0],
            nur[1],
            nur[2],
            pr,
            qr,
            rr,
            half_rho_cd_s,
            tau,
        )
    if tail[0] != 0.0:
        fx = tail[0] * tail[1]
        fy = tail[0] * tail[2]
        tx, ty, tz = p[P_TAIL], p[P_TAIL + 1], p[P_TAIL + 2]
        tau[0] += fx
        tau[1] += fy
        tau[3] += -tz * fy
        tau[4] += tz * fx
        tau[5] += tx * fy - ty * fx

    # --- restoring, with buoyancy reduced as the hull leaves the water ---
    W = envp[E_W]
    B = envp[E_B]
    if p[P_SURFACE] != 0.0:
        depth_cb = x[2] + R[2, 0] * p[P_RB] + R[2, 1] * p[P_RB + 1] + R[2, 2] * p[P_RB + 2]
        B = B * submerged_fraction(depth_cb, p[P_HULL_R])
    restoring_into(W, B, phi, theta, p[P_RG : P_RG + 3], p[P_RB : P_RB + 3], g)

    # --- right-hand side: tau - C_RB(nu) nu - C_A(nu_r) nu_r - D(nu_r) nu_r - g + M_A nu_c_dot
    for i in range(6):
        tau[i] -= g[i]
        tau[i] -= (p[P_DLIN + i] + p[P_DQUAD + i] * abs(nur[i])) * nur[i]
    coriolis_times_nu_into(M_RB, nu, tmp)
    for i in range(6):
        tau[i] -= tmp[i]
    coriolis_times_nu_into(M_A, nur, tmp)
    for i in range(6):
        tau[i] -= tmp[i]
    # nu_c_dot = -omega x nu_c (current constant in NED over the period)
    ax = -(qr * wcb - rr * vcb)
    ay = -(rr * ucb - pr * wcb)
    az = -(pr * vcb - qr * ucb)
    for i in range(6):
        tau[i] += M_A[i, 0] * ax + M_A[i, 1] * ay + M_A[i, 2] * az

    # --- nu_dot = M^-1 (...)
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += M_inv[i, j] * tau[j]
        dx[6 + i] = acc

    # --- kinematics: eta_dot = J(eta) nu
    u, v, w = nu[0], nu[1], nu[2]
    dx[0] = R[0, 0] * u + R[0, 1] * v + R[0, 2] * w
    dx[1] = R[1, 0] * u + R[1, 1] * v + R[1, 2] * w
    dx[2] = R[2, 0] * u + R[2, 1] * v + R[2, 2] * w
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth = math.cos(theta)
    tth = math.tan(theta)
    dx[3] = pr + (sphi * qr + cphi * rr) * tth
    dx[4] = cphi * qr - sphi * rr
    dx[5] = (sphi * qr + cphi * rr) / cth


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
    work: np.ndarray,
) -> float:
    """Advance one vehicle's state ``x`` (12) and fin ``phase`` (2) by ``dt`` s in place.

    ``freq`` (2, Hz) and ``delta`` (2, rad) are the side fins' frequencies and neutral
    angles, ``tail`` = [mean tail thrust N, cos beta, sin beta], ``vc`` the current
    (3, NED, m/s), ``envp`` [W, B, thrust scale]. ``scratch`` (8, 12), ``R`` (3, 3)
    and ``work`` (5, 6) are scratch space. Integration: ``n_sub`` classical RK4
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
        rhs(x, t0, phase, freq, tbar, cdel, sdel, tail, vc, envp, M_RB, M_A, M_inv, p, R, work, k1)
        for i in range(12):
            xs[i] = x[i] + 0.5 * h * k1[i]
        rhs(xs, t0 + 0.5 * h, phase, freq, tbar, cdel, sdel, tail, vc, envp, M_RB, M_A, M_inv, p, R, work, k2)
        for i in range(12):
            xs[i] = x[i] + 0.5 * h * k2[i]
        rhs(xs, t0 + 0.5 * h, phase, freq, tbar, cdel, sdel, tail, vc, envp, M_RB, M_A, M_inv, p, R, work, k3)
        for i in range(12):
            xs[i] = x[i] + h * k3[i]
        rhs(xs, t0 + h, phase, freq, tbar, cdel, sdel, tail, vc, envp, M_RB, M_A, M_inv, p, R, work, k4)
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
    work = np.empty((5, 6))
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
            work,
        )
