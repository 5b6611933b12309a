"""How far the fixed-step RK4 kernel is from a tight-tolerance reference solution.

``python -m buv_gym.dynamics.accuracy`` prints the figures for the default settings.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.simulator import CONTROL_DT, DEFAULT_SUBSTEPS, NEUTRAL_ANGLE_STEP, Simulator


def chattering_schedule(n: int, seed: int = 0) -> np.ndarray:
    """Side-fin frequencies (Hz) that switch like SMC: 3 Hz half the steps, random otherwise."""
    rng = np.random.default_rng(seed)
    return np.where(rng.random(n) < 0.5, 3.0, rng.random(n) * 3.0)


def compare_with_solve_ivp(
    duration: float = 60.0, n_substeps: int = DEFAULT_SUBSTEPS, fin_ripple: bool = True, seed: int = 0
) -> dict[str, float]:
    """Max |depth| (m) and |trim| (deg) differences, kernel vs DOP853 (rtol 1e-11), fins working.

    Both start floating at the surface and get the same fin schedule; the neutral
    angle follows each solution's own trim, as in the env. Also returns the final
    depth (m) and the largest fin-phase difference (rad).
    """
    sim = Simulator(n_substeps=n_substeps, fin_ripple=fin_ripple)
    ref = sim.state[0].copy()
    ref_phase = np.zeros(2)
    depth_err = trim_err = 0.0
    for f_k in chattering_schedule(round(duration / CONTROL_DT), seed):
        f = np.full(2, f_k)
        d_ref = np.full(2, K.trim_compensated_angle(ref[4], True, NEUTRAL_ANGLE_STEP))
        d_sim = np.full(2, K.trim_compensated_angle(sim.state[0, 4], True, NEUTRAL_ANGLE_STEP))
        sol = solve_ivp(
            lambda t, x, f=f, d=d_ref, ph=ref_phase: sim.derivative(x, t, ph, f, d),
            (0.0, CONTROL_DT),
            ref,
            method="DOP853",
            rtol=1e-11,
            atol=1e-12,
        )
        ref = sol.y[:, -1]
        ref_phase = (ref_phase + 2 * math.pi * f * CONTROL_DT) % (2 * math.pi)
        sim.step(f[None, :], d_sim[None, :])
        depth_err = max(depth_err, abs(sim.state[0, 2] - ref[2]))
        trim_err = max(trim_err, abs(math.degrees(sim.state[0, 4] - ref[4])))
    phase_err = float(np.abs(sim.phase[0] - ref_phase).max())
    return {"depth_error_m": depth_err, "trim_error_deg": trim_err, "final_depth_m": float(sim.state[0, 2]),
            "phase_error_rad": phase_err}  # fmt: skip


if __name__ == "__main__":
    for n in (1, 2, 4):
        r = compare_with_solve_ivp(n_substeps=n)
        print(f"{n} RK4 substeps: max depth error {1000 * r['depth_error_m']:.4f} mm, "
              f"max trim error {r['trim_error_deg']:.5f} deg (final depth {r['final_depth_m']:.2f} m)")  # fmt: skip
