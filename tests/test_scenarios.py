"""The scenario API: setpoint trajectories and generators, the valid setpoint range, the initial
state, and the batch state save/restore (exact replay)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import buv_gym  # noqa: F401
from buv_gym.envs import setpoints as S
from buv_gym.envs.config import TaskConfig, floating_depth
from buv_gym.envs.task import SETPOINT_CAPACITY

ENV_ID = "BUVDepth-v0"
DT = 1.0 / 18.0


def _run(env, n, action=0.0):
    out = []
    for _ in range(n):
        obs, r, _, _, info = env.step(np.array([action], dtype=np.float32))
        out.append((obs, r, info))
    return out


@pytest.mark.parametrize("mode", ["step", "linear"])
def test_a_long_trajectory_is_followed_point_by_point(mode):
    """5,000 points (a random walk every 0.02 s): the observed setpoint at each step's time is the
    trajectory's value there, held or interpolated, like np.interp / a right-continuous step."""
    rng = np.random.default_rng(0)
    t = np.arange(5000) * 0.02
    d = np.clip(2.0 + np.cumsum(rng.normal(0, 0.01, 5000)), 0.5, 5.0)
    env = gym.make(ENV_ID, task=None)
    obs, _ = env.reset(seed=0, options={"setpoints": np.column_stack((t, d)), "setpoint_interpolation": mode})
    assert env.unwrapped.task.sp_times.shape[1] >= 5000 > SETPOINT_CAPACITY
    seen = [obs[2]] + [o[2] for o, _, _ in _run(env, 900)]
    times = np.arange(901) * DT
    held = d[np.searchsorted(t, times + 1e-9, side="right") - 1]
    expected = np.interp(times, t, d) if mode == "linear" else held
    np.testing.assert_allclose(seen, expected.astype(np.float32), atol=1e-6)


def test_generators_by_hand():
    pts, mode = S.ramp(1.0, 3.0, start_time=5.0, duration=10.0)
    assert pts == ((0.0, 1.0), (5.0, 1.0), (15.0, 3.0)) and mode == "linear"
    pts, mode = S.staircase([1.0, 2.0, 3.0], hold=10.0)
    assert pts == ((0.0, 1.0), (10.0, 2.0), (20.0, 3.0)) and mode == "step"
    pts, mode = S.sinusoid(3.0, 1.0, period=20.0, duration=60.0)
    t = np.array([p[0] for p in pts])
    fine = np.linspace(0, 60, 6001)
    err = np.interp(fine, t, [p[1] for p in pts]) - (3.0 + np.sin(2 * np.pi * fine / 20.0))
    assert np.abs(err).max() < 1e-3 and mode == "linear"
    a = S.random_smooth(1.0, 4.0, duration=60.0, knot_interval=10.0, seed_=7)[0]
    assert a == S.random_smooth(1.0, 4.0, duration=60.0, knot_interval=10.0, seed_=7)[0]
    assert a != S.random_smooth(1.0, 4.0, duration=60.0, knot_interval=10.0, seed_=8)[0]
    ys = np.array([p[1] for p in a])
    assert ys.min() >= 1.0 and ys.max() <= 4.0 and np.abs(np.diff(ys)).max() < 0.2  # smooth: no jumps
    assert S.generate({"name": "staircase", "depths": [2, 1], "hold": 5}) == (((0.0, 2.0), (5.0, 1.0)), "step")
    with pytest.raises(ValueError, match="unknown setpoint generator"):
        S.generate({"name": "spiral"})
    with pytest.raises(ValueError, match="sinusoid"):
        S.generate({"name": "sinusoid", "mean": 3.0})  # amplitude and period missing


def test_generator_reset_option_and_valid_range():
    env = gym.make(ENV_ID, task=None)
    obs, _ = env.reset(seed=0, options={"setpoint_generator": {"name": "ramp", "start": 1.0, "end": 3.0}})
    assert obs[2] == pytest.approx(1.0)
    with pytest.raises(ValueError, match=r"trajectory\[\d+\] depth must be in \[0.158, 9.0\]"):
        env.reset(options={"setpoint_generator": {"name": "sinusoid", "mean": 1.0, "amplitude": 1.0, "period": 20}})


def test_valid_setpoints_follow_the_floating_depth_and_the_envelope():
    cfg = TaskConfig()
    lo, hi = cfg.setpoint_bounds()
    assert lo == pytest.approx(floating_depth(cfg.vehicle) + 0.05, abs=1e-3) and lo == pytest.approx(0.158, abs=1e-3)
    assert hi == pytest.approx(9.0)  # 10 m less 10 %
    assert TaskConfig(max_depth=20.0).setpoint_bounds()[1] == pytest.approx(18.0)
    assert TaskConfig(setpoint_margin=0.5).setpoint_bounds()[1] == pytest.approx(9.5)
    for bad in (0.0, 0.1, 9.5, 10.0):
        with pytest.raises(ValueError, match="target_depth must be in"):
            TaskConfig(scenario="constant", target_depth=bad)
    TaskConfig(scenario="constant", target_depth=lo)
    TaskConfig(scenario="constant", target_depth=hi)
    # a lighter vehicle floats deeper: its shallowest setpoint is deeper
    assert TaskConfig.from_kwargs(vehicle={"buoyancy_margin": 3.0}).setpoint_bounds()[0] > lo


def test_initial_state_in_single_and_vector_env():
    start = {"depth": 3.0, "trim": 0.05, "nu": [0.1, 0.0, -0.2, 0.0, 0.01, 0.0], "fin_frequency": 1.9}
    env = gym.make(ENV_ID, task=None)
    obs, info = env.reset(seed=0, options={"initial_state": start})
    task = env.unwrapped.task
    assert info["depth"] == 3.0 and info["trim"] == 0.05 and obs[6] == pytest.approx(0.1)
    assert obs[7] == pytest.approx(1.9) and info["fin_command_left"] == pytest.approx(1.9)
    # the fins' induced inflow built up, in the start's flow past the hull
    speed = float(np.linalg.norm(start["nu"][:3]))
    np.testing.assert_allclose(task.sim.lag[0], task.sim.steady_inflow(task.sim.tbar[0], speed))
    assert np.all(task.sim.lag[0] > 0.1)
    np.testing.assert_allclose(task.sim.tbar[0], task.sim.model.side_thrust(1.9))
    venv = gym.make_vec(ENV_ID, task=None, num_envs=3, vectorization_mode="vector_entry_point")
    vobs, vinfo = venv.reset(seed=0, options={"initial_state": start})
    np.testing.assert_array_equal(vobs[0], obs)
    assert np.all(vinfo["depth"] == 3.0)
    a = _run(env, 50, 0.1)
    b = [venv.step(np.full((3, 1), 0.1, dtype=np.float32)) for _ in range(50)]
    np.testing.assert_array_equal(np.array([x[0] for x in a]), np.array([x[0][0] for x in b]))
    # a start at the fins' hover frequency near the hover depth stays near it at first
    env.reset(seed=0, options={"initial_state": {"depth": 3.0, "fin_frequency": 0.0}})
    assert env.unwrapped.task.sim.freq[0, 0] == 0.0


def _noisy_kwargs():
    return dict(scenario="random_steps", current_speed=None, depth_noise_std=0.01, trim_noise_std=0.002,
                buoyancy_margin_range=(9.0, 15.0), thrust_scale_range=(0.9, 1.1), current_vertical=0.1,
                init_noise=0.02)  # fmt: skip


def test_save_restore_replays_exactly_single_env():
    env = gym.make(ENV_ID, task=None, **_noisy_kwargs())
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, size=(400, 1)).astype(np.float32)
    for a in acts[:100]:
        env.step(a)
    snap = env.unwrapped.get_state()
    first = [env.step(a) for a in acts[100:400]]  # crosses a noise-block refill (256 steps)
    env.unwrapped.set_state(snap)
    again = [env.step(a) for a in acts[100:400]]
    for (o1, r1, _, _, i1), (o2, r2, _, _, i2) in zip(first, again, strict=True):
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2 and i1 == i2


def test_save_restore_replays_exactly_vector_env_with_autoresets_and_copies():
    n = 8
    venv = gym.make_vec(ENV_ID, task=None, num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=60,
                        **_noisy_kwargs())  # fmt: skip
    venv.reset(seed=5)
    rng = np.random.default_rng(1)
    acts = rng.uniform(-1, 1, size=(300, n, 1)).astype(np.float32)
    for a in acts[:59]:
        venv.step(a)
    u = venv.unwrapped
    snap = u.get_state()  # one step before every sub-env truncates: the next steps autoreset
    first = [venv.step(a) for a in acts[59:300]]
    u.set_state(snap)
    again = [venv.step(a) for a in acts[59:300]]
    for x, y in zip(first, again, strict=True):
        for k in range(4):
            np.testing.assert_array_equal(x[k], y[k])
        np.testing.assert_array_equal(x[4]["depth"], y[4]["depth"])
    # copy sub-env 2 into every sub-env: all then step alike
    u.set_state(snap, dst=np.arange(n), src=np.full(n, 2))
    obs, *_ = venv.step(np.repeat(acts[59][2:3], n, axis=0))
    assert np.all(obs == obs[0])
    u.set_state(snap)
    obs2, *_ = venv.step(acts[59])
    np.testing.assert_array_equal(obs[0], obs2[2])
    with pytest.raises(ValueError, match="out of range"):
        u.set_state(snap, dst=[0], src=[n])


def test_a_snapshot_moves_between_tasks_of_different_size():
    env = gym.make(ENV_ID, task=None, current_speed=0.3, current_direction=1.0)
    env.reset(seed=0, options={"setpoint_generator": {"name": "sinusoid", "mean": 3, "amplitude": 1, "period": 30}})
    _run(env, 40, 0.4)
    snap = env.unwrapped.get_state()
    many = gym.make_vec(ENV_ID, task=None, num_envs=5, vectorization_mode="vector_entry_point", current_speed=0.3,
                        current_direction=1.0)  # fmt: skip
    many.reset(seed=9)
    many.unwrapped.set_state({**snap, "elapsed": np.zeros(1, int), "autoreset": np.zeros(1, bool)})
    ref = _run(env, 30, -0.2)
    got = [many.step(np.full((5, 1), -0.2, dtype=np.float32)) for _ in range(30)]
    for (o, r, _), g in zip(ref, got, strict=True):
        assert np.all(g[0] == o) and np.all(g[1] == r)


def test_trajectory_memory_is_checked_before_allocating():
    from buv_gym.envs import task as T

    with pytest.raises(ValueError, match="with 100000 setpoints each"):
        T.check_memory(2**22, 100_000)
    T.check_memory(16, 100_000)  # 16 vehicles of 100,000 points: 25 MB, fits
    with pytest.raises(ValueError, match=r"num_envs = 268435456 needs about"):
        T.check_memory(2**22 * 64)
