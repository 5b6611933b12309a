"""The compiled control step of the depth task: commands, fin drive, physics, sensing, reward.

:func:`task_step` advances vehicles lo..hi-1 of a :class:`buv_gym.envs.task.DepthTask` by one control
period. It takes the vehicle range and one table of the task's own arrays (``boundary.KERNEL_RECORDS``:
the vehicles' state, their setpoint schedule, the per-vehicle constants drawn at reset, the constants
they share, the step's outputs and the per-call arrays), bound once per task
(:class:`buv_gym.envs.boundary.KernelTable`; why a table and not numba records or positional arrays:
that module's docstring).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, typeof

from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.fossen import sincos
from buv_gym.envs.boundary import KERNEL_CALL, KERNEL_RECORDS, field  # noqa: F401  (re-exported: the boundary)
from buv_gym.envs.layout import I_TERMS, N_INFO, NOISE_BLOCK, T_TOTAL
from buv_gym.envs.noise import draw_block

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


@njit(cache=True, inline="always", error_model="numpy")
def depth_rate(phi: float, theta: float, u: float, v: float, w: float) -> float:
    """The depth rate in NED (m/s): the third row of R(phi, theta) times the body velocity (u, v, w)."""
    sphi, cphi = sincos(phi)
    sth, cth = sincos(theta)
    return -sth * u + cth * sphi * v + cth * cphi * w


@njit(cache=True, inline="always")
def _observe(
    e: int,
    state: np.ndarray,
    zdot: float,
    sp: float,
    integral: np.ndarray,
    freq: np.ndarray,
    meas: np.ndarray,
    obs: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
) -> None:
    x = state[e]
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
    rng: np.ndarray,
    noise_cols: np.ndarray,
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
    """Observation and info of the (just reset) vehicles ``idx``: draws each one's first noise block
    (its generator's last draws of the reset), then uses its first row."""
    for e in idx:
        draw_block(e, rng, noise, noise_idx, noise_cols)
        row = noise[e, noise_idx[e]]
        noise_idx[e] += 1
        meas[e, 0] = state[e, 2] + cfg[C_DNOISE] * row[1]
        meas[e, 1] = state[e, 4] + cfg[C_TNOISE] * row[2]
        sp = _setpoint(e, t[e], sp_times, sp_depths, sp_count, sp_idx, sp_mode)
        x = state[e]
        _observe(e, state, depth_rate(x[3], x[4], x[6], x[7], x[8]), sp, integral, freq, meas, obs, low, high)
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
                 sp_mode, integral, cur, vc, noise, noise_idx, rng, noise_cols, cfg, obs, low, high, meas, terms, term,
                 info, info_prev, dt, block):  # fmt: skip
    """After the physics: current update, sensors, observation, reward and episode end of the
    active vehicles lo..hi-1.

    ``cur`` holds per vehicle [speed, episode mean, cos dir, sin dir, vertical] (m/s).
    ``info`` is a new array every step; a vehicle that does not step (inactive) or ends on a
    non-finite state keeps its values from ``info_prev``. ``block`` is the kernel's scratch block.
    A vehicle whose noise block is used up draws the next from its generator (``rng``) at once.
    """
    fmax = cfg[C_FMAX]
    L = K.LANES
    for b in range(lo, hi, L):
        nb = min(b + L, hi) - b
        # the depth rates in one loop over rows of the block's vehicles (phi, theta, u, v, w, transposed),
        # which the compiler vectorises (its sines and cosines)
        for i in range(5):
            col = 3 + i if i < 2 else 4 + i
            for l in range(nb):
                block[i * L + l] = state[b + l, col]
        for l in range(nb):
            block[5 * L + l] = depth_rate(block[l], block[L + l], block[2 * L + l], block[3 * L + l],
                                          block[4 * L + l])  # fmt: skip
        for l in range(nb):
            e = b + l
            if not active[e]:
                for k in range(N_INFO):
                    info[k, e] = info_prev[k, e]
            else:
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
                    _observe(e, state, block[5 * L + l], sp, integral, freq, meas, obs, low, high)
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
            if noise_idx[e] >= NOISE_BLOCK:
                draw_block(e, rng, noise, noise_idx, noise_cols)


@njit(cache=True, nogil=True, error_model="numpy")
def task_step(lo, hi, table):
    """One control step of the active vehicles lo..hi-1: commands, fin drive, physics in blocks, sensing.

    Arguments: KERNEL_CALL; ``table`` describes the arrays of KERNEL_RECORDS (:class:`boundary.KernelTable`).
    """
    action, state, phase = field(table, "action"), field(table, "state"), field(table, "phase")
    freq, lag, tbar = field(table, "freq"), field(table, "lag"), field(table, "tbar")
    f_cmd, delta, cur, vc = field(table, "f_cmd"), field(table, "delta"), field(table, "cur"), field(table, "vc")
    t, integral, meas = field(table, "t"), field(table, "integral"), field(table, "meas")
    noise_idx, sp_idx = field(table, "noise_idx"), field(table, "sp_idx")
    sp_times, sp_depths = field(table, "sp_times"), field(table, "sp_depths")
    sp_count, sp_mode = field(table, "sp_count"), field(table, "sp_mode")
    noise, envp, M_lanes = field(table, "noise"), field(table, "envp"), field(table, "M_lanes")
    rng, noise_cols = field(table, "rng"), field(table, "noise_cols")
    cfg, low, high, tail = field(table, "cfg"), field(table, "low"), field(table, "high"), field(table, "tail")
    M_RB, M_A0, p = field(table, "M_RB"), field(table, "M_A0"), field(table, "p")
    f_grid, t_grid = field(table, "f_grid"), field(table, "t_grid")
    dt, n_sub = field(table, "dt"), field(table, "n_sub")
    obs, fin_z, terms, term = field(table, "obs"), field(table, "fin_z"), field(table, "terms"), field(table, "term")
    active, info, info_prev, block = (
        field(table, "active"), field(table, "info"), field(table, "info_prev"), field(table, "block")
    )  # fmt: skip
    for e in range(lo, hi):
        if active[e]:
            _actuate(e, action, state, f_cmd, delta, cur, vc, cfg, terms)
    K.fin_drive_batch(lo, hi, active, f_cmd, state, vc, freq, lag, tbar, envp, p, f_grid, t_grid, dt, block)
    K.step_batch(lo, hi, active, state, phase, freq, tbar, delta, vc, envp, M_lanes, tail, M_RB, M_A0, p, dt, n_sub,
                 fin_z, block)  # fmt: skip
    _sense_range(lo, hi, active, state, freq, f_cmd, tbar, delta, fin_z, t, sp_times, sp_depths, sp_count, sp_idx,
                 sp_mode, integral, cur, vc, noise, noise_idx, rng, noise_cols, cfg, obs, low, high, meas, terms, term,
                 info, info_prev, dt, block)  # fmt: skip


def compiled_entry(dispatcher: Any, args: tuple[Any, ...]) -> Any:
    """The compiled overload of the numba ``dispatcher`` for the types of ``args``, as a callable that
    skips the dispatcher's type resolution on each call.

    Safe only for arguments of exactly these types: the caller binds it to fixed arguments (the single
    env's step: two ints and a kernel table)."""
    sig = tuple(typeof(a) for a in args)
    result = dispatcher.overloads.get(sig)
    if result is None:
        dispatcher.compile(sig)  # loads the cached overload if there is one
        result = dispatcher.overloads[sig]
    return result.entry_point
