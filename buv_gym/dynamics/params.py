"""ABPP2-like vehicle parameters and the matrices derived from them.

ABPP2's mass, dimensions, inertia, fin geometry and thrust curves are not published
(Szymak & Praczyk give the model's structure only). Every value below is chosen to be
physically plausible for a 1.6 m torpedo-shaped fish-like vehicle and states its basis.
All quantities are SI: m, kg, N, s, rad.

The body origin is the centre of gravity (CG), as in the paper. The centre of
buoyancy (CB) lies on the hull axis, ``cb_above_cg`` above the CG.

:class:`VehicleParams` is the frozen, user-facing parameter set; :class:`VehicleModel`
holds what is derived from it once (mass matrices, damping, fin positions, thrust
tables), so that nothing is recomputed per step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from buv_gym.dynamics.free_surface import GRAVITY, radiation_damping_bound
from buv_gym.dynamics.thrust import ThrustTable, load_thrust_table
from buv_gym.validation import number

DATA_DIR = Path(__file__).resolve().parent.parent / "data"
SIDE_FIN_TABLE = DATA_DIR / "side_fin_thrust.csv"
TAIL_FIN_TABLE = DATA_DIR / "tail_fin_thrust.csv"

# Accepted range of each scalar field: (low, high, low end open, high end open). Wide around the
# ABPP2-like values, so that a user can model another vehicle of the class, but refusing values that
# make the physics meaningless (a massless hull, negative drag, a fin larger than the hull). A bound
# may be a multiple of a field checked before it, ``(field, factor)``: the hull is slender (diameter
# below its length), the CB lies inside the hull (BG below the radius), the side fins on the hull
# (|r3| within half the length). This table is the one source of the ranges: the checks and
# ``VehicleParams.accepted_ranges`` (the documented ranges) both read it.
Bound = float | tuple[str, float]
_RANGES: dict[str, tuple[Bound, Bound, bool, bool]] = {
    "length": (0.2, 20.0, False, False),
    "diameter": (0.01, ("length", 1.0), False, True),
    "mass": (0.1, 10_000.0, False, False),
    "buoyancy_margin": (-10_000.0, 10_000.0, False, False),
    "cb_above_cg": (0.0, ("diameter", 0.5), False, True),
    "rho": (500.0, 2000.0, False, False),
    "inertia_factor_roll": (0.05, 5.0, False, False),
    "inertia_factor_pitch": (0.05, 5.0, False, False),
    "cd_axial": (0.0, 10.0, False, False),
    "cd_cross": (0.0, 10.0, False, False),
    "cd_roll": (0.0, 10.0, False, False),
    "r3": (("length", -0.5), ("length", 0.5), False, False),
    "r4": (0.0, 5.0, False, False),
    "fin_height": (-1.0, 1.0, False, False),
    "fin_area": (0.0, 1.0, True, False),
    "fin_chord": (0.0, 1.0, True, False),
    "fin_plate_cd": (0.0, 10.0, False, False),
    "r1": (0.0, 20.0, False, False),
    "r2": (0.0, 20.0, False, False),
    "fin_stroke": (0.0, 1.0, True, False),
    "fin_slew_rate": (0.0, 1000.0, True, False),
    "inflow_strouhal": (0.0, 2.0, False, False),
    "inflow_cap": (1.0, 10.0, False, False),
    "body_lift_coefficient": (0.0, 10.0, False, False),
    "body_lift_center": (0.5, 1.0, False, False),
    "tail_fin_area": (0.0, 1.0, False, False),
    "tail_fin_lift_slope": (0.0, 2 * math.pi, False, False),
}


def _bound(b: Bound, values: Mapping[str, float]) -> tuple[float, str]:
    """A bound's value given the fields checked so far, and how it reads (``length * 0.5``)."""
    if isinstance(b, tuple):
        ref, factor = b
        return values[ref] * factor, f"{factor:g} x {ref}"
    return b, ""


@dataclass(frozen=True)
class VehicleParams:
    """Physical parameters of the ABPP2-like vehicle (SI units; basis per field).

    Hull and mass
        length: 1.6 m, hull length; REMUS 100 class (Prestero 2001: 1.33-1.6 m).
        diameter: 0.19 m, hull diameter; REMUS 100 (0.19 m).
        mass: 30.0 kg, dry mass incl. entrained water; REMUS 100 is 30.5 kg.
        buoyancy_margin: 12.0 N, B - W > 0 (4.1 % of W; Prestero's REMUS: 2.3 %).
            The paper's vehicle "has a little positive buoyancy". Calibrated (see
            below) so that the free rise is fast enough for SMC's 6 s 2 -> 1 m step.
        cb_above_cg: 0.035 m, metacentric height BG. Low-slung batteries; REMUS
            has 0.02 m. Sets the pitch stiffness B * BG = 10.7 N m/rad.
        rho: 1025 kg/m^3, sea water.
    Inertia (about the CG)
        ixx, iyy, izz: solid prolate spheroid with the hull's semi-axes,
            I_xx = 2/5 m b^2, I_yy = I_zz = m (a^2 + b^2) / 5, mass-concentration
            factors ``inertia_factor_*`` applied (batteries near the middle).
    Added mass
        Lamb's k-factors of a prolate spheroid with the hull's semi-axes
        (``A11 = k1 rho V``, ``A22 = A33 = k2 rho V``, ``A55 = A66 = k' I_fluid``), plus
        the side fins as flat plates (``pi/4 rho c^2 s`` normal to each plate) and a
        small roll term for the fins, since a spheroid has none.
    Damping (positive coefficients, D on the left-hand side)
        quadratic: cross-flow drag ``1/2 rho Cd A`` with ``cd_axial`` = 0.25 on the
            frontal area and ``cd_cross`` = 0.8 on the plan area (a finite body of
            L/D ~ 8 in subcritical cross flow, Hoerner: 0.6-1.0); pitch/yaw by strip
            integration of the cross-flow drag along the spheroid.
        linear: low-speed viscous terms (skin friction, fin wake) [2, 10, 10 kg/s,
            0.5, 2, 2 N m s]; they dominate only below a few cm/s.
    Side fins (eqs. 12-16)
        r3: -0.07 m, x of the side-fin pivots: 0.07 m *aft* of the CG. The paper's
            eq. (15), M_l = r3 Z_l, read with its own r x F convention (eqs. 8, 11, 14:
            the tail at x = -r5 gives N_t = -r5 Y_t, the left fin at y = -r4 gives
            N_l = r4 X_l) needs the fins at x = -r3 (docs/design.md, "The side fins'
            position"). Sets how strongly fin work pitches the vehicle.
        r4: 0.13 m, pivot distance from the hull axis (hull radius + fin root).
        fin_area: 0.015 m^2 per side fin (0.15 m x 0.10 m membrane).
        fin_plate_cd: 1.2, drag coefficient of the fin plate facing the flow
            (the paper's X_d "fin as a brake"; flat plate normal to flow ~1.2).
    Calibration against the paper
        The first set (margin 10 N, cd_cross 1.1, heave linear damping 8 kg/s,
        side-fin C_T 1.2) gave SMC settling of 8.6 s / 6.9 s but a PID first
        overshoot of only 11 % and a weak fin margin. A sweep over mass, damping,
        thrust scale and margin against the reproduction targets (docs/design.md)
        chose margin 12 N, cd_cross 0.8, heave/sway linear damping 10 kg/s and
        C_T 1.44 (thrust x 1.2). All stay within the physical ranges stated above.
        The sweep's script was not kept; ``buv-gym reproduce`` checks the outcome.
    Tail (eqs. 9-11)
        r1: 0.55 m, CG to tail-module pivot; r2: 0.25 m pivot to tail-fin rotation
        centre; r5 = r1 + r2 with a straight tail module (lambda = 0).
    Fin drive and unsteady thrust (not in the paper, which steps the frequency at once)
        fin_slew_rate: 9 Hz/s, the largest rate at which the drive changes the stroke
            frequency: 0 -> 3 Hz in 1/3 s (6 control periods, one stroke at 3 Hz). Assumed for
            the class of geared hobby servo that drives such fins (rated 0.08-0.2 s per 60 deg
            unloaded; a +-30 deg stroke at 3 Hz needs about 0.06 s per 60 deg, so the drive has
            little reserve to change its rhythm faster); not measured on ABPP2. The range it may
            take, 3-30 Hz/s (0 -> 3 Hz in 1 s to 0.1 s), is benchmarked at both ends
            (docs/design.md, "The fin drive and the thrust build-up").
        fin_stroke: 0.08 m, amplitude of the fin's trailing-edge excursion (the fin sweeps about
            its root: its centre of pressure, at 3/4 of the span, moves 0.06 m, the tip 0.08 m).
            This is the amplitude the Strouhal law of the inflow defines (the wake's width is the
            trailing edge's peak-to-peak excursion, 2 A), and the swept area's height.
        Thrust build-up: the thrust table is the steady thrust of a fin beating in still water, so
            the build-up of each half-stroke's circulation (Wagner), which restarts at every
            reversal, is inside it. What lags behind a change of frequency is the fin's induced
            inflow (momentum theory, Pitt-Peters dynamic inflow; kernel.fin_inflow), with the
            apparent mass of the water the stroke accelerates (8/3 rho R^3, R the radius of the
            swept area's equivalent disc): a time constant of 0.02 s at 3 Hz and 0.07 s at 1 Hz.
    Thrust against inflow (the thrust tables hold thrust at rest in the water)
        inflow_strouhal: 0.12, Strouhal number 2 A f / U of zero thrust (A the trailing edge's
            amplitude, ``fin_stroke``). The thrust falls
            linearly with the fin's own speed V through the water along its thrust axis,
            T (1 - V / U_0), U_0 = 2 A f / St_0, as an advance-ratio law for flapping foils;
            heaving and pitching foils produce thrust from St ~ 0.1-0.15 up (Triantafyllou
            et al. 1993; Anderson et al. 1998). 3 Hz: U_0 = 4 m/s.
        inflow_cap: 1.5, largest factor the law gives with reverse inflow (V < 0).
    Hull and tail lift (Prestero 2001, REMUS; terms in |u_r| times the local cross-flow)
        body_lift_coefficient: 1.2, c_ydbeta of the hull's lift, Y = -1/2 rho d^2 c_ydbeta
            |u| v (Prestero's value for REMUS, from Hoerner; the same L/d class).
        body_lift_center: 0.65, the hull lift's centre of pressure as a fraction of the
            length from the leading end (Prestero: 0.65 L from the nose); for flow from
            astern it moves to 0.65 L from the tail.
        tail_fin_area: 0.03 m^2, the vertical caudal fin at the tail-fin point, the tail
            fin of the thrust table (REMUS's two vertical fins, 2 x 0.00665 m^2, scaled by
            (1.6 / 1.33)^2 in length give 0.019 m^2, the same order); lift in sway and yaw
            only (no horizontal tail surface).
        tail_fin_lift_slope: 3.12 /rad, Prestero's fin lift slope.
    Free surface (one hull: the spheroid of semi-axes a = length / 2 and R, whose volume displaces B)
        buoyancy: the spheroid's exact submerged volume at any depth and attitude, acting at the
            submerged part's centroid (kernel.spheroid_buoyancy). Heave, roll and pitch stiffness at
            the surface come from it (the waterplane's rho g A_wp and rho g I_wp): floating, heave
            1.0 kN/m in heave and 77 N m/rad in pitch, beside W BG = 10.3 N m/rad.
        radiation damping: strip theory, each section by the 2-D Haskind relation
            B' = omega |F'|^2 / (rho g^2) with the long-wave exciting force of a section at any
            depth, F' = rho g (beam - k (1 + k2) A_sub e^(-k h)) per unit wave height (Froude-Krylov
            plus diffraction: the waterplane's term alone for a thin piercing section, Ogilvie's
            (1963) submerged circle, rho omega (2 pi k R^2)^2 e^(-2 k h), deep down), at each mode's
            natural frequency from the vehicle's own linearisation at its floating equilibrium
            (``radiation_tables``, ``radiation_polynomials``, ``Simulator.floating_modes``).
    """

    length: float = 1.6
    diameter: float = 0.19
    mass: float = 30.0
    buoyancy_margin: float = 12.0
    cb_above_cg: float = 0.035
    rho: float = 1025.0
    inertia_factor_roll: float = 1.0
    inertia_factor_pitch: float = 0.8
    # quadratic drag coefficients (dimensionless)
    cd_axial: float = 0.25
    cd_cross: float = 0.8
    cd_roll: float = 0.05
    # linear damping [kg/s, kg/s, kg/s, N m s, N m s, N m s]
    linear_damping: tuple[float, float, float, float, float, float] = (
        2.0,
        10.0,
        10.0,
        0.5,
        2.0,
        2.0,
    )
    # side fins
    r3: float = -0.07
    r4: float = 0.13
    fin_height: float = 0.0
    fin_area: float = 0.015
    fin_chord: float = 0.10
    fin_plate_cd: float = 1.2
    # tail
    r1: float = 0.55
    r2: float = 0.25
    # fin drive and unsteady, inflow-dependent thrust
    fin_stroke: float = 0.08
    fin_slew_rate: float = 9.0
    inflow_strouhal: float = 0.12
    inflow_cap: float = 1.5
    # hull and tail lift
    body_lift_coefficient: float = 1.2
    body_lift_center: float = 0.65
    tail_fin_area: float = 0.03
    tail_fin_lift_slope: float = 3.12
    # thrust tables (CSV, frequency Hz -> mean thrust N)
    side_fin_table: str = field(default=str(SIDE_FIN_TABLE))
    tail_fin_table: str = field(default=str(TAIL_FIN_TABLE))

    def __post_init__(self) -> None:
        # Each field is checked against a physical range (a vehicle of this class, with a wide
        # margin), converted to a plain float, and named in the error as ``vehicle.<field>``.
        values: dict[str, float] = {}
        for name, (lo_b, hi_b, lo_open, hi_open) in _RANGES.items():
            (lo, lo_s), (hi, hi_s) = _bound(lo_b, values), _bound(hi_b, values)
            try:
                v = number(f"vehicle.{name}", getattr(self, name), lo, hi, lo_open=lo_open, hi_open=hi_open)
            except ValueError as exc:
                rule = " and ".join(f"{end} bound {how}" for end, how in (("lower", lo_s), ("upper", hi_s)) if how)
                raise ValueError(f"{exc} ({rule})" if rule else str(exc)) from None
            values[name] = v
            object.__setattr__(self, name, v)
        lin = self.linear_damping
        if isinstance(lin, (str, bytes)) or not hasattr(lin, "__len__") or len(lin) != 6:
            raise ValueError(f"vehicle.linear_damping must be 6 numbers (N s/m, N m s), got {lin!r}")
        checked = tuple(number(f"vehicle.linear_damping[{i}]", d, 0.0, 1e4) for i, d in enumerate(lin))
        object.__setattr__(self, "linear_damping", checked)
        for name in ("side_fin_table", "tail_fin_table"):
            value = getattr(self, name)
            if not isinstance(value, (str, Path)) or not str(value):
                raise ValueError(f"vehicle.{name} must be the path of a CSV file, got {value!r}")
            object.__setattr__(self, name, str(value))

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def accepted_ranges(self) -> dict[str, tuple[float, float, bool, bool]]:
        """Each scalar field's accepted range for this vehicle: (low, high, low end open, high end open);
        a bound that depends on another field (the diameter below the length, BG below the radius, |r3|
        within half the length) is evaluated at this vehicle's value of it. The same table the checks use."""
        values = {name: getattr(self, name) for name in _RANGES}
        return {
            name: (_bound(lo, values)[0], _bound(hi, values)[0], lo_open, hi_open)
            for name, (lo, hi, lo_open, hi_open) in _RANGES.items()
        }

    @staticmethod
    def range_table() -> str:
        """The accepted ranges as a Markdown table (the spec's), bounds that depend on another field
        written as a multiple of it."""
        rows = ["| field | accepted range |", "|---|---|"]
        for name, (lo, hi, lo_open, hi_open) in _RANGES.items():
            show = [f"{b[1]:g} x {b[0]}" if isinstance(b, tuple) else f"{b:g}" for b in (lo, hi)]
            rows.append(f"| {name} | {'(' if lo_open else '['}{show[0]}, {show[1]}{')' if hi_open else ']'} |")
        return "\n".join(rows)


def _spheroid_added_mass(a: float, b: float, rho: float) -> tuple[float, float, float, float]:
    """Lamb's k-factors for a prolate spheroid (semi-axes a > b): (A11, A22, A55, V).

    Imlay (1961) closed forms with eccentricity e = sqrt(1 - (b/a)^2).
    """
    e = math.sqrt(1.0 - (b / a) ** 2)
    L = math.log((1 + e) / (1 - e))
    alpha0 = 2 * (1 - e**2) / e**3 * (0.5 * L - e)
    beta0 = 1 / e**2 - (1 - e**2) / (2 * e**3) * L
    k1 = alpha0 / (2 - alpha0)
    k2 = beta0 / (2 - beta0)
    k_rot = e**4 * (beta0 - alpha0) / ((2 - e**2) * (2 * e**2 - (2 - e**2) * (beta0 - alpha0)))
    V = 4.0 / 3.0 * math.pi * a * b**2
    m_f = rho * V
    I_f = m_f * (a**2 + b**2) / 5.0
    return k1 * m_f, k2 * m_f, k_rot * I_f, V


@dataclass(frozen=True)
class VehicleModel:
    """Matrices and constants derived once from :class:`VehicleParams`.

    Attributes (SI): ``M_RB``, ``M_A``, ``M`` and ``M_inv`` (6x6), ``d_lin`` and
    ``d_quad`` (6, diagonal damping), ``r_g`` and ``r_b`` (3), ``weight`` and
    ``buoyancy`` (N), ``hull_radius`` (m), the side-fin pivots ``r_fin_left`` and
    ``r_fin_right`` (3), the tail-fin point ``r_tail`` (3) and the two thrust tables.
    """

    params: VehicleParams
    M_RB: np.ndarray
    M_A: np.ndarray
    M: np.ndarray
    M_inv: np.ndarray
    d_lin: np.ndarray
    d_quad: np.ndarray
    r_g: np.ndarray
    r_b: np.ndarray
    weight: float
    buoyancy: float
    hull_radius: float
    r_fin_left: np.ndarray
    r_fin_right: np.ndarray
    r_tail: np.ndarray
    side_thrust: ThrustTable
    tail_thrust: ThrustTable
    body_lift: float
    body_lift_x: float
    tail_lift: float
    tail_lift_x: float
    lateral_k: float
    inflow_fin: float
    inflow_mass: float

    @classmethod
    def from_params(cls, p: VehicleParams) -> VehicleModel:
        W = p.mass * GRAVITY
        B = W + p.buoyancy_margin
        if B <= 0.0:
            raise ValueError(f"vehicle.buoyancy_margin ({p.buoyancy_margin} N) leaves no buoyancy (weight {W:.1f} N)")
        a = p.length / 2
        # The hull's displaced volume is B / (rho g); its radius is set by that volume
        # for a spheroid of the given length, so geometry and buoyancy agree.
        volume = B / (p.rho * GRAVITY)
        b = math.sqrt(volume / (4.0 / 3.0 * math.pi * a))
        if abs(2 * b - p.diameter) > 0.25 * p.diameter:
            raise ValueError(
                f"vehicle.mass ({p.mass} kg) and vehicle.buoyancy_margin ({p.buoyancy_margin} N) give a buoyancy of "
                f"{B:.1f} N, which implies a hull diameter of {2 * b:.3f} m, more than 25 % from "
                f"vehicle.diameter = {p.diameter} m: mass, margin and size disagree"
            )
        A11, A22, A55, _ = _spheroid_added_mass(a, b, p.rho)
        # Side fins: flat plates, added mass pi/4 rho c^2 s normal to the plate.
        # At the neutral angle of 90 deg the plate normal is x, so it adds to surge.
        fin_span = p.fin_area / p.fin_chord
        A_fin_plate = 2 * (math.pi / 4) * p.rho * p.fin_chord**2 * fin_span
        A44 = A_fin_plate * p.r4**2 * 0.5  # fins sweeping in roll, half-effective
        A_diag = np.array([A11 + A_fin_plate, A22, A22, A44, A55, A55])
        M_A = np.diag(A_diag)
        # Added mass acts at the hull centroid (CB); move it to the CG origin with
        # H(r)^T M_A H(r), r = CB position from CG.
        r_b = np.array([0.0, 0.0, -p.cb_above_cg])
        M_A = _transform_mass(M_A, r_b)

        ixx = p.inertia_factor_roll * 0.4 * p.mass * b**2
        iyy = p.inertia_factor_pitch * p.mass * (a**2 + b**2) / 5.0
        M_RB = np.diag([p.mass, p.mass, p.mass, ixx, iyy, iyy])
        M = M_RB + M_A
        M_inv = np.linalg.inv(M)

        half_rho = 0.5 * p.rho
        frontal = math.pi * b**2
        plan = math.pi * a * b
        # Pitch/yaw quadratic drag: strip integral of 1/2 rho Cd (2 b(x)) |q x|^2 x dx.
        xs = np.linspace(-a, a, 401)
        width = 2 * b * np.sqrt(np.clip(1 - (xs / a) ** 2, 0.0, None))
        m_qq = half_rho * p.cd_cross * float(np.trapezoid(width * np.abs(xs) ** 3, xs))
        k_pp = half_rho * p.cd_roll * 2 * p.fin_area * p.r4**3
        d_quad = np.array(
            [
                half_rho * p.cd_axial * frontal,
                half_rho * p.cd_cross * plan,
                half_rho * p.cd_cross * plan,
                k_pp,
                m_qq,
                m_qq,
            ]
        )
        d_lin = np.array(p.linear_damping, dtype=np.float64)

        z_fin = -p.cb_above_cg + p.fin_height
        r_fin_left = np.array([p.r3, -p.r4, z_fin])
        r_fin_right = np.array([p.r3, p.r4, z_fin])
        r_tail = np.array([-(p.r1 + p.r2), 0.0, -p.cb_above_cg])
        # hull lift at body_lift_center of the length from the leading end; tail-fin lift at the tail fin
        body_lift = half_rho * (2 * b) ** 2 * p.body_lift_coefficient
        body_lift_x = a - p.body_lift_center * p.length
        tail_lift = half_rho * p.tail_fin_area * p.tail_fin_lift_slope
        # the fin's swept area (span x the trailing edge's peak-to-peak excursion) and the apparent mass
        # of the water its stroke accelerates, 8/3 rho R_d^3 of the equivalent disc (Pitt-Peters)
        swept = fin_span * 2.0 * p.fin_stroke
        r_disc = math.sqrt(swept / math.pi)
        return cls(
            params=p,
            M_RB=M_RB,
            M_A=M_A,
            M=M,
            M_inv=M_inv,
            d_lin=d_lin,
            d_quad=d_quad,
            r_g=np.zeros(3),
            r_b=r_b,
            weight=W,
            buoyancy=B,
            hull_radius=b,
            r_fin_left=r_fin_left,
            r_fin_right=r_fin_right,
            r_tail=r_tail,
            side_thrust=_table("side_fin_table", p.side_fin_table),
            tail_thrust=_table("tail_fin_table", p.tail_fin_table),
            body_lift=body_lift,
            body_lift_x=body_lift_x,
            tail_lift=tail_lift,
            tail_lift_x=float(r_tail[0]),
            lateral_k=A22 / (p.rho * 4.0 / 3.0 * math.pi * a * b**2),
            inflow_fin=2.0 * p.rho * swept,
            inflow_mass=8.0 / 3.0 * p.rho * r_disc**3,
        )

    def max_stable_substep(self, added_mass_scale: float = 1.0, buoyancy_margin: float | None = None) -> float:
        """The largest RK4 substep (s) that resolves this vehicle's fastest linearised mode.

        RK4 is stable for a decaying mode with rate ``lambda`` while ``lambda h < 2.78`` and for
        an oscillation of angular frequency ``omega`` while ``omega h < 2.83``; this keeps 2.5.
        The rates are those of each degree of freedom alone (the diagonal of ``M``): linear plus
        linearised quadratic damping at 3 m/s or 3 rad/s (the observation's bounds), the roll and
        pitch restoring moment ``B * BG`` plus the waterplane's, the heave stiffness at the surface,
        the hull and tail lift at 3 m/s and the largest radiation damping. ``added_mass_scale`` and
        ``buoyancy_margin`` are the extremes that domain randomisation may draw (less added mass and
        more buoyancy are faster).
        """
        M_diag = np.diag(self.M_RB) + added_mass_scale * np.diag(self.M_A)
        prm = self.params
        rates = (self.d_lin + 2.0 * self.d_quad * 3.0) / M_diag
        # hull and tail lift at 3 m/s of surge: damping of sway/heave and yaw/pitch
        lift = self.body_lift + self.tail_lift
        lift_rot = self.body_lift * self.body_lift_x**2 + self.tail_lift * self.tail_lift_x**2
        rates = np.maximum(rates, 3.0 * np.array([0.0, lift, lift, 0.0, lift_rot, lift_rot]) / M_diag)
        # radiation damping: its largest value over the depths, at the fastest floating frequencies
        # (a bound: the heave and pitch stiffness at their largest over the depths, the least mass)
        a = 0.5 * prm.length
        R = self.hull_radius
        rho_g = prm.rho * GRAVITY
        w_h = math.sqrt(rho_g * math.pi * a * R / M_diag[2])
        w_p = math.sqrt((self.buoyancy * prm.cb_above_cg + 0.25 * math.pi * rho_g * a**3 * R) / M_diag[4])
        b33, b55 = radiation_damping_bound(a, R, prm.rho, w_h, w_p, self.lateral_k * added_mass_scale)
        rates = np.maximum(rates, np.array([0.0, 0.0, b33, 0.0, b55, 0.0]) / M_diag)
        margin = self.buoyancy - self.weight if buoyancy_margin is None else buoyancy_margin
        B = self.weight + max(margin, 0.0)
        bg = prm.cb_above_cg
        omegas = [
            math.sqrt((B * bg + 0.25 * math.pi * rho_g * a * R**3) / M_diag[3]),
            math.sqrt((B * bg + 0.25 * math.pi * rho_g * a**3 * R) / M_diag[4]),
            math.sqrt(max(rho_g * math.pi * a * R, B * 2.0 / (math.pi * R), B * 0.75 / R) / M_diag[2]),
        ]
        fastest = max(float(np.max(rates)), max(omegas))
        return 2.5 / fastest if fastest > 0 else math.inf

    def heave_terminal_speed(self, net_force: float) -> float:
        """Steady heave speed (m/s, >= 0) under a net vertical force (N) with fins off.

        Solves d_quad w^2 + d_lin w = F for the hull in pure heave.
        """
        a, b, c = self.d_quad[2], self.d_lin[2], -abs(net_force)
        if a == 0:
            return abs(net_force) / b if b > 0 else math.inf
        return (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)


def _table(name: str, path: str) -> ThrustTable:
    try:
        return load_thrust_table(path)
    except (OSError, ValueError) as exc:
        raise ValueError(f"vehicle.{name}: {exc}") from None


def _transform_mass(M: np.ndarray, r: np.ndarray) -> np.ndarray:
    """System transformation H(r)^T M H(r): a mass matrix given at point r, seen from the origin."""
    H = np.eye(6)
    S = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    H[:3, 3:] = S.T
    return H.T @ M @ H
