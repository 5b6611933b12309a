"""The depth-control task, batch-first: N vehicles, their setpoints, currents, rewards.

Both ``BUVDepthEnv`` (N = 1) and ``BUVDepthVectorEnv`` (N) drive a :class:`DepthTask`,
so they share every line of task logic as well as the physics kernel. One control
step of all N vehicles is one call of the compiled :func:`task_step` (from
``PARALLEL_MIN_ENVS`` vehicles: one call per thread, each on a chunk of whole blocks).

Randomness: vehicle ``i`` draws everything (initial perturbation, random setpoints,
current, domain randomisation, sensor and current noise) from its own generator
``rngs[i]``, in a fixed order, so a vector env whose sub-env ``i`` is seeded with
``seed + i`` reproduces N single envs exactly. Per-step noise is drawn in blocks of
``NOISE_BLOCK`` rows of standard normals, refilled at reset and, inside the compiled step, when used
up (``buv_gym.envs.noise``: NumPy's values from the vehicle's own bit generator).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.simulator import MAX_FIN_FREQUENCY, Simulator, as_rows
from buv_gym.envs import missions, snapshot, threads
from buv_gym.envs import step as step_module
from buv_gym.envs.actions import check_action
from buv_gym.envs.boundary import KernelTable
from buv_gym.envs.config import (
    CURRENT_SPEED_BOUND,
    MAX_SETPOINTS,
    PHYSICS_SWITCHES,
    TaskConfig,
)
from buv_gym.envs.layout import (  # noqa: F401  (the layout's names, re-exported: the task's public constants)
    I_TERMS,
    INFO_KEYS,
    N_INFO,
    N_NOISE,
    NOISE_BLOCK,
    OBS_DIM,
    OBS_NAMES,
    REWARD_TERMS,
    T_TOTAL,
    TERMINATION_REASONS,
    dict_builder,
)
from buv_gym.envs.memory import SETPOINT_CAPACITY, check_memory
from buv_gym.envs.missions import MissionSpec
from buv_gym.envs.noise import Generators, uniform
from buv_gym.envs.reset_options import InitialState, ResetPlan, reset_plan
from buv_gym.envs.step import (  # noqa: F401  (re-exported: the kernel's constants and tables)
    _C,
    C_COMP,
    C_DNOISE,
    C_ESCALE,
    C_FMAX,
    C_HSCALE,
    C_IBAND,
    C_ILIM,
    C_INDEP,
    C_MAXDEPTH,
    C_MAXTRIM,
    C_MU,
    C_QSTEP,
    C_SIGMA,
    C_TNOISE,
    C_TPEN,
    C_VLAYER,
    C_VMAX,
    C_WEFF,
    C_WHOLD,
    C_WSMOOTH,
    C_WTRACK,
    DIVERGED_SPEED,
    KERNEL_CALL,
    KERNEL_RECORDS,
    N_CFG,
    TASK_CONSTANTS,
    observe_batch,
    task_step,
    vertical_profile,
    vertical_profile_slope,
)
from buv_gym.envs.threads import PARALLEL_MIN_ENVS, step_threads

# the action dtypes of the single env's short step (native byte order); any other takes check_action's path
_STEP_DTYPES = (np.dtype(np.float32), np.dtype(np.float64))
# the compiled record, its bound call, the views and the generated info builder: not pickled, rebuilt
_REBUILT_ON_UNPICKLING = ("kernel", "_single_step", "_single_args", "_single_tables", "_info_col", "_action_flat",
                          "_obs_row", "_info_builder")  # fmt: skip


class DepthTask:
    """N depth-control episodes on one :class:`Simulator`; all arrays are (N, ...)."""

    def __init__(self, cfg: TaskConfig, n: int, *, single: bool = False) -> None:
        """``single``: the task of one single env, whose actions have shape (act_dim,)."""
        self.cfg = cfg
        self.n = n
        self._single = single and n == 1
        if n > 1:
            check_memory(n)
        switches = {name: getattr(cfg, name) for name in PHYSICS_SWITCHES}
        self.sim = Simulator(
            cfg.vehicle, n=n, dt=cfg.dt, n_substeps=cfg.n_substeps, fin_ripple=cfg.fin_ripple, **switches
        )
        self._check_stability()
        self.sim.set_tail(cfg.tail_fin_frequency, cfg.tail_fin_angle)
        if self.sim.model.buoyancy <= self.sim.model.weight:
            raise ValueError(
                f"vehicle.buoyancy_margin must be > 0 N (the vehicle floats at the start of every episode), "
                f"got {cfg.vehicle.buoyancy_margin}"
            )
        self._bounds: tuple[float, float] | None = None
        self.act_dim = 2 if cfg.independent_fins else 1
        self.obs_low, self.obs_high = cfg.observation_bounds()
        self._low64 = self.obs_low.astype(np.float64)
        self._high64 = self.obs_high.astype(np.float64)
        self.packed = np.zeros(N_CFG)
        c = self.packed
        c[C_COMP] = 1.0 if cfg.trim_compensation else 0.0
        c[C_QSTEP] = math.radians(cfg.neutral_angle_step_deg)
        c[C_MU], c[C_SIGMA], c[C_VMAX] = cfg.current_gm_mu, cfg.current_gm_sigma, CURRENT_SPEED_BOUND
        c[C_DNOISE], c[C_TNOISE] = cfg.depth_noise_std, cfg.trim_noise_std
        c[C_WTRACK], c[C_WEFF], c[C_WSMOOTH] = cfg.w_track, cfg.w_effort, cfg.w_smooth
        c[C_ESCALE], c[C_TPEN] = cfg.depth_error_scale, cfg.termination_penalty
        c[C_MAXDEPTH], c[C_MAXTRIM] = cfg.max_depth, math.radians(cfg.max_trim_deg)
        c[C_ILIM], c[C_FMAX] = cfg.integral_limit, MAX_FIN_FREQUENCY
        c[C_INDEP] = 1.0 if cfg.independent_fins else 0.0
        c[C_VLAYER] = cfg.current_vertical_layer
        c[C_IBAND] = math.inf if cfg.integral_band is None else cfg.integral_band
        c[C_WHOLD], c[C_HSCALE] = cfg.w_hold, cfg.hold_error_scale

        self.t = np.zeros(n)
        self.freq = self.sim.freq  # the fins' actual frequencies (the simulator's fin drive state)
        self.f_cmd = np.zeros((n, 2))  # the commanded frequencies
        self.delta = np.full((n, 2), math.pi / 2)
        self.fin_z = np.zeros(n)
        self.sp_times = np.zeros((n, SETPOINT_CAPACITY))
        self.sp_depths = np.zeros((n, SETPOINT_CAPACITY))
        self.sp_count = np.ones(n, dtype=np.int64)
        self.sp_idx = np.zeros(n, dtype=np.int64)
        self.sp_mode = np.zeros(n, dtype=np.int64)
        self.integral = np.zeros(n)
        # current per vehicle: [speed, episode mean speed, cos dir, sin dir, vertical]
        self.cur = np.zeros((n, 5))
        self.cur[:, 2] = 1.0
        # quantity-major: each quantity's N values contiguous. Rows are padded so that their stride
        # is not a multiple of 4 KiB (18 rows at such a stride share cache sets: 6x slower writes)
        self._info_row = -(-n // 64) * 64 + 8
        if self._single:
            # the single env hands its info out as Python scalars, so two arrays alternate (the step
            # reads the last one while it writes the other); the vector env's are new every step
            # (views of padded rows, as the vector env's: one compiled step serves both)
            pair = (np.zeros((N_INFO, self._info_row))[:, :1], np.zeros((N_INFO, self._info_row))[:, :1])
            self._info_pair = pair
            self._info_col = (pair[0][:, 0], pair[1][:, 0])
            self._info_k = 1
            keys = (*INFO_KEYS, "nonfinite", "termination_code")
            self._info_keys = (*keys, "termination_reason") if cfg.info_strings else keys
            self._info_builder = dict_builder(self._info_keys)
            # the info's last values per termination code: (nonfinite, code[, reason])
            self._info_tails = tuple(
                (code == 3, code, reason) if cfg.info_strings else (code == 3, code)
                for code, reason in enumerate(TERMINATION_REASONS)
            )
        self.info = self._new_info()
        self.info[...] = 0.0
        self.vc = np.zeros((n, 4))
        self.noise = np.zeros((n, NOISE_BLOCK, N_NOISE))
        stds = (cfg.current_gm_sigma, cfg.depth_noise_std, cfg.trim_noise_std)
        # the sources drawn; the others' columns stay 0
        self._noise_cols = np.array([k for k, std in enumerate(stds) if std > 0.0], dtype=np.int64)
        self.noise_idx = np.zeros(n, dtype=np.int64)
        self.obs = np.zeros((n, OBS_DIM))
        self._obs_row = self.obs[0]  # vehicle 0's observation (the single env's)
        self.meas = np.zeros((n, 2))
        self.terms = np.zeros((n, len(REWARD_TERMS) + 1))  # the terms, then their sum
        self.term = np.zeros(n, dtype=np.int64)
        self._action = np.zeros((n, self.act_dim))  # float64 copy of the actions; the kernel clips
        self._action_flat = self._action.reshape(-1)
        self._act_shape = (self.act_dim,) if self._single else (n, self.act_dim)
        self._all_active = np.ones(n, dtype=np.bool_)
        self._blocks: list[np.ndarray] = [self.sim.block]  # zeroed scratch buffers, one per stepping thread
        # one generator per vehicle, with the table of their bit generators the compiled step draws from
        self.rngs = Generators(np.random.default_rng() for _ in range(n))
        self._default_plan = ResetPlan(
            cfg.schedule(), cfg.current_speed, cfg.current_direction, cfg.current_vertical_fixed,
            cfg.setpoint_interpolation, random_kind="mission" if cfg.scenario == "mission" else "random_steps",
        )  # fmt: skip
        self._bind_kernel_args()

    def __getstate__(self) -> dict[str, Any]:
        # the compiled record and the views are rebuilt on unpickling (a pickled view is a copy)
        state = self.__dict__.copy()
        for name in _REBUILT_ON_UNPICKLING:
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._action_flat = self._action.reshape(-1)
        if self._single:
            self._info_col = (self._info_pair[0][:, 0], self._info_pair[1][:, 0])
            self._info_builder = dict_builder(self._info_keys)
        self._obs_row = self.obs[0]
        self._bind_kernel_args()

    def _bind_kernel_args(self) -> None:
        """Bind the kernel's table (``boundary.KERNEL_RECORDS``) to this task's arrays: once, and again when
        an array is replaced (a longer setpoint trajectory)."""
        sim = self.sim
        sources = {
            "action": self._action, "state": sim.state, "phase": sim.phase, "freq": sim.freq, "lag": sim.lag,
            "tbar": sim.tbar, "f_cmd": self.f_cmd, "delta": self.delta, "cur": self.cur, "vc": self.vc, "t": self.t,
            "integral": self.integral, "meas": self.meas, "noise_idx": self.noise_idx, "sp_idx": self.sp_idx,
            "sp_times": self.sp_times, "sp_depths": self.sp_depths, "sp_count": self.sp_count, "sp_mode": self.sp_mode,
            "noise": self.noise, "envp": sim.envp, "M_lanes": sim.M_lanes, "rng": self.rngs.table,
            "noise_cols": self._noise_cols,
            "cfg": self.packed, "low": self._low64, "high": self._high64, "tail": sim.tail,
            "M_RB": sim.M_RB, "M_A0": sim.M_A0, "p": sim.p, "f_grid": sim.f_grid, "t_grid": sim.t_grid,
            "dt": float(sim.dt), "n_sub": int(sim.n_substeps),
            "obs": self.obs, "fin_z": self.fin_z, "terms": self.terms, "term": self.term,
            "active": self._all_active, "info": self.info, "info_prev": self.info, "block": self._blocks[0],
        }  # fmt: skip
        self.kernel = KernelTable(sources, rows=len(self._blocks))
        for r in range(1, len(self._blocks)):
            self.kernel.point("block", self._blocks[r], row=r)
        if self._single:
            # the single env's step: task_step's compiled overload called directly, on one table per info
            # array it writes (the two alternate), none of them replaced until the next bind
            pair = self._info_pair
            self._single_tables = tuple(KernelTable({**sources, "info": pair[k], "info_prev": pair[1 - k]})
                                        for k in (0, 1))  # fmt: skip
            self._single_args = tuple((0, 1, tab.row()) for tab in self._single_tables)
            self._single_step = step_module.compiled_entry(step_module.task_step, self._single_args[0])

    def _check_stability(self) -> None:
        """Refuse an RK4 substep too coarse for this vehicle's fastest mode (it would blow up)."""
        cfg = self.cfg
        scale = cfg.added_mass_scale_range[0] if cfg.added_mass_scale_range is not None else 1.0
        margin = cfg.buoyancy_margin_range[1] if cfg.buoyancy_margin_range is not None else None
        h_max = self.sim.model.max_stable_substep(scale, margin)
        h = cfg.dt / cfg.n_substeps
        if h > h_max:
            raise ValueError(
                f"dt / n_substeps = {h:.4g} s is too coarse for this vehicle (its fastest mode needs an RK4 substep "
                f"<= {h_max:.4g} s): raise n_substeps to at least {math.ceil(cfg.dt / h_max)} or change vehicle"
            )

    # -- reset ----------------------------------------------------------------------
    def reset_plan(self, options: Any = None) -> ResetPlan:
        """Check ``reset(options=...)`` and resolve it, changing nothing (a rejected reset is a no-op):
        :func:`buv_gym.envs.reset_options.reset_plan` against this task's configuration."""
        return reset_plan(self.cfg, self.setpoint_bounds, self._default_plan, options)

    @property
    def setpoint_bounds(self) -> tuple[float, float]:
        """The depths (m) a setpoint may take (:meth:`TaskConfig.setpoint_bounds`)."""
        if self._bounds is None:
            self._bounds = self.cfg.setpoint_bounds()
        return self._bounds

    def _ensure_setpoint_capacity(self, points: int) -> None:
        """Room for trajectories of ``points`` points per vehicle (the arrays grow, never shrink)."""
        cap = self.sp_times.shape[1]
        if points <= cap:
            return
        new_cap = max(points, min(2 * cap, MAX_SETPOINTS))
        check_memory(self.n, new_cap)
        for name in ("sp_times", "sp_depths"):
            old = getattr(self, name)
            arr = np.zeros((self.n, new_cap))
            arr[:, :cap] = old
            setattr(self, name, arr)
        self._bind_kernel_args()

    def reset_envs(
        self, idx: Sequence[int] | np.ndarray, plan: ResetPlan | None = None, *, new_info: bool = True
    ) -> None:
        """Start new episodes for vehicles ``idx`` (distinct) following ``plan`` (:meth:`reset_plan`;
        default: the config's), each vehicle drawing from its own generator.

        The info goes into a new array (the other vehicles' values copied) unless
        ``new_info=False``: an autoreset right after :meth:`step`, whose array is not handed out yet.
        """
        cfg = self.cfg
        if plan is None:
            plan = self._default_plan
        schedule = plan.schedule
        cur_speed_opt, cur_dir_opt = plan.current_speed, plan.current_direction
        idx = np.asarray(idx, dtype=np.int64)
        sim = self.sim
        n_random = max(1, math.ceil(cfg.episode_duration / cfg.step_interval - 1e-9))
        mission = None
        if schedule is None and plan.random_kind == "mission":
            mission = cfg.mission if cfg.mission is not None else MissionSpec()
            n_random = mission.max_points(cfg.episode_duration)
        self._ensure_setpoint_capacity(n_random if schedule is None else len(schedule))
        fixed = np.asarray(schedule, dtype=np.float64) if schedule is not None else None
        # first each vehicle's draws from its own generator, in their order (the noise block, its last
        # draw, comes in observe_batch); then the vehicles' parameters together; then their starts
        starts: list[tuple[np.ndarray, InitialState | None, float, float, float]] = []
        margins = np.zeros(len(idx)) if cfg.buoyancy_margin_range is not None else None
        thrusts, addeds = np.ones(len(idx)), np.ones(len(idx))
        for i, e in enumerate(idx):
            rng = self.rngs[e]
            start = plan.initial_state
            mode = 1 if plan.interpolation == "linear" else 0
            s = np.zeros(12)
            if mission is not None:
                # the mission first (its trajectory and start), then the perturbation as for every start
                drawn, how, sub = missions.draw(rng, mission, cfg.depth_range, cfg.episode_duration,
                                                self.setpoint_bounds)  # fmt: skip
                pts = drawn
                mode = 1 if how == "linear" else 0
                if start is None and sub is not None:
                    start = InitialState(sub.depth, sub.trim, (0.0, 0.0, sub.heave_speed, 0.0, 0.0, 0.0),
                                         (sub.fin_frequency, sub.fin_frequency))  # fmt: skip
            if start is not None:
                s[4] = start.trim
                s[6:12] = start.nu
            if cfg.init_noise > 0:
                w, th, q = rng.uniform(-1.0, 1.0, size=3) * cfg.init_noise
                s[8] += w
                s[4] += th
                s[10] += q
            if mission is None and fixed is None:
                lo, hi = cfg.depth_range
                depths = rng.uniform(lo, hi, size=n_random)
                pts = np.column_stack((np.arange(n_random) * cfg.step_interval, depths))
            elif mission is None and fixed is not None:
                pts = fixed
            m = pts.shape[0]
            self.sp_count[e] = m
            self.sp_idx[e] = 0
            self.sp_mode[e] = mode
            self.sp_times[e, :m] = pts[:, 0]
            self.sp_depths[e, :m] = pts[:, 1]
            self.sp_times[e, m:] = 0.0
            self.sp_depths[e, m:] = 0.0
            speed = uniform(rng, 0.0, CURRENT_SPEED_BOUND) if cur_speed_opt is None else cur_speed_opt
            direction = uniform(rng, -math.pi, math.pi) if cur_dir_opt is None else cur_dir_opt
            if plan.current_vertical_fixed is not None:
                vert = plan.current_vertical_fixed
            else:
                vert = uniform(rng, -cfg.current_vertical, cfg.current_vertical) if cfg.current_vertical > 0 else 0.0
            self.cur[e] = (speed, speed, math.cos(direction), math.sin(direction), vert)
            if margins is not None and cfg.buoyancy_margin_range is not None:
                margins[i] = uniform(rng, *cfg.buoyancy_margin_range)
            if cfg.thrust_scale_range is not None:
                thrusts[i] = uniform(rng, *cfg.thrust_scale_range)
            if cfg.added_mass_scale_range is not None:
                addeds[i] = uniform(rng, *cfg.added_mass_scale_range)
            starts.append((s, start, speed, direction, vert))  # (direction: in cur, its cosine and sine)
        sim.reset_vehicles(idx, margins, thrusts, addeds)
        # each vehicle starts at its own floating depth (its own weight and buoyancy), unless told
        states = np.array([s for s, *_ in starts]).reshape(-1, 12)
        for j, (e, (_, start, *_)) in enumerate(zip(idx, starts, strict=True)):
            given = start.depth if start is not None else None
            states[j, 2] = given if given is not None else sim.float_depth(int(e))
        rows = as_rows(idx)  # (a slice for consecutive vehicles: basic indexing, a fifth of the cost)
        sim.reset(states, index=rows)
        self.t[rows] = 0.0
        self.integral[rows] = 0.0
        self.f_cmd[rows] = 0.0  # the fins at rest (sim.reset stopped their drive)
        for j, (e, (_, start, *_)) in enumerate(zip(idx, starts, strict=True)):
            if start is not None and any(start.fin_frequency):
                # fins already beating at this frequency, their induced inflow built up
                f = np.asarray(start.fin_frequency)
                self.f_cmd[e] = f
                sim.freq[e] = f
                sim.tbar[e] = sim.envp[e, K.E_THRUST] * sim.model.side_thrust(f)
                sim.lag[e] = sim.steady_inflow(sim.tbar[e], float(np.linalg.norm(states[j, 6:9])))
        self.delta[rows] = math.pi / 2
        self.fin_z[rows] = 0.0
        # the current over the first period: the horizontal one, and the vertical one's share at the
        # start depth and the water's acceleration through the surface layer (vertical_profile and its
        # slope, as the step computes them)
        speeds, verts = np.array([c[2] for c in starts]), np.array([c[4] for c in starts])
        depth, layer = states[:, 2], cfg.current_vertical_layer
        if layer > 0.0:
            share = np.minimum(np.maximum(depth / layer, 0.0), 1.0)
            slope = np.where((depth > 0.0) & (depth < layer), 1.0 / layer, 0.0)
        else:
            share, slope = np.ones(len(idx)), np.zeros(len(idx))
        self.vc[rows, 0] = speeds * self.cur[rows, 2]
        self.vc[rows, 1] = speeds * self.cur[rows, 3]
        self.vc[rows, 2] = verts * share
        self.vc[rows, 3] = verts * share * verts * slope
        self.terms[rows] = 0.0
        self.term[rows] = 0
        if new_info:
            prev, self.info = self.info, self._new_info()
            if len(idx) < self.n:
                self.info[...] = prev
        observe_batch(
            idx, sim.state, self.t, self.sp_times, self.sp_depths, self.sp_count, self.sp_idx, self.sp_mode,
            self.integral, self.freq, self.f_cmd, self.sim.tbar, self.meas, self.noise, self.noise_idx, self.rngs.table,
            self._noise_cols, self.packed, self.obs, self._low64, self._high64, self.delta, self.fin_z, self.vc,
            self.terms, self.info,
        )  # fmt: skip

    # -- step -----------------------------------------------------------------------
    def check_action(self, action: Any) -> np.ndarray:
        """Validate an action batch; returns an (N, act_dim) float array (:func:`actions.check_action`)."""
        return check_action(action, self.n, self.act_dim, self._single)

    def step(self, action: np.ndarray, active: np.ndarray | None = None) -> None:
        """Advance the ``active`` vehicles (default all); ``action`` from :meth:`check_action`.

        Actions are clipped to [-1, 1]. Inactive vehicles are left untouched.
        """
        self._action[...] = action
        # a new info array every step: the arrays handed out for the last step stay as they were
        prev, self.info = self.info, self._new_info()
        n_threads = step_threads() if self.n >= PARALLEL_MIN_ENVS else 1
        if n_threads > len(self._blocks):
            self._blocks += [np.zeros(K.BLOCK_SIZE) for _ in range(n_threads - len(self._blocks))]
            self.kernel.grow(n_threads)
            for r in range(1, n_threads):
                self.kernel.point("block", self._blocks[r], row=r)
        self.bind_call(self._all_active if active is None else active, prev)
        if n_threads > 1:
            threads.pool().run(self.n, [self.kernel.row(r) for r in range(n_threads)])
        else:
            threads.step_chunk(0, self.n, self.kernel.row(0))

    def step_single(self, action: Any) -> None:
        """The single env's step: :meth:`check_action` and :meth:`step` of its one vehicle, the common
        action (a float32 or float64 array of shape (act_dim,)) on a short path that allocates nothing:
        its values written into the bound action buffer, the two info arrays swapped, the compiled step
        called once. Any other action takes :meth:`check_action`'s path (the same checks and messages)."""
        if type(action) is np.ndarray and action.shape == self._act_shape and action.dtype in _STEP_DTYPES:
            vals = action.tolist()
            if math.isfinite(sum(vals)):  # every value finite (else check_action's path says which is not)
                flat = self._action_flat
                for j, v in enumerate(vals):
                    flat[j] = v
                k = self._info_k = 1 - self._info_k  # write the other of the two info arrays
                self.info = self._info_pair[k]
                self._single_step(*self._single_args[k])
                return
        self.step(self.check_action(action))

    def info_single(self) -> dict[str, Any]:
        """The single env's ``info``: :meth:`info_dict` of vehicle 0, built from the cached column of this
        step's info array."""
        vals = self._info_col[self._info_k].tolist()
        vals += self._info_tails[self.term.item(0)]
        return self._info_builder(vals)

    def single_result(self) -> tuple[np.ndarray, float, bool, dict[str, Any]]:
        """The single env's step result after :meth:`step_single`: the observation (float32), the
        reward, whether the episode terminated, and :meth:`info_single`."""
        obs = self._obs_row.astype(np.float32)
        return obs, self.terms.item(0, T_TOTAL), self.term.item(0) != 0, self.info_single()

    def bind_call(self, active: np.ndarray, info_prev: np.ndarray) -> None:
        """Point the kernel's per-call fields at ``active``, this step's info array and ``info_prev``."""
        kernel = self.kernel
        if kernel.array("active") is not active:
            kernel.rebind("active", active)
        kernel.rebind("info", self.info)
        kernel.rebind("info_prev", info_prev)

    def _new_info(self) -> np.ndarray:
        """An (N_INFO, N) array, quantity-major. Rows are padded so that their stride is not a
        multiple of 4 KiB (18 rows at such a stride share cache sets: 6x slower writes)."""
        if self._single:  # the other of the two
            self._info_k = 1 - self._info_k
            return self._info_pair[self._info_k]
        return np.empty((N_INFO, self._info_row))[:, : self.n]

    def info_arrays(self) -> dict[str, np.ndarray]:
        """Physical quantities for analysis (N,) each, keyed as INFO_KEYS; SI units, angles in rad.

        Views of this step's info array, which no later step writes to.
        """
        out = dict(zip(INFO_KEYS, self.info, strict=True))
        out["nonfinite"] = self.term == 3
        out["termination_code"] = self.term.copy()
        return out

    def info_dict(self, e: int) -> dict[str, Any]:
        """Vehicle ``e``'s info as Python scalars (the single env's ``info``)."""
        out: dict[str, Any] = dict(zip(INFO_KEYS, self.info[:, e].tolist(), strict=True))
        code = int(self.term[e])
        out["nonfinite"] = code == 3
        out["termination_code"] = code
        if self.cfg.info_strings:
            out["termination_reason"] = TERMINATION_REASONS[code]
        return out

    # -- batch state save / restore (buv_gym.envs.snapshot) ------------------------------
    def get_state(self) -> dict[str, Any]:
        """A copy of every vehicle's physical and task state: the vehicle state, the fin drive, the
        per-vehicle parameters (domain randomisation, M^-1, radiation constants), the current, the
        setpoint trajectory and its cursor, the sensors' noise blocks and each vehicle's random
        generator, the last observation, reward terms and info, and the task's configuration.
        :meth:`set_state` puts it back; stepping on from it gives bit-identical results."""
        return snapshot.take(self)

    def set_state(
        self, snap: Mapping[str, Any], dst: Sequence[int] | np.ndarray | None = None,
        src: Sequence[int] | np.ndarray | None = None,
    ) -> None:  # fmt: skip
        """Put vehicles ``src`` of ``snap`` (:meth:`get_state` of a task of the same configuration)
        into this task's vehicles ``dst`` (default: all). ``src`` defaults to the same indices, or to
        vehicle 0 for every ``dst`` when the snapshot holds one vehicle (a planner copying one vehicle
        into many). The whole snapshot is checked first (``snapshot.check``): a refused one raises
        ValueError naming the key (TypeError if it is not a mapping) and changes nothing; one of an env
        with other settings is refused with the settings that differ."""
        dst_i, src_i = snapshot.check(self, snap, dst, src)
        snapshot.restore(self, snap, dst_i, src_i)
