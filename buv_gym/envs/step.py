"""The compiled control step of the depth task: commands, fin drive, physics, sensing, reward.

:func:`task_step` advances vehicles lo..hi-1 of a :class:`buv_gym.envs.task.DepthTask` by one control
period. Its boundary is one record, bound once per task (:func:`bind`), whose fields are five named
records of the task's own arrays (``KERNEL_RECORDS``: the vehicles' state, their setpoint schedule,
the per-vehicle constants drawn at reset, the constants they share, and the step's outputs), beside
the per-call arguments (``KERNEL_CALL``: the vehicle range, the active mask, this step's and the last
step's info arrays, a scratch block). The records hold references to the arrays, not copies: the task
writes its arrays in place and the kernel sees them; a task that replaces an array (a longer setpoint
trajectory) binds again.

Why records: numba types and unboxes every argument at each call. 43 positional arrays cost 3.4-5 us
of dispatch per call, more than the single vehicle's physics; one record of records costs 1.3-2.5 us
(``buv-gym bench``'s "dispatch" row; ``python scripts/dispatch_forms.py`` measures the forms side by
side). Five records passed side by side cost about as much as the 43 arrays (each record's type is
looked up in Python), hence the one record around them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, typeof
from numba.core import types
from numba.experimental import structref

from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.fossen import sincos
from buv_gym.envs.layout import I_TERMS, N_INFO, T_TOTAL

# m/s or rad/s: a body velocity beyond this is a diverged integration ("nonfinite_state"); the
# vehicle's real speeds are below 3 m/s and 3 rad/s (the observation's bounds)
DIVERGED_SPEED = 100.0

# The task's packed constant vector ``cfg`` (written once by DepthTask), one (name, width, unit) table.
TASK_CONSTANTS: tuple[tuple[str, int, str], ...] = (
    ("trim_compensation", 1, "-, 1: neutral angle follows the trim"),
    ("neutral_angle_step", 1, "rad, the quantiser's step (0: continuous)"),
    ("current_gm_mu", 1, "1/s"),
    ("current_gm_sigma", 1, "m/s^1.5"),
    ("current_speed_bound", 1, "m/s"),
    ("depth_noise_std", 1, "m"),
    ("trim_noise_std", 1, "rad"),
    ("w_track", 1, "-"),
    ("w_effort", 1, "-"),
    ("w_smooth", 1, "-"),
    ("depth_error_scale", 1, "m"),
    ("termination_penalty", 1, "-"),
    ("max_depth", 1, "m"),
    ("max_trim", 1, "rad"),
    ("integral_limit", 1, "m s"),
    ("max_fin_frequency", 1, "Hz"),
    ("independent_fins", 1, "-, 1: two actions"),
    ("current_vertical_layer", 1, "m"),
    ("integral_band", 1, "m, the error integral accumulates while |error| <= this (inf: always)"),
    ("w_hold", 1, "-"),
    ("hold_error_scale", 1, "m"),
)
_C, N_CFG = K.layout(TASK_CONSTANTS)
C_COMP, C_QSTEP = _C["trim_compensation"], _C["neutral_angle_step"]
C_MU, C_SIGMA = _C["current_gm_mu"], _C["current_gm_sigma"]
C_VMAX, C_DNOISE, C_TNOISE = _C["current_speed_bound"], _C["depth_noise_std"], _C["trim_noise_std"]
C_WTRACK, C_WEFF, C_WSMOOTH = _C["w_track"], _C["w_effort"], _C["w_smooth"]
C_ESCALE, C_TPEN, C_MAXDEPTH, C_MAXTRIM = (
    _C["depth_error_scale"], _C["termination_penalty"], _C["max_depth"], _C["max_trim"]
)  # fmt: skip
C_ILIM, C_FMAX, C_INDEP, C_VLAYER = (
    _C["integral_limit"], _C["max_fin_frequency"], _C["independent_fins"], _C["current_vertical_layer"]
)  # fmt: skip
C_IBAND, C_WHOLD, C_HSCALE = _C["integral_band"], _C["w_hold"], _C["hold_error_scale"]


@njit(cache=True, inline="always")
def _setpoint(
    e: int, t: float, times: np.ndarray, depths: np.ndarray, count: np.ndarray, cursor: np.ndarray, mode: np.ndarray
) -> float:
    """Vehicle ``e``'s setpoint at time ``t``: its trajectory's point at or before ``t`` ("step", mode 0)
    or the line to the next point ("linear", mode 1; held after the last point).

    ``cursor[e]`` is the index of the last point reached; time only grows within an episode, so it
    moves forward a point at a time: O(1) per step whatever the trajectory's length.
    """
    i = cursor[e]
    n = count[e]
    while i + 1 < n and t + 1e-9 >= times[e, i + 1]:
        i += 1
    cursor[e] = i
    if mode[e] == 1 and i + 1 < n:
        t0 = times[e, i]
        frac = min(max((t - t0) / (times[e, i + 1] - t0), 0.0), 1.0)
        return depths[e, i] + frac * (depths[e, i + 1] - depths[e, i])
    return depths[e, i]


@njit(cache=True, inline="always")
def _observe(
    e: int,
    state: np.ndarray,
    sp: float,
    integral: np.ndarray,
    freq: np.ndarray,
    meas: np.ndarray,
    obs: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
) -> None:
    x = state[e]
    # depth rate in NED: third row of R times the body velocity
    sphi, cphi = sincos(x[3])
    sth, cth = sincos(x[4])
    zdot = -sth * x[6] + cth * sphi * x[7] + cth * cphi * x[8]
    vals = (
        meas[e, 0],
        sp - meas[e, 0],
        sp,
        zdot,
        meas[e, 1],
        x[10],
        x[6],
        freq[e, 0],
        freq[e, 1],
        integral[e],
    )
    for i in range(10):
        v = vals[i]
        obs[e, i] = min(max(v, low[i]), high[i])


@njit(cache=True)
def observe_batch(
    idx: np.ndarray,
    state: np.ndarray,
    t: np.ndarray,
    sp_times: np.ndarray,
    sp_depths: np.ndarray,
    sp_count: np.ndarray,
    sp_idx: np.ndarray,
    sp_mode: np.ndarray,
    integral: np.ndarray,
    freq: np.ndarray,
    f_cmd: np.ndarray,
    tbar: np.ndarray,
    meas: np.ndarray,
    noise: np.ndarray,
    noise_idx: np.ndarray,
    cfg: np.ndarray,
    obs: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    delta: np.ndarray,
    fin_z: np.ndarray,
    vc: np.ndarray,
    terms: np.ndarray,
    info: np.ndarray,
) -> None:
    """Observation and info of the (just reset) vehicles ``idx``; draws one row of sensor noise."""
    for e in idx:
        row = noise[e, noise_idx[e]]
        noise_idx[e] += 1
        meas[e, 0] = state[e, 2] + cfg[C_DNOISE] * row[1]
        meas[e, 1] = state[e, 4] + cfg[C_TNOISE] * row[2]
        sp = _setpoint(e, t[e], sp_times, sp_depths, sp_count, sp_idx, sp_mode)
        _observe(e, state, sp, integral, freq, meas, obs, low, high)
        _fill_info(e, info, state, t, obs, freq, f_cmd, tbar, delta, fin_z, vc, terms)


@njit(cache=True, inline="always")
def _fill_info(e, info, state, t, obs, freq, f_cmd, tbar, delta, fin_z, vc, terms):
    """Row ``e`` of the info array, in the order of INFO_KEYS."""
    x = state[e]
    info[0, e] = t[e]
    info[1, e] = x[2]
    info[2, e] = obs[e, 2]
    info[3, e] = obs[e, 2] - x[2]
    info[4, e] = x[4]
    info[5, e] = freq[e, 0]
    info[6, e] = freq[e, 1]
    info[7, e] = f_cmd[e, 0]
    info[8, e] = f_cmd[e, 1]
    info[9, e] = delta[e, 0]
    info[10, e] = fin_z[e]
    info[11, e] = tbar[e, 0] + tbar[e, 1]
    info[12, e] = vc[e, 0]
    info[13, e] = vc[e, 1]
    info[14, e] = vc[e, 2]
    info[15, e] = x[0]
    info[16, e] = x[1]
    for k in range(4):
        info[I_TERMS + k, e] = terms[e, k]


@njit(cache=True, inline="always")
def vertical_profile(depth: float, layer: float) -> float:
    """Share (0..1) of the deep vertical current at ``depth`` (m): 0 at the surface, rising linearly
    to 1 at ``layer`` m and 1 below (the water cannot flow through the free surface)."""
    if layer <= 0.0:
        return 1.0
    return min(max(depth / layer, 0.0), 1.0)


@njit(cache=True, inline="always")
def vertical_profile_slope(depth: float, layer: float) -> float:
    """d(share)/d(depth) (1/m) of :func:`vertical_profile`: 1 / layer inside the surface layer, else 0."""
    if layer <= 0.0 or depth <= 0.0 or depth >= layer:
        return 0.0
    return 1.0 / layer


@njit(cache=True, inline="always")
def _actuate(e, action, state, f_cmd, delta, cur, vc, cfg, terms):
    """Vehicle ``e``'s commands for this step: fin frequencies, neutral angle, current; smoothness term."""
    fmax = cfg[C_FMAX]
    # action clipped to [-1, 1] -> 0..fmax Hz; the neutral angle follows the trim
    f0 = 0.5 * (min(max(action[e, 0], -1.0), 1.0) + 1.0) * fmax
    f1 = 0.5 * (min(max(action[e, 1], -1.0), 1.0) + 1.0) * fmax if cfg[C_INDEP] != 0.0 else f0
    df0 = abs(f0 - f_cmd[e, 0])
    df1 = abs(f1 - f_cmd[e, 1])
    f_cmd[e, 0] = f0
    f_cmd[e, 1] = f1
    d = K.trim_compensated_angle(state[e, 4], cfg[C_COMP] != 0.0, cfg[C_QSTEP])
    delta[e, 0] = d
    delta[e, 1] = d
    V = cur[e, 0]
    vc[e, 0] = V * cur[e, 2]
    vc[e, 1] = V * cur[e, 3]
    w_deep = cur[e, 4]
    z = state[e, 2]
    w_c = w_deep * vertical_profile(z, cfg[C_VLAYER])
    vc[e, 2] = w_c
    # the water's own acceleration down as it rises or sinks through the profile, w dw/dz (m/s^2)
    vc[e, 3] = w_c * w_deep * vertical_profile_slope(z, cfg[C_VLAYER])
    terms[e, 2] = -cfg[C_WSMOOTH] * 0.5 * (df0 + df1) / fmax


@njit(cache=True, error_model="numpy")
def _sense_range(lo, hi, active, state, freq, f_cmd, tbar, delta, fin_z, t, sp_times, sp_depths, sp_count, sp_idx,
                 sp_mode, integral, cur, vc, noise, noise_idx, cfg, obs, low, high, meas, terms, term, info, info_prev,
                 dt):  # fmt: skip
    """After the physics: current update, sensors, observation, reward and episode end of the
    active vehicles lo..hi-1.

    ``cur`` holds per vehicle [speed, episode mean, cos dir, sin dir, vertical] (m/s).
    ``info`` is a new array every step; a vehicle that does not step (inactive) or ends on a
    non-finite state keeps its values from ``info_prev``.
    """
    fmax = cfg[C_FMAX]
    for e in range(lo, hi):
        if not active[e]:
            for k in range(N_INFO):
                info[k, e] = info_prev[k, e]
            continue
        t[e] += dt
        row = noise[e, noise_idx[e]]
        noise_idx[e] += 1
        # first-order Gauss-Markov current speed around its episode mean, bounded; a mean of 0 is
        # still water (no fluctuation either: the walk clipped at 0 would drift to a few cm/s)
        if cur[e, 1] > 0.0:
            V = cur[e, 0]
            V = V - dt * cfg[C_MU] * (V - cur[e, 1]) + cfg[C_SIGMA] * math.sqrt(dt) * row[0]
            cur[e, 0] = min(max(V, 0.0), cfg[C_VMAX])
        # effort: the fins' actual frequencies over the period
        terms[e, 1] = -cfg[C_WEFF] * 0.5 * ((freq[e, 0] / fmax) ** 2 + (freq[e, 1] / fmax) ** 2)
        m0 = state[e, 2] + cfg[C_DNOISE] * row[1]
        m1 = state[e, 4] + cfg[C_TNOISE] * row[2]
        finite = math.isfinite(m0) and math.isfinite(m1)
        for i in range(12):
            if not math.isfinite(state[e, i]):
                finite = False
        # a diverging integration ends the episode before its numbers overflow
        for i in range(6, 12):
            if abs(state[e, i]) > DIVERGED_SPEED:
                finite = False
        if finite:
            meas[e, 0] = m0
            meas[e, 1] = m1
            sp = _setpoint(e, t[e], sp_times, sp_depths, sp_count, sp_idx, sp_mode)
            err_meas = sp - meas[e, 0]
            lim = cfg[C_ILIM]
            if abs(err_meas) <= cfg[C_IBAND]:  # conditional integration: not while far from the setpoint
                integral[e] = min(max(integral[e] + err_meas * dt, -lim), lim)
            _observe(e, state, sp, integral, freq, meas, obs, low, high)
            err = abs(sp - state[e, 2])
            scale = cfg[C_ESCALE]
            terms[e, 0] = cfg[C_WTRACK] * (1.0 - min(err, scale) / scale)
            if cfg[C_WHOLD] > 0.0:  # a sharp peak at zero error: values centimetres near the setpoint
                terms[e, 0] += cfg[C_WHOLD] * math.exp(-err / cfg[C_HSCALE])
            if state[e, 2] > cfg[C_MAXDEPTH]:
                term[e] = 1
            elif abs(state[e, 4]) > cfg[C_MAXTRIM]:
                term[e] = 2
            else:
                term[e] = 0
            terms[e, 3] = -cfg[C_TPEN] if term[e] != 0 else 0.0
        else:
            # keep the last finite observation and info; the episode ends here
            term[e] = 3
            terms[e, 0] = 0.0
            terms[e, 3] = -cfg[C_TPEN]
        terms[e, T_TOTAL] = ((terms[e, 0] + terms[e, 1]) + terms[e, 2]) + terms[e, 3]
        if finite:
            _fill_info(e, info, state, t, obs, freq, f_cmd, tbar, delta, fin_z, vc, terms)
        else:
            for k in range(N_INFO):
                info[k, e] = info_prev[k, e]
            info[0, e] = t[e]
            for k in range(4):
                info[I_TERMS + k, e] = terms[e, k]


# --- the kernel's boundary ----------------------------------------------------------------------
# (name, shape, unit, writer) per field; each record's fields in the order its constructor takes them.
KERNEL_RECORDS: dict[str, tuple[tuple[str, str, str, str], ...]] = {
    # changed by every step
    "state": (
        ("action", "(N, act_dim)", "-1..1, this step's commands (written by the caller)", "caller"),
        ("state", "(N, 12)", "eta, nu: m, rad, m/s, rad/s", "physics"),
        ("phase", "(N, 2)", "rad, fin phases", "physics"),
        ("freq", "(N, 2)", "Hz, the fins' actual frequencies (observed)", "fin drive"),
        ("lag", "(N, 2)", "m/s, each fin's induced inflow (its thrust's build-up)", "fin drive"),
        ("tbar", "(N, 2)", "N, mean thrust at rest in the water over the period", "fin drive"),
        ("f_cmd", "(N, 2)", "Hz, commanded frequencies", "actuation"),
        ("delta", "(N, 2)", "rad, neutral angles", "actuation"),
        ("cur", "(N, 5)", "m/s: speed, episode mean, cos dir, sin dir, vertical", "sensing (Gauss-Markov)"),
        ("vc", "(N, 4)", "m/s, current in NED over the period; m/s^2, the water's acceleration down", "actuation"),
        ("t", "(N,)", "s, episode time", "sensing"),
        ("integral", "(N,)", "m s, depth-error integral", "sensing"),
        ("meas", "(N, 2)", "m, rad: measured depth and trim", "sensing"),
        ("noise_idx", "(N,)", "next row of the noise block", "sensing"),
        ("sp_idx", "(N,)", "the setpoint trajectory's last point reached", "sensing"),
    ),
    # the setpoint trajectory, per episode (capacity: the longest in use, grown on demand)
    "schedule": (
        ("sp_times", "(N, capacity)", "s", "reset"),
        ("sp_depths", "(N, capacity)", "m", "reset"),
        ("sp_count", "(N,)", "points in use", "reset"),
        ("sp_mode", "(N,)", "0: step, 1: linear interpolation", "reset"),
    ),
    # per-vehicle constants drawn at reset
    "vehicle": (
        ("noise", "(N, NOISE_BLOCK, N_NOISE)", "standard normals", "reset, refills"),
        ("envp", "(N, N_ENVP)", "kernel.VEHICLE_CONSTANTS", "reset"),
        ("M_lanes", "(ceil(N / LANES), 36 LANES)", "M^-1 in block layout", "reset"),
    ),
    # shared constants
    "shared": (
        ("cfg", "(N_CFG,)", "TASK_CONSTANTS", "init"),
        ("low", "(OBS_DIM,)", "observation bounds", "init"),
        ("high", "(OBS_DIM,)", "observation bounds", "init"),
        ("tail", "(3,)", "N, -, -: tail thrust, cos beta, sin beta", "init"),
        ("M_RB", "(6, 6)", "rigid-body mass matrix", "init"),
        ("M_A0", "(6, 6)", "nominal added-mass matrix", "init"),
        ("p", "(N_CONST,)", "kernel.CONSTANTS", "init"),
        ("f_grid", "(n,)", "Hz, side-fin thrust table", "init"),
        ("t_grid", "(n,)", "N, side-fin thrust table", "init"),
        ("dt", "scalar", "s, control period", "init"),
        ("n_sub", "scalar", "RK4 substeps per period", "init"),
    ),
    # the step's outputs
    "outputs": (
        ("obs", "(N, OBS_DIM)", "OBS_NAMES", "sensing"),
        ("fin_z", "(N,)", "N, side fins' thrust Z force", "physics"),
        ("terms", "(N, 5)", "REWARD_TERMS and their sum", "actuation, sensing"),
        ("term", "(N,)", "TERMINATION_REASONS index", "sensing"),
    ),
}
# task_step's arguments, in order: the per-call ones around the bound record
KERNEL_CALL: tuple[tuple[str, str, str], ...] = (
    ("lo", "int", "first vehicle of the chunk"),
    ("hi", "int", "one past its last vehicle"),
    ("active", "(N,) bool", "the vehicles that step"),
    ("kernel", "KernelRecord", "the task's arrays (KERNEL_RECORDS), bound once"),
    ("info", "(N_INFO, N)", "INFO_KEYS: this step's array (written)"),
    ("info_prev", "(N_INFO, N)", "the last step's info (read: inactive and non-finite vehicles keep it)"),
    ("block", "(kernel.BLOCK_SIZE,)", "zero-initialised scratch buffer, one per thread"),
)


class _Record(types.StructRef):
    """A numba record of arrays and scalars, typed by what it is built with (literals widened)."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(t)) for name, t in fields)


@structref.register
class StateRecordType(_Record):
    pass


@structref.register
class ScheduleRecordType(_Record):
    pass


@structref.register
class VehicleRecordType(_Record):
    pass


@structref.register
class SharedRecordType(_Record):
    pass


@structref.register
class OutputsRecordType(_Record):
    pass


@structref.register
class KernelRecordType(_Record):
    pass


class StateRecord(structref.StructRefProxy):
    """The vehicles' state (``KERNEL_RECORDS["state"]``)."""


class ScheduleRecord(structref.StructRefProxy):
    """The setpoint trajectories (``KERNEL_RECORDS["schedule"]``)."""


class VehicleRecord(structref.StructRefProxy):
    """Per-vehicle constants drawn at reset (``KERNEL_RECORDS["vehicle"]``)."""


class SharedRecord(structref.StructRefProxy):
    """Constants all vehicles share (``KERNEL_RECORDS["shared"]``)."""


class OutputsRecord(structref.StructRefProxy):
    """The step's outputs (``KERNEL_RECORDS["outputs"]``)."""


class KernelRecord(structref.StructRefProxy):
    """The five records, the one argument of :func:`task_step` bound per task."""


def _names(group: str) -> tuple[str, ...]:
    return tuple(name for name, *_ in KERNEL_RECORDS[group])


structref.define_proxy(StateRecord, StateRecordType, _names("state"))
structref.define_proxy(ScheduleRecord, ScheduleRecordType, _names("schedule"))
structref.define_proxy(VehicleRecord, VehicleRecordType, _names("vehicle"))
structref.define_proxy(SharedRecord, SharedRecordType, _names("shared"))
structref.define_proxy(OutputsRecord, OutputsRecordType, _names("outputs"))
structref.define_proxy(KernelRecord, KernelRecordType, tuple(KERNEL_RECORDS))


# the constructors, compiled once and cached (a proxy class's own constructor compiles in every process)
@njit(cache=True)
def _new_state(action, state, phase, freq, lag, tbar, f_cmd, delta, cur, vc, t, integral, meas, noise_idx, sp_idx):
    return StateRecord(action, state, phase, freq, lag, tbar, f_cmd, delta, cur, vc, t, integral, meas, noise_idx,
                       sp_idx)  # fmt: skip


@njit(cache=True)
def _new_schedule(sp_times, sp_depths, sp_count, sp_mode):
    return ScheduleRecord(sp_times, sp_depths, sp_count, sp_mode)


@njit(cache=True)
def _new_vehicle(noise, envp, M_lanes):
    return VehicleRecord(noise, envp, M_lanes)


@njit(cache=True)
def _new_shared(cfg, low, high, tail, M_RB, M_A0, p, f_grid, t_grid, dt, n_sub):
    return SharedRecord(cfg, low, high, tail, M_RB, M_A0, p, f_grid, t_grid, dt, n_sub)


@njit(cache=True)
def _new_outputs(obs, fin_z, terms, term):
    return OutputsRecord(obs, fin_z, terms, term)


@njit(cache=True)
def _new_kernel(state, schedule, vehicle, shared, outputs):
    return KernelRecord(state, schedule, vehicle, shared, outputs)


_CONSTRUCTORS: dict[str, Any] = {"state": _new_state, "schedule": _new_schedule, "vehicle": _new_vehicle,
                                  "shared": _new_shared, "outputs": _new_outputs}  # fmt: skip


def bind(sources: dict[str, object]) -> KernelRecord:
    """The kernel record of a task's arrays, ``sources`` keyed by the fields' names of KERNEL_RECORDS
    (every field given, no other: a KeyError or ValueError names the difference)."""
    fields = [name for group in KERNEL_RECORDS for name in _names(group)]
    missing = sorted(set(fields) - set(sources))
    extra = sorted(set(sources) - set(fields))
    if missing or extra:
        raise ValueError(f"kernel record: missing fields {missing}, unknown fields {extra}")
    records = [_CONSTRUCTORS[group](*(sources[name] for name in _names(group))) for group in KERNEL_RECORDS]
    return _new_kernel(*records)


def compiled_entry(dispatcher: Any, args: tuple[Any, ...]) -> Any:
    """The compiled overload of the numba ``dispatcher`` for the types of ``args``, as a callable that
    skips the dispatcher's type resolution on each call (about 1.5 us for ``task_step``'s record).

    Safe only for arguments of exactly these types: the caller binds it to fixed arrays and records
    (the single env's step), and binds it again whenever one of them is replaced."""
    sig = tuple(typeof(a) for a in args)
    result = dispatcher.overloads.get(sig)
    if result is None:
        dispatcher.compile(sig)  # loads the cached overload if there is one
        result = dispatcher.overloads[sig]
    return result.entry_point


@njit(cache=True, nogil=True, error_model="numpy")
def task_step(lo, hi, active, kernel, info, info_prev, block):
    """One control step of the active vehicles lo..hi-1: commands, fin drive, physics in blocks, sensing.

    Arguments: KERNEL_CALL (the fields of ``kernel``: KERNEL_RECORDS).
    """
    s, sc, v, c, o = kernel.state, kernel.schedule, kernel.vehicle, kernel.shared, kernel.outputs
    for e in range(lo, hi):
        if active[e]:
            _actuate(e, s.action, s.state, s.f_cmd, s.delta, s.cur, s.vc, c.cfg, o.terms)
    K.fin_drive_batch(lo, hi, active, s.f_cmd, s.state, s.vc, s.freq, s.lag, s.tbar, v.envp, c.p, c.f_grid,
                      c.t_grid, c.dt)  # fmt: skip
    K.step_batch(lo, hi, active, s.state, s.phase, s.freq, s.tbar, s.delta, s.vc, v.envp, v.M_lanes, c.tail,
                 c.M_RB, c.M_A0, c.p, c.dt, c.n_sub, o.fin_z, block)  # fmt: skip
    _sense_range(lo, hi, active, s.state, s.freq, s.f_cmd, s.tbar, s.delta, o.fin_z, s.t, sc.sp_times,
                 sc.sp_depths, sc.sp_count, s.sp_idx, sc.sp_mode, s.integral, s.cur, s.vc, v.noise, s.noise_idx,
                 c.cfg, o.obs, c.low, c.high, s.meas, o.terms, o.term, info, info_prev, c.dt)  # fmt: skip
