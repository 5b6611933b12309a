"""The sea current: still water at speed 0, a vertical part that vanishes at the free surface."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from baselines import SMC
from buv_gym import ENV_ID
from buv_gym.envs.task import vertical_profile
from buv_gym.evaluation import run_episode


def rollout(env, steps, action=-1.0, seed=0, options=None):
    _, info = env.reset(seed=seed, options=options)
    infos = [info]
    for _ in range(steps):
        _, _, term, trunc, info = env.step(np.array([action], dtype=np.float32))
        infos.append(info)
        if term or trunc:
            break
    return infos


def test_current_speed_zero_is_still_water_even_with_fluctuations_on():
    env = gym.make(ENV_ID, task=None, current_speed=0.0, current_gm_sigma=0.05)
    for info in rollout(env, 1079, action=0.3):
        assert (info["current_north"], info["current_east"], info["current_down"]) == (0.0, 0.0, 0.0)


def test_paper_scenario_is_the_same_for_every_seed():
    a = run_episode(SMC(), env_kwargs={"scenario": "paper"}, seed=0)
    b = run_episode(SMC(), env_kwargs={"scenario": "paper"}, seed=123)
    np.testing.assert_array_equal(a["depth"], b["depth"])


def test_a_mean_current_still_fluctuates():
    env = gym.make(ENV_ID, task=None, current_speed=0.3, current_direction=0.0, current_gm_sigma=0.02)
    north = [i["current_north"] for i in rollout(env, 300)]
    assert np.std(north) > 1e-3 and min(north) > 0.0 and max(north) <= 0.5


@pytest.mark.parametrize(("depth", "layer", "share"), [(0.0, 2.0, 0.0), (0.5, 2.0, 0.25), (2.0, 2.0, 1.0),
                                                       (7.0, 2.0, 1.0), (-0.1, 2.0, 0.0), (0.3, 0.0, 1.0)])  # fmt: skip
def test_vertical_profile_by_hand(depth, layer, share):
    assert vertical_profile(depth, layer) == pytest.approx(share)


def test_floating_vehicle_is_not_pulled_down_by_a_vertical_current():
    """The water cannot flow through the surface: a 0.5 m/s downwelling barely moves a floating vehicle."""
    env = gym.make(ENV_ID, task=None, current_vertical_fixed=0.5)
    infos = rollout(env, 540)  # 30 s, fins off
    assert max(i["depth"] for i in infos) < 0.3
    uniform = gym.make(ENV_ID, task=None, current_vertical_fixed=0.5, current_vertical_layer=0.0)
    assert max(i["depth"] for i in rollout(uniform, 540)) > 2.0  # the old, depth-uniform current did


def test_vertical_current_follows_the_profile_with_depth():
    env = gym.make(ENV_ID, task=None, scenario="constant", target_depth=3.5, current_vertical_fixed=0.1)
    ctrl = SMC()
    obs, info = env.reset(seed=0)
    prev_depth = info["depth"]
    deep_seen = False
    for _ in range(900):
        action, _ = ctrl.predict(obs)
        obs, _, term, _, info = env.step(action)
        # the current of a step is set from the depth at the step's start
        assert info["current_down"] == pytest.approx(0.1 * min(max(prev_depth / 2.0, 0.0), 1.0), abs=1e-12)
        deep_seen |= prev_depth > 2.0
        prev_depth = info["depth"]
        assert not term
    assert deep_seen


def test_reset_option_fixes_the_vertical_current():
    env = gym.make(ENV_ID, task=None, current_vertical=0.3)
    env.reset(seed=0, options={"current_vertical_fixed": -0.2})
    assert env.unwrapped.task.cur[0, 4] == -0.2
    with pytest.raises(ValueError, match="current_vertical_fixed"):
        env.reset(options={"current_vertical_fixed": 0.7})
