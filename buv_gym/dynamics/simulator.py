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
from buv_gym.dynamics.params import VehicleModel, VehicleParams

CONTROL_DT = 1.0 / 18.0  # s, the paper's control period
DEFAULT_SUBSTEPS = 2
NEUTRAL_ANGLE_STEP = math.radians(2.0)  # the motor controller's quantisation
MAX_FIN_FREQUENCY = 3.0  # Hz


def pack_constants(model: VehicleModel, fin_ripple: bool = True, free_surface: bool = True) -> np.ndarray:
    """The packed constant vector ``p`` the kernel reads (layout: ``kernel.P_*``)."""
    p = np.zeros(K.N_CONST)
    p[K.P_RHO] = model.params.rho
    p[K.P_HULL_R] = model.hull_radius
    p[K.P_DLIN : K.P_DLIN + 6] = model.d_lin
    p[K.P_DQUAD : K.P_DQUAD + 6] = model.d_quad
    p[K.P_RB : K.P_RB + 3] = model.r_b
    p[K.P_RG : K.P_RG + 3] = model.r_g
    p[K.P_FIN_L : K.P_FIN_L + 3] = model.r_fin_left
    p[K.P_FIN_R : K.P_FIN_R + 3] = model.r_fin_right
    p[K.P_TAIL : K.P_TAIL + 3] = model.r_tail
    p[K.P_FIN_AREA] = model.params.fin_area
    p[K.P_FIN_CD] = model.params.fin_plate_cd
    p[K.P_RIPPLE] = 1.0 if fin_ripple else 0.0
    p[K.P_SURFACE] = 1.0 if free_surface else 0.0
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

    Attributes: ``state`` (N, 12) = [eta, nu] in m, rad, m/s, rad/s; ``phase`` (N, 2)
    side-fin phases (rad); ``envp`` (N, 4) per-vehicle [W N, B N, thrust scale,
    added-mass scale]; ``M_lanes`` the per-vehicle inverse mass matrix in the kernel's
    block layout (``M_inv`` gives it as (N, 6, 6) matrices). A vehicle's added mass is the
    nominal ``M_A0`` times its scale (domain randomisation).
    """

    def __init__(
        self,
        params: VehicleParams | None = None,
        n: int = 1,
        dt: float = CONTROL_DT,
        n_substeps: int = DEFAULT_SUBSTEPS,
        fin_ripple: bool = True,
        free_surface: bool = True,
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
        self.p = pack_constants(self.model, fin_ripple, free_surface)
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

        ``freq`` (N, 2) side-fin frequencies in Hz, clipped to 0..3 Hz; ``delta``
        (N, 2) neutral angles in rad (default: trim-compensated); ``current``
        (N, 3) NED current in m/s (default none). Returns the side fins' body-axis Z
        force (N,) at the end of the period.
        """
        freq = np.clip(_finite_array("freq", freq, (self.n, 2)), 0.0, MAX_FIN_FREQUENCY)
        if delta is None:
            delta = np.repeat(self.neutral_angle()[:, None], 2, axis=1)
        delta = np.ascontiguousarray(_finite_array("delta", delta, (self.n, 2), broadcast=True))
        if current is None:
            current = np.zeros((self.n, 3))
        current = np.ascontiguousarray(_finite_array("current", current, (self.n, 3), broadcast=True))
        K.step_batch(
            self._all, self.state, self.phase, np.ascontiguousarray(freq), delta, self.tail, current, self.envp,
            self.M_RB, self.M_A0, self.M_lanes, self.p, self.f_grid, self.t_grid, self.dt, self.n_substeps,
            self.fin_force_z, 0, self.n, self.block,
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
    ) -> np.ndarray:
        """The kernel's state derivative (12,) for vehicle ``index``, for reference solvers."""
        freq = np.asarray(freq, dtype=np.float64).reshape(1, 2)
        delta = np.asarray(delta, dtype=np.float64).reshape(1, 2)
        S = np.zeros(K.BLOCK_SIZE)
        K.load_block(
            S, 0, 1, np.asarray(x, dtype=np.float64).reshape(1, 12), np.asarray(phase, dtype=np.float64).reshape(1, 2),
            freq, delta, np.zeros((1, 3)) if current is None else np.asarray(current, dtype=np.float64).reshape(1, 3),
            self.envp[index : index + 1], self._lanes_of(index), self.f_grid, self.t_grid,
        )  # fmt: skip
        for i in range(12):
            S[(K.R_XS + i) * K.LANES] = S[(K.R_X + i) * K.LANES]
        K.rhs_block(S, 1, float(t_off), self.tail, self.M_RB, self.M_A0, self.p)
        return np.array([S[(K.R_DX + i) * K.LANES] for i in range(12)])
