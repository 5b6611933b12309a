"""The kernel's packed layouts: the shared constants ``p``, the per-vehicle constants ``envp`` and the
rows of a vehicle block, each one (name, width, unit) table whose offsets are derived from it."""

from __future__ import annotations

from buv_gym.dynamics.free_surface import RAD_DEGREE

# --- packed layouts: one (name, width, unit) table each; the offsets are derived from it ----------


def layout(table: tuple[tuple[str, int, str], ...]) -> tuple[dict[str, int], int]:
    """Offsets of the entries of a packed (name, width, unit) table, and its total width."""
    offsets: dict[str, int] = {}
    k = 0
    for name, width, _unit in table:
        if name in offsets or width < 1:
            raise ValueError(f"bad layout entry {name!r}")
        offsets[name] = k
        k += width
    return offsets, k


# The radiation damping's strip integrals T_bA, T_AA (heave) and their x^2-weighted T_bA2, T_AA2 (pitch)
# are (1 + delta)^2.5 P(delta) in the axis depth delta R, each P of degree RAD_DEGREE
# (``free_surface.radiation_polynomials``); their coefficients, lowest first, in turn.
RAD_NC = RAD_DEGREE + 1

# The shared constant vector ``p`` (written once by ``simulator.pack_constants``).
CONSTANTS: tuple[tuple[str, int, str], ...] = (
    ("rho", 1, "kg/m^3"),
    ("hull_radius", 1, "m"),
    ("d_lin", 6, "kg/s, kg/s, kg/s, N m s, N m s, N m s"),
    ("d_quad", 6, "kg/m, kg/m, kg/m, kg m^2, kg m^2, kg m^2"),
    ("r_b", 3, "m, CB from CG"),
    ("r_g", 3, "m, CG from the origin (0)"),
    ("fin_left", 3, "m, left side-fin pivot"),
    ("fin_right", 3, "m, right side-fin pivot"),
    ("tail", 3, "m, tail-fin point"),
    ("fin_area", 1, "m^2, one side fin"),
    ("fin_cd", 1, "-, side-fin plate drag coefficient"),
    ("ripple", 1, "-, 1: thrust ripples with the fin phase, 0: cycle-averaged"),
    ("surface", 1, "-, 1: buoyancy follows the submerged fraction (free surface)"),
    ("fin_dynamics", 1, "-, 1: fin drive slew and thrust build-up, 0: instant (the paper)"),
    ("fin_slew", 1, "Hz/s, the drive's frequency slew-rate limit"),
    ("fin_stroke", 1, "m, amplitude of the fin's trailing-edge excursion"),
    ("inflow_strouhal", 1, "-, Strouhal number of zero thrust (0: no inflow dependence)"),
    ("inflow_cap", 1, "-, largest thrust factor in reverse inflow"),
    ("body_lift", 1, "kg/m, hull lift 1/2 rho d^2 c_ydbeta (0: none)"),
    ("body_lift_x", 1, "m, x of the hull lift's centre of pressure (flow from ahead)"),
    ("tail_lift", 1, "kg/m, tail-fin lift 1/2 rho S c_Lalpha (0: none)"),
    ("tail_lift_x", 1, "m, x of the tail fin's centre of pressure"),
    ("half_length", 1, "m, hull semi-axis a"),
    ("current_accel", 1, "-, 1: the water's acceleration through the vertical current's profile acts"),
    ("spheroid", 1, "-, 1: buoyancy of the spheroid's exact submerged volume at its centroid, 0: circular section"),
    ("inflow_fin", 1, "m^2, 2 rho S of a fin's swept area for its induced inflow (0: no inflow lag)"),
    ("inflow_mass", 1, "kg, apparent mass of the fluid a fin's stroke accelerates"),
    ("rad_polys", 4 * RAD_NC, "-, polynomial coefficients of the radiation damping's strip integrals"),
)
_P, N_CONST = layout(CONSTANTS)
P_RHO, P_HULL_R, P_DLIN, P_DQUAD = _P["rho"], _P["hull_radius"], _P["d_lin"], _P["d_quad"]
P_RB, P_RG, P_FIN_L, P_FIN_R, P_TAIL = _P["r_b"], _P["r_g"], _P["fin_left"], _P["fin_right"], _P["tail"]
P_FIN_AREA, P_FIN_CD, P_RIPPLE, P_SURFACE = _P["fin_area"], _P["fin_cd"], _P["ripple"], _P["surface"]
P_FDYN, P_SLEW, P_STROKE = _P["fin_dynamics"], _P["fin_slew"], _P["fin_stroke"]
P_ST0, P_INCAP = _P["inflow_strouhal"], _P["inflow_cap"]
P_KB, P_XB, P_KT, P_XT = _P["body_lift"], _P["body_lift_x"], _P["tail_lift"], _P["tail_lift_x"]
P_A, P_SPHEROID, P_RADPOLY = _P["half_length"], _P["spheroid"], _P["rad_polys"]
P_IN2RS, P_INMASS, P_CACC = _P["inflow_fin"], _P["inflow_mass"], _P["current_accel"]

# Per-vehicle constants ``envp``, drawn at reset (domain randomisation).
VEHICLE_CONSTANTS: tuple[tuple[str, int, str], ...] = (
    ("weight", 1, "N"),
    ("buoyancy", 1, "N, fully submerged"),
    ("thrust_scale", 1, "-, side-fin thrust x this"),
    ("added_mass_scale", 1, "-, M_A = scale * M_A0"),
    ("rad_heave", 3, "kg/m^3, 1/m, 1/m: rho omega, k, kappa of the heave radiation damping (0: none)"),
    ("rad_pitch", 3, "kg/m^3, 1/m, 1/m: rho omega, k, kappa of the pitch radiation damping (0: none)"),
)
_E, N_ENVP = layout(VEHICLE_CONSTANTS)
E_W, E_B, E_THRUST, E_ADDED = _E["weight"], _E["buoyancy"], _E["thrust_scale"], _E["added_mass_scale"]
E_RADH, E_RADP = _E["rad_heave"], _E["rad_pitch"]


# --- the vehicle block: scratch rows of LANES values, one lane per vehicle -------------
# Loops over the lanes of one row layout with a constant row stride let LLVM prove that
# the rows do not overlap and vectorise the right-hand side across vehicles (SIMD).
LANES = 32
BLOCK_ROWS: tuple[tuple[str, int, str], ...] = (
    ("x", 12, "state being integrated"),
    ("x_stage", 12, "stage state the right-hand side reads"),
    ("dx", 12, "right-hand side output"),
    ("acc", 12, "RK4 accumulator k1 + 2 k2 + 2 k3 + k4"),
    ("phase", 2, "rad, fin phases at the start of the period"),
    ("freq", 2, "Hz, the fins' actual frequencies"),
    ("tbar", 2, "N, the fins' mean thrust over the period at rest in the water"),
    ("cos_delta", 2, "-, cos of the neutral angles"),
    ("sin_delta", 2, "-, sin of the neutral angles"),
    ("inv_u0", 2, "s/m, 1 / the inflow speed of zero thrust (0: no inflow dependence)"),
    ("current", 3, "m/s, current in NED"),
    ("current_accel", 1, "m/s^2, the water's own acceleration down (NED) at the vehicle"),
    ("weight", 1, "N"),
    ("buoyancy", 1, "N"),
    ("added_mass_scale", 1, "-"),
    ("rad", 6, "rho omega, k, kappa of heave, then of pitch (kernel.VEHICLE_CONSTANTS)"),
    ("M_inv", 36, "M^-1, row-major"),
    ("phase_end", 2, "rad, fin phases at the end of the period"),
    ("fin_z", 1, "N, side fins' thrust Z force at the latest right-hand side"),
)
_R, N_ROWS = layout(BLOCK_ROWS)
R_X, R_XS, R_DX, R_ACC = _R["x"], _R["x_stage"], _R["dx"], _R["acc"]
R_PH, R_FR, R_TB, R_CD, R_SD, R_IU = _R["phase"], _R["freq"], _R["tbar"], _R["cos_delta"], _R["sin_delta"], _R["inv_u0"]
R_VC, R_W, R_B, R_AS, R_MI = _R["current"], _R["weight"], _R["buoyancy"], _R["added_mass_scale"], _R["M_inv"]
R_PHN, R_FZ, R_AC, R_RAD = _R["phase_end"], _R["fin_z"], _R["current_accel"], _R["rad"]
BLOCK_SIZE = N_ROWS * LANES
