"""The model's terms beyond the paper: fin drive and thrust build-up, inflow-dependent thrust, hull and
tail lift, the free surface's waterplane and radiation damping; each with its sign, a magnitude on a
by-hand case and the switch that removes it. Also the packed layouts and the kernel's argument table."""

from __future__ import annotations

import inspect
import math

import gymnasium as gym
import numpy as np
import pytest

import buv_gym  # noqa: F401  (registers the env)
from buv_gym.dynamics import branchfree
from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.free_surface import GRAVITY
from buv_gym.dynamics.params import VehicleParams
from buv_gym.dynamics.simulator import CONTROL_DT, PAPER_PHYSICS, Simulator
from buv_gym.envs import task as T
from buv_gym.envs.config import PHYSICS_SWITCHES, PRESETS, TaskConfig

DT = CONTROL_DT


def _wrench(sim: Simulator, x: np.ndarray, freq=(0.0, 0.0), current=None, tbar=None) -> np.ndarray:
    """The generalised force (6,) behind the kernel's acceleration: M nu_dot (SI)."""
    dx = sim.derivative(x, 0.0, np.zeros(2), np.asarray(freq, float), np.full(2, math.pi / 2), current, tbar=tbar)
    return sim.model.M @ dx[6:]


def _state(depth=3.0, theta=0.0, psi=0.0, nu=(0, 0, 0, 0, 0, 0)) -> np.ndarray:
    x = np.zeros(12)
    x[2], x[4], x[5] = depth, theta, psi
    x[6:] = nu
    return x


# --- 1. fin drive and thrust build-up --------------------------------------------------------


def test_fin_drive_slews_at_the_stated_rate():
    sim = Simulator()
    rate = sim.params.fin_slew_rate
    seen = []
    for _ in range(8):
        sim.step(np.full((1, 2), 3.0))
        seen.append(sim.freq[0, 0])
    np.testing.assert_allclose(seen[:5], rate * DT * np.arange(1, 6), rtol=1e-12)
    assert seen[5] == pytest.approx(3.0) and seen[-1] == 3.0  # 0 -> 3 Hz in 6 periods at 9 Hz/s
    sim.step(np.zeros((1, 2)))
    assert sim.freq[0, 0] == pytest.approx(3.0 - rate * DT)


def _inflow_by_hand(prm: VehicleParams, t_ss: float, f: float, v: float, flow: float, dt: float, n: int):
    """Forward Euler with n fine steps of m_a dv/dt = T(v) - 2 rho S v (v + V), T(v) = T_ss (1 - (v - v_ss) / U_0)."""
    fin_span = prm.fin_area / prm.fin_chord
    swept = fin_span * 2 * prm.fin_stroke
    two_rho_s = 2 * prm.rho * swept
    m_a = 8 / 3 * prm.rho * math.sqrt(swept / math.pi) ** 3
    u0 = 2 * prm.fin_stroke * f / prm.inflow_strouhal
    v_ss = 0.5 * (math.sqrt(flow**2 + 4 * t_ss / two_rho_s) - flow)
    h = dt / n
    thrust = []
    for _ in range(n):
        t = t_ss * min(max(1 - (v - v_ss) / u0, 0.0), prm.inflow_cap)
        thrust.append(t)
        v += h * (t - two_rho_s * v * (v + flow)) / m_a
    return v, float(np.mean(thrust)), v_ss, m_a, two_rho_s


def test_thrust_builds_up_with_the_induced_inflow_by_hand():
    """With an instant drive, a fin started from rest in still water has no induced inflow yet: its
    thrust starts above the table's steady value (less inflow, by the inflow law) and settles to it as
    the inflow builds up by momentum theory. The kernel's implicit update follows a fine explicit
    integration of the same equation; the inflow's time constant is tens of milliseconds."""
    prm = VehicleParams(fin_slew_rate=1000.0)
    sim = Simulator(prm)
    steady = float(sim.model.side_thrust(3.0))
    v_fine, t_mean, v_ss, m_a, two_rho_s = _inflow_by_hand(prm, steady, 3.0, 0.0, 0.0, DT, 20000)
    sim.step(np.full((1, 2), 3.0))
    # two implicit trapezoidal steps a period: the mean thrust within 1 % of the fine integration, the
    # inflow itself (stiffest from rest: the time constant is 0.6 of a step) within 5 %
    assert sim.tbar[0, 0] == pytest.approx(t_mean, rel=0.01)
    assert sim.lag[0, 0] == pytest.approx(v_fine, rel=0.05)
    assert steady < sim.tbar[0, 0] < 1.25 * steady  # more thrust before the inflow is built up
    # the inflow's time constant at 3 Hz, linearised: m_a / (T / U_0 + 2 rho S 2 v_ss)
    tau = m_a / (steady * prm.inflow_strouhal / (2 * prm.fin_stroke * 3.0) + two_rho_s * 2 * v_ss)
    assert 0.02 < tau < 0.05
    for _ in range(18):
        sim.step(np.full((1, 2), 3.0))
    # built up after 1 s (the vehicle now sinks through the water: its inflow follows that flow)
    assert sim.tbar[0, 0] == pytest.approx(steady, rel=2e-3)
    flow = float(np.linalg.norm(sim.state[0, 6:9]))
    assert sim.lag[0, 0] == pytest.approx(float(sim.steady_inflow(np.array([steady]), flow)[0]), rel=0.02)
    # a stopped fin gives no thrust at once (the circulation goes with the stroke); its jet decays
    sim.step(np.zeros((1, 2)))
    assert sim.tbar[0, 0] == 0.0 and 0.0 < sim.lag[0, 0] < v_ss
    # without the inflow law the table's thrust acts at once
    sim = Simulator(VehicleParams(fin_slew_rate=1000.0), inflow_thrust=False)
    sim.step(np.full((1, 2), 3.0))
    assert sim.tbar[0, 0] == steady


def test_a_command_flipping_every_step_modulates_little_thrust():
    """0 <-> 3 Hz every step: under the paper's assumption the mean thrust steps by the full steady
    3 Hz thrust each step; through the drive and the build-up by a few per cent of it."""
    steps = {}
    for name, kw in (("full", {}), ("paper", PAPER_PHYSICS)):
        sim = Simulator(**kw)
        tb = []
        for k in range(360):
            sim.step(np.full((1, 2), 3.0 if k % 2 else 0.0))
            tb.append(sim.tbar[0].sum())
        steps[name] = np.abs(np.diff(tb[180:])).max()
    steady = 2 * float(Simulator().model.side_thrust(3.0))
    assert steps["paper"] == pytest.approx(steady)
    assert steps["full"] < 0.05 * steady  # measured 0.66 N of 28.3 N


def test_the_observation_carries_the_actual_fin_frequency_and_reset_stops_the_fins():
    env = gym.make("BUVDepth-v0", task=None)
    obs, info = env.reset(seed=0)
    assert obs[7] == 0.0 and info["fin_frequency_left"] == 0.0
    for _ in range(3):
        obs, _, _, _, info = env.step(np.array([1.0], dtype=np.float32))
    assert info["fin_command_left"] == 3.0
    assert obs[7] == pytest.approx(1.5) and info["fin_frequency_left"] == pytest.approx(1.5)
    obs, info = env.reset(seed=1)
    task = env.unwrapped.task
    assert obs[7] == 0.0 and np.all(task.sim.lag == 0.0) and np.all(task.sim.tbar == 0.0)
    assert task.sim.lag.shape == (1, 2)  # one induced inflow per fin
    env_paper = gym.make("BUVDepth-v0", task=None, preset="paper")
    env_paper.reset(seed=0)
    obs, *_ = env_paper.step(np.array([1.0], dtype=np.float32))
    assert obs[7] == 3.0  # the paper's assumption: the command at once


# --- 3. thrust against the inflow ------------------------------------------------------------


def test_thrust_falls_with_inflow_along_the_thrust_axis_by_hand():
    """Descending (w > 0) with the thrust straight down: each fin's thrust is T (1 - w / U_0),
    U_0 = 2 A f / St_0; ascending raises it, up to the cap; the switch removes it."""
    prm = VehicleParams()
    on, off = Simulator(fin_ripple=False), Simulator(inflow_thrust=False, fin_ripple=False)
    T3 = float(on.model.side_thrust(3.0))
    u0 = 2 * prm.fin_stroke * 3.0 / prm.inflow_strouhal
    for w in (0.3, -0.4, -5.0):
        x = _state(nu=(0, 0, w, 0, 0, 0))
        dz = _wrench(on, x, (3.0, 3.0))[2] - _wrench(off, x, (3.0, 3.0))[2]
        factor = min(max(1 - w / u0, 0.0), prm.inflow_cap)
        assert dz == pytest.approx(2 * T3 * (factor - 1.0), rel=1e-9)
    assert 2 * T3 * (1 - 0.3 / u0) < 2 * T3  # descending at 0.3 m/s: less thrust than at hover
    x = _state(nu=(0, 0, 0.3, 0, 0, 0))
    zero = Simulator(VehicleParams(inflow_strouhal=0.0), fin_ripple=False)  # the switch = a zero coefficient
    np.testing.assert_array_equal(_wrench(off, x, (3.0, 3.0)), _wrench(zero, x, (3.0, 3.0)))


# --- 2. hull and tail lift -------------------------------------------------------------------


def test_lift_forces_and_moments_by_hand():
    """Relative flow from ahead with sideslip and angle of attack, and body rates: the lift parts
    (Y_uv, Y_ur, Z_uw, Z_uq, M_uw, M_uq, N_uv, N_ur) against the formulas of params.py, each acting at
    its point on the hull axis (cb_above_cg above the CG) with that point's velocity nu_r + omega x r,
    so that the roll rate enters the cross-flow and the side force has a roll moment K = -z Y."""
    on, off = Simulator(), Simulator(hull_lift=False)
    m = on.model
    u, v, w, p, q, r = 0.5, 0.1, -0.08, 0.3, 0.05, -0.2
    x = _state(nu=(u, v, w, p, q, r))
    d = _wrench(on, x) - _wrench(off, x)
    kb, xb, kt, xt = m.body_lift, m.body_lift_x, m.tail_lift, m.tail_lift_x
    z_ax = -on.params.cb_above_cg  # the hull axis, above the CG
    assert kb == pytest.approx(0.5 * 1025 * (2 * m.hull_radius) ** 2 * 1.2)
    assert xb == pytest.approx(0.8 - 0.65 * 1.6) and xt == pytest.approx(-0.8)
    # the velocity of the lift's point r = (x, 0, z_ax): nu_1 + omega x r
    u_ax = u + q * z_ax
    y_b = -kb * abs(u_ax) * (v + xb * r - p * z_ax)
    z_b = -kb * abs(u_ax) * (w - xb * q)
    y_t = -kt * abs(u_ax) * (v + xt * r - p * z_ax)
    # r x F with F = (0, Y, Z): K = -z Y, M = -x Z, N = x Y
    expect = [0.0, y_b + y_t, z_b, -z_ax * (y_b + y_t), -xb * z_b, xb * y_b + xt * y_t]
    np.testing.assert_allclose(d, expect, atol=1e-12)
    assert abs(d[3]) > 0.02  # a roll moment the lift at the CG's level would not have
    # signs: sideslip v > 0 gives a side force against it and a yaw moment that turns the nose into
    # the flow (the tail fin aft): N_uv > 0; angle of attack w > 0 gives Z < 0 and a bow-down moment
    d = _wrench(on, _state(nu=(0.5, 0.1, 0.0, 0, 0, 0))) - _wrench(off, _state(nu=(0.5, 0.1, 0.0, 0, 0, 0)))
    assert d[1] < 0 and d[5] > 0
    assert d[3] < 0  # the side force acts above the CG: it rolls the vehicle away from the sideslip
    d = _wrench(on, _state(nu=(0.5, 0.0, 0.1, 0, 0, 0))) - _wrench(off, _state(nu=(0.5, 0.0, 0.1, 0, 0, 0)))
    assert d[2] < 0 and d[4] < 0
    # the switch is the same as zero coefficients
    zero = Simulator(VehicleParams(body_lift_coefficient=0.0, tail_fin_area=0.0))
    np.testing.assert_array_equal(_wrench(off, x), _wrench(zero, x))


def test_weathercocking_in_a_current_is_stable_with_lift_and_not_without():
    """Deep, fins holding, the water flowing past from 20 deg off the bow (the vehicle moves through
    the water towards 20 deg): with the hull and tail lift the nose turns towards the flow's direction
    (yaw > 0); without it the Munk moment turns it away, towards broadside."""
    chi = math.radians(200.0)  # the current flows to 200 deg: relative to the water the vehicle moves to 20 deg
    current = np.array([[0.3 * math.cos(chi), 0.3 * math.sin(chi), 0.0]])
    yaw = {}
    for name, kw in (("lift", {}), ("none", {"hull_lift": False})):
        sim = Simulator(**kw)
        sim.reset(_state(depth=3.0))
        for _ in range(18 * 20):
            sim.step(np.full((1, 2), 1.95), current=current)
        yaw[name] = math.degrees(sim.state[0, 5])
    assert 0.5 < yaw["lift"] < 20.0
    assert yaw["none"] < -20.0


# --- 4. the free surface ---------------------------------------------------------------------


def _spheroid_quadrature(z_centre: float, phi: float, theta: float, a: float, R: float, n: int = 90):
    """Submerged volume fraction and centroid offset (body axes) of the spheroid by a midpoint grid."""
    g = (np.arange(n) + 0.5) / n * 2 - 1
    X, Y, Z = np.meshgrid(g * a, g * R, g * R, indexing="ij")
    inside = (X / a) ** 2 + (Y / R) ** 2 + (Z / R) ** 2 <= 1.0
    # depth of a body point: z_centre + n . r, n the earth's down axis in body axes
    nd = np.array([-math.sin(theta), math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta)])
    wet = inside & (z_centre + nd[0] * X + nd[1] * Y + nd[2] * Z > 0)
    frac = wet.sum() / inside.sum()
    centroid = np.array([X[wet].mean(), Y[wet].mean(), Z[wet].mean()]) if wet.any() else np.zeros(3)
    return frac, centroid


def test_spheroid_buoyancy_matches_a_quadrature_of_the_hull():
    """The kernel's closed form of the spheroid's submerged volume and centroid, at depths across the
    surface and attitudes of up to 40 deg, against counting the points of a grid inside the hull."""
    R, a = Simulator().model.hull_radius, 0.8
    for z_c, phi, theta in ((0.0, 0.0, 0.0), (0.05, 0.1, -0.2), (-0.06, -0.3, 0.4), (0.3, 0.2, 0.7), (-0.2, 0.0, 0.1)):
        nd = (-math.sin(theta), math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta))
        frac, ox, oy, oz = K.spheroid_buoyancy(z_c, *nd, a, R)
        q_frac, q_c = _spheroid_quadrature(z_c, phi, theta, a, R)
        assert frac == pytest.approx(q_frac, abs=0.01)
        if 0.02 < frac < 0.98:
            np.testing.assert_allclose([ox, oy, oz], q_c, atol=0.01 * a)
    assert K.spheroid_buoyancy(1.0, 0.0, 0.0, 1.0, a, R) == (1.0, 0.0, 0.0, 0.0)  # deep: all of it, at the centre
    assert K.spheroid_buoyancy(-1.0, 0.0, 0.0, 1.0, a, R)[0] == 0.0


def test_floating_modes_from_a_finite_difference_of_the_restoring_force():
    """Heave and pitch natural frequencies of the floating vehicle against an independent finite
    difference of the hydrostatic force and moment (the grid quadrature of the submerged hull): the
    waterplane's stiffness rho g A_wp and rho g I_wp come from the one spheroid that also sets the
    draught, and the pitch stiffness is W BG + the waterplane's, not B BG."""
    sim = Simulator()
    m = sim.model
    W, B, bg = m.weight, m.buoyancy, sim.params.cb_above_cg
    z0 = sim.float_depth()
    w_h, w_p = sim.floating_modes(B)

    def load(z_cg: float, theta: float) -> tuple[float, float]:
        """Heave force and pitch moment about the CG of gravity and buoyancy (body axes, fins off), the
        buoyancy integrated strip by strip: each cross-section of the spheroid is a circle in the body's
        y-z plane, cut by the waterline at a body height z* (a circular segment's area and centroid)."""
        x = np.linspace(-0.8, 0.8, 40001)
        r = m.hull_radius * np.sqrt(np.clip(1 - (x / 0.8) ** 2, 0, None))
        z_c = z_cg - bg * math.cos(theta)  # the hull's centre, bg above the CG along the body's -z
        # depth of a body point (x, y, z) from the centre: z_c - sin(theta) x + cos(theta) z; wet below z*
        z_cut = (math.sin(theta) * x - z_c) / math.cos(theta)
        c = np.clip(z_cut / np.where(r > 0, r, 1), -1, 1)
        area = np.where(r > 0, r**2 * (np.arccos(c) - c * np.sqrt(1 - c * c)), 0.0)
        zbar = np.where(area > 0, 2 * r**3 * (1 - c * c) ** 1.5 / (3 * np.where(area > 0, area, 1)), 0.0)
        nd = np.array([-math.sin(theta), 0.0, math.cos(theta)])
        dB = 1025 * GRAVITY * area  # buoyancy per length, along -nd
        vol_b = np.trapezoid(dB, x)
        fz = W * nd[2] - vol_b * nd[2]
        # moment about the CG of strip forces -dB nd at (x, 0, -bg + zbar): M_y = z F_x - x F_z
        my = np.trapezoid((-bg + zbar) * (-dB * nd[0]) - x * (-dB * nd[2]), x)
        return fz, my

    dz, dth = 1e-3, 1e-3
    k33 = -(load(z0 + dz, 0.0)[0] - load(z0 - dz, 0.0)[0]) / (2 * dz)
    k55 = -(load(z0, dth)[1] - load(z0, -dth)[1]) / (2 * dth)
    assert k33 == pytest.approx(w_h**2 * m.M[2, 2], rel=2e-3)
    assert k55 == pytest.approx(w_p**2 * m.M[4, 4], rel=2e-3)
    # and the waterplane's textbook values: rho g A_wp in heave, rho g I_wp + W BG' in pitch (BG' the
    # height of the CG below the submerged part's centroid)
    s2 = 1 - ((z0 - bg) / m.hull_radius) ** 2
    assert k33 == pytest.approx(1025 * GRAVITY * math.pi * 0.8 * m.hull_radius * s2, rel=2e-3)
    assert w_p**2 * m.M[4, 4] > 5 * B * bg  # the waterplane dominates the floating pitch stiffness
    # per vehicle: a less buoyant vehicle floats deeper, with its own frequencies
    w_h3, w_p3 = sim.floating_modes(W + 3.0)
    assert w_h3 != pytest.approx(w_h, rel=1e-3) and w_p3 != pytest.approx(w_p, rel=1e-3)


def _radiation_by_strips(depth_axis: float, R: float, a: float, rho_omega: float, k: float, kappa: float,
                         pitch: bool, n: int = 20001) -> float:  # fmt: skip
    """Strip theory by hand: each section's 2-D Haskind damping rho omega (beam - kappa e^(-k h) A_sub)^2."""
    x = np.linspace(-a, a, n)
    r = R * np.sqrt(np.clip(1 - (x / a) ** 2, 0, None))
    beam = 2 * np.sqrt(np.clip(r**2 - depth_axis**2, 0, None))
    area = np.zeros_like(x)
    for i, ri in enumerate(r):
        if ri > 0:
            c = min(max(-depth_axis / ri, -1.0), 1.0)
            area[i] = (math.acos(c) - c * math.sqrt(1 - c * c)) * ri * ri
    f = beam - kappa * math.exp(-k * max(depth_axis, 0.0)) * area
    return rho_omega * float(np.trapezoid(f**2 * (x**2 if pitch else 1.0), x))


def test_radiation_damping_by_strips_from_the_surface_to_the_deep():
    """One formula from the piercing to the submerged hull: the kernel's damping at the floating draught,
    across the transition and below against a strip integration by hand; its limits are the waterplane's
    long-wave term (rho omega beam^2 per length) and Ogilvie's submerged circle; it fades with depth."""
    on, off = Simulator(), Simulator(surface_effects=False)
    m = on.model
    R, e = m.hull_radius, on.envp[0]
    rh, kh, kap_h = e[K.E_RADH : K.E_RADH + 3]
    rp, kp, kap_p = e[K.E_RADP : K.E_RADP + 3]
    assert rh == pytest.approx(1025 * on.floating_modes(m.buoyancy)[0])
    assert kap_h == pytest.approx(kh * (1 + m.lateral_k))
    for z_axis in (on.float_depth() + m.r_b[2], -0.05, 0.0, 0.06, 0.12, 0.3):
        x = _state(depth=z_axis - m.r_b[2], nu=(0, 0, 0.1, 0, 0.05, 0))
        d = _wrench(on, x) - _wrench(off, x)
        # the heave and pitch parts that are the radiation damping's: the hydrostatics differ too
        b33 = _radiation_by_strips(z_axis, R, 0.8, rh, kh, kap_h, False)
        b55 = _radiation_by_strips(z_axis, R, 0.8, rp, kp, kap_p, True)
        xs = _state(depth=z_axis - m.r_b[2])
        ds = _wrench(on, xs) - _wrench(off, xs)
        assert d[2] - ds[2] == pytest.approx(-b33 * 0.1, rel=2e-3, abs=1e-6)
        assert d[4] - ds[4] == pytest.approx(-b55 * 0.05, rel=2e-3, abs=1e-7)
    # the limits: a thin piercing section (kappa = 0) is the waterplane's term, deep down Ogilvie's
    s3 = (1 - 0.3**2) ** 1.5
    assert _radiation_by_strips(0.3 * R, R, 0.8, 1.0, kh, 0.0, False) == pytest.approx(
        16 / 3 * 0.8 * R**2 * s3, rel=1e-4
    )
    ogilvie = 1.0 * (2 * math.pi * kh) ** 2 * math.exp(-2 * kh * 2.0) * 16 / 15 * 0.8 * R**4
    assert _radiation_by_strips(2.0, R, 0.8, 1.0, kh, 2 * kh, False) == pytest.approx(ogilvie, rel=1e-4)
    # the floating heave damping ratio is small: the inertia term nearly cancels the waterplane's
    zeta = _radiation_by_strips(on.float_depth() + m.r_b[2], R, 0.8, rh, kh, kap_h, False) / (2 * m.M[2, 2] * rh / 1025)
    assert 0.005 < zeta < 0.05
    x = _state(depth=5.0, nu=(0, 0, 0.1, 0, 0.05, 0))
    deep = _wrench(on, x) - _wrench(off, x)
    assert abs(deep[2]) < 1e-6 and abs(deep[4]) < 1e-6  # 5 m deep: it has faded


def test_surfacing_settles_sooner_and_the_vehicle_does_not_fly_out():
    """Released at 1 m with the fins off: it rises to the surface and floats. With the spheroid's
    waterplane and the radiation damping it stays within +-1 cm of its floating depth after 13 s
    (measured 11.1 s, overshoot 4.2 cm); with the paper preset's circular section and no radiation
    damping after 16.7 s (overshoot 5.3 cm)."""
    out = {}
    for name, kw in (("on", {}), ("off", {"surface_effects": False})):
        sim = Simulator(**kw)
        fd = sim.float_depth()
        sim.reset(_state(depth=1.0))
        z = []
        for _ in range(18 * 30):
            sim.step(np.zeros((1, 2)))
            z.append(sim.state[0, 2])
        z = np.array(z)
        outside = np.flatnonzero(np.abs(z - fd) > 0.01)
        out[name] = ((outside[-1] + 1) * DT, fd - z.min())
    assert out["on"][0] < 13.0 and out["off"][0] > 15.0
    assert out["on"][1] < out["off"][1] < 0.1
    # shot upwards at 2 m/s from 1 m: it breaks the surface and falls back, it does not fly away
    sim = Simulator()
    sim.reset(_state(depth=1.0, nu=(0, 0, -2.0, 0, 0, 0)))
    z = []
    for _ in range(18 * 20):
        sim.step(np.zeros((1, 2)))
        z.append(sim.state[0, 2])
    assert min(z) > -0.5 and abs(z[-1] - sim.float_depth()) < 0.02


# --- presets, switches, layouts --------------------------------------------------------------


def test_presets_set_the_switches_unless_given():
    assert all(not getattr(TaskConfig.from_kwargs(preset="paper"), s) for s in PHYSICS_SWITCHES)
    assert all(getattr(TaskConfig(), s) for s in PHYSICS_SWITCHES)
    cfg = TaskConfig.from_kwargs(preset="paper", hull_lift=True)
    assert cfg.hull_lift and not cfg.fin_dynamics
    assert set(PRESETS) == {"full", "paper"}
    assert TaskConfig.from_kwargs(preset=None) == TaskConfig()
    for bad in ("fancy", 1, ["paper"]):
        with pytest.raises(ValueError, match="unknown preset"):
            TaskConfig.from_kwargs(preset=bad)
    with pytest.raises(ValueError, match="fin_dynamics"):
        TaskConfig(fin_dynamics="yes")  # type: ignore[arg-type]


def test_paper_preset_equals_a_kernel_without_the_new_terms():
    """Each switch off gives the numbers of a model whose terms are zero: with every switch off and the
    new vehicle coefficients zeroed (no lift, no inflow law), the trajectories agree bit for bit."""
    zeroed = VehicleParams(body_lift_coefficient=0.0, tail_fin_area=0.0, inflow_strouhal=0.0)
    a = Simulator(**PAPER_PHYSICS)
    b = Simulator(zeroed, fin_dynamics=False, surface_effects=False)
    cur = np.array([[0.3, -0.2, 0.05]])
    for k in range(200):
        f = np.full((1, 2), 3.0 if k % 3 else 1.0)
        a.step(f, current=cur)
        b.step(f, current=cur)
    np.testing.assert_array_equal(a.state, b.state)


def _tiles(table: tuple[tuple[str, int, str], ...], offsets: dict[str, int], total: int) -> None:
    k = 0
    for name, width, unit in table:
        assert offsets[name] == k and width >= 1 and unit
        k += width
    assert k == total and len(offsets) == len(table)


def test_packed_layouts_tile_their_tables():
    _tiles(K.CONSTANTS, K._P, K.N_CONST)
    _tiles(K.VEHICLE_CONSTANTS, K._E, K.N_ENVP)
    _tiles(K.BLOCK_ROWS, K._R, K.N_ROWS)
    _tiles(T.TASK_CONSTANTS, T._C, T.N_CFG)
    assert K.BLOCK_SIZE == K.N_ROWS * K.LANES
    with pytest.raises(ValueError):
        K.layout((("a", 1, "m"), ("a", 2, "m")))


def test_kernel_tables_are_task_steps_signature_and_its_table():
    from numba import njit

    from buv_gym.envs import boundary as B
    from buv_gym.envs import step as S

    params = list(inspect.signature(S.task_step.py_func).parameters)
    assert params == [name for name, *_ in S.KERNEL_CALL]
    assert list(S.KERNEL_RECORDS) == ["state", "schedule", "vehicle", "shared", "outputs", "call"]
    venv = gym.make_vec("BUVDepth-v0", num_envs=5, vectorization_mode="vector_entry_point", task=None)
    venv.reset(seed=0)
    venv.step(np.zeros((5, 1), dtype=np.float32))
    task = venv.unwrapped.task
    # the table describes the task's own arrays (the same memory), field by field
    arrays = {"state": task.sim.state, "freq": task.sim.freq, "cfg": task.packed, "sp_times": task.sp_times,
              "envp": task.sim.envp, "obs": task.obs, "info": task.info, "noise": task.noise}  # fmt: skip
    addresses = task.kernel.addresses()
    for name, a in arrays.items():
        assert addresses[name] == a.ctypes.data, name

    # and the kernel rebuilds them as they are: shape, strides (the info array's rows are padded), values
    @njit
    def seen(table):
        info, state, noise = B.field(table, "info"), B.field(table, "state"), B.field(table, "noise")
        return (info.shape, info.strides, state.shape, state[3, 4], noise.shape, noise[4, 2, 1],
                B.field(table, "dt"), B.field(table, "n_sub"))  # fmt: skip

    info_shape, info_strides, state_shape, x34, noise_shape, n421, dt, n_sub = seen(task.kernel.row())
    assert info_shape == task.info.shape and info_strides == task.info.strides
    assert not task.info.flags.c_contiguous  # the padded rows are what is tested here
    assert state_shape == (5, 12) and x34 == task.sim.state[3, 4]
    assert noise_shape == task.noise.shape and n421 == task.noise[4, 2, 1]
    assert (dt, n_sub) == (task.sim.dt, task.sim.n_substeps)

    sources = task.kernel.sources()
    with pytest.raises(ValueError, match="missing fields"):
        B.KernelTable({"state": task.sim.state})
    with pytest.raises(ValueError, match="field 'state' takes a float64 array of 2 dimensions, got float32"):
        B.KernelTable({**sources, "state": task.sim.state.astype(np.float32)})
    with pytest.raises(ValueError, match="field 'obs' takes a C-contiguous array"):
        B.KernelTable({**sources, "obs": np.zeros((12, 5)).T})


def test_branch_free_exponential_matches_libm():
    xs = np.linspace(0.0, 20.0, 20001)
    rel = np.array([branchfree.exp_neg(x) for x in xs]) / np.exp(-xs) - 1.0
    assert np.abs(rel).max() < 1e-9
    assert branchfree.exp_neg(35.0) == branchfree.exp_neg(20.0) == pytest.approx(math.exp(-20.0), rel=1e-9)


# --- the fidelity corrections of the one-hull model ---------------------------------------------


def test_the_paper_preset_is_bit_identical_to_its_stored_trajectories():
    """The stored trajectories of the paper preset (tests/paper_reference.py, written before the default
    model's corrections) are reproduced bit for bit: observations, rewards and info."""
    import paper_reference as ref

    stored = np.load(ref.PATH)
    now = ref.trajectories()
    assert set(stored.files) == set(now)
    for key in stored.files:
        np.testing.assert_array_equal(now[key], stored[key], err_msg=key)


@pytest.mark.parametrize("margin", [3.0, 20.0])
def test_each_vehicle_starts_at_rest_at_its_own_floating_depth(margin):
    """A randomised buoyancy margin: with the fins off the vehicle stays where it starts (at rest), its
    radiation constants are its own vehicle's, and the shallowest setpoint is below its floating depth."""
    env = gym.make(
        "BUVDepth-v0", task=None, buoyancy_margin_range=(margin, margin), scenario="constant", target_depth=2.0
    )
    _, info = env.reset(seed=0)
    task = env.unwrapped.task
    start = info["depth"]
    nominal = Simulator().float_depth()
    assert (start > nominal) if margin < 12.0 else (start < nominal)
    for _ in range(36):
        _, _, _, _, info = env.step(np.array([-1.0], dtype=np.float32))
    assert abs(info["depth"] - start) < 1e-6
    sim = task.sim
    expect = sim.radiation_constants(sim.model.weight + margin, 1.0, 0)
    np.testing.assert_allclose(sim.envp[0, K.E_RADH : K.E_RADH + 6], expect)
    assert not np.allclose(expect, Simulator().envp[0, K.E_RADH : K.E_RADH + 6])
    assert task.setpoint_bounds[0] == pytest.approx(round(start + 0.05, 3), abs=1e-3)


def test_a_vector_env_of_mixed_vehicles_takes_the_least_buoyant_ones_setpoint_range():
    """With a randomised margin every sub-env shares one setpoint range: that of the least buoyant vehicle
    the range can draw (it floats deepest), and each sub-env still starts at rest at its own depth."""
    from buv_gym.envs.config import floating_depth

    cfg = TaskConfig(buoyancy_margin_range=(6.0, 18.0))
    assert cfg.setpoint_bounds()[0] == pytest.approx(round(floating_depth(cfg.vehicle, True, 6.0) + 0.05, 3))
    assert cfg.setpoint_bounds()[0] > TaskConfig().setpoint_bounds()[0]
    env = gym.make_vec("BUVDepth-v0", task=None, num_envs=16, vectorization_mode="vector_entry_point",
                       buoyancy_margin_range=(6.0, 18.0), scenario="constant", target_depth=2.0)  # fmt: skip
    _, info = env.reset(seed=3)
    start = info["depth"].copy()
    assert np.ptp(start) > 1e-3  # their own depths
    for _ in range(18):
        _, _, _, _, info = env.step(-np.ones((16, 1), dtype=np.float32))
    np.testing.assert_allclose(info["depth"], start, atol=1e-6)


def test_the_water_accelerates_through_a_vertical_currents_profile_by_hand():
    """A 0.2 m/s vertical current vanishing at the surface over 2 m: inside the layer the water accelerates
    by w dw/dz; at rest the vehicle feels (rho V_sub + A33) times it (Froude-Krylov and added mass, Auton
    et al. 1988); below the layer, in still water and under the paper preset nothing."""
    sim = Simulator()
    m = sim.model
    x = _state(depth=1.0)
    a_f = 0.1 * 0.2 / 2.0  # w(1 m) dw/dz
    kw = dict(current=(0.0, 0.0, 0.1))
    d = sim.derivative(x, 0.0, (0, 0), (0, 0), (math.pi / 2,) * 2, current_accel=a_f, **kw)
    d0 = sim.derivative(x, 0.0, (0, 0), (0, 0), (math.pi / 2,) * 2, **kw)
    force = m.M @ (d[6:] - d0[6:])
    expect = (m.buoyancy / GRAVITY + m.M_A[2, 2]) * a_f
    assert force[2] == pytest.approx(expect, rel=1e-9)
    assert 0.5 < expect < 1.0 and abs(force[0]) < 1e-12 and abs(force[1]) < 1e-12
    # the env supplies w dw/dz inside the layer only
    assert T.vertical_profile_slope(1.0, 2.0) == 0.5 and T.vertical_profile_slope(3.0, 2.0) == 0.0
    assert T.vertical_profile_slope(1.0, 0.0) == 0.0
    env = gym.make("BUVDepth-v0", task=None, current_vertical_fixed=0.2, scenario="constant", target_depth=1.0)
    env.reset(seed=0, options={"initial_state": {"depth": 1.0}})
    assert env.unwrapped.task.vc[0, 3] == pytest.approx(0.2 * 0.5 * 0.2 * 0.5)
    paper = Simulator(**PAPER_PHYSICS)
    dp = paper.derivative(x, 0.0, (0, 0), (0, 0), (math.pi / 2,) * 2, current_accel=a_f, **kw)
    np.testing.assert_array_equal(dp, paper.derivative(x, 0.0, (0, 0), (0, 0), (math.pi / 2,) * 2, **kw))


def test_the_shipped_radiation_polynomials_fit_the_strip_integrals():
    """free_surface.RADIATION_POLYS (printed by scripts/fit_radiation_polys.py) against the strip integrals
    computed afresh on another grid: within 1e-4 of each integral's largest value, zero where dry."""
    from buv_gym.dynamics.free_surface import radiation_integrals, radiation_tables

    tab = radiation_tables(n=161, points=2001)
    deltas = np.linspace(-1.0, 1.0, 161)
    fit = np.array([radiation_integrals(d) for d in deltas]).T
    for k in range(4):
        assert np.abs(fit[k] - tab[k]).max() < 1e-4 * tab[k].max()
    assert np.all(radiation_integrals(-1.0) == 0.0)
    # deep down every section is submerged: T_AA = pi^2 int (1 - u^2)^2 du = 16/15 pi^2
    assert radiation_integrals(1.0)[1] == pytest.approx(16 / 15 * math.pi**2, rel=1e-4)
