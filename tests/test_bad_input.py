"""Bad input gives a clear error naming the problem; finite out-of-range actions are clipped."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from buv_gym import ENV_ID


@pytest.fixture
def env():
    e = gym.make(ENV_ID, task=None)
    e.reset(seed=0)
    return e


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nonfinite_action_raises(env, bad):
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.array([bad], dtype=np.float32))


@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros((1, 2)), np.zeros(3)])
def test_wrong_action_shape_raises(env, bad):
    with pytest.raises(ValueError, match="action has shape"):
        env.step(bad)


def test_vector_env_rejects_wrong_batch():
    venv = gym.make_vec(ENV_ID, task=None, num_envs=3, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"action has shape \(2, 1\), expected \(3, 1\)"):
        venv.step(np.zeros((2, 1)))
    bad = np.zeros((3, 1))
    bad[1] = np.nan
    with pytest.raises(ValueError, match="action must be finite"):
        venv.step(bad)


def test_out_of_range_action_is_clipped():
    a, b = gym.make(ENV_ID, task=None), gym.make(ENV_ID, task=None)
    a.reset(seed=0)
    b.reset(seed=0)
    for big, edge in ((5.0, 1.0), (-7.0, -1.0)):
        oa, ra, *_ = a.step(np.array([big], dtype=np.float32))
        ob, rb, *_ = b.step(np.array([edge], dtype=np.float32))
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"vehicle": {"mass": -3.0}}, ValueError, r"vehicle.mass must be in \[0.1, 10000\]"),
        ({"vehicle": {"wingspan": 2.0}}, TypeError, "unknown vehicle parameter"),
        ({"dt": 0.0}, ValueError, "dt must be in"),
        ({"dt": -0.1}, ValueError, "dt must be in"),
        ({"current_speed": 0.7}, ValueError, r"current_speed must be in \[0, 0.5\]"),
        ({"current_vertical": 0.6}, ValueError, "current_vertical"),
        ({"scenario": "zigzag"}, ValueError, "unknown scenario 'zigzag'"),
        ({"max_depth": 1.0}, ValueError, "outside the valid setpoints"),
        ({"scenario": "constant", "target_depth": 0.0}, ValueError, r"target_depth must be in \[0.158, 9.0\]"),
        ({"scenario": "constant", "target_depth": 9.5}, ValueError, r"target_depth must be in \[0.158, 9.0\]"),
        ({"setpoint_margin": 10.0}, ValueError, "setpoint_margin"),
        ({"max_depth": 1.0, "setpoint_margin": 0.9}, ValueError, "no setpoint is valid"),
        ({"setpoint_interpolation": "spline"}, ValueError, "setpoint_interpolation must be one of"),
        ({"depth_range": (3.0, 1.0)}, ValueError, "low <= high"),
        ({"n_substeps": 0}, ValueError, "n_substeps"),
        ({"trim_compensation": "yes"}, ValueError, "trim_compensation must be True or False"),
        ({"setpoints": [(1.0, 2.0)]}, ValueError, "first setpoint must be at time 0"),
        ({"depth_noise_std": float("nan")}, ValueError, "depth_noise_std must be finite"),
        ({"buoyancy_margin_range": (-1.0, 5.0)}, ValueError, "buoyancy_margin_range"),
        ({"warp_drive": True}, TypeError, "unexpected keyword argument 'warp_drive'"),
    ],
)
def test_invalid_kwargs_fail_at_make(kwargs, error, message):
    with pytest.raises(error, match=message):
        gym.make(ENV_ID, task=None, **kwargs)


def test_invalid_vector_kwargs_fail_at_make_vec():
    with pytest.raises(ValueError, match="current_speed"):
        gym.make_vec(ENV_ID, task=None, num_envs=2, vectorization_mode="vector_entry_point", current_speed=1.0)


def test_invalid_reset_options(env):
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"depth": 3.0})
    with pytest.raises(ValueError, match="current_speed"):
        env.reset(options={"current_speed": 0.9})
    with pytest.raises(ValueError, match="setpoints: times must be strictly increasing"):
        env.reset(options={"setpoints": [(0.0, 1.0), (0.0, 2.0)]})


# -- the hardening cases, one by one (tests/test_fuzz.py covers the classes) --------------------------
@pytest.mark.parametrize(
    ("action", "error"),
    [
        (np.array(0.5), ValueError),
        (np.float32(0.5), ValueError),
        (0.5, ValueError),
        (np.zeros((1, 1)), ValueError),
        ([10**400], ValueError),
        ("0.5", TypeError),
        (b"\x00", TypeError),
        (None, TypeError),
        ({"a": 1}, TypeError),
        (np.array([1 + 2j]), TypeError),
        (np.array([0.5], dtype=object), TypeError),
        ([True], TypeError),
    ],
)
def test_single_env_refuses_each_bad_action(env, action, error):
    before = env.unwrapped.task.sim.state.copy()
    with pytest.raises(error, match=r"^action"):
        env.step(action)
    np.testing.assert_array_equal(env.unwrapped.task.sim.state, before)


def test_huge_finite_actions_are_clipped_without_a_warning():
    import warnings

    single = gym.make(ENV_ID, task=None)
    venv = gym.make_vec(ENV_ID, task=None, num_envs=2, vectorization_mode="vector_entry_point")
    single.reset(seed=0)
    venv.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for a in (np.array([1e308]), np.array([np.finfo(np.float16).max], dtype=np.float16), [2**70]):
            obs, *_ = single.step(a)
            assert np.all(np.isfinite(obs))
        for a in (np.full((2, 1), 1e308), np.full((2, 1), np.finfo(np.float16).max, dtype=np.float16)):
            obs, *_ = venv.step(a)
            assert np.all(np.isfinite(obs))


def test_numpy_scalars_are_accepted_and_numeric_strings_refused():
    env = gym.make(ENV_ID, task=None, target_depth=np.float32(2.0), n_substeps=np.int64(3), fin_ripple=np.bool_(True),
                   vehicle={"mass": np.float32(30.0)})  # fmt: skip
    cfg = env.unwrapped.config
    assert (type(cfg.target_depth), type(cfg.n_substeps), type(cfg.fin_ripple)) == (float, int, bool)
    assert type(cfg.vehicle.mass) is float
    cases = (
        ({"target_depth": "2.0"}, "target_depth"),
        ({"n_substeps": "2"}, "n_substeps"),
        ({"fin_ripple": "True"}, "fin_ripple"),
        ({"vehicle": {"mass": "30"}}, "vehicle.mass"),
    )
    for kw, name in cases:
        with pytest.raises(ValueError, match=name):
            gym.make(ENV_ID, task=None, **kw)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": 1.0, "n_substeps": 1}, "dt must be in"),
        ({"dt": 0.5, "n_substeps": 2}, "coarser RK4 substep than"),
        ({"n_substeps": 10**9}, "n_substeps must be an integer in"),
        ({"w_smooth": 1e308}, "w_smooth must be in"),
        ({"termination_penalty": 1e39}, "termination_penalty must be in"),
        ({"integral_limit": 1e39}, "integral_limit must be in"),
        ({"max_depth": 10**400}, "max_depth must be finite"),
        ({"depth_range": None, "scenario": "random_steps"}, "depth_range must be a"),
        ({"vehicle": {"linear_damping": 5}}, "vehicle.linear_damping"),
        ({"vehicle": {"mass": 100.0}}, "vehicle.mass"),
        ({"vehicle": {"side_fin_table": "no_such.csv"}}, "vehicle.side_fin_table"),
        ({"vehicle": {"buoyancy_margin": -2.0}}, "vehicle.buoyancy_margin"),
        ({"vehicle": {"inertia_factor_roll": 0.05, "linear_damping": [2, 10, 10, 1e4, 2, 2]}}, "too coarse"),
        ({"render_mode": 5}, "render_mode must be None or one of"),
        ({"render_mode": ["human"]}, "render_mode must be None or one of"),
    ],
)
def test_meaningless_configurations_fail_at_make(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make(ENV_ID, task=None, **kwargs)


def test_num_envs_too_large_for_memory_names_num_envs():
    with pytest.raises(ValueError, match=r"num_envs = 10000000 needs about .* GiB"):
        gym.make_vec(ENV_ID, task=None, num_envs=10**7, vectorization_mode="vector_entry_point")


def _state(e):
    task = e.unwrapped.task
    rng = [repr(r.bit_generator.state) for r in task.rngs]
    return task.sim.state.copy(), task.t.copy(), task.sp_depths.copy(), rng


@pytest.mark.parametrize(
    ("seed", "options", "error", "message"),
    [
        (5, [("scenario", "paper")], TypeError, "reset options must be a dict"),
        (5, {"depth": 3.0}, ValueError, "unknown reset option"),
        (1.5, None, TypeError, "seed must be an integer"),
        (-1, None, ValueError, "seed must be an integer in"),
        (True, None, TypeError, "seed must be an integer"),
        (5, {"target_depth": 7.0}, ValueError, r"target_depth must be in \[0.158, 5.4\]"),
        (5, {"target_depth": 5.5}, ValueError, r"target_depth must be in \[0.158, 5.4\]"),
        (5, {"target_depth": 0.0}, ValueError, r"target_depth must be in \[0.158, 5.4\]"),
        (5, {"setpoints": [(0.0, 2.0), (10.0, 0.1)]}, ValueError, r"setpoints\[1\] depth must be in \[0.158, 5.4\]"),
        (5, {"setpoints": [(0.0, 2.0)], "setpoint_generator": {"name": "ramp"}}, ValueError, "not both"),
        (5, {"setpoint_generator": {"name": "zigzag"}}, ValueError, "unknown setpoint generator"),
        (5, {"setpoint_generator": {"name": "ramp", "start": 1.0}}, ValueError, "ramp"),
        (5, {"setpoint_interpolation": "cubic"}, ValueError, "setpoint_interpolation must be one of"),
        (5, {"initial_state": {"depth": 6.0}}, ValueError, "initial_state depth"),
        (5, {"initial_state": {"trim": 1.0}}, ValueError, "initial_state trim"),
        (5, {"initial_state": {"nu": [0, 0, 0]}}, ValueError, "initial_state nu must be 6 numbers"),
        (5, {"initial_state": {"fin_frequency": 4.0}}, ValueError, "initial_state fin_frequency"),
        (5, {"initial_state": {"height": 1.0}}, ValueError, "unknown initial_state key"),
        (5, {"initial_state": [1.0]}, ValueError, "initial_state must be a mapping"),
        (5, {"scenario": "zigzag"}, ValueError, "unknown scenario"),
    ],
)
def test_rejected_reset_changes_nothing(seed, options, error, message):
    e = gym.make(ENV_ID, task=None, max_depth=6.0, depth_range=(1.0, 4.0))
    e.reset(seed=3)
    e.step(np.array([0.4], dtype=np.float32))
    before = _state(e)
    with pytest.raises(error, match=message):
        e.reset(seed=seed, options=options)
    after = _state(e)
    for x, y in zip(before, after, strict=True):
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y)
        else:
            assert x == y


def test_reset_options_use_this_envs_own_envelope():
    e = gym.make(ENV_ID, task=None, max_depth=6.0, depth_range=(1.0, 4.0))
    obs, _ = e.reset(seed=0, options={"scenario": "random_steps"})  # the defaults' (1, 5) range is not used
    assert 1.0 <= obs[2] <= 4.0
    e.reset(seed=0, options={"target_depth": 5.4})  # max_depth 6 less its 10 % setpoint margin
    with pytest.raises(ValueError, match="target_depth"):
        e.reset(seed=0, options={"target_depth": 5.5})
    with pytest.raises(ValueError, match="setpoints"):
        e.reset(seed=0, options={"setpoints": [(0.0, 7.0)]})


def test_numpy_integer_seeds_work_like_python_ints():
    a, b = gym.make(ENV_ID, task=None, init_noise=0.05), gym.make(ENV_ID, task=None, init_noise=0.05)
    np.testing.assert_array_equal(a.reset(seed=np.int64(9))[0], b.reset(seed=9)[0])
    va = gym.make_vec(ENV_ID, task=None, num_envs=2, vectorization_mode="vector_entry_point", init_noise=0.05)
    np.testing.assert_array_equal(va.reset(seed=np.int64(9))[0][0], b.reset(seed=9)[0])
