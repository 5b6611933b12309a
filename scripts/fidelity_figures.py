"""Print the figures docs/design.md and the README quote for the model's terms beyond the paper.

    python scripts/fidelity_figures.py

Fin drive and thrust build-up (a command flipping 0 <-> 3 Hz every step; a steady 3 Hz from rest),
surfacing and the free surface's heave and pitch, weathercocking in a current, and a constant 3 Hz
without trim compensation; each with the term switched on and off. About 10 s.
"""

from __future__ import annotations

import math

import numpy as np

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


def waterplane() -> None:
    sim = Simulator()
    m = sim.model
    z_axis = sim.float_depth() + m.r_b[2]
    sw = math.sqrt(1.0 - (z_axis / m.hull_radius) ** 2)
    k = math.pi / 4 * sim.params.rho * 9.81 * (0.5 * sim.params.length * sw) ** 3 * (m.hull_radius * sw)
    bg = m.buoyancy * sim.params.cb_above_cg
    print(f"floating: waterplane pitch stiffness {k:.1f} N m/rad beside B BG = {bg:.1f} N m/rad")


def weathercocking() -> None:
    chi = math.radians(200.0)  # flowing past from 20 deg off the bow
    current = np.array([[0.3 * math.cos(chi), 0.3 * math.sin(chi), 0.0]])
    for name, kw in (("with hull and tail lift", {}), ("without", {"hull_lift": False})):
        sim = Simulator(**kw)
        s = np.zeros(12)
        s[2] = 3.0
        sim.reset(s)
        for _ in range(18 * 60):
            sim.step(np.full((1, 2), 1.95), current=current)
        yaw = math.degrees(sim.state[0, 5])
        print(f"0.3 m/s current from 20 deg off the bow, {name}: yaw {yaw:+.1f} deg after 60 s")


def no_trim_compensation() -> None:
    for name, kw in (("full model", {}), ("paper preset", PAPER_PHYSICS)):
        sim = Simulator(**kw)
        for _ in range(18 * 60):
            sim.step(np.full((1, 2), 3.0), delta=np.full((1, 2), math.pi / 2))
        print(f"3 Hz without trim compensation, {name}: after 60 s trim {math.degrees(sim.state[0, 4]):+.1f} deg, "
              f"depth {sim.state[0, 2]:.2f} m, x {sim.state[0, 0]:.1f} m")  # fmt: skip


if __name__ == "__main__":
    fin_drive()
    waterplane()
    surfacing()
    weathercocking()
    no_trim_compensation()
