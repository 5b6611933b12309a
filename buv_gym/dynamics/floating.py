"""The floating vehicle: its equilibrium depth and the natural frequencies of its heave and pitch, from
which a reset draws each vehicle's wave-radiation constants (``Simulator.radiation_constants``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.free_surface import floating_axis_depth
from buv_gym.dynamics.params import VehicleModel

# the floating modes' four perturbed states: z + step, z - step, theta + step, theta - step
_Z_STEPS = np.array([1.0, -1.0, 0.0, 0.0])
_THETA_STEPS = np.array([0.0, 0.0, 1.0, -1.0])


def float_depth(model: VehicleModel, spheroid: bool = True, weight: float | None = None,
                buoyancy: float | None = None) -> float:  # fmt: skip
    """Depth (m) of the CG at which the floating vehicle, level and at rest, is in equilibrium: with the
    spheroid's submerged volume (``spheroid``, the default model's) or the circular section's (the paper
    preset's), for the model's weight and buoyancy or those given (a randomised vehicle's)."""
    W = model.weight if weight is None else weight
    B = model.buoyancy if buoyancy is None else buoyancy
    if W >= B:
        raise ValueError("the vehicle is not positively buoyant: it does not float")
    if spheroid:
        return floating_axis_depth(W, B, model.hull_radius, True) - float(model.r_b[2])
    # the circular section: bisection on the kernel's own submerged fraction (the paper preset's numbers)
    target = W / B
    lo, hi = -model.hull_radius, model.hull_radius  # depth of the hull axis
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if K.submerged_fraction(mid, model.hull_radius) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi) - float(model.r_b[2])


def floating_modes_of(
    sim: Any, buoyancy: np.ndarray, added_mass_scale: np.ndarray, rows: np.ndarray, M_inv: np.ndarray
) -> np.ndarray:
    """``sim.floating_modes`` (k, 2) rad/s of k vehicles of the ``Simulator`` ``sim`` (its model, envp,
    cache of modes and right-hand side of a block): their buoyancies (N), added-mass scales, the
    rows of ``sim.envp`` their right-hand sides start from and their inverse mass matrices (k, 6, 6).
    The ones not in ``sim``'s cache are computed together: the four perturbed states of each (z + step,
    z - step, theta + step, theta - step) as four lanes of a block, LANES / 4 vehicles a block (each
    lane's arithmetic is that of a block of its own), and the eigenproblems of all in one call."""
    m = sim.model
    out = np.empty((buoyancy.size, 2))
    todo: dict[tuple[float, float], list[int]] = {}
    for i in range(buoyancy.size):
        key = (float(buoyancy[i]), float(added_mass_scale[i]))
        hit = sim._modes.get(key)
        if hit is not None:
            out[i] = hit
        else:
            todo.setdefault(key, []).append(i)
    if not todo:
        return out
    firsts = np.array([where[0] for where in todo.values()])
    u = firsts.size
    step = 1e-5
    # per vehicle: its four states (z + step, z - step, theta + step, theta - step) and constants
    x = np.zeros((u, 4, 12))
    z0 = np.array([float_depth(m, sim.spheroid, m.weight, float(buoyancy[i])) for i in firsts])
    x[:, :, 2] = z0[:, None] + _Z_STEPS * step
    x[:, :, 4] = _THETA_STEPS * step
    envp = sim.envp[rows[firsts]]
    envp[:, K.E_W], envp[:, K.E_B], envp[:, K.E_ADDED] = m.weight, buoyancy[firsts], added_mass_scale[firsts]
    M_rows = M_inv[firsts].reshape(u, 36)
    d = np.empty((u, 4, 12))
    per_block = K.LANES // 4
    for c0 in range(0, u, per_block):
        c1 = min(c0 + per_block, u)
        lanes = np.zeros((1, 36 * K.LANES))
        lanes.reshape(36, K.LANES)[:, : 4 * (c1 - c0)] = np.repeat(M_rows[c0:c1].T, 4, axis=1)
        d[c0:c1] = sim._derivatives_of_lanes(
            x[c0:c1].reshape(-1, 12), np.repeat(envp[c0:c1], 4, axis=0), lanes
        ).reshape(-1, 4, 12)
    jac = np.empty((u, 2, 2))
    for col in range(2):
        jac[:, :, col] = (d[:, 2 * col, 8:11:2] - d[:, 2 * col + 1, 8:11:2]) / (2.0 * step)  # w_dot, q_dot
    vals, vecs = np.linalg.eig(-jac)
    omegas = np.sqrt(np.maximum(vals.real, 0.0))
    a = 0.5 * sim.params.length
    v_z, v_theta = np.abs(vecs[:, 0, :]), np.abs(vecs[:, 1, :])
    heave = np.argmax(v_z / (v_z + a * v_theta), axis=1)
    for j, (key, where) in enumerate(todo.items()):
        pair = (float(omegas[j, heave[j]]), float(omegas[j, 1 - heave[j]]))
        out[where] = pair
        if len(sim._modes) < 4096:  # the nominal vehicle and a few fixed ones; random draws never repeat
            sim._modes[key] = pair
    return out
