"""BUVDepth-v0: the Gymnasium API, determinism, vector parity, scenarios, episode end."""

from __future__ import annotations

import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from buv_gym import ENV_ID, MAX_EPISODE_STEPS
from buv_gym.envs.task import OBS_NAMES, REWARD_TERMS

NOISY = dict(
    current_speed=None,
    current_direction=None,
    current_vertical=0.05,
    current_gm_sigma=0.02,
    depth_noise_std=0.01,
    trim_noise_std=0.002,
    init_noise=0.02,
    scenario="random_steps",
    buoyancy_margin_range=(6.0, 14.0),
    thrust_scale_range=(0.8, 1.2),
    added_mass_scale_range=(0.9, 1.1),
)


def rollout(env, actions, seed):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            obs, _ = env.reset()
            out.append(obs)
    return np.array(out), np.array(rewards)


def test_gymnasium_check_env_passes_without_warnings():
    env = gym.make(ENV_ID, task=None, render_mode="rgb_array", **NOISY)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_sb3_check_env_passes_without_warnings():
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_checker.check_env(gym.make(ENV_ID, task=None), warn=True)
    assert [str(w.message) for w in caught] == []


def test_seeded_determinism_with_current_and_noise():
    actions = np.random.default_rng(3).uniform(-1, 1, size=(500, 1)).astype(np.float32)
    a = gym.make(ENV_ID, task=None, **NOISY)
    b = gym.make(ENV_ID, task=None, **NOISY)
    obs_a, r_a = rollout(a, actions, seed=42)
    obs_b, r_b = rollout(b, actions, seed=42)
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(r_a, r_b)
    obs_c, _ = rollout(gym.make(ENV_ID, task=None, **NOISY), actions, seed=43)
    assert not np.array_equal(obs_a, obs_c)
    # the current really acted: the vehicle drifted horizontally
    assert abs(a.unwrapped.task.sim.state[0, 0]) > 0.05


def test_reset_with_same_seed_restarts_the_same_episode():
    env = gym.make(ENV_ID, task=None, **NOISY)
    actions = np.full((50, 1), 0.3, dtype=np.float32)
    first, _ = rollout(env, actions, seed=7)
    second, _ = rollout(env, actions, seed=7)
    np.testing.assert_array_equal(first, second)


def test_pickle_round_trip_continues_identically():
    env = gym.make(ENV_ID, task=None, **NOISY)
    env.reset(seed=5)
    for _ in range(20):
        env.step(np.array([0.8], dtype=np.float32))
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(100):
        o1, r1, *_ = env.step(np.array([0.1], dtype=np.float32))
        o2, r2, *_ = clone.step(np.array([0.1], dtype=np.float32))
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2


@pytest.mark.parametrize(
    "kwargs",
    [{}, NOISY, {"independent_fins": True, "max_depth": 1.5, "scenario": "constant", "target_depth": 1.2}],
)
def test_vector_env_equals_single_envs_step_for_step(kwargs):
    """Sub-env i seeded with seed + i equals a single env seeded with seed + i, autoresets included."""
    n, seed, steps, max_steps = 4, 11, 160, 60
    venv = gym.make_vec(
        ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=max_steps, task=None, **kwargs
    )
    singles = [gym.make(ENV_ID, task=None, max_episode_steps=max_steps, **kwargs) for _ in range(n)]
    act_dim = venv.single_action_space.shape[0]
    actions = np.random.default_rng(0).uniform(-1, 1.2, size=(steps, n, act_dim)).astype(np.float32)
    v_obs, _ = venv.reset(seed=seed)
    s_obs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_array_equal(v_obs, np.array(s_obs))
    done = [False] * n
    n_resets = 0
    for k in range(steps):
        v_obs, v_rew, v_term, v_trunc, v_info = venv.step(actions[k])
        for i, env in enumerate(singles):
            if done[i]:
                obs, _ = env.reset()
                rew, term, trunc = 0.0, False, False
                n_resets += 1
            else:
                obs, rew, term, trunc, info = env.step(actions[k, i])
                assert v_info["fin_force_z"][i] == info["fin_force_z"]
                assert v_info["termination_reason"][i] == info["termination_reason"]
            np.testing.assert_array_equal(v_obs[i], obs)
            assert v_rew[i] == rew and v_term[i] == term and v_trunc[i] == trunc
            done[i] = term or trunc
    assert n_resets >= n  # every sub-env went through at least one autoreset


def test_reward_terms_add_up_and_info_carries_physics():
    env = gym.make(ENV_ID, task=None, **NOISY)
    env.reset(seed=0)
    for k in range(200):
        _, r, _term, _trunc, info = env.step(np.array([math.sin(k / 10)], dtype=np.float32))
        assert r == pytest.approx(sum(info[t] for t in REWARD_TERMS), abs=1e-12)
        assert 0.0 <= info["reward_tracking"] <= 1.0
        assert info["reward_effort"] <= 0.0 and info["reward_smoothness"] <= 0.0
    for key in ("time", "depth", "setpoint", "trim", "fin_frequency_left", "neutral_angle", "fin_force_z",
                "current_north", "current_east", "current_down"):  # fmt: skip
        assert key in info and math.isfinite(info[key])
    assert info["time"] == pytest.approx(200 / 18)
    assert math.hypot(info["current_north"], info["current_east"]) <= 0.5


def test_observations_finite_and_inside_the_space():
    env = gym.make(ENV_ID, task=None, **NOISY)
    env.reset(seed=1)
    for a in np.random.default_rng(1).uniform(-1, 1, size=(1500, 1)).astype(np.float32):
        obs, _, term, trunc, _ = env.step(a)
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        if term or trunc:
            env.reset()
    assert len(OBS_NAMES) == env.observation_space.shape[0]


def test_observation_matches_documented_layout():
    env = gym.make(ENV_ID, task=None)
    env.reset(seed=0)
    integral = 0.0
    for _ in range(40):
        obs, _, _, _, info = env.step(np.array([1.0], dtype=np.float32))
        integral += (2.0 - info["depth"]) / 18
    o = dict(zip(OBS_NAMES, obs, strict=True))
    assert o["depth"] == pytest.approx(info["depth"], abs=1e-6)
    assert o["setpoint"] == 2.0
    assert o["depth_error"] == pytest.approx(2.0 - info["depth"], abs=1e-6)
    assert o["depth_rate"] > 0.1  # descending
    assert o["trim"] == pytest.approx(info["trim"], abs=1e-6)
    assert o["fin_frequency_left"] == o["fin_frequency_right"] == 3.0
    assert o["depth_error_integral"] == pytest.approx(integral, rel=1e-5)


def test_paper_scenario_schedule_and_truncation():
    env = gym.make(ENV_ID, task=None)
    obs, _ = env.reset(seed=0)
    assert obs[2] == 2.0
    setpoints, trunc, k = [], False, 0
    while not trunc:
        obs, _, term, trunc, info = env.step(np.array([0.0], dtype=np.float32))
        setpoints.append((info["time"], obs[2]))
        assert not term
        k += 1
    assert k == MAX_EPISODE_STEPS
    assert all(sp == 2.0 for t, sp in setpoints if t < 30 - 1e-6)
    assert all(sp == 1.0 for t, sp in setpoints if t >= 30 - 1e-6)


def test_random_steps_and_constant_scenarios_and_reset_options():
    env = gym.make(ENV_ID, task=None, scenario="random_steps", depth_range=(1.5, 4.5), step_interval=20.0)
    sps = set()
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        sps.add(float(obs[2]))
        assert 1.5 <= obs[2] <= 4.5
    assert len(sps) == 5
    env = gym.make(ENV_ID, task=None, scenario="constant", target_depth=3.5)
    assert env.reset(seed=0)[0][2] == 3.5
    obs, _ = env.reset(options={"setpoints": [(0.0, 1.0), (1.0, 4.0)]})
    assert obs[2] == 1.0
    for _ in range(18):
        obs, *_ = env.step(np.zeros(1, dtype=np.float32))
    assert obs[2] == 4.0
    assert env.reset(options={"scenario": "paper"})[0][2] == 2.0
    assert env.reset(options={"target_depth": 4.2})[0][2] == pytest.approx(4.2)
    obs, info = env.reset(options={"current_speed": 0.4, "current_direction": 0.0})
    assert info["current_north"] == pytest.approx(0.4)


def test_leaving_the_depth_envelope_terminates_with_penalty():
    env = gym.make(ENV_ID, task=None, max_depth=1.0, scenario="constant", target_depth=0.9)
    env.reset(seed=0)
    for _ in range(MAX_EPISODE_STEPS):
        obs, _r, term, trunc, info = env.step(np.array([1.0], dtype=np.float32))
        if term:
            break
    assert term and not trunc
    assert info["termination_reason"] == "depth_envelope"
    assert info["reward_termination"] == -10.0
    assert env.observation_space.contains(obs)


def test_trim_limit_terminates():
    env = gym.make(ENV_ID, task=None, max_trim_deg=3.0)
    env.reset(seed=0)
    for _ in range(200):
        *_, term, _, info = env.step(np.array([1.0], dtype=np.float32))
        if term:
            break
    assert term and info["termination_reason"] == "trim_limit"


def test_nonfinite_state_terminates_and_never_leaks_nan():
    env = gym.make(ENV_ID, task=None)
    obs0, _ = env.reset(seed=0)
    env.unwrapped.task.sim.state[0, 8] = np.nan
    obs, r, term, _trunc, info = env.step(np.array([0.0], dtype=np.float32))
    assert term and info["nonfinite"] and info["termination_reason"] == "nonfinite_state"
    assert np.all(np.isfinite(obs)) and math.isfinite(r)
    np.testing.assert_array_equal(obs, obs0)


def test_trim_compensation_off_keeps_neutral_angle_at_90_deg():
    on = gym.make(ENV_ID, task=None)
    off = gym.make(ENV_ID, task=None, trim_compensation=False)
    on.reset(seed=0)
    off.reset(seed=0)
    angles_on, angles_off = [], []
    for _ in range(200):
        angles_on.append(on.step(np.array([1.0], dtype=np.float32))[4]["neutral_angle"])
        angles_off.append(off.step(np.array([1.0], dtype=np.float32))[4]["neutral_angle"])
    assert np.allclose(angles_off, math.pi / 2)
    deg = np.degrees(angles_on)
    assert np.allclose(deg, np.round(deg / 2) * 2, atol=1e-9)  # 2 deg steps
    assert len(set(np.round(deg, 6))) >= 3


def test_independent_fins_action_space():
    env = gym.make(ENV_ID, task=None, independent_fins=True)
    assert env.action_space.shape == (2,)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1.0, -1.0], dtype=np.float32))
    assert info["fin_command_left"] == 3.0 and info["fin_command_right"] == 0.0
    # the left fin's drive starts towards 3 Hz, the right one stays at rest
    assert 0.0 < info["fin_frequency_left"] < 3.0 and info["fin_frequency_right"] == 0.0


def test_render_rgb_array_and_nothing_opened_in_init():
    env = gym.make(ENV_ID, task=None, render_mode="rgb_array")
    assert env.unwrapped._renderer is None
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.array([0.5], dtype=np.float32))
    frame = env.render()
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # something was drawn
    env.close()


def test_human_render_mode_runs_headless():
    env = gym.make(ENV_ID, task=None, render_mode="human")
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.array([0.5], dtype=np.float32))
    env.close()


def test_docstring_kwargs_table_matches_the_signature():
    """The env docstring is its spec: every argument is in the Arguments table and vice versa."""
    import dataclasses
    import re

    from buv_gym.envs.buv_depth import BUVDepthEnv
    from buv_gym.envs.config import TaskConfig

    doc = BUVDepthEnv.__doc__ or ""
    table = doc[doc.index("## Arguments") : doc.index("## Version History")]
    documented = set()
    for row in re.findall(r"^\s*\| ([a-z_, ]+) \|", table, flags=re.M):
        documented.update(name.strip() for name in row.split(","))
    documented.discard("argument")
    fields = {f.name for f in dataclasses.fields(TaskConfig)} | {"render_mode", "preset"}
    assert documented == fields


def test_only_noise_sources_in_use_are_drawn():
    """A zero std draws nothing for that source; the sources in use get standard normals."""
    env = gym.make("BUVDepth-v0", task=None, depth_noise_std=0.0, trim_noise_std=0.01)
    env.reset(seed=0)
    noise = env.unwrapped.task.noise[0]
    assert np.all(noise[:, 1] == 0.0)  # depth sensor: off
    for col in (0, 2):  # current speed (Gauss-Markov) and trim sensor
        assert abs(noise[:, col].mean()) < 0.3 and 0.7 < noise[:, col].std() < 1.3
    quiet = gym.make("BUVDepth-v0", task=None, current_gm_sigma=0.0)
    quiet.reset(seed=0)
    assert np.all(quiet.unwrapped.task.noise[0] == 0.0)


def test_a_frame_shows_the_depth_setpoint_and_fin_traces_with_a_legend():
    """The rgb_array frame (Pillow): the three traces in their colours, the legend, the vehicle."""
    from buv_gym.envs import render as R

    env = gym.make(ENV_ID, task=None, render_mode="rgb_array", scenario="paper")
    env.reset(seed=0)
    for _ in range(200):
        env.step(np.full(1, 0.5, dtype=np.float32))  # 2.25 Hz
    frame = env.render()
    assert frame.shape == (R.HEIGHT, R.WIDTH, 3) and frame.dtype == np.uint8
    for colour in (R.DEPTH, R.SETPOINT, R.FIN, R.HULL, R.SURFACE):
        assert np.all(frame == np.array(colour), axis=-1).sum() > 50, colour
    # the fin trace sits at 2.25 Hz of the right axis's 0..3 Hz: three quarters up the lower panel
    top, bottom = 270, 440
    rows = np.flatnonzero(np.all(frame[top:bottom, 500:570] == np.array(R.FIN), axis=-1).any(axis=1)) + top
    assert abs(np.median(rows) - (bottom - 0.75 * (bottom - top))) < 3


@pytest.mark.parametrize("info_strings", [True, False])
def test_the_single_envs_short_path_gives_what_the_general_path_gives(info_strings):
    # step_single's path for a float array, against the same env stepped with lists (check_action's path)
    fast = gym.make(ENV_ID, task=None, info_strings=info_strings, **NOISY)
    slow = gym.make(ENV_ID, task=None, info_strings=info_strings, **NOISY)
    fast.reset(seed=4)
    slow.reset(seed=4)
    rng = np.random.default_rng(0)
    for k in range(300):  # past a refill of the noise block
        a = rng.uniform(-1.1, 1.1, size=1)
        o1, r1, t1, _, i1 = fast.step(a.astype(np.float64 if k % 2 else np.float32))
        o2, r2, t2, _, i2 = slow.step([float(np.float32(a[0])) if k % 2 == 0 else float(a[0])])
        np.testing.assert_array_equal(o1, o2)
        assert (r1, t1) == (r2, t2) and type(r1) is float and type(t1) is bool
        assert list(i1) == list(i2) and i1 == i2
        assert i1 == fast.unwrapped.task.info_dict(0)
    assert ("termination_reason" in i1) is info_strings


def test_the_single_envs_short_path_leaves_the_unusual_actions_to_the_general_path():
    # values whose sum overflows, a byte-swapped float and float16 are taken as the general path takes them
    cases = [np.array([1e308, 1e308]), np.array([0.3, -0.7], dtype=">f8"), np.array([0.25, 0.5], np.float16)]
    same = [[1.0, 1.0], [0.3, -0.7], [0.25, 0.5]]
    for a, b in zip(cases, same, strict=True):
        fast = gym.make(ENV_ID, task=None, independent_fins=True)
        slow = gym.make(ENV_ID, task=None, independent_fins=True)
        fast.reset(seed=1)
        slow.reset(seed=1)
        for _ in range(5):
            o1, r1, *_ = fast.step(a)
            o2, r2, *_ = slow.step(b)
            np.testing.assert_array_equal(o1, o2)
            assert r1 == r2


def test_dict_builder_makes_the_dict_of_its_keys():
    from buv_gym.envs.layout import INFO_KEYS, dict_builder

    build = dict_builder(INFO_KEYS)
    values = [float(i) for i in range(len(INFO_KEYS))]
    out = build(values)
    assert out == dict(zip(INFO_KEYS, values, strict=True)) and list(out) == list(INFO_KEYS)
    assert build(values) is not out  # a new dict every call
    with pytest.raises(ValueError):
        build(values[:-1])
    assert dict_builder(("a b", "'q'"))([1, 2]) == {"a b": 1, "'q'": 2}


def test_the_single_envs_short_path_refuses_what_check_action_refuses():
    env = gym.make(ENV_ID, task=None)
    env.reset(seed=0)
    before = env.unwrapped.get_state()
    for bad in (np.array([np.nan], np.float32), np.array([np.inf]), np.array([1.0, 2.0], np.float32)):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    after = env.unwrapped.get_state()
    np.testing.assert_array_equal(before["state"], after["state"])
