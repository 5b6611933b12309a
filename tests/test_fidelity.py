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
from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.params import GRAVITY, VehicleParams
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


def test_thrust_builds_up_by_wagners_function_by_hand():
    """With an instant drive, the first period's mean thrust from rest is T(3 Hz) times the period's
    mean of Wagner's function over the travel ds = (4 A f + wake speed) dt / (c/2) (the hull at rest)."""
    prm = VehicleParams(fin_slew_rate=1000.0)
    sim = Simulator(prm)
    sim.step(np.full((1, 2), 3.0))
    ds = (4 * prm.fin_stroke * 3.0 + prm.fin_wake_speed) * DT / (0.5 * prm.fin_chord)
    mean_exp = [(1 - math.exp(-b * ds)) / (b * ds) for b in (K.WAGNER_B1, K.WAGNER_B2)]
    phi_mean = 1.0 - K.WAGNER_A1 * mean_exp[0] - K.WAGNER_A2 * mean_exp[1]
    steady = float(sim.model.side_thrust(3.0))
    assert sim.tbar[0, 0] == pytest.approx(steady * phi_mean, rel=1e-12)
    assert 0.5 < phi_mean < 0.6  # half at once, a little more over the first period
    for _ in range(18 * 5):
        sim.step(np.full((1, 2), 3.0))
    assert sim.tbar[0, 0] == pytest.approx(steady, rel=0.01)  # built up after 5 s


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
    env = gym.make("BUVDepth-v0")
    obs, info = env.reset(seed=0)
    assert obs[7] == 0.0 and info["fin_frequency_left"] == 0.0
    for _ in range(3):
        obs, _, _, _, info = env.step(np.array([1.0], dtype=np.float32))
    assert info["fin_command_left"] == 3.0
    assert obs[7] == pytest.approx(1.5) and info["fin_frequency_left"] == pytest.approx(1.5)
    obs, info = env.reset(seed=1)
    task = env.unwrapped.task
    assert obs[7] == 0.0 and np.all(task.sim.lag == 0.0) and np.all(task.sim.tbar == 0.0)
    env_paper = gym.make("BUVDepth-v0", preset="paper")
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
    (Y_uv, Y_ur, Z_uw, Z_uq, M_uw, M_uq, N_uv, N_ur) against the formulas of params.py."""
    on, off = Simulator(), Simulator(hull_lift=False)
    m = on.model
    u, v, w, q, r = 0.5, 0.1, -0.08, 0.05, -0.2
    x = _state(nu=(u, v, w, 0.0, q, r))
    d = _wrench(on, x) - _wrench(off, x)
    kb, xb, kt, xt = m.body_lift, m.body_lift_x, m.tail_lift, m.tail_lift_x
    assert kb == pytest.approx(0.5 * 1025 * (2 * m.hull_radius) ** 2 * 1.2)
    assert xb == pytest.approx(0.8 - 0.65 * 1.6) and xt == pytest.approx(-0.8)
    y_b, z_b = -kb * u * (v + xb * r), -kb * u * (w - xb * q)
    y_t = -kt * u * (v + xt * r)
    np.testing.assert_allclose(d, [0.0, y_b + y_t, z_b, 0.0, -xb * z_b, xb * y_b + xt * y_t], atol=1e-12)
    # signs: sideslip v > 0 gives a side force against it and a yaw moment that turns the nose into
    # the flow (the tail fin aft): N_uv > 0; angle of attack w > 0 gives Z < 0 and a bow-down moment
    d = _wrench(on, _state(nu=(0.5, 0.1, 0.0, 0, 0, 0))) - _wrench(off, _state(nu=(0.5, 0.1, 0.0, 0, 0, 0)))
    assert d[1] < 0 and d[5] > 0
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


def _waterplane(sim: Simulator) -> tuple[float, float, float]:
    """(a', b', s) of the floating hull's waterplane."""
    R = sim.model.hull_radius
    z_axis = sim.float_depth() + sim.model.r_b[2]
    s = math.sqrt(1 - (z_axis / R) ** 2)
    return 0.8 * s, R * s, s


def test_waterplane_pitch_and_roll_stiffness_by_hand():
    on, off = Simulator(), Simulator(surface_effects=False)
    ap, bp, _ = _waterplane(on)
    rho_g = 1025.0 * GRAVITY
    k_pitch = math.pi / 4 * rho_g * ap**3 * bp
    k_roll = math.pi / 4 * rho_g * ap * bp**3
    assert 34.0 < k_pitch < 37.0  # 35.3 N m/rad, about 3x the B BG = 10.7 N m/rad of the submerged hull
    fd = on.float_depth()
    # a small trim about the CB keeps the hull axis at the floating depth to first order
    for th in (0.01, -0.02):
        x = _state(depth=fd, theta=th)
        x[2] = fd + on.model.r_b[2] * (1 - math.cos(th))  # keep the CB at its floating depth
        d = _wrench(on, x) - _wrench(off, x)
        assert d[4] == pytest.approx(-k_pitch * math.sin(th), rel=1e-6)
    x = _state(depth=fd)
    x[3] = 0.02
    x[2] = fd + on.model.r_b[2] * (1 - math.cos(0.02))
    d = _wrench(on, x) - _wrench(off, x)
    assert d[3] == pytest.approx(-k_roll * math.sin(0.02), rel=1e-6)


def test_radiation_damping_by_hand_and_it_fades_with_depth():
    on, off = Simulator(), Simulator(surface_effects=False)
    m, prm = on.model, on.params
    rad = m.radiation
    ap, bp, _ = _waterplane(on)
    fd = on.float_depth()
    h = fd + m.r_b[2]
    b33 = prm.rho * rad["omega_heave"] * (16 / 3 * ap * bp**2 + rad["heave_sub"] * math.exp(-2 * rad["k_heave"] * h))
    b55 = (
        prm.rho * rad["omega_pitch"] * (16 / 15 * ap**3 * bp**2 + rad["pitch_sub"] * math.exp(-2 * rad["k_pitch"] * h))
    )
    x = _state(depth=fd, nu=(0, 0, 0.1, 0, 0.05, 0))
    d = _wrench(on, x) - _wrench(off, x)
    assert d[2] == pytest.approx(-b33 * 0.1, rel=1e-7)
    assert d[4] == pytest.approx(-b55 * 0.05, rel=1e-7)
    assert 2 * math.pi / rad["omega_heave"] == pytest.approx(1.45, abs=0.1)  # the floating heave period
    x = _state(depth=5.0, nu=(0, 0, 0.1, 0, 0.05, 0))
    deep = _wrench(on, x) - _wrench(off, x)
    assert abs(deep[2]) < 1e-6 * abs(d[2]) and abs(deep[4]) < 1e-3 * abs(d[4])  # 5 m deep: it has faded


def test_surfacing_settles_sooner_and_the_vehicle_does_not_fly_out():
    """Released at 1 m with the fins off: it rises to the surface and floats. With the waterplane and
    radiation damping it stays within +-1 cm of its floating depth after 8 s (measured 6.4 s,
    overshoot 3.3 cm); without them after 16.7 s (overshoot 5.3 cm)."""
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
    assert out["on"][0] < 8.0 and out["off"][0] > 12.0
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


def test_kernel_argument_table_is_task_steps_signature():
    params = list(inspect.signature(T.task_step.py_func).parameters)
    names = [name for name, *_ in T.KERNEL_ARGS]
    assert params == ["lo", "hi", *names, "block"]
    env = gym.make("BUVDepth-v0")
    env.reset(seed=0)
    task = env.unwrapped.task
    args = task.kernel_args(task._all_active, task.info)
    assert len(args) == len(names)
    assert args[names.index("state")] is task.sim.state and args[names.index("freq")] is task.sim.freq
    assert args[names.index("cfg")] is task.packed and args[-1] is task.info


def test_branch_free_exponential_matches_libm():
    xs = np.linspace(0.0, 20.0, 20001)
    rel = np.array([K.exp_neg(x) for x in xs]) / np.exp(-xs) - 1.0
    assert np.abs(rel).max() < 1e-9
    assert K.exp_neg(35.0) == K.exp_neg(20.0) == pytest.approx(math.exp(-20.0), rel=1e-9)
