"""Branch-free elementary functions for the vectorised kernel: acos and exp(-x) from polynomials, and a
degree-12 polynomial read and evaluated without loops (a branch or a loop in the lane loop of
``kernel.rhs_block`` stops the compiler's vectorisation over vehicles). Each is tested against libm
(``tests/test_physics.py``, ``tests/test_fidelity.py``)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# asin(x) = x + x z P(z), z = x^2, on 0 <= x <= 1/2: least-squares polynomial of degree 11,
# within 1.2e-16 of libm (scripts/fit_asin_poly.py prints these and the error).
ASIN_COEFFS = (
    0.16666666666666652,
    0.07500000000022487,
    0.0446428571006785,
    0.03038194754112152,
    0.02237204193242911,
    0.017355369071821173,
    0.013928350208165505,
    0.011885477718711299,
    0.007753837308990206,
    0.016185412866592933,
    -0.011007385356740739,
    0.02836132099932338,
)
HALF_PI = 0.5 * math.pi


@njit(cache=True, inline="always", error_model="numpy")
def acos_poly(c: float) -> float:
    """acos(c) for -1 <= c <= 1 from a polynomial, branch-free (so loops over vehicles vectorise).

    |c| <= 1/2: acos = pi/2 - asin(c); beyond: asin|c| = pi/2 - 2 asin(sqrt((1 - |c|)/2)).
    Within 4.5e-16 of libm (tested).
    """
    a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11 = ASIN_COEFFS
    a = abs(c)
    big = a > 0.5
    x = math.sqrt(0.5 * (1.0 - a)) if big else a
    z = x * x
    pz = a0 + z * (a1 + z * (a2 + z * (a3 + z * (a4 + z * (a5 + z * (a6 + z * (a7 + z * (a8 + z * (a9 + z * (
        a10 + z * a11))))))))))  # fmt: skip
    s = x + x * z * pz
    asin_a = HALF_PI - 2.0 * s if big else s
    return HALF_PI - (asin_a if c >= 0.0 else -asin_a)


@njit(cache=True, inline="always")
def poly_coeffs(p: np.ndarray, k0: int) -> tuple[float, ...]:
    """The 13 coefficients ``p[k0 : k0 + 13]`` as a tuple: read once before the lane loop (reads of ``p``
    inside it, which the block's stores might alias, would stop the vectorisation)."""
    return (
        p[k0], p[k0 + 1], p[k0 + 2], p[k0 + 3], p[k0 + 4], p[k0 + 5], p[k0 + 6], p[k0 + 7], p[k0 + 8],
        p[k0 + 9], p[k0 + 10], p[k0 + 11], p[k0 + 12],
    )  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def horner(c: tuple[float, ...], d: float) -> float:
    """The degree-12 polynomial with coefficients ``c`` (lowest first) at ``d``, written out (a loop here
    can stop the vectorisation)."""
    c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12 = c
    return c0 + d * (c1 + d * (c2 + d * (c3 + d * (c4 + d * (c5 + d * (c6 + d * (c7 + d * (c8 + d * (c9 + d * (
        c10 + d * (c11 + d * c12)))))))))))  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def exp_neg(x: float) -> float:
    """exp(-x) for x >= 0, branch-free (so loops over vehicles vectorise); relative error < 1e-9 for
    x <= 20, and x is clipped to 20 (exp(-20) = 2e-9 of the surface value: nothing here needs less).

    exp(-x) = (e^(-x/256))^256: a degree-6 Taylor polynomial of the small exponent, squared eight
    times (written out: a loop here can stop the vectorisation).
    """
    y = min(x, 20.0) * (1.0 / 256.0)
    t = 1.0 - y * (1.0 - y * (0.5 - y * (1.0 / 6.0 - y * (1.0 / 24.0 - y * (1.0 / 120.0 - y * (1.0 / 720.0))))))
    t = t * t
    t = t * t
    t = t * t
    t = t * t
    t = t * t
    t = t * t
    t = t * t
    return t * t
