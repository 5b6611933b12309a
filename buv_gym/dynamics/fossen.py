"""Fossen's building blocks for a 6-DOF marine craft, compiled with numba.

Each formula is written once, as an ``*_into`` kernel that fills a caller-provided
array (no allocation, so the integrator can call it on its hot path), plus a thin
allocating wrapper for use from Python and tests.

Notation (Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*):

=========  =====================================================  ==========
symbol     meaning                                                unit
=========  =====================================================  ==========
eta        [x, y, z, phi, theta, psi], NED position, zyx Euler    m, rad
nu         [u, v, w, p, q, r], body-fixed velocity                m/s, rad/s
nu_r       nu - nu_c, velocity relative to the water              m/s, rad/s
M          M_RB + M_A, rigid-body plus added mass                 kg, kg m^2
C(nu)      Coriolis-centripetal matrix                            kg/s ...
D(nu)      damping matrix                                         kg/s ...
g(eta)     restoring forces and moments (left-hand side)          N, N m
tau        forces and moments from fins and environment           N, N m
S(a)       skew-symmetric matrix, S(a) b = a x b                  -
R          body-to-NED rotation, zyx convention                   -
T          Euler-angle rate matrix, eta_2_dot = T nu_2            -
W, B       weight and buoyancy                                    N
r_g, r_b   CG and CB in body axes, from the body origin           m
=========  =====================================================  ==========
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "coriolis_from_mass",
    "coriolis_times_nu_into",
    "euler_rate_zyx",
    "euler_rate_zyx_into",
    "restoring",
    "restoring_into",
    "rotation_zyx",
    "rotation_zyx_into",
    "sincos",
    "skew",
]


_TWO_OVER_PI = 2.0 / math.pi
_PIO2_HI = 1.5707963267341256  # pi/2 split in two for an accurate range reduction (Cody-Waite)
_PIO2_LO = 6.077100506506192e-11


@njit(cache=True, inline="always", error_model="numpy")
def sincos(x: float) -> tuple[float, float]:
    """(sin x, cos x) from polynomials, branch-free, so loops over vehicles vectorise.

    x is reduced to r in [-pi/4, pi/4] by multiples of pi/2; the Taylor series to r^15
    (sin) and r^16 (cos) are accurate to about 1e-16 there; the quadrant is applied with
    arithmetic instead of branches. Within 2.3e-16 of libm for |x| < 1e3 (tested).
    """
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = (x - k * _PIO2_HI) - k * _PIO2_LO
    r2 = r * r
    s = r * (
        1.0
        + r2
        * (
            -1.0 / 6.0
            + r2
            * (
                1.0 / 120.0
                + r2
                * (
                    -1.0 / 5040.0
                    + r2
                    * (
                        1.0 / 362880.0
                        + r2 * (-1.0 / 39916800.0 + r2 * (1.0 / 6227020800.0 + r2 * (-1.0 / 1307674368000.0)))
                    )
                )
            )
        )
    )
    c = 1.0 + r2 * (
        -0.5
        + r2
        * (
            1.0 / 24.0
            + r2
            * (
                -1.0 / 720.0
                + r2
                * (
                    1.0 / 40320.0
                    + r2
                    * (
                        -1.0 / 3628800.0
                        + r2 * (1.0 / 479001600.0 + r2 * (-1.0 / 87178291200.0 + r2 * (1.0 / 20922789888000.0)))
                    )
                )
            )
        )
    )
    q = k - 4.0 * math.floor(k * 0.25)  # quadrant 0..3
    h = math.floor(q * 0.5)
    t = q - 2.0 * h
    sign = 1.0 - 2.0 * h
    return sign * (s + t * (c - s)), sign * (c - t * (s + c))


@njit(cache=True)
def skew_into(a: np.ndarray, out: np.ndarray) -> None:
    """Fill ``out`` (3x3) with S(a), so that S(a) b = a x b."""
    out[0, 0] = 0.0
    out[0, 1] = -a[2]
    out[0, 2] = a[1]
    out[1, 0] = a[2]
    out[1, 1] = 0.0
    out[1, 2] = -a[0]
    out[2, 0] = -a[1]
    out[2, 1] = a[0]
    out[2, 2] = 0.0


def skew(a: np.ndarray) -> np.ndarray:
    """S(a) (3x3) for a 3-vector ``a``."""
    out = np.empty((3, 3))
    skew_into(np.asarray(a, dtype=np.float64), out)
    return out


@njit(cache=True, inline="always", error_model="numpy")
def rotation_from_trig(
    cphi: float, sphi: float, cth: float, sth: float, cpsi: float, spsi: float
) -> tuple[float, float, float, float, float, float, float, float, float]:
    """R = Rz(psi) Ry(theta) Rx(phi) (body to NED), row by row, from the angles' cosines and sines."""
    return (
        cpsi * cth,
        -spsi * cphi + cpsi * sth * sphi,
        spsi * sphi + cpsi * cphi * sth,
        spsi * cth,
        cpsi * cphi + sphi * sth * spsi,
        -cpsi * sphi + sth * spsi * cphi,
        -sth,
        cth * sphi,
        cth * cphi,
    )


@njit(cache=True, inline="always", error_model="numpy")
def rotation_from_trig_into(
    cphi: float, sphi: float, cth: float, sth: float, cpsi: float, spsi: float, out: np.ndarray
) -> None:
    """Fill ``out`` (3x3) with :func:`rotation_from_trig`."""
    r = rotation_from_trig(cphi, sphi, cth, sth, cpsi, spsi)
    for i in range(3):
        for j in range(3):
            out[i, j] = r[3 * i + j]


@njit(cache=True)
def rotation_zyx_into(phi: float, theta: float, psi: float, out: np.ndarray) -> None:
    """Fill ``out`` (3x3) with R = Rz(psi) Ry(theta) Rx(phi), body to NED."""
    rotation_from_trig_into(
        math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi), out
    )


def rotation_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body-to-NED rotation matrix (3x3) for zyx Euler angles in rad."""
    out = np.empty((3, 3))
    rotation_zyx_into(float(phi), float(theta), float(psi), out)
    return out


@njit(cache=True, inline="always", error_model="numpy")
def euler_rates(
    cphi: float, sphi: float, cth: float, sth: float, p: float, q: float, r: float
) -> tuple[float, float, float]:
    """[phi, theta, psi]_dot = T(phi, theta) [p, q, r], from cos/sin of roll and pitch.

    Singular at theta = +-90 deg; the env terminates long before (trim limit).
    """
    a = (sphi * q + cphi * r) / cth
    return (p + a * sth, cphi * q - sphi * r, a)


@njit(cache=True)
def euler_rate_zyx_into(phi: float, theta: float, out: np.ndarray) -> None:
    """Fill ``out`` (3x3) with T(phi, theta), column by column from :func:`euler_rates`."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    for j in range(3):
        col = euler_rates(cphi, sphi, cth, sth, 1.0 if j == 0 else 0.0, 1.0 if j == 1 else 0.0, 1.0 if j == 2 else 0.0)
        for i in range(3):
            out[i, j] = col[i]


def euler_rate_zyx(phi: float, theta: float) -> np.ndarray:
    """Euler-angle rate matrix T (3x3)."""
    out = np.empty((3, 3))
    euler_rate_zyx_into(float(phi), float(theta), out)
    return out


@njit(cache=True, inline="always", error_model="numpy")
def mat6_entries(M: np.ndarray) -> tuple[float, ...]:
    """The 36 entries of a 6x6 matrix, row-major, as a tuple of values.

    A hot loop that reads a matrix through this tuple loads each entry once: values in
    registers, where entries read from an array inside the loop are reloaded in every
    iteration (the compiler cannot rule out that the loop's stores change them).
    """
    return (
        M[0, 0], M[0, 1], M[0, 2], M[0, 3], M[0, 4], M[0, 5],
        M[1, 0], M[1, 1], M[1, 2], M[1, 3], M[1, 4], M[1, 5],
        M[2, 0], M[2, 1], M[2, 2], M[2, 3], M[2, 4], M[2, 5],
        M[3, 0], M[3, 1], M[3, 2], M[3, 3], M[3, 4], M[3, 5],
        M[4, 0], M[4, 1], M[4, 2], M[4, 3], M[4, 4], M[4, 5],
        M[5, 0], M[5, 1], M[5, 2], M[5, 3], M[5, 4], M[5, 5],
    )  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def coriolis_times_nu(
    m: tuple[float, ...], u: float, v: float, w: float, p: float, q: float, r: float
) -> tuple[float, float, float, float, float, float]:
    """C(nu) nu (6-tuple) for nu = (u, v, w, p, q, r), C from the mass matrix M.

    ``m`` is M's 36 entries, row-major (:func:`mat6_entries`). Fossen's velocity-independent
    parametrisation C = [[0, -S(a1)], [-S(a1), -S(a2)]] with [a1; a2] = M nu gives
    C nu = [nu2 x a1; nu1 x a1 + nu2 x a2], computed here without forming C.
    It is skew-symmetric, so nu^T C(nu) nu = 0 (C does no work).
    """
    a0 = m[0] * u + m[1] * v + m[2] * w + m[3] * p + m[4] * q + m[5] * r
    a1 = m[6] * u + m[7] * v + m[8] * w + m[9] * p + m[10] * q + m[11] * r
    a2 = m[12] * u + m[13] * v + m[14] * w + m[15] * p + m[16] * q + m[17] * r
    b0 = m[18] * u + m[19] * v + m[20] * w + m[21] * p + m[22] * q + m[23] * r
    b1 = m[24] * u + m[25] * v + m[26] * w + m[27] * p + m[28] * q + m[29] * r
    b2 = m[30] * u + m[31] * v + m[32] * w + m[33] * p + m[34] * q + m[35] * r
    return (
        q * a2 - r * a1,
        r * a0 - p * a2,
        p * a1 - q * a0,
        (v * a2 - w * a1) + (q * b2 - r * b1),
        (w * a0 - u * a2) + (r * b0 - p * b2),
        (u * a1 - v * a0) + (p * b1 - q * b0),
    )


@njit(cache=True)
def coriolis_times_nu_into(M: np.ndarray, nu: np.ndarray, out: np.ndarray) -> None:
    """Fill ``out`` (6) with C(nu) nu (see :func:`coriolis_times_nu`)."""
    c = coriolis_times_nu(mat6_entries(M), nu[0], nu[1], nu[2], nu[3], nu[4], nu[5])
    for i in range(6):
        out[i] = c[i]


def coriolis_from_mass(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """The 6x6 matrix C(nu) of :func:`coriolis_times_nu_into`, for analysis and tests."""
    M = np.asarray(M, dtype=np.float64)
    nu = np.asarray(nu, dtype=np.float64)
    a = M @ nu
    s1 = skew(a[:3])
    s2 = skew(a[3:])
    C = np.zeros((6, 6))
    C[:3, 3:] = -s1
    C[3:, :3] = -s1
    C[3:, 3:] = -s2
    return C


@njit(cache=True, inline="always", error_model="numpy")
def restoring_from_trig(
    W: float,
    B: float,
    cphi: float,
    sphi: float,
    cth: float,
    sth: float,
    xg: float,
    yg: float,
    zg: float,
    xb: float,
    yb: float,
    zb: float,
) -> tuple[float, float, float, float, float, float]:
    """g(eta) (6-tuple) from cos/sin of roll and pitch; CG (xg, yg, zg), CB (xb, yb, zb) in m."""
    mx = xg * W - xb * B
    my = yg * W - yb * B
    mz = zg * W - zb * B
    return (
        (W - B) * sth,
        -(W - B) * cth * sphi,
        -(W - B) * cth * cphi,
        -my * cth * cphi + mz * cth * sphi,
        mz * sth + mx * cth * cphi,
        -mx * cth * sphi - my * sth,
    )


@njit(cache=True)
def restoring_into(
    W: float,
    B: float,
    phi: float,
    theta: float,
    r_g: np.ndarray,
    r_b: np.ndarray,
    out: np.ndarray,
) -> None:
    """Fill ``out`` (6) with g(eta), as it stands on the left of M nu_dot + ... + g = tau.

    W, B in N; r_g, r_b (3) in m from the body origin; angles in rad.
    """
    g = restoring_from_trig(
        W, B, math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
        r_g[0], r_g[1], r_g[2], r_b[0], r_b[1], r_b[2],
    )  # fmt: skip
    for i in range(6):
        out[i] = g[i]


def restoring(W: float, B: float, phi: float, theta: float, r_g: np.ndarray, r_b: np.ndarray) -> np.ndarray:
    """Restoring vector g(eta) (6) for weight W, buoyancy B and CG/CB positions."""
    out = np.empty(6)
    restoring_into(
        float(W),
        float(B),
        float(phi),
        float(theta),
        np.asarray(r_g, dtype=np.float64),
        np.asarray(r_b, dtype=np.float64),
        out,
    )
    return out
