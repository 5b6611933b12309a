"""Physics of the simulator: structure of the model, conservation laws, hand-computed checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from buv_gym.dynamics import branchfree, fossen
from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.accuracy import compare_with_solve_ivp
from buv_gym.dynamics.params import VehicleModel, VehicleParams
from buv_gym.dynamics.simulator import CONTROL_DT, PAPER_PHYSICS, Simulator
from buv_gym.dynamics.thrust import ThrustTable, load_thrust_table

MODEL = VehicleModel.from_params(VehicleParams())


def deep_state(depth: float = 3.0, nu: np.ndarray | None = None) -> np.ndarray:
    s = np.zeros(12)
    s[2] = depth
    if nu is not None:
        s[6:] = nu
    return s


@pytest.mark.parametrize("scale", [1.0, 0.5, 1.5])
def test_mass_matrix_symmetric_positive_definite(scale):
    sim = Simulator()
    sim.reset_params(added_mass_scale=scale)
    M = sim.M_RB + sim.M_A0 * sim.envp[0, K.E_ADDED]
    assert sim.envp[0, K.E_ADDED] == scale
    np.testing.assert_allclose(M, M.T, atol=1e-12)
    assert np.linalg.eigvalsh(M).min() > 0.1
    np.testing.assert_allclose(sim.M_inv[0] @ M, np.eye(6), atol=1e-10)


def test_added_mass_matches_spheroid_figures():
    """Lamb's k-factors for the 1.6 m x 0.19 m hull: heave ~29 kg, pitch ~3.1 kg m^2."""
    A = MODEL.M_A
    assert 25.0 < A[2, 2] < 33.0
    assert 2.5 < A[4, 4] < 4.5


@pytest.mark.parametrize("seed", range(5))
def test_coriolis_does_no_work(seed):
    nu = np.random.default_rng(seed).normal(size=6)
    out = np.empty(6)
    for M in (MODEL.M_RB, MODEL.M_A, MODEL.M):
        fossen.coriolis_times_nu_into(np.ascontiguousarray(M), nu, out)
        assert abs(nu @ out) < 1e-12 * (1 + np.abs(nu).sum() ** 3)
        C = fossen.coriolis_from_mass(M, nu)
        np.testing.assert_allclose(C, -C.T, atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_damping_power_is_dissipative(seed):
    """With fins still and no current: nu^T (M nu_dot + g) = -nu^T D(nu) nu < 0."""
    sim = Simulator()
    nu = np.random.default_rng(seed).normal(scale=0.3, size=6)
    x = deep_state(3.0, nu)
    x[3:5] = np.random.default_rng(seed + 10).normal(scale=0.1, size=2)
    dx = sim.derivative(x, 0.0, np.zeros(2), np.zeros(2), np.full(2, math.pi / 2))
    g = fossen.restoring(MODEL.weight, MODEL.buoyancy, x[3], x[4], MODEL.r_g, MODEL.r_b)
    power = nu @ (MODEL.M @ dx[6:] + g)
    # fin plates also damp surge when they face the flow (delta = 90 deg)
    lin = (MODEL.d_lin + MODEL.d_quad * np.abs(nu)) * nu
    assert power < 0
    assert power <= -(nu @ lin) + 1e-9


def test_mechanical_energy_decreases_when_neutrally_buoyant():
    """W = B, fins still: kinetic + restoring potential energy never grows, and decays."""
    sim = Simulator(VehicleParams(buoyancy_margin=0.0, diameter=0.186))
    sim.reset(deep_state(4.0, np.array([0.3, -0.2, 0.25, 0.5, -0.3, 0.2])))
    bg = -MODEL.r_b[2]

    def energy() -> float:
        x = sim.state[0]
        kinetic = 0.5 * x[6:] @ sim.model.M @ x[6:]
        potential = sim.model.buoyancy * bg * (1 - math.cos(x[3]) * math.cos(x[4]))
        return kinetic + potential

    e = [energy()]
    for _ in range(18 * 20):
        sim.step(np.zeros((1, 2)))
        e.append(energy())
    e = np.array(e)
    assert np.all(np.diff(e) <= 1e-9)
    assert e[-1] < 0.05 * e[0]


def test_terminal_rise_speed_matches_hand_computation():
    """Fins still, deep: buoyancy margin = heave drag.

    By hand: 12 N = Z_ww w^2 + Z_w w with Z_ww = 1/2 rho Cd pi a b
    = 0.5 * 1025 * 0.8 * pi * 0.8 * 0.09534 = 98.23 kg/m and Z_w = 10 kg/s, so
    w = (-10 + sqrt(10^2 + 4 * 98.23 * 12)) / (2 * 98.23) = 0.3023 m/s (upward).
    """
    zww = 0.5 * 1025 * 0.8 * math.pi * 0.8 * MODEL.hull_radius
    assert MODEL.hull_radius == pytest.approx(0.09534, abs=1e-5)
    w_hand = (-10 + math.sqrt(100 + 4 * zww * 12)) / (2 * zww)
    assert w_hand == pytest.approx(0.3023, abs=2e-4)
    sim = Simulator()
    sim.reset(deep_state(5.0))
    for _ in range(18 * 10):
        sim.step(np.zeros((1, 2)))
    w = sim.state[0, 8]
    assert -w == pytest.approx(w_hand, rel=2e-3)
    assert abs(sim.state[0, 4]) < 1e-6  # rises level


def test_floats_at_surface_and_does_not_fly_out():
    sim = Simulator()
    z0 = sim.float_depth()
    assert 0.0 < z0 < 2 * MODEL.hull_radius
    for _ in range(18 * 30):
        sim.step(np.zeros((1, 2)))
    assert sim.depth[0] == pytest.approx(z0, abs=1e-6)
    # released from 1.5 m it rises, breaks the surface a little and settles back to float
    sim.reset(deep_state(1.5))
    depths = []
    for _ in range(18 * 60):
        sim.step(np.zeros((1, 2)))
        depths.append(sim.depth[0])
    assert min(depths) > z0 - 2 * MODEL.hull_radius  # never leaves the water entirely
    assert depths[-1] == pytest.approx(z0, abs=0.01)


def test_symmetric_side_fins_give_no_roll_or_yaw():
    sim = Simulator()
    for k in range(18 * 20):
        sim.step(np.full((1, 2), 3.0 if (k // 9) % 2 else 1.0))
    x = sim.state[0]
    assert sim.depth[0] > 1.0  # the fins did work
    for i in (1, 3, 5, 7, 9, 11):  # y, phi, psi, v, p, r
        assert abs(x[i]) < 1e-12


def test_asymmetric_side_fins_yaw_the_vehicle():
    sim = Simulator()
    for _ in range(18 * 5):
        sim.step(np.array([[3.0, 1.0]]))
    assert abs(sim.state[0, 5]) > 1e-3 and abs(sim.state[0, 3]) > 1e-4


def test_fin_pitch_moment_pitches_bow_up():
    """Side fins aft of the CG (x = r3 < 0, the paper's eq. 15) push the stern down: bow up (theta > 0)
    by a few degrees; mirrored fins (r3 > 0) pitch the bow down by as much under the paper's physics."""
    trims = {}
    for r3 in (-0.07, 0.07):
        sim = Simulator(VehicleParams(r3=r3), **PAPER_PHYSICS)
        th = []
        for _ in range(18 * 20):
            sim.step(np.full((1, 2), 3.0))
            th.append(sim.trim[0])
        trims[r3] = math.degrees(np.mean(th[18 * 5 :]))
    assert 1.0 < trims[-0.07] < 15.0
    assert trims[0.07] == pytest.approx(-trims[-0.07], abs=1e-6)


def test_vehicle_drifts_with_the_current():
    """Drag acts on nu_r = nu - nu_c: left alone deep in a 0.3 m/s current it takes it up."""
    p = VehicleParams(buoyancy_margin=0.0, diameter=0.186)
    sim = Simulator(p)
    sim.reset(deep_state(4.0))
    current = np.array([[0.3, 0.0, 0.0]])
    for _ in range(18 * 120):
        sim.step(np.zeros((1, 2)), current=current)
    ground_u = sim.state[0, 6]
    assert ground_u == pytest.approx(0.3, rel=0.02)
    assert sim.state[0, 0] > 20.0


def test_rk4_matches_solve_ivp_over_60s_with_fins_working():
    """Default settings (2 RK4 substeps, ripple on) vs DOP853 at rtol 1e-11.

    The fin schedule switches like SMC (0-3 Hz each step); the neutral angle follows each solution's
    own trim, continuously (the 2 deg quantiser can flip on a difference far below the bound: the test
    below). Required: depth error < 1 mm, trim error < 0.01 deg.
    """
    r = compare_with_solve_ivp(duration=60.0)
    assert r["final_depth_m"] > 3.0  # the vehicle really went down
    assert r["depth_error_m"] < 1e-3
    assert r["trim_error_deg"] < 0.01
    assert r["phase_error_rad"] < 1e-9


@pytest.mark.parametrize(
    ("schedule", "ripple", "current"),
    [("constant 3 Hz", True, "current"), ("chattering (SMC-like)", True, "current"), ("square 0/3 Hz, 1/3 s", True,
      "no current"), ("constant 2 Hz", False, "current")],
)  # fmt: skip
def test_two_substeps_hold_the_accuracy_bound_on_the_schedule_set(schedule, ripple, current):
    """The default integration against DOP853 with a continuous trim compensation (the integration's
    own error; the worst case of the whole set is in the README, ``python -m buv_gym.dynamics.accuracy``)."""
    from buv_gym.dynamics.accuracy import CURRENTS, SCHEDULES, TRIM_BOUND_DEG, kernel_run, reference_run

    sched = SCHEDULES[schedule](360)  # 20 s
    ref_depth, ref_trim = reference_run(sched, ripple, CURRENTS[current], angle_step=0.0)
    errors = {}
    for n in (1, 2):
        depth, trim, _ = kernel_run(sched, n, ripple, CURRENTS[current], angle_step=0.0)
        errors[n] = (np.abs(depth - ref_depth).max(), np.degrees(np.abs(trim - ref_trim).max()))
    assert errors[2][0] < 0.3e-3 and errors[2][1] < TRIM_BOUND_DEG / 5
    assert errors[2][0] < errors[1][0]  # more substeps, closer


def test_the_quantiser_not_the_integration_makes_quantised_runs_part():
    """With the 2 deg quantiser a tiny difference can flip the neutral angle: two runs whose trims start
    1e-9 rad apart, either side of a step boundary (1 deg), part by thousands of times more than the
    same two runs without the quantiser (measured: 0.0031 deg against 1.7e-7 deg at 3 Hz from the
    surface), so a quantised comparison measures the quantiser, not the integration."""
    from buv_gym.dynamics.simulator import NEUTRAL_ANGLE_STEP

    def run(trim0: float, step: float) -> np.ndarray:
        sim = Simulator()
        x = np.zeros(12)
        x[2], x[4] = sim.float_depth(), trim0
        sim.reset(x)
        trims = []
        for _ in range(1080):
            d = np.full((1, 2), K.trim_compensated_angle(sim.state[0, 4], True, step))
            sim.step(np.full((1, 2), 3.0), d)
            trims.append(sim.state[0, 4])
        return np.array(trims)

    edge = 0.5 * NEUTRAL_ANGLE_STEP
    quantised = np.degrees(np.abs(run(edge - 1e-9, NEUTRAL_ANGLE_STEP) - run(edge + 1e-9, NEUTRAL_ANGLE_STEP)).max())
    smooth = np.degrees(np.abs(run(edge - 1e-9, 0.0) - run(edge + 1e-9, 0.0)).max())
    assert quantised > 1e3 * smooth and quantised > 1e-3


def test_thrust_table_interpolation():
    table = MODEL.side_thrust
    f, t = table.frequency, table.thrust
    np.testing.assert_allclose(table(f), t)
    mid = 0.5 * (f[10] + f[11])
    assert table(mid) == pytest.approx(0.5 * (t[10] + t[11]))
    assert table(5.0) == pytest.approx(t[-1])  # held beyond the table
    assert table(0.0) == 0.0
    assert table.max_frequency == 3.0
    # the shipped table follows its stated law T = 1/2 rho C_T S (2 pi f A)^2
    expected = 0.5 * 1025 * 1.44 * 0.015 * (2 * math.pi * 3.0 * 0.06) ** 2
    assert table(3.0) == pytest.approx(expected, rel=1e-6)


def test_a_thrust_table_is_read_again_when_its_file_changes(tmp_path):
    f = tmp_path / "t.csv"
    f.write_text("0,0\n1,2\n2,5\n")
    a, b = load_thrust_table(f), load_thrust_table(f)
    assert a is b  # the same file read twice: one parse
    with pytest.raises(ValueError, match="read-only"):
        a.thrust[1] = 9.0  # a cached table cannot be changed under the envs that share it
    f.write_text("0,0\n1,3\n2,5\n")  # the same size, within the same clock tick
    c = load_thrust_table(f)
    assert c is not a and c(1.0) == 3.0 and a(1.0) == 2.0


def test_thrust_table_rejects_bad_files(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("frequency_hz,thrust_n\n0,0\n1,-2\n")
    with pytest.raises(ValueError, match=r"thrust must be in \[0, 5000\] N"):
        load_thrust_table(bad)
    bad.write_text("0,0\n2,1\n1,3\n")
    with pytest.raises(ValueError, match="strictly increasing"):
        load_thrust_table(bad)
    bad.write_text("0,0\n1,abc\n")
    with pytest.raises(ValueError, match="not a number"):
        load_thrust_table(bad)
    with pytest.raises(FileNotFoundError):
        load_thrust_table(tmp_path / "missing.csv")
    with pytest.raises(ValueError, match="first row"):
        ThrustTable(np.array([0.5, 1.0]), np.array([1.0, 2.0]), "x")


def test_fin_thrust_ripples_with_mean_of_table():
    """Instantaneous thrust averages to the table value over a fin cycle, ripple at 2 f."""
    tbar = 7.0
    phases = np.linspace(0, 2 * math.pi, 1000, endpoint=False)
    vals = np.array([K.side_fin_thrust_now(tbar, ph, 1.0) for ph in phases])
    assert vals.mean() == pytest.approx(tbar, rel=1e-9)
    assert vals.max() == pytest.approx(2 * tbar) and vals.min() == pytest.approx(0.0, abs=1e-9)
    assert K.side_fin_thrust_now(tbar, 1.0, 0.0) == tbar  # cycle-averaged switch


def test_fin_phase_continuous_across_frequency_changes():
    """The phase advances with the fins' actual frequency (the drive's state), continuously."""
    for kw in ({}, PAPER_PHYSICS):
        sim = Simulator(**kw)
        expected = np.zeros(2)
        for f in (3.0, 1.2, 0.0, 2.5, 2.5, 0.7):
            sim.step(np.full((1, 2), f))
            expected = (expected + 2 * math.pi * sim.freq[0] * CONTROL_DT) % (2 * math.pi)
            np.testing.assert_allclose(sim.phase[0], expected, atol=1e-12)
        if kw:
            np.testing.assert_allclose(sim.freq[0], 0.7)  # instant: the command itself


def test_ripple_switch_changes_force_not_mean_motion():
    rip, avg = Simulator(fin_ripple=True), Simulator(fin_ripple=False)
    fz_r, fz_a = [], []
    for _ in range(18 * 10):
        fz_r.append(rip.step(np.full((1, 2), 2.0))[0])
        fz_a.append(avg.step(np.full((1, 2), 2.0))[0])
    assert np.std(fz_r[18:]) > 3.0 and np.std(fz_a[18:]) < 0.5
    assert rip.depth[0] == pytest.approx(avg.depth[0], abs=0.02)


def test_trim_compensated_angle_quantised_in_2_deg_steps():
    step = math.radians(2.0)
    for theta_deg in (-7.3, -3.0, -0.9, 0.0, 0.99, 1.01, 4.4):
        d = math.degrees(K.trim_compensated_angle(math.radians(theta_deg), True, step))
        assert d == pytest.approx(90.0 + 2.0 * math.floor(theta_deg / 2.0 + 0.5), abs=1e-9)
        assert abs(d - (90.0 + theta_deg)) <= 1.0 + 1e-9
    assert K.trim_compensated_angle(0.3, False, step) == pytest.approx(math.pi / 2)


def test_compensated_thrust_is_vertical_in_ned():
    """delta = 90 deg + theta turns the fin thrust (cos d, 0, sin d) onto the NED vertical."""
    for theta in (-0.2, -0.05, 0.1):
        d = K.trim_compensated_angle(theta, True, 0.0)
        R = fossen.rotation_zyx(0.0, theta, 0.0)
        f_ned = R @ np.array([math.cos(d), 0.0, math.sin(d)])
        np.testing.assert_allclose(f_ned, [0.0, 0.0, 1.0], atol=1e-12)


def test_submerged_fraction_is_monotone_and_bounded():
    r = MODEL.hull_radius
    zs = np.linspace(-2 * r, 2 * r, 201)
    frac = np.array([K.submerged_fraction(z, r) for z in zs])
    assert frac[0] == 0.0 and frac[-1] == 1.0
    assert np.all(np.diff(frac) >= 0)
    assert K.submerged_fraction(0.0, r) == pytest.approx(0.5)


def test_polynomial_acos_matches_libm():
    """The branch-free acos of the free surface is within a few ulp of libm on all of [-1, 1]."""
    cs = np.concatenate([np.linspace(-1.0, 1.0, 40_001), [-1.0, -0.5, 0.5, 1.0, np.nextafter(0.5, 1.0), -0.0]])
    err = max(abs(branchfree.acos_poly(c) - math.acos(c)) for c in cs)
    assert err <= 4.5e-16
    assert branchfree.acos_poly(1.0) == 0.0 and branchfree.acos_poly(-1.0) == math.pi


def test_submerged_fraction_matches_the_circular_segment_formula():
    r = MODEL.hull_radius
    for z in np.linspace(-1.2 * r, 1.2 * r, 2001):
        c = min(max(-z / r, -1.0), 1.0)
        exact = (math.acos(c) - c * math.sqrt(1.0 - c * c)) / math.pi
        assert abs(K.submerged_fraction(z, r) - exact) <= 1e-15
    assert K.submerged_fraction(5.0, r) == 1.0 and K.submerged_fraction(-5.0, r) == 0.0


def test_mass_inverse_block_layout_per_vehicle():
    """Each vehicle's M^-1 (nominal or added-mass randomised) sits in its own lane of M_lanes."""
    sim = Simulator(n=11)
    sim.reset_params(index=9, added_mass_scale=1.3)
    nominal = np.linalg.inv(MODEL.M_RB + MODEL.M_A)
    scaled = np.linalg.inv(MODEL.M_RB + 1.3 * MODEL.M_A)
    M_inv = sim.M_inv
    assert M_inv.shape == (11, 6, 6)
    for e in range(11):
        np.testing.assert_allclose(M_inv[e], scaled if e == 9 else nominal, rtol=1e-14)
        lane = sim.M_lanes.reshape(-1, 36, K.LANES)[e // K.LANES, :, e % K.LANES]
        np.testing.assert_array_equal(lane, M_inv[e].reshape(36))


def test_bad_vehicle_parameters_raise():
    with pytest.raises(ValueError, match="mass"):
        VehicleParams(mass=-1.0)
    with pytest.raises(ValueError, match="linear_damping"):
        VehicleParams(linear_damping=(1.0, 2.0))
    with pytest.raises(ValueError, match="diameter"):
        VehicleModel.from_params(VehicleParams(mass=60.0))
    with pytest.raises(ValueError, match="dt"):
        Simulator(dt=0.0)


def test_table_lookup_matches_numpy_interp():
    table = MODEL.side_thrust
    xs = np.concatenate([np.linspace(-1, 4, 2001), table.frequency])
    ours = np.array([K.table_lookup(x, table.frequency, table.thrust) for x in xs])
    np.testing.assert_allclose(ours, np.interp(xs, table.frequency, table.thrust), rtol=1e-14, atol=1e-14)


def test_polynomial_sincos_matches_libm():
    xs = np.concatenate([np.linspace(-1000.0, 1000.0, 20001), np.linspace(-4.0, 4.0, 20001)])
    s, c = zip(*(fossen.sincos(x) for x in xs), strict=True)
    assert np.abs(np.array(s) - np.sin(xs)).max() < 5e-16
    assert np.abs(np.array(c) - np.cos(xs)).max() < 5e-16
