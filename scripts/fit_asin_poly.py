"""Coefficients of the polynomial asin in ``buv_gym.dynamics.branchfree`` (``ASIN_COEFFS``).

asin(x) = x + x z P(z), z = x^2, for 0 <= x <= 1/2. P is the least-squares fit of degree
11 at 400 Chebyshev nodes to g(z) = (asin(sqrt z) / sqrt z - 1) / z, which is summed
from its Taylor series (80 terms; they fall as 4^-n on z <= 1/4). Prints the tuple and the
largest error against math.asin on a fine grid. Run: ``python scripts/fit_asin_poly.py``.
"""

from __future__ import annotations

import math

import numpy as np

DEGREE = 11


def g(z: float) -> float:
    coeffs = [math.comb(2 * n, n) / 4.0**n / (2 * n + 1) for n in range(1, 81)]
    s = 0.0
    for c in reversed(coeffs):
        s = s * z + c
    return s


def main() -> None:
    nodes = 400
    zs = 0.125 + 0.125 * np.cos(np.pi * (np.arange(nodes) + 0.5) / nodes)
    # fit in t = 4 z on [0, 1] for conditioning, then rescale to powers of z
    A = np.vander(4.0 * zs, DEGREE + 1, increasing=True)
    coef, *_ = np.linalg.lstsq(A, np.array([g(z) for z in zs]), rcond=None)
    mono = [float(c) for c in coef * 4.0 ** np.arange(DEGREE + 1)]

    def asin_poly(x: float) -> float:
        z = x * x
        s = 0.0
        for c in reversed(mono):
            s = s * z + c
        return x + x * z * s

    err = max(abs(asin_poly(x) - math.asin(x)) for x in np.linspace(0.0, 0.5, 20_001))
    print("ASIN_COEFFS = (")
    for c in mono:
        print(f"    {c!r},")
    print(")")
    print(f"# max |error| on [0, 0.5]: {err:.3e}")


if __name__ == "__main__":
    main()
