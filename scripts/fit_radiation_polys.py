"""Fit the radiation damping's strip integrals and print the coefficients free_surface.RADIATION_POLYS holds.

    python scripts/fit_radiation_polys.py

The four strip integrals of ``free_surface.radiation_tables`` over the axis depth delta R are fitted as
``(1 + delta)^2.5 P_k(delta)``, each P_k a Chebyshev least-squares polynomial of degree
``free_surface.RAD_DEGREE`` converted to a power series (lowest coefficient first). The kernel evaluates them
branch-free; shipping the coefficients keeps the fit (a few seconds and a large temporary grid) out of
every process start. Prints the coefficients and each fit's largest error relative to its integral's
largest value (about 5e-5).
"""

from __future__ import annotations

import numpy as np

from buv_gym.dynamics.free_surface import RAD_DEGREE, radiation_tables

NAMES = ("T_bA", "T_AA", "T_bA2", "T_AA2")


def fit(n: int = 2049, points: int = 4001) -> tuple[np.ndarray, np.ndarray]:
    tab = radiation_tables(n, points)
    delta = np.linspace(-1.0, 1.0, n)
    env = (1.0 + delta) ** 2.5
    wet = env > 0.0
    coeffs = np.zeros((4, RAD_DEGREE + 1))
    errors = np.zeros(4)
    for k in range(4):
        cheb = np.polynomial.chebyshev.chebfit(delta[wet], tab[k][wet] / env[wet], RAD_DEGREE)
        coeffs[k] = np.polynomial.chebyshev.cheb2poly(cheb)
        errors[k] = np.abs(np.polynomial.polynomial.polyval(delta, coeffs[k]) * env - tab[k]).max() / tab[k].max()
    return coeffs, errors


if __name__ == "__main__":
    coeffs, errors = fit()
    print("RADIATION_POLYS = (")
    for k, row in enumerate(coeffs):
        print(f"    # {NAMES[k]}: largest error {errors[k]:.1e} of its largest value")
        print("    (" + ", ".join(repr(float(c)) for c in row) + "),")
    print(")")
