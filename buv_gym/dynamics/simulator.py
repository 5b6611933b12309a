"""Batch simulator of N ABPP2-like vehicles around the one numba kernel (no gymnasium).

>>> sim = Simulator(n=1)
>>> sim.reset()
>>> fz = sim.step(freq=np.full((1, 2), 2.0))       # both side fins at 2 Hz
>>> float(sim.depth[0]) > sim.float_depth()          # pushed down from the surface
True
"""

from __future__ import annotations

import math

import numpy as np

from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.params import GRAVITY, VehicleModel, VehicleParams

CONTROL_DT = 1.0 / 18.0  # s, the paper's control period
DEFAULT_SUBSTEPS = 2
NEUTRAL_ANGLE_STEP = math.radians(2.0)  # the motor controller's quantisation
MAX_FIN_FREQUENCY = 3.0  # Hz
# The paper's assumptions: Simulator(..., **PAPER_PHYSICS) (the env's preset="paper")
PAPER_PHYSICS = {"fin_dynamics": False, "hull_lift": False, "inflow_thrust": False, "surface_effects": False}


def pack_constants(
    model: VehicleModel,
    fin_ripple: bool = True,
    free_surface: bool = True,
    fin_dynamics: bool = True,
    hull_lift: bool = True,
    inflow_thrust: bool = True,
    surface_effects: bool = True,
) -> np.ndarray:
    """The packed constant vector ``p`` the kernel reads (layout: ``kernel.CONSTANTS``).

    Each switch off sets its terms' coefficients to zero (or, for the fin drive, a flag), which
    gives the same numbers as a kernel without those terms.
    """
    prm = model.params
    p = np.zeros(K.N_CONST)
    p[K.P_RHO] = prm.rho
    p[K.P_HULL_R] = model.hull_radius
    p[K.P_DLIN : K.P_DLIN + 6] = model.d_lin
    p[K.P_DQUAD : K.P_DQUAD + 6] = model.d_quad
    p[K.P_RB : K.P_RB + 3] = model.r_b
    p[K.P_RG : K.P_RG + 3] = model.r_g
    p[K.P_FIN_L : K.P_FIN_L + 3] = model.r_fin_left
    p[K.P_FIN_R : K.P_FIN_R + 3] = model.r_fin_right
    p[K.P_TAIL : K.P_TAIL + 3] = model.r_tail
    p[K.P_FIN_AREA] = prm.fin_area
    p[K.P_FIN_CD] = prm.fin_plate_cd
    p[K.P_RIPPLE] = 1.0 if fin_ripple else 0.0
    p[K.P_SURFACE] = 1.0 if free_surface else 0.0
    p[K.P_FDYN] = 1.0 if fin_dynamics else 0.0
    p[K.P_SLEW] = prm.fin_slew_rate
    p[K.P_STROKE] = prm.fin_stroke
    p[K.P_SEMI] = 0.5 * prm.fin_chord
    p[K.P_WAKE] = prm.fin_wake_speed
    p[K.P_ST0] = prm.inflow_strouhal if inflow_thrust else 0.0
    p[K.P_INCAP] = prm.inflow_cap
    p[K.P_KB] = model.body_lift if hull_lift else 0.0
    p[K.P_XB] = model.body_lift_x
    p[K.P_KT] = model.tail_lift if hull_lift else 0.0
    p[K.P_XT] = model.tail_lift_x
    p[K.P_A] = 0.5 * prm.length
    surf = free_surface and surface_effects
    p[K.P_RHOG_WP] = prm.rho * GRAVITY if surf else 0.0
    rad = model.radiation
    p[K.P_RADH] = prm.rho * rad["omega_heave"] if surf else 0.0
    p[K.P_RADH_SUB] = rad["heave_sub"]
    p[K.P_RADH_K] = rad["k_heave"]
    p[K.P_RADP] = prm.rho * rad["omega_pitch"] if surf else 0.0
    p[K.P_RADP_SUB] = rad["pitch_sub"]
    p[K.P_RADP_K] = rad["k_pitch"]
    return p


def _finite_array(name: str, value: object, shape: tuple[int, int], broadcast: bool = False) -> np.ndarray:
    """``value`` as a finite float64 array of ``shape`` (broadcast to it if asked), else ValueError."""
    try:
        a = np.asarray(value, dtype=np.float64)
        a = np.broadcast_to(a, shape) if broadcast else a.reshape(shape)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be {shape} numbers: {exc}") from None
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def float_depth(model: VehicleModel) -> float:
    """Depth (m) of the CG at which the floating vehicle, level and at rest, is in equilibrium."""
    target = model.weight / model.buoyancy
    if target >= 1.0:
        raise ValueError("the vehicle is not positively buoyant: it does not float")
    lo, hi = -model.hull_radius, model.hull_radius  # depth of the hull axis
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if K.submerged_fraction(mid, model.hull_radius) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi) - float(model.r_b[2])


class Simulator:
    """N vehicles stepped together; arrays are batch-first.

    Attributes: ``state`` (N, 12) = [eta, nu] in m, rad, m/s, rad/s; the fin actuators
    ``phase`` (N, 2) side-fin phases (rad), ``freq`` (N, 2) the fins' actual frequencies (Hz),
    ``lag`` (N, 4) the thrust build-up's two states per fin (Hz), ``tbar`` (N, 2) the last
    period's mean thrust at rest in the water (N); ``envp`` (N, 4) per-vehicle [W N, B N, thrust
    scale, added-mass scale]; ``M_lanes`` the per-vehicle inverse mass matrix in the kernel's
    block layout (``M_inv`` gives it as (N, 6, 6) matrices). A vehicle's added mass is the
    nominal ``M_A0`` times its scale (domain randomisation).

    Model switches (all on by default; ``PAPER_PHYSICS`` turns off what the paper leaves out):
    ``fin_dynamics`` (the drive's slew and the thrust's build-up; off: the command acts at once),
    ``hull_lift`` (hull and tail-fin lift), ``inflow_thrust`` (thrust falls with the inflow),
    ``surface_effects`` (waterplane stiffness and radiation damping), ``fin_ripple``,
    ``free_surface`` (buoyancy of the submerged fraction).
    """

    def __init__(
        self,
        params: VehicleParams | None = None,
        n: int = 1,
        dt: float = CONTROL_DT,
        n_substeps: int = DEFAULT_SUBSTEPS,
        fin_ripple: bool = True,
        free_surface: bool = True,
        fin_dynamics: bool = True,
        hull_lift: bool = True,
        inflow_thrust: bool = True,
        surface_effects: bool = True,
    ) -> None:
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise ValueError(f"n must be an integer >= 1, got {n!r}")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0 s, got {dt!r}")
        if not (isinstance(n_substeps, (int, np.integer)) and n_substeps >= 1):
            raise ValueError(f"n_substeps must be an integer >= 1, got {n_substeps!r}")
        self.params = params if params is not None else VehicleParams()
        self.model = VehicleModel.from_params(self.params)
        self.n = int(n)
        self.dt = float(dt)
        self.n_substeps = int(n_substeps)
        self.p = pack_constants(
            self.model, fin_ripple, free_surface, fin_dynamics, hull_lift, inflow_thrust, surface_effects
        )
        self.f_grid = np.ascontiguousarray(self.model.side_thrust.frequency)
        self.t_grid = np.ascontiguousarray(self.model.side_thrust.thrust)
        self.tail_f_grid = self.model.tail_thrust.frequency
        self.tail_t_grid = self.model.tail_thrust.thrust
        self.M_RB = np.ascontiguousarray(self.model.M_RB)
        self.M_A0 = np.ascontiguousarray(self.model.M_A)  # nominal; per vehicle x envp[:, E_ADDED]
        self.block = np.zeros(K.BLOCK_SIZE)
        self._all = np.ones(self.n, dtype=np.bool_)
        self.state = np.zeros((self.n, 12))
        self.phase = np.zeros((self.n, 2))
        self.freq = np.zeros((self.n, 2))
        self.lag = np.zeros((self.n, 4))
        self.tbar = np.zeros((self.n, 2))
        self.envp = np.zeros((self.n, K.N_ENVP))
        # M^-1 per vehicle in the kernel's block layout: row b, entry (6 i + j) * LANES + lane
        self.M_lanes = np.zeros(((self.n + K.LANES - 1) // K.LANES, 36 * K.LANES))
        self.tail = np.zeros(3)
        self.fin_force_z = np.zeros(self.n)
        self.set_tail(0.0, 0.0)
        self.reset_params()
        if self.model.buoyancy > self.model.weight:
            self.reset()

    # -- configuration -------------------------------------------------------------
    def reset_params(
        self,
        index: int | slice = slice(None),
        buoyancy_margin: float | None = None,
        thrust_scale: float = 1.0,
        added_mass_scale: float = 1.0,
    ) -> None:
        """Set per-vehicle physical parameters (nominal unless given)."""
        m = self.model
        W = m.weight
        margin = m.buoyancy - m.weight if buoyancy_margin is None else buoyancy_margin
        self.envp[index, K.E_W] = W
        self.envp[index, K.E_B] = W + margin
        self.envp[index, K.E_THRUST] = thrust_scale
        self.envp[index, K.E_ADDED] = added_mass_scale
        # the nominal inverse is computed once (and is the same number): no LAPACK call per reset
        M_inv = m.M_inv if added_mass_scale == 1.0 else np.linalg.inv(m.M_RB + m.M_A * added_mass_scale)
        e = index if isinstance(index, (int, np.integer)) else np.arange(self.n)[index]
        self.M_lanes.reshape(-1, 36, K.LANES)[e // K.LANES, :, e % K.LANES] = M_inv.reshape(36)

    @property
    def M_inv(self) -> np.ndarray:
        """Per-vehicle inverse mass matrix (N, 6, 6), a copy (the kernel reads ``M_lanes``)."""
        lanes = self.M_lanes.reshape(-1, 36, K.LANES)
        return lanes.transpose(0, 2, 1).reshape(-1, 6, 6)[: self.n].copy()

    def set_tail(self, frequency: float, angle: float) -> None:
        """Tail fin frequency (Hz) and angle beta (rad); off (0 Hz) by default."""
        if not (math.isfinite(frequency) and 0.0 <= frequency <= self.tail_f_grid[-1]):
            raise ValueError(f"tail fin frequency must be in [0, {self.tail_f_grid[-1]}] Hz, got {frequency!r}")
        if not math.isfinite(angle):
            raise ValueError(f"tail fin angle must be finite, got {angle!r}")
        self.tail[0] = float(np.interp(frequency, self.tail_f_grid, self.tail_t_grid))
        self.tail[1] = math.cos(angle)
        self.tail[2] = math.sin(angle)

    def float_depth(self) -> float:
        """Floating equilibrium depth of the CG (m) with the nominal parameters."""
        return float_depth(self.model)

    def reset(self, state: np.ndarray | None = None, index: int | slice = slice(None)) -> None:
        """Put vehicles at ``state`` (12,) or (N, 12); default: floating at rest, level.

        A vehicle that is not positively buoyant does not float: pass ``state``.
        """
        if state is None:
            s = np.zeros(12)
            s[2] = self.float_depth()
            self.state[index] = s
        else:
            self.state[index] = state
        self.phase[index] = 0.0
        self.freq[index] = 0.0  # the fins at rest
        self.lag[index] = 0.0
        self.tbar[index] = 0.0

    # -- stepping -----------------------------------------------------------------
    @property
    def depth(self) -> np.ndarray:
        """Depth of the CG (N,), m, positive down."""
        return self.state[:, 2]

    @property
    def trim(self) -> np.ndarray:
        """Pitch angle theta (N,), rad, positive bow up."""
        return self.state[:, 4]

    def neutral_angle(self, compensate: bool = True, step: float = NEUTRAL_ANGLE_STEP) -> np.ndarray:
        """Trim-compensated side-fin neutral angles (N,), rad (see kernel.trim_compensated_angle)."""
        return np.array([K.trim_compensated_angle(th, compensate, step) for th in self.state[:, 4]])

    def step(
        self,
        freq: np.ndarray,
        delta: np.ndarray | None = None,
        current: np.ndarray | None = None,
    ) -> np.ndarray:
        """Advance every vehicle by one control period.

        ``freq`` (N, 2) commanded side-fin frequencies in Hz, clipped to 0..3 Hz (the fins
        follow through their drive, ``self.freq``); ``delta`` (N, 2) neutral angles in rad
        (default: trim-compensated); ``current`` (N, 3) NED current in m/s (default none).
        Returns the side fins' body-axis Z force (N,) at the end of the period.
        """
        f_cmd = np.ascontiguousarray(np.clip(_finite_array("freq", freq, (self.n, 2)), 0.0, MAX_FIN_FREQUENCY))
        if delta is None:
            delta = np.repeat(self.neutral_angle()[:, None], 2, axis=1)
        delta = np.ascontiguousarray(_finite_array("delta", delta, (self.n, 2), broadcast=True))
        if current is None:
            current = np.zeros((self.n, 3))
        current = np.ascontiguousarray(_finite_array("current", current, (self.n, 3), broadcast=True))
        K.fin_drive_batch(
            0, self.n, self._all, f_cmd, self.state, current, self.freq, self.lag, self.tbar, self.envp, self.p,
            self.f_grid, self.t_grid, self.dt,
        )  # fmt: skip
        K.step_batch(
            0, self.n, self._all, self.state, self.phase, self.freq, self.tbar, delta, current, self.envp,
            self.M_lanes, self.tail, self.M_RB, self.M_A0, self.p, self.dt, self.n_substeps, self.fin_force_z,
            self.block,
        )  # fmt: skip
        return self.fin_force_z.copy()

    def _lanes_of(self, index: int) -> np.ndarray:
        """Vehicle ``index``'s M^-1 alone in a one-block layout (lane 0)."""
        out = np.zeros((1, 36 * K.LANES))
        out.reshape(36, K.LANES)[:, 0] = self.M_lanes.reshape(-1, 36, K.LANES)[index // K.LANES, :, index % K.LANES]
        return out

    def derivative(
        self,
        x: np.ndarray,
        t_off: float,
        phase: np.ndarray,
        freq: np.ndarray,
        delta: np.ndarray,
        current: np.ndarray | None = None,
        index: int = 0,
        tbar: np.ndarray | None = None,
    ) -> np.ndarray:
        """The kernel's state derivative (12,) for vehicle ``index``, for reference solvers.

        ``freq`` are the fins' actual frequencies (Hz) and ``tbar`` their mean thrusts at rest in the
        water (N); without ``tbar``, the steady thrust of ``freq`` (the table times the thrust scale).
        """
        freq = np.asarray(freq, dtype=np.float64).reshape(1, 2)
        delta = np.asarray(delta, dtype=np.float64).reshape(1, 2)
        if tbar is None:
            scale = self.envp[index, K.E_THRUST]
            tb = np.array([[scale * K.table_lookup(float(f), self.f_grid, self.t_grid) for f in freq[0]]])
        else:
            tb = np.asarray(tbar, dtype=np.float64).reshape(1, 2)
        S = np.zeros(K.BLOCK_SIZE)
        K.load_block(
            S, 0, 1, np.asarray(x, dtype=np.float64).reshape(1, 12), np.asarray(phase, dtype=np.float64).reshape(1, 2),
            freq, tb, delta,
            np.zeros((1, 3)) if current is None else np.asarray(current, dtype=np.float64).reshape(1, 3),
            self.envp[index : index + 1], self._lanes_of(index), self.p,
        )  # fmt: skip
        for i in range(12):
            S[(K.R_XS + i) * K.LANES] = S[(K.R_X + i) * K.LANES]
        K.rhs_block(S, 1, float(t_off), self.tail, self.M_RB, self.M_A0, self.p)
        return np.array([S[(K.R_DX + i) * K.LANES] for i in range(12)])
