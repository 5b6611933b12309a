"""The one physics kernel: 6-DOF Fossen dynamics of the fin-driven vehicle, batch-first.

``step_batch`` advances N vehicles by one control period with fixed-step RK4
substeps, in blocks of ``LANES`` vehicles whose right-hand side (``rhs_block``) is
evaluated lane by lane in one loop that LLVM vectorises (SIMD across vehicles; the
trigonometry and the free surface's acos are polynomial and branch-free, ``fossen.sincos``
and ``acos_poly``, so nothing in the loop is a library call or a branch). The single env
calls it with N = 1 and the vector env with N; there is no other implementation of these
equations.

The right-hand side itself (the equations of motion, the fins' propulsion, the free surface) is
``buv_gym.dynamics.rhs``.

State layout: ``x = [x, y, z, phi, theta, psi, u, v, w, p, q, r]`` (eta, nu).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from buv_gym.dynamics.fins import (  # noqa: F401  (re-exported: the kernel's public names)
    INFLOW_SUBSTEPS,
    fin_drive_batch,
    fin_inflow,
    side_fin_thrust_now,
    side_fin_wrench,
    steady_inflow,
    table_lookup,
    trim_compensated_angle,
)
from buv_gym.dynamics.fossen import (
    sincos,
)

# fmt: off
from buv_gym.dynamics.layout import (  # noqa: F401  (the packed layouts, re-exported)
    _E,
    _P,
    _R,
    BLOCK_ROWS,
    BLOCK_SIZE,
    CONSTANTS,
    E_ADDED,
    E_B,
    E_RADH,
    E_RADP,
    E_THRUST,
    E_W,
    LANES,
    N_CONST,
    N_ENVP,
    N_ROWS,
    P_A,
    P_CACC,
    P_DLIN,
    P_DQUAD,
    P_FDYN,
    P_FIN_AREA,
    P_FIN_CD,
    P_FIN_L,
    P_FIN_R,
    P_HULL_R,
    P_IN2RS,
    P_INCAP,
    P_INMASS,
    P_KB,
    P_KT,
    P_RADPOLY,
    P_RB,
    P_RG,
    P_RHO,
    P_RIPPLE,
    P_SLEW,
    P_SPHEROID,
    P_ST0,
    P_STROKE,
    P_SURFACE,
    P_TAIL,
    P_XB,
    P_XT,
    R_AC,
    R_ACC,
    R_AS,
    R_B,
    R_CD,
    R_DX,
    R_FR,
    R_FZ,
    R_IU,
    R_MI,
    R_PH,
    R_PHN,
    R_RAD,
    R_SD,
    R_TB,
    R_VC,
    R_W,
    R_X,
    R_XS,
    RAD_NC,
    VEHICLE_CONSTANTS,
    layout,
)

# fmt: on
from buv_gym.dynamics.rhs import rhs_block, spheroid_buoyancy, submerged_fraction  # noqa: F401  (re-exported)

TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def load_block(
    S: np.ndarray,
    lo: int,
    hi: int,
    state: np.ndarray,
    phase: np.ndarray,
    freq: np.ndarray,
    tbar: np.ndarray,
    delta: np.ndarray,
    vc_n: np.ndarray,
    envp: np.ndarray,
    M_lanes: np.ndarray,
    p: np.ndarray,
) -> None:
    """Copy vehicles lo..hi-1 (at most LANES, ``lo`` a multiple of LANES) into the block buffer.

    ``M_lanes`` holds M^-1 of every vehicle already in block layout (see
    ``Simulator.M_lanes``): row ``lo // LANES`` is copied as it is.
    """
    # inflow of zero thrust U_0 = 2 A f / St_0 (the fin's Strouhal number 2 A f / U at zero thrust)
    iu_scale = p[P_ST0] / (2.0 * p[P_STROKE])
    for i in range(12):  # rows outer, lanes inner: a transposing copy the compiler vectorises
        for l in range(hi - lo):
            S[(R_X + i) * LANES + l] = state[lo + l, i]
    for k in range(2):
        for l in range(hi - lo):
            S[(R_PH + k) * LANES + l] = phase[lo + l, k]
            S[(R_FR + k) * LANES + l] = freq[lo + l, k]
            S[(R_TB + k) * LANES + l] = tbar[lo + l, k]
            S[(R_IU + k) * LANES + l] = iu_scale / max(freq[lo + l, k], 1e-3)
        for l in range(hi - lo):  # polynomial sin/cos: vectorised across the lanes
            sd, cd = sincos(delta[lo + l, k])
            S[(R_CD + k) * LANES + l] = cd
            S[(R_SD + k) * LANES + l] = sd
    for i in range(3):
        for l in range(hi - lo):
            S[(R_VC + i) * LANES + l] = vc_n[lo + l, i]
    for l in range(hi - lo):
        S[R_AC * LANES + l] = vc_n[lo + l, 3]
        S[R_W * LANES + l] = envp[lo + l, E_W]
        S[R_B * LANES + l] = envp[lo + l, E_B]
        S[R_AS * LANES + l] = envp[lo + l, E_ADDED]
    for i in range(6):
        for l in range(hi - lo):
            S[(R_RAD + i) * LANES + l] = envp[lo + l, E_RADH + i]
    mb = lo // LANES
    for i in range(36):  # M^-1 of the block's vehicles (of a partial block: its lanes only)
        for l in range(hi - lo):
            S[(R_MI + i) * LANES + l] = M_lanes[mb, i * LANES + l]


@njit(cache=True, inline="always", error_model="numpy")
def integrate_block(
    S: np.ndarray, L: int, tail: np.ndarray, M_RB: np.ndarray, M_A0: np.ndarray, p: np.ndarray, dt: float, n_sub: int
) -> None:
    """Advance the ``L`` lanes of a loaded block by ``dt`` s: ``n_sub`` classical RK4 substeps.

    The fin frequencies, neutral angles and the current are held over the period; the
    fin phase advances exactly inside the right-hand side. The four stages run in one
    loop around a single call of the right-hand side: stage k reads x + c_k h k_{k-1}
    (c = 0, 1/2, 1/2, 1) at time t + c_k h and adds w_k k_k (w = 1, 2, 2, 1) to the accumulator.
    The stage arithmetic (:func:`_stage`) runs over all LANES lanes of a full block and lane by lane
    over the ``L`` lanes of a partial one (the single env's one vehicle), the right-hand side over the
    ``L`` vehicles.
    """
    h = dt / n_sub
    # the four 12-row groups as views of their own: the stage loops run over 12 LANES contiguous values
    # of disjoint views, which LLVM vectorises (indexing the one buffer it cannot prove disjoint)
    x = S[R_X * LANES : (R_X + 12) * LANES]
    xs = S[R_XS * LANES : (R_XS + 12) * LANES]
    dxs = S[R_DX * LANES : (R_DX + 12) * LANES]
    acc = S[R_ACC * LANES : (R_ACC + 12) * LANES]
    for s in range(n_sub):
        t0 = s * h
        for k in range(-1, 4):  # -1: the substep's start (one call site of _stage: less code to compile)
            if k >= 0:
                c_now = 0.0 if k == 0 else (1.0 if k == 3 else 0.5)
                rhs_block(S, L, t0 + c_now * h, tail, M_RB, M_A0, p)
            _stage(x, xs, dxs, acc, k, h, L)


@njit(cache=True, inline="always", error_model="numpy")
def _stage(x: np.ndarray, xs: np.ndarray, dxs: np.ndarray, acc: np.ndarray, k: int, h: float, L: int) -> None:
    """The RK4 arithmetic after stage ``k`` (-1: the substep's start; 3: its end) of a substep of ``h`` s,
    on the 12-row groups: over all 12 LANES values of a full block in one loop (a constant trip count the
    compiler vectorises), lane by lane for the ``L`` vehicles of a partial one (the single env's)."""
    w = 2.0 if k == 1 or k == 2 else 1.0
    c_next = 0.5 * h if k < 2 else h
    if L == LANES:
        if k < 0:
            for j in range(12 * LANES):
                xs[j] = x[j]
                acc[j] = 0.0
        elif k < 3:
            for j in range(12 * LANES):
                dx = dxs[j]
                acc[j] += w * dx
                xs[j] = x[j] + c_next * dx
        else:
            for j in range(12 * LANES):
                acc[j] += dxs[j]
                x[j] += h / 6.0 * acc[j]
    else:
        for l in range(L):
            for i in range(12):
                j = i * LANES + l
                if k < 0:
                    xs[j] = x[j]
                    acc[j] = 0.0
                elif k < 3:
                    dx = dxs[j]
                    acc[j] += w * dx
                    xs[j] = x[j] + c_next * dx
                else:
                    acc[j] += dxs[j]
                    x[j] += h / 6.0 * acc[j]


@njit(cache=True, inline="always")
def store_block(
    S: np.ndarray, lo: int, hi: int, active: np.ndarray, state: np.ndarray, phase: np.ndarray, dt: float,
    fin_force_z: np.ndarray,
) -> None:  # fmt: skip
    """Write the integrated lanes back (active vehicles only), advance the fin phases.

    ``fin_force_z`` receives the body-axis Z force of both side fins' thrust at the end
    of the period (eq. 5; the last right-hand side, at the period's end), N.
    """
    # phases at the end of the period, vectorised across the lanes
    for l in range(hi - lo):
        for k in range(2):
            ph = S[(R_PH + k) * LANES + l] + TWO_PI * S[(R_FR + k) * LANES + l] * dt
            ph -= TWO_PI * math.floor(ph / TWO_PI)  # wrap to [0, 2 pi)
            S[(R_PHN + k) * LANES + l] = ph
    for l in range(hi - lo):
        e = lo + l
        if not active[e]:
            continue
        for i in range(12):
            state[e, i] = S[(R_X + i) * LANES + l]
        phase[e, 0] = S[R_PHN * LANES + l]
        phase[e, 1] = S[(R_PHN + 1) * LANES + l]
        fin_force_z[e] = S[R_FZ * LANES + l]


@njit(cache=True, inline="always")
def step_batch(
    lo: int,
    hi: int,
    active: np.ndarray,
    state: np.ndarray,
    phase: np.ndarray,
    freq: np.ndarray,
    tbar: np.ndarray,
    delta: np.ndarray,
    vc_n: np.ndarray,
    envp: np.ndarray,
    M_lanes: np.ndarray,
    tail: np.ndarray,
    M_RB: np.ndarray,
    M_A0: np.ndarray,
    p: np.ndarray,
    dt: float,
    n_sub: int,
    fin_force_z: np.ndarray,
    S: np.ndarray,
) -> None:
    """Advance vehicles lo..hi-1 (the ``active`` ones) by one control period, in blocks of LANES.

    Arguments in groups: the vehicles; their state (``state`` (N, 12), ``phase`` (N, 2)); the
    period's actuation (``freq`` and ``tbar`` (N, 2) from :func:`fin_drive_batch`, ``delta`` (N, 2),
    ``vc_n`` (N, 3)); per-vehicle constants (``envp`` (N, N_ENVP), ``M_lanes``
    (ceil(N / LANES), 36 LANES) M^-1 in block layout); shared constants; the output ``fin_force_z``
    (N,) and ``S``, a zero-initialised scratch buffer of BLOCK_SIZE. Each vehicle's arithmetic does
    not depend on which others share its block, so any partition gives the same result.
    """
    for b in range(lo, hi, LANES):
        bh = min(b + LANES, hi)
        load_block(S, b, bh, state, phase, freq, tbar, delta, vc_n, envp, M_lanes, p)
        integrate_block(S, bh - b, tail, M_RB, M_A0, p, dt, n_sub)
        store_block(S, b, bh, active, state, phase, dt, fin_force_z)
