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
from buv_gym.dynamics.floating import float_depth, floating_modes_of
from buv_gym.dynamics.fossen import sincos
from buv_gym.dynamics.free_surface import GRAVITY, radiation_polynomials
from buv_gym.dynamics.params import VehicleModel, VehicleParams

CONTROL_DT = 1.0 / 18.0  # s, the paper's control period
DEFAULT_SUBSTEPS = 2
NEUTRAL_ANGLE_STEP = math.radians(2.0)  # the motor controller's quantisation
MAX_FIN_FREQUENCY = 3.0  # Hz
# The paper's assumptions: Simulator(..., **PAPER_PHYSICS) (the env's preset="paper")
PAPER_PHYSICS = {
    "fin_dynamics": False, "hull_lift": False, "inflow_thrust": False, "surface_effects": False,
    "current_acceleration": False,
}  # fmt: skip


def pack_constants(
    model: VehicleModel,
    fin_ripple: bool = True,
    free_surface: bool = True,
    fin_dynamics: bool = True,
    hull_lift: bool = True,
    inflow_thrust: bool = True,
    surface_effects: bool = True,
    current_acceleration: bool = True,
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
    p[K.P_ST0] = prm.inflow_strouhal if inflow_thrust else 0.0
    p[K.P_INCAP] = prm.inflow_cap
    p[K.P_IN2RS] = model.inflow_fin
    p[K.P_INMASS] = model.inflow_mass
    p[K.P_KB] = model.body_lift if hull_lift else 0.0
    p[K.P_XB] = model.body_lift_x
    p[K.P_KT] = model.tail_lift if hull_lift else 0.0
    p[K.P_XT] = model.tail_lift_x
    p[K.P_A] = 0.5 * prm.length
    p[K.P_SPHEROID] = 1.0 if free_surface and surface_effects else 0.0
    p[K.P_CACC] = 1.0 if current_acceleration else 0.0
    p[K.P_RADPOLY : K.P_RADPOLY + 4 * K.RAD_NC] = radiation_polynomials().reshape(-1)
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


# the neutral angle pi/2's sine and cosine as the kernel's polynomial gives them (the same arithmetic in
# Python floats)
_REST_SIN, _REST_COS = sincos.py_func(0.5 * math.pi)


def as_rows(idx: np.ndarray) -> np.ndarray | slice:
    """Distinct vehicle indices ``idx`` as a slice if they are consecutive and ascending (basic indexing: a
    view, and a fifth of the cost of indexing by the array), else as they are."""
    n = idx.size
    if n and int(idx[-1]) - int(idx[0]) == n - 1 and (n < 3 or bool((np.diff(idx) == 1).all())):
        return slice(int(idx[0]), int(idx[0]) + n)
    return idx


class Simulator:
    """N vehicles stepped together; arrays are batch-first.

    Attributes: ``state`` (N, 12) = [eta, nu] in m, rad, m/s, rad/s; the fin actuators
    ``phase`` (N, 2) side-fin phases (rad), ``freq`` (N, 2) the fins' actual frequencies (Hz),
    ``lag`` (N, 2) each fin's induced inflow (m/s, its thrust's build-up), ``tbar`` (N, 2) the last
    period's mean thrust at rest in the water (N); ``envp`` (N, N_ENVP) per-vehicle [W N, B N, thrust
    scale, added-mass scale, the heave and pitch radiation constants drawn from the vehicle's own
    floating equilibrium]; ``M_lanes`` the per-vehicle inverse mass matrix in the kernel's
    block layout (``M_inv`` gives it as (N, 6, 6) matrices). A vehicle's added mass is the
    nominal ``M_A0`` times its scale (domain randomisation).

    Model switches (all on by default; ``PAPER_PHYSICS`` turns off what the paper leaves out):
    ``fin_dynamics`` (the drive's slew and the thrust's build-up; off: the command acts at once),
    ``hull_lift`` (hull and tail-fin lift), ``inflow_thrust`` (thrust falls with the inflow),
    ``surface_effects`` (the spheroid's exact submerged volume, hence the waterplane's stiffness, and
    radiation damping; off: the paper preset's circular section through the CB),
    ``current_acceleration`` (the water's acceleration through a depth-varying vertical current),
    ``fin_ripple``, ``free_surface`` (buoyancy of the submerged part; off: always fully submerged).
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
        current_acceleration: bool = True,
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
            self.model, fin_ripple, free_surface, fin_dynamics, hull_lift, inflow_thrust, surface_effects,
            current_acceleration,
        )  # fmt: skip
        self.spheroid = bool(free_surface and surface_effects)
        self._modes: dict[tuple[float, float], tuple[float, float]] = {}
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
        self.lag = np.zeros((self.n, 2))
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
        """Set per-vehicle physical parameters (nominal unless given), and the radiation constants of the
        vehicle they make (its own floating equilibrium's natural frequencies)."""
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
        self.envp[index, K.E_RADH : K.E_RADH + 6] = self.radiation_constants(W + margin, added_mass_scale, e, M_inv)

    def reset_vehicles(
        self,
        idx: np.ndarray,
        buoyancy_margin: np.ndarray | None,
        thrust_scale: np.ndarray,
        added_mass_scale: np.ndarray,
    ) -> None:
        """:meth:`reset_params` of each vehicle of ``idx`` (distinct indices) with its own values (arrays
        of ``len(idx)``; no margins: the nominal one), in one pass: the same numbers, the inverse mass
        matrices and the floating modes of all of them computed together."""
        m = self.model
        idx = np.asarray(idx, dtype=np.int64)
        rows = as_rows(idx)
        W = m.weight
        margin = np.full(idx.size, m.buoyancy - m.weight) if buoyancy_margin is None else buoyancy_margin
        B = W + np.asarray(margin, dtype=np.float64)
        added = np.asarray(added_mass_scale, dtype=np.float64)
        envp = self.envp[rows]  # (a view when the vehicles are consecutive, as a full reset's are)
        envp[:, K.E_W] = W
        envp[:, K.E_B] = B
        envp[:, K.E_THRUST] = thrust_scale
        envp[:, K.E_ADDED] = added
        nominal = added == 1.0
        if nominal.all():  # the nominal inverse is computed once (and is the same number)
            M_inv = np.broadcast_to(m.M_inv, (idx.size, 6, 6))
        else:
            M_inv = np.linalg.inv(m.M_RB + m.M_A * added[:, None, None])
            M_inv[nominal] = m.M_inv
        self.M_lanes.reshape(-1, 36, K.LANES)[idx // K.LANES, :, idx % K.LANES] = M_inv.reshape(-1, 36)
        if not isinstance(rows, slice):
            self.envp[rows] = envp
        self.envp[rows, K.E_RADH : K.E_RADH + 6] = self._radiation_constants_of(B, added, idx, M_inv)

    def radiation_constants(
        self, buoyancy: float, added_mass_scale: float, index: int | np.ndarray, M_inv: np.ndarray | None = None
    ) -> np.ndarray:
        """(rho omega, k, kappa) of heave, then of pitch, for a vehicle of this buoyancy (N) and added-mass
        scale: omega from :meth:`floating_modes`, k = omega^2 / g, kappa = k (1 + k2 scale). Zero without
        the surface effects, or for a vehicle that does not float."""
        m = self.model
        if M_inv is None:
            M_inv = m.M_inv if added_mass_scale == 1.0 else np.linalg.inv(m.M_RB + m.M_A * added_mass_scale)
        rows = np.array([int(np.ravel(index)[0])])
        return self._radiation_constants_of(
            np.array([float(buoyancy)]), np.array([float(added_mass_scale)]), rows, M_inv.reshape(1, 6, 6)
        )[0]

    def _radiation_constants_of(
        self, buoyancy: np.ndarray, added_mass_scale: np.ndarray, rows: np.ndarray, M_inv: np.ndarray
    ) -> np.ndarray:
        """:meth:`radiation_constants` (k, 6) of k vehicles: buoyancies, added-mass scales, the envp rows
        their right-hand sides start from and their inverse mass matrices (k, 6, 6)."""
        out = np.zeros((buoyancy.size, 6))
        floats = buoyancy > self.model.weight
        if not self.spheroid or not floats.any():
            return out
        every = floats.all()
        scale = added_mass_scale if every else added_mass_scale[floats]
        w = self._floating_modes_of(*((buoyancy, scale, rows, M_inv) if every else (
            buoyancy[floats], scale, rows[floats], M_inv[floats])))  # fmt: skip
        w_h, w_p = w[:, 0], w[:, 1]
        rho, k2 = self.params.rho, self.model.lateral_k * scale
        k_h, k_p = w_h * w_h / GRAVITY, w_p * w_p / GRAVITY
        consts = out if every else np.zeros((w.shape[0], 6))
        consts[:, 0], consts[:, 1], consts[:, 2] = rho * w_h, k_h, k_h * (1.0 + k2)
        consts[:, 3], consts[:, 4], consts[:, 5] = rho * w_p, k_p, k_p * (1.0 + k2)
        if not every:
            out[floats] = consts
        return out

    def floating_modes(
        self, buoyancy: float, added_mass_scale: float = 1.0, index: int = 0, M_inv: np.ndarray | None = None
    ) -> tuple[float, float]:
        """Natural frequencies (rad/s) of heave and pitch of the vehicle floating at rest, from the model's
        own linearisation: the Jacobian of (w_dot, q_dot) in (z, theta) by central differences of the
        kernel's right-hand side at the floating equilibrium, fins off (its eigenvalues are -omega^2;
        the heave mode is the one that moves the depth most per metre of hull length). ``M_inv``: the
        vehicle's inverse mass matrix if the caller has it (else computed)."""
        m = self.model
        if M_inv is None:
            M_inv = m.M_inv if added_mass_scale == 1.0 else np.linalg.inv(m.M_RB + m.M_A * added_mass_scale)
        w = self._floating_modes_of(
            np.array([float(buoyancy)]), np.array([float(added_mass_scale)]), np.array([index]),
            M_inv.reshape(1, 6, 6),
        )  # fmt: skip
        return float(w[0, 0]), float(w[0, 1])

    def _floating_modes_of(
        self, buoyancy: np.ndarray, added_mass_scale: np.ndarray, rows: np.ndarray, M_inv: np.ndarray
    ) -> np.ndarray:
        """:meth:`floating_modes` (k, 2) of k vehicles (as :meth:`_radiation_constants_of` takes them), those
        not in the cache computed together (:func:`buv_gym.dynamics.floating.floating_modes_of`)."""
        return floating_modes_of(self, buoyancy, added_mass_scale, rows, M_inv)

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

    def float_depth(self, index: int | None = None) -> float:
        """Floating equilibrium depth of the CG (m): of the nominal vehicle, or of vehicle ``index`` (its
        own weight and buoyancy, :meth:`reset_params`)."""
        m = self.model
        B = float(self.envp[index, K.E_B]) if index is not None else m.buoyancy
        return float_depth(m, self.spheroid, float(m.weight), B)

    def reset(self, state: np.ndarray | None = None, index: int | slice | np.ndarray = slice(None)) -> None:
        """Put vehicles at ``state`` (12,) or (N, 12); default: each floating at rest, level, at its own
        floating depth.

        A vehicle that is not positively buoyant does not float: pass ``state``.
        """
        if state is None:
            for e in np.arange(self.n)[index] if not isinstance(index, (int, np.integer)) else [int(index)]:
                s = np.zeros(12)
                s[2] = self.float_depth(int(e))
                self.state[e] = s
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
        current_accel: np.ndarray | None = None,
    ) -> np.ndarray:
        """Advance every vehicle by one control period.

        ``freq`` (N, 2) commanded side-fin frequencies in Hz, clipped to 0..3 Hz (the fins
        follow through their drive, ``self.freq``); ``delta`` (N, 2) neutral angles in rad
        (default: trim-compensated); ``current`` (N, 3) NED current in m/s (default none), held over
        the period; ``current_accel`` (N,) the water's own acceleration down (m/s^2, default 0), where a
        vertical current varies with depth (the env's ``vertical_profile``).
        Returns the side fins' body-axis Z force (N,) at the end of the period.
        """
        f_cmd = np.ascontiguousarray(np.clip(_finite_array("freq", freq, (self.n, 2)), 0.0, MAX_FIN_FREQUENCY))
        if delta is None:
            delta = np.repeat(self.neutral_angle()[:, None], 2, axis=1)
        delta = np.ascontiguousarray(_finite_array("delta", delta, (self.n, 2), broadcast=True))
        if current is None:
            current = np.zeros((self.n, 3))
        vc = np.zeros((self.n, 4))
        vc[:, :3] = _finite_array("current", current, (self.n, 3), broadcast=True)
        if current_accel is not None:
            vc[:, 3] = _finite_array("current_accel", current_accel, (self.n, 1), broadcast=True)[:, 0]
        current = vc
        K.fin_drive_batch(
            0, self.n, self._all, f_cmd, self.state, current, self.freq, self.lag, self.tbar, self.envp, self.p,
            self.f_grid, self.t_grid, self.dt, self.block,
        )  # fmt: skip
        K.step_batch(
            0, self.n, self._all, self.state, self.phase, self.freq, self.tbar, delta, current, self.envp,
            self.M_lanes, self.tail, self.M_RB, self.M_A0, self.p, self.dt, self.n_substeps, self.fin_force_z,
            self.block,
        )  # fmt: skip
        return self.fin_force_z.copy()

    def steady_inflow(self, thrust: np.ndarray, flow: float = 0.0) -> np.ndarray:
        """Each fin's induced inflow (m/s) when beating steadily with these mean thrusts (N) in a flow (m/s)
        (momentum theory, ``kernel.steady_inflow``): the fin drive's state of fins already beating."""
        return np.array([K.steady_inflow(float(t), flow, self.model.inflow_fin) for t in np.ravel(thrust)])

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
        current_accel: float = 0.0,
    ) -> np.ndarray:
        """The kernel's state derivative (12,) for vehicle ``index``, for reference solvers.

        ``freq`` are the fins' actual frequencies (Hz) and ``tbar`` their mean thrusts at rest in the
        water (N); without ``tbar``, the steady thrust of ``freq`` (the table times the thrust scale).
        ``current`` (3,) m/s NED; ``current_accel`` the water's own acceleration down, m/s^2.
        """
        freq = np.asarray(freq, dtype=np.float64).reshape(1, 2)
        if tbar is None:
            scale = self.envp[index, K.E_THRUST]
            tb = np.array([[scale * K.table_lookup(float(f), self.f_grid, self.t_grid) for f in freq[0]]])
        else:
            tb = np.asarray(tbar, dtype=np.float64).reshape(1, 2)
        return self._derivative_with(
            x, self.envp[index], self._lanes_of(index), t_off, phase, freq, tb, delta, current, current_accel
        )

    def _derivatives_of_lanes(self, x: np.ndarray, envp: np.ndarray, lanes: np.ndarray) -> np.ndarray:
        """The right-hand sides (k, 12) of k <= LANES vehicles at rest in still water, fins off, at states
        ``x`` (k, 12) with constants ``envp`` (k, N_ENVP) and M^-1 ``lanes`` (1, 36 LANES), in one block."""
        k = x.shape[0]
        S = self._rest_block(x, envp, lanes)
        rows = S.reshape(K.N_ROWS, K.LANES)
        rows[K.R_XS : K.R_XS + 12, :k] = rows[K.R_X : K.R_X + 12, :k]
        K.rhs_block(S, k, 0.0, self.tail, self.M_RB, self.M_A0, self.p)
        return rows[K.R_DX : K.R_DX + 12, :k].T.copy()

    def _rest_block(self, x: np.ndarray, envp: np.ndarray, lanes: np.ndarray) -> np.ndarray:
        """``kernel.load_block``'s block of k <= LANES vehicles at rest in still water, fins off (phases,
        frequencies and thrusts 0, neutral angles pi/2), written by numpy: the floating modes of the first
        reset need no compiled copy of load_block (0.4 s of first use; ``tests/test_batched_reset.py``
        checks that the two blocks are equal)."""
        k = x.shape[0]
        S = np.zeros(K.BLOCK_SIZE)
        rows = S.reshape(K.N_ROWS, K.LANES)
        rows[K.R_X : K.R_X + 12, :k] = x.T
        rows[K.R_IU : K.R_IU + 2, :k] = self.p[K.P_ST0] / (2.0 * self.p[K.P_STROKE]) / 1e-3  # a stopped fin's
        rows[K.R_CD : K.R_CD + 2, :k] = _REST_COS
        rows[K.R_SD : K.R_SD + 2, :k] = _REST_SIN
        rows[K.R_W, :k] = envp[:, K.E_W]
        rows[K.R_B, :k] = envp[:, K.E_B]
        rows[K.R_AS, :k] = envp[:, K.E_ADDED]
        rows[K.R_RAD : K.R_RAD + 6, :k] = envp[:, K.E_RADH : K.E_RADH + 6].T
        rows[K.R_MI : K.R_MI + 36, :k] = lanes.reshape(36, K.LANES)[:, :k]
        return S

    def _derivative_with(
        self, x: np.ndarray, envp: np.ndarray, lanes: np.ndarray, t_off: float = 0.0, phase: object = (0.0, 0.0),
        freq: object = (0.0, 0.0), tbar: object = (0.0, 0.0), delta: object = (0.5 * math.pi, 0.5 * math.pi),
        current: np.ndarray | None = None, current_accel: float = 0.0,
    ) -> np.ndarray:  # fmt: skip
        """The right-hand side (12,) of one vehicle given its constants ``envp`` and M^-1 ``lanes``."""
        vc = np.zeros((1, 4))
        if current is not None:
            vc[0, :3] = np.asarray(current, dtype=np.float64).reshape(3)
        vc[0, 3] = current_accel
        S = np.zeros(K.BLOCK_SIZE)
        K.load_block(
            S, 0, 1, np.asarray(x, dtype=np.float64).reshape(1, 12), np.asarray(phase, dtype=np.float64).reshape(1, 2),
            np.asarray(freq, dtype=np.float64).reshape(1, 2), np.asarray(tbar, dtype=np.float64).reshape(1, 2),
            np.asarray(delta, dtype=np.float64).reshape(1, 2), vc, np.asarray(envp).reshape(1, -1), lanes, self.p,
        )  # fmt: skip
        for i in range(12):
            S[(K.R_XS + i) * K.LANES] = S[(K.R_X + i) * K.LANES]
        K.rhs_block(S, 1, float(t_off), self.tail, self.M_RB, self.M_A0, self.p)
        return np.array([S[(K.R_DX + i) * K.LANES] for i in range(12)])
