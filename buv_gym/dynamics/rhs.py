"""The right-hand side of the 6-DOF Fossen dynamics of the fin-driven vehicle, for a block of vehicles
(``rhs_block``: its lanes in one loop the compiler vectorises; ``buv_gym.dynamics.kernel`` integrates it).

Equation of motion (Fossen, eq. (1) of the paper, with Coriolis and current)::

    M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau
    eta_dot = J(eta) nu,      nu_r = nu - nu_c,   nu_c = [R^T v_c, 0]

The current v_c (NED, m/s) is held constant over a control period; the water itself accelerates
by a_f (down, NED) where a vertical current varies with depth, so nu_c_dot = [R^T a_f -
omega x (R^T v_c), 0], M nu_dot = tau - ... + M_A nu_c_dot, and the Froude-Krylov force
rho V_sub R^T a_f acts at the submerged centroid.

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
* hull and tail-fin lift on the cross-flow at their points on the hull axis, with those
  points' velocities through the water and their moments r x F.

Free surface (``p[P_SPHEROID]`` = 1): the buoyancy of the hull spheroid's exact submerged volume
at its centroid (``spheroid_buoyancy``), which floats the vehicle and gives the waterplane's heave,
roll and pitch stiffness, and wave-radiation damping in heave and pitch by strip theory at each
vehicle's floating frequencies. The paper preset (0): the submerged fraction of the circular
section through the CB, at the CB. Waves and the surface's effect on added mass and drag are not
modelled.

State layout: ``x = [x, y, z, phi, theta, psi, u, v, w, p, q, r]`` (eta, nu).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from buv_gym.dynamics.branchfree import acos_poly, exp_neg, horner, poly_coeffs
from buv_gym.dynamics.fins import side_fin_thrust_now, side_fin_wrench
from buv_gym.dynamics.fossen import (
    coriolis_times_nu,
    euler_rates,
    mat6_entries,
    restoring_from_trig,
    rotation_from_trig,
    sincos,
)
from buv_gym.dynamics.free_surface import GRAVITY
from buv_gym.dynamics.layout import (
    LANES,
    P_A,
    P_CACC,
    P_DLIN,
    P_DQUAD,
    P_FIN_AREA,
    P_FIN_CD,
    P_FIN_L,
    P_FIN_R,
    P_HULL_R,
    P_INCAP,
    P_KB,
    P_KT,
    P_RADPOLY,
    P_RB,
    P_RG,
    P_RHO,
    P_RIPPLE,
    P_SPHEROID,
    P_SURFACE,
    P_TAIL,
    P_XB,
    P_XT,
    R_AC,
    R_AS,
    R_B,
    R_CD,
    R_DX,
    R_FR,
    R_FZ,
    R_IU,
    R_MI,
    R_PH,
    R_RAD,
    R_SD,
    R_TB,
    R_VC,
    R_W,
    R_XS,
    RAD_NC,
)

TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always", error_model="numpy")
def submerged_fraction(depth_axis: float, radius: float) -> float:
    """Submerged area fraction of a horizontal circular section (0..1), branch-free.

    ``depth_axis`` is the depth of the section's centre (m, positive down):
    (acos c - c sqrt(1 - c^2)) / pi with c = -depth / radius clipped to [-1, 1].
    """
    c = min(max(-depth_axis / radius, -1.0), 1.0)
    return (acos_poly(c) - c * math.sqrt(1.0 - c * c)) / math.pi


@njit(cache=True, inline="always", error_model="numpy")
def spheroid_buoyancy(
    z_centre: float, n0: float, n1: float, n2: float, a: float, radius: float
) -> tuple[float, float, float, float]:
    """Submerged volume fraction of the hull spheroid (semi-axes ``a`` along x, ``radius`` across) and
    the offset (body axes, m) of its submerged volume's centroid from the spheroid's centre.

    The centre is at depth ``z_centre`` (m, positive down); ``(n0, n1, n2)`` is the earth's down axis
    in body axes (the third row of R). Exact for any attitude, branch-free: the spheroid is a sphere of
    radius R stretched by a / R along x, a map that keeps volume fractions and centroids, so the
    submerged part is a spherical cap of height ``h = R + z_centre / |A n|`` (A = diag(a/R, 1, 1)),
    of volume fraction h^2 (3 R - h) / (4 R^3) and centroid 3 (2 R - h)^2 / (4 (3 R - h)) from the
    centre along the stretched normal, mapped back by A.
    """
    ar = a / radius
    an0 = ar * n0
    inv_norm = 1.0 / math.sqrt(an0 * an0 + n1 * n1 + n2 * n2)
    t = min(max(1.0 + z_centre * inv_norm / radius, 0.0), 2.0)  # h / R
    frac = 0.25 * t * t * (3.0 - t)
    c = 0.75 * radius * (2.0 - t) ** 2 / (3.0 - t) * inv_norm
    return frac, c * ar * an0, c * n1, c * n2


@njit(cache=True, error_model="numpy")
def rhs_block(
    S: np.ndarray, L: int, t_off: float, tail: np.ndarray, M_RB: np.ndarray, M_A0: np.ndarray, p: np.ndarray
) -> None:
    """Right-hand side for the ``L`` lanes of a block: rows R_DX from the stage state rows R_XS.

    ``S`` is the flat block buffer (row r, lane l at ``r * LANES + l``); per-vehicle inputs
    are in rows R_PH .. R_MI. ``tail`` = [mean thrust N, cos beta, sin beta]; ``M_A0`` is
    the nominal added-mass matrix, scaled per vehicle by row R_AS (C_A is linear in M_A).
    """
    xb, yb, zb = p[P_RB], p[P_RB + 1], p[P_RB + 2]
    surface = p[P_SURFACE] != 0.0
    radius = p[P_HULL_R]
    half_rho_cd_s = 0.5 * p[P_RHO] * p[P_FIN_CD] * p[P_FIN_AREA]
    ripple = p[P_RIPPLE]
    cap = p[P_INCAP]
    xg, yg, zg = p[P_RG], p[P_RG + 1], p[P_RG + 2]
    lx, ly, lz = p[P_FIN_L], p[P_FIN_L + 1], p[P_FIN_L + 2]
    rx, ry, rz = p[P_FIN_R], p[P_FIN_R + 1], p[P_FIN_R + 2]
    tx, ty, tz = p[P_TAIL], p[P_TAIL + 1], p[P_TAIL + 2]
    dl0, dl1, dl2, dl3, dl4, dl5 = p[P_DLIN], p[P_DLIN + 1], p[P_DLIN + 2], p[P_DLIN + 3], p[P_DLIN + 4], p[P_DLIN + 5]
    dq0, dq1, dq2 = p[P_DQUAD], p[P_DQUAD + 1], p[P_DQUAD + 2]
    dq3, dq4, dq5 = p[P_DQUAD + 3], p[P_DQUAD + 4], p[P_DQUAD + 5]
    kb, xcp, kt, xt = p[P_KB], p[P_XB], p[P_KT], p[P_XT]
    half_a = p[P_A]
    spheroid = p[P_SPHEROID] != 0.0
    accel_on = p[P_CACC]
    inv_g = 1.0 / GRAVITY
    # radiation damping, strip theory (free_surface.radiation_tables): per unit rho omega, heave
    # I_bb - 2 kappa E I_bA + kappa^2 E^2 I_AA with I_bb = (16/3) a R^2 s^3 in closed form and the others
    # fitted over the axis depth; pitch the same with x^2 (I_bb2 = (16/15) a^3 R^2 s^5)
    c_bb = (16.0 / 3.0) * half_a * radius**2
    c_bb2 = (16.0 / 15.0) * half_a**3 * radius**2
    c_ba = half_a * radius**3
    c_aa = half_a * radius**4
    c_ba2 = half_a**3 * radius**3
    c_aa2 = half_a**3 * radius**4
    poly_ba = poly_coeffs(p, P_RADPOLY)
    poly_aa = poly_coeffs(p, P_RADPOLY + RAD_NC)
    poly_ba2 = poly_coeffs(p, P_RADPOLY + 2 * RAD_NC)
    poly_aa2 = poly_coeffs(p, P_RADPOLY + 3 * RAD_NC)
    tfx = tail[0] * tail[1]
    tfy = tail[0] * tail[2]
    mrb = mat6_entries(M_RB)
    ma = mat6_entries(M_A0)
    for l in range(L):
        sphi, cphi = sincos(S[(R_XS + 3) * LANES + l])
        sth, cth = sincos(S[(R_XS + 4) * LANES + l])
        spsi, cpsi = sincos(S[(R_XS + 5) * LANES + l])
        R00, R01, R02, R10, R11, R12, R20, R21, R22 = rotation_from_trig(cphi, sphi, cth, sth, cpsi, spsi)
        # the hull's centre (the CB of the whole hull) and its depth
        z_axis = S[(R_XS + 2) * LANES + l] + R20 * xb + R21 * yb + R22 * zb
        if spheroid:
            # the spheroid's exact submerged volume at its centroid (waterplane stiffness included)
            frac, ox, oy, oz = spheroid_buoyancy(z_axis, R20, R21, R22, half_a, radius)
            B = S[R_B * LANES + l] * frac
            cbx, cby, cbz = xb + ox, yb + oy, zb + oz
        else:
            # the paper preset: the submerged fraction of the circular section through the CB
            frac = submerged_fraction(z_axis, radius)
            B = S[R_B * LANES + l] * (frac if surface else 1.0)
            cbx, cby, cbz = xb, yb, zb
        # radiation damping at the axis depth (zero when its coefficients are: surface effects off)
        dlt = min(max(z_axis / radius, -1.0), 1.0)
        s2 = 1.0 - dlt * dlt
        s3 = s2 * math.sqrt(s2)
        wet = 1.0 + dlt
        env = wet * wet * math.sqrt(wet)
        i_ba = c_ba * env * horner(poly_ba, dlt)
        i_aa = c_aa * env * horner(poly_aa, dlt)
        i_ba2 = c_ba2 * env * horner(poly_ba2, dlt)
        i_aa2 = c_aa2 * env * horner(poly_aa2, dlt)
        h_sub = max(z_axis, 0.0)
        kap_h = S[(R_RAD + 2) * LANES + l] * exp_neg(S[(R_RAD + 1) * LANES + l] * h_sub)
        kap_p = S[(R_RAD + 5) * LANES + l] * exp_neg(S[(R_RAD + 4) * LANES + l] * h_sub)
        b_heave = S[R_RAD * LANES + l] * max(c_bb * s3 - 2.0 * kap_h * i_ba + kap_h * kap_h * i_aa, 0.0)
        b_pitch = S[(R_RAD + 3) * LANES + l] * max(c_bb2 * s3 * s2 - 2.0 * kap_p * i_ba2 + kap_p * kap_p * i_aa2, 0.0)
        u = S[(R_XS + 6) * LANES + l]
        v = S[(R_XS + 7) * LANES + l]
        w = S[(R_XS + 8) * LANES + l]
        pr = S[(R_XS + 9) * LANES + l]
        qr = S[(R_XS + 10) * LANES + l]
        rr = S[(R_XS + 11) * LANES + l]
        vcx = S[R_VC * LANES + l]
        vcy = S[(R_VC + 1) * LANES + l]
        vcz = S[(R_VC + 2) * LANES + l]
        # current in body axes, R^T v_c, and the velocity relative to the water
        ucb = R00 * vcx + R10 * vcy + R20 * vcz
        vcb = R01 * vcx + R11 * vcy + R21 * vcz
        wcb = R02 * vcx + R12 * vcy + R22 * vcz
        ur, vr, wr = u - ucb, v - vcb, w - wcb

        # propulsion: the two side fins (rippling thrust) and the tail fin
        ph_l = S[R_PH * LANES + l] + TWO_PI * S[R_FR * LANES + l] * t_off
        wl = side_fin_wrench(
            lx, ly, lz, side_fin_thrust_now(S[R_TB * LANES + l], ph_l, ripple), S[R_CD * LANES + l],
            S[R_SD * LANES + l],
            ur, wr, pr, qr, rr, half_rho_cd_s, S[R_IU * LANES + l], cap,
        )  # fmt: skip
        ph_r = S[(R_PH + 1) * LANES + l] + TWO_PI * S[(R_FR + 1) * LANES + l] * t_off
        wrt = side_fin_wrench(
            rx, ry, rz, side_fin_thrust_now(S[(R_TB + 1) * LANES + l], ph_r, ripple), S[(R_CD + 1) * LANES + l],
            S[(R_SD + 1) * LANES + l], ur, wr, pr, qr, rr, half_rho_cd_s, S[(R_IU + 1) * LANES + l], cap,
        )  # fmt: skip
        S[R_FZ * LANES + l] = wl[5] + wrt[5]
        # hull and tail-fin lift on the local cross-flow (Prestero's Y_uv, Y_ur, Z_uw, Z_uq, M_uw,
        # M_uq, N_uv, N_ur lift parts), each at its point on the hull axis (z = zb for the hull, tz for
        # the tail fin) with that point's velocity through the water, nu_r + omega x r, and its moment
        # r x F: the hull's lift acts at x_cp on the lee end of the flow (aft for flow from ahead), the
        # tail fin's at its own x; lift ~ |u| times the cross-flow
        ub = ur + qr * zb
        au = abs(ub)
        xc = xcp if ub >= 0.0 else -xcp
        y_body = -kb * au * (vr + xc * rr - pr * zb)
        z_body = -kb * au * (wr - xc * qr)
        y_tail = -kt * abs(ur + qr * tz) * (vr + xt * rr - pr * tz)
        # the water's own acceleration a_f (down, NED) where the vertical current varies with depth:
        # Froude-Krylov force rho V_sub a_f at the submerged centroid (the added-mass part is in M_A nu_c_dot)
        af = accel_on * S[R_AC * LANES + l]
        fk = B * inv_g * af
        fkx, fky, fkz = fk * R20, fk * R21, fk * R22
        # tail fin (cycle-averaged) + left + right side fin + lift + Froude-Krylov: (X, Y, Z, K, M, N);
        # side fins have no Y
        t0 = tfx + wl[0] + wrt[0] + fkx
        t1 = tfy + y_body + y_tail + fky
        t2 = wl[1] + wrt[1] + z_body + fkz
        t3 = -tz * tfy + wl[2] + wrt[2] - zb * y_body - tz * y_tail + (cby * fkz - cbz * fky)
        t4 = tz * tfx + wl[3] + wrt[3] - xc * z_body + (cbz * fkx - cbx * fkz)
        t5 = tx * tfy - ty * tfx + wl[4] + wrt[4] + xc * y_body + xt * y_tail + (cbx * fky - cby * fkx)

        # restoring with the free surface, Coriolis, damping, and M_A nu_c_dot
        g = restoring_from_trig(S[R_W * LANES + l], B, cphi, sphi, cth, sth, xg, yg, zg, cbx, cby, cbz)
        crb = coriolis_times_nu(mrb, u, v, w, pr, qr, rr)
        ca = coriolis_times_nu(ma, ur, vr, wr, pr, qr, rr)
        a_s = S[R_AS * LANES + l]
        # nu_c_dot = R^T a_f - omega x nu_c: the current is held in NED over the period, and the water
        # accelerates by a_f (down) where it rises or sinks through its depth profile (Auton et al. 1988:
        # the added mass sees the water's material acceleration)
        ax = -(qr * wcb - rr * vcb) + R20 * af
        ay = -(rr * ucb - pr * wcb) + R21 * af
        az = -(pr * vcb - qr * ucb) + R22 * af
        f0 = t0 - crb[0] - a_s * (ca[0] - (ma[0] * ax + ma[1] * ay + ma[2] * az))
        f1 = t1 - crb[1] - a_s * (ca[1] - (ma[6] * ax + ma[7] * ay + ma[8] * az))
        f2 = t2 - crb[2] - a_s * (ca[2] - (ma[12] * ax + ma[13] * ay + ma[14] * az))
        f3 = t3 - crb[3] - a_s * (ca[3] - (ma[18] * ax + ma[19] * ay + ma[20] * az))
        f4 = t4 - crb[4] - a_s * (ca[4] - (ma[24] * ax + ma[25] * ay + ma[26] * az))
        f5 = t5 - crb[5] - a_s * (ca[5] - (ma[30] * ax + ma[31] * ay + ma[32] * az))
        f0 -= (dl0 + dq0 * abs(ur)) * ur + g[0]
        f1 -= (dl1 + dq1 * abs(vr)) * vr + g[1]
        f2 -= (dl2 + dq2 * abs(wr)) * wr + g[2]
        f3 -= (dl3 + dq3 * abs(pr)) * pr + g[3]
        f4 -= (dl4 + dq4 * abs(qr)) * qr + g[4]
        f5 -= (dl5 + dq5 * abs(rr)) * rr + g[5]
        # the free surface's wave-radiation damping in heave and pitch
        f2 -= b_heave * wr
        f4 -= b_pitch * qr
        # nu_dot = M^-1 (...), written out (an inner loop would stop the vectorisation)
        m = R_MI * LANES + l
        S[(R_DX + 6) * LANES + l] = (
            S[m] * f0
            + S[m + 1 * LANES] * f1
            + S[m + 2 * LANES] * f2
            + S[m + 3 * LANES] * f3
            + S[m + 4 * LANES] * f4
            + S[m + 5 * LANES] * f5
        )
        S[(R_DX + 7) * LANES + l] = (
            S[m + 6 * LANES] * f0
            + S[m + 7 * LANES] * f1
            + S[m + 8 * LANES] * f2
            + S[m + 9 * LANES] * f3
            + S[m + 10 * LANES] * f4
            + S[m + 11 * LANES] * f5
        )
        S[(R_DX + 8) * LANES + l] = (
            S[m + 12 * LANES] * f0
            + S[m + 13 * LANES] * f1
            + S[m + 14 * LANES] * f2
            + S[m + 15 * LANES] * f3
            + S[m + 16 * LANES] * f4
            + S[m + 17 * LANES] * f5
        )
        S[(R_DX + 9) * LANES + l] = (
            S[m + 18 * LANES] * f0
            + S[m + 19 * LANES] * f1
            + S[m + 20 * LANES] * f2
            + S[m + 21 * LANES] * f3
            + S[m + 22 * LANES] * f4
            + S[m + 23 * LANES] * f5
        )
        S[(R_DX + 10) * LANES + l] = (
            S[m + 24 * LANES] * f0
            + S[m + 25 * LANES] * f1
            + S[m + 26 * LANES] * f2
            + S[m + 27 * LANES] * f3
            + S[m + 28 * LANES] * f4
            + S[m + 29 * LANES] * f5
        )
        S[(R_DX + 11) * LANES + l] = (
            S[m + 30 * LANES] * f0
            + S[m + 31 * LANES] * f1
            + S[m + 32 * LANES] * f2
            + S[m + 33 * LANES] * f3
            + S[m + 34 * LANES] * f4
            + S[m + 35 * LANES] * f5
        )
        # kinematics: eta_dot = J(eta) nu
        S[R_DX * LANES + l] = R00 * u + R01 * v + R02 * w
        S[(R_DX + 1) * LANES + l] = R10 * u + R11 * v + R12 * w
        S[(R_DX + 2) * LANES + l] = R20 * u + R21 * v + R22 * w
        e0, e1, e2 = euler_rates(cphi, sphi, cth, sth, pr, qr, rr)
        S[(R_DX + 3) * LANES + l] = e0
        S[(R_DX + 4) * LANES + l] = e1
        S[(R_DX + 5) * LANES + l] = e2
