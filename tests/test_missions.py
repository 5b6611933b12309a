"""The mission scenario, the conditional error integral, the hold reward and the selection suite."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import buv_gym  # noqa: F401
from buv_gym.envs.missions import KINDS, MissionSpec, draw
from buv_gym.envs.task import OBS_NAMES

I_ERR = OBS_NAMES.index("depth_error")
I_INT = OBS_NAMES.index("depth_error_integral")


def make(**kw):
    return gym.make("BUVDepth-v0", task=None, scenario="mission", depth_range=(0.3, 8.5), **kw).unwrapped


def trajectory(env, e=0):
    t = env.task
    m = t.sp_count[e]
    return t.sp_times[e, :m].copy(), t.sp_depths[e, :m].copy(), int(t.sp_mode[e])


def test_a_seed_gives_the_same_mission_and_start_and_seeds_differ():
    env = make(current_speed=None)
    seen = set()
    for seed in range(12):
        env.reset(seed=seed)
        a = trajectory(env)
        s_a = env.task.sim.state[0].copy()
        env.reset(seed=seed)
        b = trajectory(env)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]
        assert np.array_equal(s_a, env.task.sim.state[0])
        seen.add((len(a[0]), round(float(a[1][0]), 6)))
    assert len(seen) == 12


@pytest.mark.parametrize("kind", KINDS)
def test_each_kind_stays_in_its_depth_range_over_the_episode(kind):
    spec = MissionSpec.from_value({"kinds": {kind: 1.0}, "submerged_start": 0.0})
    rng = np.random.default_rng(7)
    for _ in range(200):
        pts, mode, start = draw(rng, spec, (0.3, 8.5), 60.0, (0.16, 9.0))
        t = np.array([p[0] for p in pts])
        d = np.array([p[1] for p in pts])
        assert t[0] == 0.0 and np.all(np.diff(t) > 0)
        assert d.min() >= 0.3 and d.max() <= 8.5
        assert start is None
        assert len(pts) <= spec.max_points(60.0)
        if kind == "hold":
            assert len(pts) == 1 and mode == "step"
        elif kind == "steps":
            assert mode == "step" and len(pts) >= 2
            sizes = np.abs(np.diff(d))
            # a change is its drawn size unless both sides lacked room (then clipped to the range)
            assert np.all(sizes <= 4.0 + 1e-12) and np.mean(sizes >= 0.05 - 1e-12) > 0.95
        elif kind == "ramps":
            assert mode == "linear"
            rates = np.abs(np.diff(d)) / np.diff(t)
            assert rates.max() <= 0.4 + 1e-9
        else:
            assert mode == "linear" and np.allclose(np.diff(t), 0.5)


def test_step_sizes_span_centimetres_to_metres():
    spec = MissionSpec.from_value({"kinds": ["steps"]})
    rng = np.random.default_rng(1)
    sizes = []
    for _ in range(300):
        pts, _, _ = draw(rng, spec, (0.3, 8.5), 60.0, (0.16, 9.0))
        sizes += list(np.abs(np.diff([p[1] for p in pts])))
    sizes = np.array(sizes)
    assert (sizes < 0.15).mean() > 0.1 and (sizes > 1.5).mean() > 0.1


def test_submerged_starts_begin_near_the_first_setpoint_with_fins_beating():
    env = make(mission={"submerged_start": 1.0, "start_offset": 0.5}, current_speed=0.0)
    for seed in range(10):
        obs, _ = env.reset(seed=seed)
        _, d, _ = trajectory(env)
        z = env.task.sim.state[0, 2]
        assert abs(z - d[0]) <= 0.5 + 1e-9 or z == pytest.approx(env.task.setpoint_bounds[0])
        assert 0.0 <= env.task.freq[0, 0] <= 3.0 and env.task.freq[0, 0] == env.task.f_cmd[0, 0]
        assert np.isfinite(obs).all()
    env = make(mission={"submerged_start": 0.0}, current_speed=0.0)
    env.reset(seed=3)
    assert env.task.sim.state[0, 2] == pytest.approx(env.task.sim.float_depth(0))
    assert env.task.freq[0, 0] == 0.0


def test_an_initial_state_option_overrides_the_missions_start():
    env = make(mission={"submerged_start": 1.0})
    env.reset(seed=0, options={"initial_state": {"depth": 2.0}})
    assert env.task.sim.state[0, 2] == 2.0 and env.task.freq[0, 0] == 0.0


def test_the_vector_env_draws_the_single_envs_missions():
    kw = dict(scenario="mission", depth_range=(0.3, 8.5), current_speed=None, buoyancy_margin_range=(9.0, 15.0))
    venv = gym.make_vec("BUVDepth-v0", task=None, num_envs=3, vectorization_mode="vector_entry_point", **kw)
    obs_v, _ = venv.reset(seed=40)
    for i in range(3):
        env = gym.make("BUVDepth-v0", task=None, **kw)
        obs, _ = env.reset(seed=40 + i)
        assert np.array_equal(obs, obs_v[i])
        a = trajectory(env.unwrapped)
        tv = venv.unwrapped.task
        m = tv.sp_count[i]
        assert np.array_equal(a[1], tv.sp_depths[i, :m])


@pytest.mark.parametrize(
    "mission, fragment",
    [
        ({"kinds": {"zigzag": 1.0}}, "unknown mission kind 'zigzag'"),
        ({"kinds": {"steps": -1.0}}, "weight of steps"),
        ({"kinds": {"steps": 0.0}}, "positive weight"),
        ({"hold": 3}, "unknown mission field(s) 'hold'"),
        ({"hold_range": [10.0, 5.0]}, "low <= high"),
        ({"step_range": [0.0, 1.0]}, "mission step_range[0]"),
        ({"submerged_start": 1.5}, "mission submerged_start"),
        ({"depth_range": [0.3, 9.5]}, "mission depth_range"),
        ("steps", "mission must be a mapping"),
    ],
)
def test_bad_mission_settings_name_the_field(mission, fragment):
    with pytest.raises(ValueError) as exc:
        gym.make("BUVDepth-v0", task=None, scenario="mission", mission=mission)
    assert fragment in str(exc.value)


def test_a_mission_scenario_as_a_reset_option():
    env = gym.make("BUVDepth-v0", task=None, scenario="constant", target_depth=2.0).unwrapped
    env.reset(seed=5, options={"scenario": "mission"})
    assert env.task.sp_count[0] >= 1 and env.task.sp_depths[0, 0] != 2.0
    env.reset(seed=5)
    assert env.task.sp_count[0] == 1 and env.task.sp_depths[0, 0] == 2.0


def test_the_integral_does_not_wind_up_far_from_the_setpoint_with_a_band():
    def run(band):
        env = gym.make("BUVDepth-v0", task=None, scenario="constant", target_depth=6.0, integral_band=band).unwrapped
        obs, _ = env.reset(seed=0)
        integ, errs = [], []
        for _ in range(360):  # 20 s with the fins off: the vehicle floats 6 m above its setpoint
            obs, *_ = env.step(np.array([-1.0], dtype=np.float32))
            integ.append(obs[I_INT])
            errs.append(obs[I_ERR])
        return np.array(integ), np.array(errs)

    free, _ = run(None)
    assert free[-1] == pytest.approx(20.0)  # pinned at integral_limit
    banded, errs = run(0.3)
    assert np.all(np.abs(errs) > 0.3) and np.all(banded == 0.0)


def test_the_band_integrates_near_the_setpoint_exactly():
    env = gym.make("BUVDepth-v0", task=None, scenario="constant", target_depth=0.2, integral_band=0.3).unwrapped
    env.reset(seed=0)
    total = 0.0
    for _ in range(20):
        obs, *_ = env.step(np.array([-1.0], dtype=np.float32))
        if abs(obs[I_ERR]) <= 0.3:
            total += float(0.2 - env.task.meas[0, 0]) * env.task.sim.dt
    assert abs(obs[I_ERR]) <= 0.3
    assert obs[I_INT] == pytest.approx(total, rel=1e-5)


def test_the_hold_reward_is_a_sharp_peak_at_zero_error():
    kw = dict(scenario="constant", target_depth=1.0, w_effort=0.0, w_smooth=0.0)
    base = gym.make("BUVDepth-v0", task=None, **kw).unwrapped
    sharp = gym.make("BUVDepth-v0", task=None, w_hold=2.0, hold_error_scale=0.05, **kw).unwrapped
    for env in (base, sharp):
        env.reset(seed=1)
    for _ in range(5):
        _, r0, *_ = base.step(np.array([0.0], dtype=np.float32))
        _, r1, *_, info = sharp.step(np.array([0.0], dtype=np.float32))
    err = abs(info["setpoint"] - info["depth"])
    assert r1 - r0 == pytest.approx(2.0 * math.exp(-err / 0.05), rel=1e-9, abs=1e-12)
    assert info["reward_tracking"] == pytest.approx(r1)


def test_the_selection_suite_is_fixed_held_out_and_covers_every_kind():
    from buv_gym.evaluation.suites import SELECTION_SEED, selection_suite, suite_by_name
    from training.config import training_env_kwargs

    a, b = selection_suite(), selection_suite()
    assert a == b
    kinds = {sc.name for sc in a.scenarios}
    spec = MissionSpec.from_value(training_env_kwargs()["mission"])
    assert kinds == {k for k, w in spec.kinds if w > 0}
    assert {sc.current for sc in a.scenarios} == {0.0, 0.25, 0.5}
    test_seeds = {sc.seed + i for sc in suite_by_name("test").scenarios for i in range(5)}
    sel_seeds = {sc.seed + i for sc in a.scenarios for i in range(a.seeds)}
    assert not test_seeds & sel_seeds and min(sel_seeds) >= SELECTION_SEED
    # every case draws only its own kind
    for sc in a.scenarios[::3]:
        kwargs = {k: v for k, v in sc.env_kwargs().items() if k != "max_episode_steps"}
        env = gym.make("BUVDepth-v0", task=None, **kwargs)
        env.reset(seed=sc.seed)
        count, mode = env.unwrapped.task.sp_count[0], env.unwrapped.task.sp_mode[0]
        assert (count == 1) == (sc.name == "hold") and (mode == 1) == (sc.name in ("ramps", "smooth"))


def test_the_shipped_hyperparameter_files_train_on_one_distribution():
    from buv_gym.envs.config import REWARD_ARGS
    from training.config import load_hyperparams
    from training.names import ALGOS

    # one distribution; the reward's weights are each recipe's own (PPO's smoothness weight is 0.3)
    envs = [{k: v for k, v in load_hyperparams(a)["env_kwargs"].items() if k not in REWARD_ARGS} for a in ALGOS]
    assert all(e == envs[0] for e in envs)
    assert envs[0]["scenario"] == "mission"
