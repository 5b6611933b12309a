"""How far the fixed-step RK4 kernel is from a tight-tolerance reference solution.

``python -m buv_gym.dynamics.accuracy`` integrates a set of fin schedules (constant 0, 2 and
3 Hz, square waves, SMC-like chattering), each with and without the fin-force ripple and with
and without a current, with scipy's DOP853 at rtol 1e-11 and with the kernel at 1..4 RK4
substeps per control step, and prints the largest depth and trim differences of each case and
the worst case per substep count, first with a continuous trim compensation (the integration's
accuracy), then with the env's 2 deg quantiser (see :func:`accuracy_table` for why the two
differ). Pass ``--quick`` for 20 s instead of 60 s.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.simulator import CONTROL_DT, DEFAULT_SUBSTEPS, NEUTRAL_ANGLE_STEP, Simulator

TRIM_BOUND_DEG = 0.01  # the accuracy the integration is meant to hold (trim, against DOP853)


def chattering_schedule(n: int, seed: int = 0) -> np.ndarray:
    """Side-fin frequencies (Hz) that switch like SMC: 3 Hz half the steps, random otherwise."""
    rng = np.random.default_rng(seed)
    return np.where(rng.random(n) < 0.5, 3.0, rng.random(n) * 3.0)


def square_schedule(n: int, period_steps: int) -> np.ndarray:
    """0 and 3 Hz alternating, ``period_steps`` control steps per period (half each)."""
    k = np.arange(n)
    return np.where((k % period_steps) < period_steps // 2, 3.0, 0.0)


SCHEDULES: dict[str, Callable[[int], np.ndarray]] = {
    "constant 0 Hz": lambda n: np.zeros(n),
    "constant 2 Hz": lambda n: np.full(n, 2.0),
    "constant 3 Hz": lambda n: np.full(n, 3.0),
    "square 0/3 Hz, 2 s": lambda n: square_schedule(n, 36),
    "square 0/3 Hz, 1/3 s": lambda n: square_schedule(n, 6),
    "chattering (SMC-like)": lambda n: chattering_schedule(n, 0),
}
CURRENTS: dict[str, np.ndarray] = {
    "no current": np.zeros(3),
    # 0.5 m/s to the north-east and 0.1 m/s down: the largest horizontal current and a vertical part
    "current": np.array([0.5 * math.cos(math.pi / 4), 0.5 * math.sin(math.pi / 4), 0.1]),
}


def reference_run(
    schedule: np.ndarray,
    fin_ripple: bool = True,
    current: np.ndarray | None = None,
    angle_step: float = NEUTRAL_ANGLE_STEP,
    with_phase: bool = False,
) -> tuple[np.ndarray, ...]:
    """Depth (m) and trim (rad) after each control step, DOP853 at rtol 1e-11, from floating at rest.

    The neutral angle follows the solution's own trim in ``angle_step`` steps (rad; 2 deg in
    the env, 0 for a continuous compensation); the fin drive (actual frequency, thrust build-up)
    runs once per control step from the solution's own state, as in the kernel, and the fin phase
    advances exactly with the actual frequency. ``with_phase``: also the final fin phases (rad).
    """
    sim = Simulator(fin_ripple=fin_ripple)
    x = sim.state[0].copy()
    phase = np.zeros(2)
    cur = np.zeros(3) if current is None else np.asarray(current, dtype=np.float64)
    cur_b = np.ascontiguousarray(cur.reshape(1, 3))
    depth, trim = np.empty(len(schedule)), np.empty(len(schedule))
    for k, f_k in enumerate(schedule):
        sim.state[0] = x
        K.fin_drive_batch(0, 1, sim._all, np.full((1, 2), float(f_k)), sim.state, cur_b, sim.freq, sim.lag, sim.tbar,
                          sim.envp, sim.p, sim.f_grid, sim.t_grid, CONTROL_DT, sim.block)  # fmt: skip
        f = sim.freq[0].copy()
        tb = sim.tbar[0].copy()
        d = np.full(2, K.trim_compensated_angle(x[4], True, angle_step))
        sol = solve_ivp(
            lambda t, y, f=f, d=d, ph=phase, tb=tb: sim.derivative(y, t, ph, f, d, current=cur, tbar=tb),
            (0.0, CONTROL_DT),
            x,
            method="DOP853",
            rtol=1e-11,
            atol=1e-12,
        )
        x = sol.y[:, -1]
        phase = (phase + 2 * math.pi * f * CONTROL_DT) % (2 * math.pi)
        depth[k], trim[k] = x[2], x[4]
    return (depth, trim, phase) if with_phase else (depth, trim)


def kernel_run(
    schedule: np.ndarray,
    n_substeps: int,
    fin_ripple: bool = True,
    current: np.ndarray | None = None,
    angle_step: float = NEUTRAL_ANGLE_STEP,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Depth (m) and trim (rad) after each control step, the kernel with ``n_substeps`` RK4 substeps,
    and the fins' final phase (rad)."""
    sim = Simulator(n_substeps=n_substeps, fin_ripple=fin_ripple)
    cur = np.zeros((1, 3)) if current is None else np.asarray(current, dtype=np.float64).reshape(1, 3)
    depth, trim = np.empty(len(schedule)), np.empty(len(schedule))
    for k, f_k in enumerate(schedule):
        d = np.full((1, 2), K.trim_compensated_angle(sim.state[0, 4], True, angle_step))
        sim.step(np.full((1, 2), f_k), d, cur)
        depth[k], trim[k] = sim.state[0, 2], sim.state[0, 4]
    return depth, trim, sim.phase[0].copy()


def compare_with_solve_ivp(
    duration: float = 60.0, n_substeps: int = DEFAULT_SUBSTEPS, fin_ripple: bool = True, seed: int = 0,
    angle_step: float = 0.0,
) -> dict[str, float]:  # fmt: skip
    """Max |depth| (m) and |trim| (deg) differences, kernel vs DOP853, on the chattering schedule
    (a continuous trim compensation by default, which measures the integration; ``angle_step`` the
    env's 2 deg quantiser); also the final depth (m) and the fin-phase error (rad)."""
    schedule = chattering_schedule(round(duration / CONTROL_DT), seed)
    ref_depth, ref_trim, exact_phase = reference_run(schedule, fin_ripple, angle_step=angle_step, with_phase=True)
    depth, trim, phase = kernel_run(schedule, n_substeps, fin_ripple, angle_step=angle_step)
    return {
        "depth_error_m": float(np.max(np.abs(depth - ref_depth))),
        "trim_error_deg": float(np.degrees(np.max(np.abs(trim - ref_trim)))),
        "final_depth_m": float(depth[-1]),
        "phase_error_rad": float(np.max(np.abs(np.angle(np.exp(1j * (phase - exact_phase)))))),
    }


def accuracy_table(
    duration: float = 60.0, substeps: tuple[int, ...] = (1, 2, 3, 4), quantised: bool = False
) -> list[dict[str, object]]:
    """One row per (schedule, ripple, current, substeps): the largest depth (mm) and trim (deg) errors.

    ``quantised=False`` compensates the trim continuously, which measures the integration;
    with the env's 2 deg quantiser, a difference far below the bound flips the neutral angle by
    2 deg when the trim sits near a step boundary, and the two solutions then part by a tenth of
    a degree or more whatever the integrator: that measures the quantiser, not the integration.
    """
    step = NEUTRAL_ANGLE_STEP if quantised else 0.0
    n = round(duration / CONTROL_DT)
    rows: list[dict[str, object]] = []
    for name, make in SCHEDULES.items():
        schedule = make(n)
        for ripple in (True, False):
            for cur_name, current in CURRENTS.items():
                ref_depth, ref_trim = reference_run(schedule, ripple, current, step)
                for s in substeps:
                    depth, trim, _ = kernel_run(schedule, s, ripple, current, step)
                    rows.append({
                        "schedule": name, "ripple": ripple, "current": cur_name, "substeps": s,
                        "depth_error_mm": 1000.0 * float(np.max(np.abs(depth - ref_depth))),
                        "trim_error_deg": float(np.degrees(np.max(np.abs(trim - ref_trim)))),
                    })  # fmt: skip
    return rows


def format_table(rows: list[dict[str, object]]) -> str:
    substeps = sorted({int(r["substeps"]) for r in rows})  # type: ignore[call-overload]
    head = "| schedule | ripple | current | " + " | ".join(f"{s} substeps: depth mm / trim deg" for s in substeps)
    lines = [head + " |", "|---|---|---|" + "---|" * len(substeps)]
    cases = list(dict.fromkeys((r["schedule"], r["ripple"], r["current"]) for r in rows))
    for case in cases:
        cells = []
        for s in substeps:
            r = next(r for r in rows if (r["schedule"], r["ripple"], r["current"]) == case and r["substeps"] == s)
            cells.append(f"{r['depth_error_mm']:.4f} / {r['trim_error_deg']:.5f}")
        lines.append(f"| {case[0]} | {'on' if case[1] else 'off'} | {case[2]} | " + " | ".join(cells) + " |")
    lines += ["", f"worst case over the {len(cases)} cases (bound: trim within {TRIM_BOUND_DEG} deg)", ""]
    lines += [
        "| substeps | max depth error, mm | max trim error, deg | case of the worst trim | holds |",
        "|---|---|---|---|---|",
    ]
    for s in substeps:
        sel = [r for r in rows if r["substeps"] == s]
        worst = max(sel, key=lambda r: float(r["trim_error_deg"]))  # type: ignore[arg-type]
        depth = max(float(r["depth_error_mm"]) for r in sel)  # type: ignore[arg-type]
        trim = float(worst["trim_error_deg"])  # type: ignore[arg-type]
        where = f"{worst['schedule']}, ripple {'on' if worst['ripple'] else 'off'}, {worst['current']}"
        lines.append(f"| {s} | {depth:.4f} | {trim:.5f} | {where} | {'yes' if trim <= TRIM_BOUND_DEG else 'no'} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--quick", action="store_true", help="20 s per case instead of 60 s (default: off)")
    args = parser.parse_args(argv)
    duration = 20.0 if args.quick else 60.0
    print("## Continuous trim compensation (the integration's accuracy)\n")
    print(format_table(accuracy_table(duration=duration)))
    print("\n## With the env's 2 deg neutral-angle quantiser (for information: see accuracy_table)\n")
    print(format_table(accuracy_table(duration=duration, quantised=True)))


if __name__ == "__main__":
    main()
