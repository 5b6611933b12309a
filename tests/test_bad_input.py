"""Bad input gives a clear error naming the problem; finite out-of-range actions are clipped."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from buv_gym import ENV_ID


@pytest.fixture
def env():
    e = gym.make(ENV_ID)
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
    venv = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"action has shape \(2, 1\), expected \(3, 1\)"):
        venv.step(np.zeros((2, 1)))
    bad = np.zeros((3, 1))
    bad[1] = np.nan
    with pytest.raises(ValueError, match="action must be finite"):
        venv.step(bad)


def test_out_of_range_action_is_clipped():
    a, b = gym.make(ENV_ID), gym.make(ENV_ID)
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
        ({"max_depth": 1.0}, ValueError, "beyond max_depth"),
        ({"depth_range": (3.0, 1.0)}, ValueError, "low <= high"),
        ({"n_substeps": 0}, ValueError, "n_substeps"),
        ({"trim_compensation": "yes"}, ValueError, "trim_compensation must be True or False"),
        ({"setpoints": [(1.0, 2.0)]}, ValueError, "first setpoint must be at time 0"),
        ({"depth_noise_std": float("nan")}, ValueError, "depth_noise_std must be finite"),
        ({"buoyancy_margin_range": (-1.0, 5.0)}, ValueError, "buoyancy_margin_range"),
        ({"warp_drive": True}, TypeError, "unknown argument.*'warp_drive'"),
    ],
)
def test_invalid_kwargs_fail_at_make(kwargs, error, message):
    with pytest.raises(error, match=message):
        gym.make(ENV_ID, **kwargs)


def test_invalid_vector_kwargs_fail_at_make_vec():
    with pytest.raises(ValueError, match="current_speed"):
        gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", current_speed=1.0)


def test_invalid_reset_options(env):
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"depth": 3.0})
    with pytest.raises(ValueError, match="current_speed"):
        env.reset(options={"current_speed": 0.9})
    with pytest.raises(ValueError, match="setpoints: times must be strictly increasing"):
        env.reset(options={"setpoints": [(0.0, 1.0), (0.0, 2.0)]})
