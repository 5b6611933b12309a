"""The hull at the free surface: its submerged fraction and floating depth, and the radiation damping of
its heave and pitch (strip theory), for the vehicle's model, the kernel's packed constants and the checks.

SI units: m, kg, N, s, rad. The kernel evaluates the radiation damping from the polynomial fits
:data:`RADIATION_POLYS` (``buv_gym/dynamics/kernel.py``); the functions here are the same formula in
NumPy, for bounds, figures and tests.
"""

from __future__ import annotations

import math

import numpy as np

GRAVITY = 9.81  # m/s^2
RAD_DEGREE = 12  # degree of the polynomial fits of the radiation damping's strip integrals


def submerged_area_fraction(depth_axis: float, radius: float) -> float:
    """Submerged fraction of a horizontal circular section whose centre is at ``depth_axis`` (m)."""
    c = min(max(-depth_axis / radius, -1.0), 1.0)
    return (math.acos(c) - c * math.sqrt(1.0 - c * c)) / math.pi


def spheroid_submerged_fraction(depth_axis: float, radius: float) -> float:
    """Submerged volume fraction of a level spheroid (or sphere) whose centre is at ``depth_axis`` (m)."""
    h = min(max(radius + depth_axis, 0.0), 2.0 * radius)
    return h * h * (3.0 * radius - h) / (4.0 * radius**3)


def floating_axis_depth(weight: float, buoyancy: float, radius: float, spheroid: bool = False) -> float:
    """Depth (m) of the hull axis at which the level, floating hull displaces its weight: the spheroid's
    submerged volume (``spheroid``, the default model) or the circular section's (the paper preset)."""
    target = weight / buoyancy
    if spheroid:
        # t^2 (3 - t) / 4 = target for t = h / R in [0, 2]: the cubic's root in closed form
        q = min(max(target, 0.0), 1.0)
        t = 1.0 + 2.0 * math.cos((math.acos(1.0 - 2.0 * q) - 2.0 * math.pi) / 3.0)
        return (t - 1.0) * radius
    fraction = submerged_area_fraction
    lo, hi = -radius, radius
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if fraction(mid, radius) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def radiation_tables(n: int = 2049, points: int = 4001) -> np.ndarray:
    """Strip integrals of the radiation damping over a spheroid's length, on ``n`` axis depths.

    Row k of the (4, n) result holds, at the axis depth delta_k R (delta from -1 to 1, R the largest
    radius), with u = x / a, the section radius r(u) = sqrt(1 - u^2) R, its waterline beam b(u) and
    submerged area A(u) (both in units of R): T_bA = int b A du, T_AA = int A^2 du, T_bA2 = int u^2 b A du,
    T_AA2 = int u^2 A^2 du (u from -1 to 1). The kernel scales them by a R^3, a R^4, a^3 R^3, a^3 R^4.
    Beyond delta = 1 every section is submerged (b = 0, A = pi r^2); above -1 none is wet.
    Computed in blocks of depths (a few MB at a time); ``scripts/fit_radiation_polys.py`` fits them.
    """
    u = np.linspace(-1.0, 1.0, points)[None, :]
    r = np.sqrt(np.clip(1.0 - u * u, 0.0, None))
    safe_r = np.where(r > 0.0, r, 1.0)
    u2 = u * u
    out = np.zeros((4, n))
    deltas = np.linspace(-1.0, 1.0, n)
    for k0 in range(0, n, 64):
        delta = deltas[k0 : k0 + 64, None]
        c = np.clip(-delta / safe_r, -1.0, 1.0)
        area = np.where(r > 0.0, (np.arccos(c) - c * np.sqrt(1.0 - c * c)) * r * r, 0.0)
        beam = 2.0 * np.sqrt(np.clip(r * r - delta * delta, 0.0, None))
        for row, f in enumerate((beam * area, area * area, u2 * beam * area, u2 * area * area)):
            out[row, k0 : k0 + 64] = np.trapezoid(f, u, axis=1)
    return out


# The strip integrals of :func:`radiation_tables` as ``(1 + delta)^2.5 P_k(delta)``, each P_k of degree
# RAD_DEGREE, power-series coefficients lowest first: ``python scripts/fit_radiation_polys.py`` prints
# them (a Chebyshev least-squares fit on 2049 depths; tests/test_fidelity.py refits and compares).
RADIATION_POLYS = (
    # T_bA: largest error 3.7e-05 of its largest value
    (
        3.701120976613831,
        -3.919088856498562,
        0.38884350229120146,
        -0.1412379068999964,
        -0.2108717443545405,
        0.0031530540534776483,
        0.33780142850775646,
        0.08993647705413046,
        -0.371263989067914,
        -0.08861817219923275,
        0.23972651975949774,
        0.03321450469052762,
        -0.06274933996335713,
    ),
    # T_AA: largest error 4.6e-06 of its largest value
    (
        2.6318930136046728,
        0.8225284119737665,
        -1.6574033256410157,
        0.13201059171416518,
        -0.05794107327628437,
        -0.06025979725589921,
        0.00960150846925368,
        0.06621260908296905,
        0.012761882599791542,
        -0.04250441350067674,
        -0.012959160786841336,
        0.012535154719116122,
        0.004563594122624216,
    ),
    # T_bA2: largest error 5.1e-05 of its largest value
    (
        0.6168707606952846,
        -0.47508997762330407,
        -0.5877166256979489,
        0.36028968606152434,
        -0.21230309721382085,
        0.10814208514875577,
        0.43561059901816956,
        0.051807748654311425,
        -0.4775804932642776,
        -0.06945444481418214,
        0.31110860970244086,
        0.024335244611941954,
        -0.08602742621973311,
    ),
    # T_AA2: largest error 4.4e-05 of its largest value
    (
        0.37598330391904045,
        0.293809486742806,
        -0.372401435257829,
        -0.1507601335150165,
        0.09327851929642529,
        -0.05481185626196412,
        0.03856127843969116,
        0.08158363691716193,
        0.0037790382253680152,
        -0.050899576111020556,
        -0.009669294521714038,
        0.014019082335857688,
        0.003401177218792765,
    ),
)


def radiation_polynomials() -> np.ndarray:
    """The (4, RAD_DEGREE + 1) coefficients of :data:`RADIATION_POLYS`: within 5e-5 of each strip
    integral's largest value, zero where the hull is dry, and branch-free for the kernel (a table
    lookup per vehicle would not vectorise)."""
    return np.array(RADIATION_POLYS, dtype=np.float64)


def radiation_integrals(delta: float | np.ndarray) -> np.ndarray:
    """(T_bA, T_AA, T_bA2, T_AA2) at the axis depth ``delta`` R (clipped to [-1, 1]) from the fits; for an
    array of depths, a (4, len) array."""
    d = np.clip(np.asarray(delta, dtype=np.float64), -1.0, 1.0)
    return (1.0 + d) ** 2.5 * np.array([np.polynomial.polynomial.polyval(d, c) for c in radiation_polynomials()])


def radiation_damping(
    depth_axis: float | np.ndarray, a: float, radius: float, rho_omega: float, k: float, kappa: float, pitch: bool
) -> float | np.ndarray:
    """The radiation damping (kg/s, or N m s in pitch) of the level hull whose axis is at ``depth_axis``
    (a number or an array of depths), at the wave number ``k`` of ``rho_omega / rho``, with
    ``kappa = k (1 + k2)``: the kernel's formula, for checks and bounds."""
    z = np.asarray(depth_axis, dtype=np.float64)
    dlt = np.clip(z / radius, -1.0, 1.0)
    ints = radiation_integrals(dlt)
    t_ba, t_aa = ints[2 if pitch else 0], ints[3 if pitch else 1]
    s2 = 1.0 - dlt * dlt
    e = kappa * np.exp(-k * np.maximum(z, 0.0))
    if pitch:
        i_bb, i_ba, i_aa = 16.0 / 15.0 * a**3 * radius**2 * s2**2.5, a**3 * radius**3 * t_ba, a**3 * radius**4 * t_aa
    else:
        i_bb, i_ba, i_aa = 16.0 / 3.0 * a * radius**2 * s2**1.5, a * radius**3 * t_ba, a * radius**4 * t_aa
    out = rho_omega * np.maximum(i_bb - 2.0 * e * i_ba + e * e * i_aa, 0.0)
    return float(out) if out.ndim == 0 else out


def radiation_damping_bound(
    a: float, radius: float, rho: float, omega_heave: float, omega_pitch: float, k2: float
) -> tuple[float, float]:
    """The largest heave and pitch radiation damping over the axis depths at these frequencies."""
    depths = np.linspace(-radius, 3.0 * radius, 81)
    out = []
    for omega, pitch in ((omega_heave, False), (omega_pitch, True)):
        k = omega * omega / GRAVITY
        out.append(float(np.max(radiation_damping(depths, a, radius, rho * omega, k, k * (1.0 + k2), pitch))))
    return out[0], out[1]
