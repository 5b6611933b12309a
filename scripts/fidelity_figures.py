"""Print the figures docs/design.md and the README quote for the model's terms beyond the paper.

    python scripts/fidelity_figures.py

Fin drive and thrust build-up (a command flipping 0 <-> 3 Hz every step; a steady 3 Hz from rest; the
induced inflow's time constant), the floating vehicle's stiffness, frequencies and radiation damping,
surfacing and the free surface's heave and pitch, the roll moment of the lift in an oblique current,
weathercocking in a current, the water's acceleration through a vertical current's profile, and a
constant 3 Hz without trim compensation; each with the term switched on and off. About 15 s.
"""

from __future__ import annotations

import math

import numpy as np

from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.free_surface import radiation_damping
from buv_gym.dynamics.simulator import PAPER_PHYSICS, Simulator


def fin_drive() -> None:
    steps = {}
    for name, kw in (("full", {}), ("paper", PAPER_PHYSICS)):
        sim = Simulator(**kw)
        tb = []
        for k in range(360):
            sim.step(np.full((1, 2), 3.0 if k % 2 else 0.0))
            tb.append(sim.tbar[0].sum())
        steps[name] = float(np.abs(np.diff(tb[180:])).max())
    steady = 2 * float(Simulator().model.side_thrust(3.0))
    print(f"command flipping 0 <-> 3 Hz every step: mean thrust moves {steps['full']:.2f} N per step "
          f"(paper's assumption: {steps['paper']:.2f} N); steady 3 Hz: {steady:.2f} N")  # fmt: skip
    sim = Simulator()
    fractions = []
    for _ in range(54):
        sim.step(np.full((1, 2), 3.0))
        fractions.append(sim.tbar[0].sum() / steady)
    shown = ", ".join(f"{(k + 1) / 18:.2f} s: {fractions[k]:.1%}" for k in (4, 10, 25, 52))
    print(f"steady 3 Hz command from rest, thrust built up: {shown}")


def surfacing() -> None:
    for name, kw in (("with surface effects", {}), ("without", {"surface_effects": False})):
        sim = Simulator(**kw)
        fd = sim.float_depth()
        s = np.zeros(12)
        s[2] = 1.0
        sim.reset(s)
        z = []
        for _ in range(18 * 40):
            sim.step(np.zeros((1, 2)))
            z.append(sim.state[0, 2])
        z = np.array(z)
        outside = np.flatnonzero(np.abs(z - fd) > 0.01)
        settle = (outside[-1] + 1) / 18 if outside.size else 0.0
        line = f"released at 1 m, fins off, {name}: within +-1 cm of floating after {settle:.1f} s, overshoot "
        line += f"{100 * (fd - z.min()):.1f} cm"
        # free oscillations at the surface: heave 5 cm, pitch 5 deg
        for dof, idx, amp in (("heave", 2, 0.05), ("pitch", 4, math.radians(5))):
            sim = Simulator(**kw)
            s = np.zeros(12)
            s[2] = fd
            s[idx] += amp
            sim.reset(s)
            x = []
            for _ in range(18 * 20):
                sim.step(np.zeros((1, 2)))
                x.append(sim.state[0, idx] - (fd if idx == 2 else 0.0))
            x = np.array(x)
            pk = [i for i in range(1, len(x) - 1) if x[i] > x[i - 1] and x[i] >= x[i + 1] and x[i] > 1e-6]
            if len(pk) >= 2:
                dec = math.log(x[pk[0]] / x[pk[1]])
                zeta = dec / math.hypot(2 * math.pi, dec)
                line += f"; {dof} period {(pk[1] - pk[0]) / 18:.2f} s, damping ratio {zeta:.3f}"
        print(line)


def inflow_time_constant() -> None:
    """The induced inflow's time constant by linearising fin_inflow's momentum balance at each frequency."""
    sim = Simulator()
    m = sim.model
    out = []
    for f in (1.0, 2.0, 3.0):
        t_ss = float(m.side_thrust(f))
        v = K.steady_inflow(t_ss, 0.0, m.inflow_fin)
        inv_u0 = sim.params.inflow_strouhal / (2.0 * sim.params.fin_stroke * f)
        slope = t_ss * inv_u0 + m.inflow_fin * 2.0 * v
        out.append(f"{f:.0f} Hz: {m.inflow_mass / slope:.3f} s (inflow {v:.2f} m/s)")
    print(f"induced inflow's time constant (apparent mass {m.inflow_mass:.2f} kg): " + ", ".join(out))


def floating() -> None:
    sim = Simulator()
    m = sim.model
    w_h, w_p = sim.floating_modes(m.buoyancy)
    z_axis = sim.float_depth() + m.r_b[2]
    e = sim.envp[0]
    a = 0.5 * sim.params.length
    b33 = radiation_damping(z_axis, a, m.hull_radius, e[K.E_RADH], e[K.E_RADH + 1], e[K.E_RADH + 2], False)
    b55 = radiation_damping(z_axis, a, m.hull_radius, e[K.E_RADP], e[K.E_RADP + 1], e[K.E_RADP + 2], True)
    print(f"floating at {sim.float_depth():.4f} m (paper preset {Simulator(**PAPER_PHYSICS).float_depth():.4f} m): "
          f"heave stiffness {w_h**2 * m.M[2, 2]:.0f} N/m, pitch {w_p**2 * m.M[4, 4]:.1f} N m/rad "
          f"(W BG = {m.weight * sim.params.cb_above_cg:.1f}); natural periods heave {2 * math.pi / w_h:.2f} s, "
          f"pitch {2 * math.pi / w_p:.2f} s; radiation damping heave {b33:.1f} kg/s (ratio "
          f"{b33 / (2 * m.M[2, 2] * w_h):.3f}), pitch {b55:.2f} N m s "
          f"(ratio {b55 / (2 * m.M[4, 4] * w_p):.3f})")  # fmt: skip


def _in_current(flow_to_deg: float) -> dict[str, np.ndarray]:
    """States over 60 s at 3 m holding 1.95 Hz in a 0.3 m/s current flowing to ``flow_to_deg``, with the
    hull and tail lift and without."""
    chi = math.radians(flow_to_deg)
    current = np.array([[0.3 * math.cos(chi), 0.3 * math.sin(chi), 0.0]])
    out = {}
    for name, kw in (("with hull and tail lift", {}), ("without", {"hull_lift": False})):
        sim = Simulator(**kw)
        s = np.zeros(12)
        s[2] = 3.0
        sim.reset(s)
        states = []
        for _ in range(18 * 60):
            sim.step(np.full((1, 2), 1.95), current=current)
            states.append(sim.state[0].copy())
        out[name] = np.array(states)
    return out


def lift_roll() -> None:
    """The largest roll in a 0.3 m/s current flowing across at 45 deg off the stern."""
    for name, states in _in_current(135.0).items():
        print(f"0.3 m/s current at 45 deg off the stern, {name}: largest roll "
              f"{np.degrees(np.abs(states[:, 3])).max():.2f} deg in 60 s")  # fmt: skip


def weathercocking() -> None:
    """The yaw after 60 s with the water flowing past from 20 deg off the bow."""
    for name, states in _in_current(200.0).items():
        print(f"0.3 m/s current from 20 deg off the bow, {name}: yaw {math.degrees(states[-1, 5]):+.1f} deg after 60 s")


def current_acceleration() -> None:
    """The water's acceleration w dw/dz at the base of the surface layer (2 m) of a 0.2 m/s vertical current."""
    sim = Simulator()
    m = sim.model
    x = np.zeros(12)
    x[2] = 2.0 - 1e-9
    a_f = 0.2 * 0.2 / 2.0
    d_on = sim.derivative(
        x, 0.0, (0.0, 0.0), (0.0, 0.0), (math.pi / 2, math.pi / 2), (0.0, 0.0, 0.2), current_accel=a_f
    )
    d_off = sim.derivative(x, 0.0, (0.0, 0.0), (0.0, 0.0), (math.pi / 2, math.pi / 2), (0.0, 0.0, 0.2))
    force = float((m.M @ (d_on[6:] - d_off[6:]))[2])
    print(
        f"0.2 m/s vertical current, at rest at the base of its 2 m layer: the water accelerates by {a_f:.3f} m/s^2, "
        f"a force of {force:.2f} N down (the margin is {m.buoyancy - m.weight:.0f} N)"
    )


def no_trim_compensation() -> None:
    for name, kw in (("full model", {}), ("paper preset", PAPER_PHYSICS)):
        sim = Simulator(**kw)
        for _ in range(18 * 60):
            sim.step(np.full((1, 2), 3.0), delta=np.full((1, 2), math.pi / 2))
        print(f"3 Hz without trim compensation, {name}: after 60 s trim {math.degrees(sim.state[0, 4]):+.1f} deg, "
              f"depth {sim.state[0, 2]:.2f} m, x {sim.state[0, 0]:.1f} m")  # fmt: skip


if __name__ == "__main__":
    fin_drive()
    inflow_time_constant()
    floating()
    surfacing()
    lift_roll()
    weathercocking()
    current_acceleration()
    no_trim_compensation()
