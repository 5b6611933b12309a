"""The native vector env's three autoreset modes against Gymnasium's ``SyncVectorEnv`` of single envs, bit for
bit: observations, rewards, flags and every info array with its mask (``final_obs``/``final_info`` in SAME_STEP,
``reset_mask`` resets in DISABLED)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from buv_gym import ENV_ID

# terminations (a shallow envelope under a deep setpoint: depth_envelope) and truncations (short episodes) both
CASES = {
    "truncations, noisy": (
        {"depth_noise_std": 0.01, "trim_noise_std": 0.003, "current_speed": None, "scenario": "random_steps"},
        25,
    ),
    "terminations, no strings": (
        {"scenario": "constant", "target_depth": 1.2, "max_depth": 1.5, "init_noise": 0.05, "info_strings": False},
        400,
    ),
}


def assert_same(a, b, where="infos"):
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{where}: keys {sorted(set(a) ^ set(b))}"
        for k in a:
            assert_same(a[k], b[k], f"{where}[{k!r}]")
        return
    if isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
        return
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape, f"{where}: {a.dtype}{a.shape} vs {b.dtype}{b.shape}"
    if a.dtype == object:
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            if x is None or y is None:
                assert x is None and y is None, f"{where}[{i}]"
            else:
                assert_same(x, y, f"{where}[{i}]")
    else:
        np.testing.assert_array_equal(a, b, err_msg=where)


def pair(mode, kwargs, max_steps, n=4):
    native = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode,
                          max_episode_steps=max_steps, **kwargs)  # fmt: skip
    sync = SyncVectorEnv([lambda: gym.make(ENV_ID, max_episode_steps=max_steps, **kwargs) for _ in range(n)],
                         autoreset_mode=mode)  # fmt: skip
    return native, sync


@pytest.mark.parametrize("mode", list(AutoresetMode))
@pytest.mark.parametrize("case", list(CASES))
def test_native_vector_env_equals_sync_vector_env(mode, case):
    kwargs, max_steps = CASES[case]
    native, sync = pair(mode, kwargs, max_steps)
    assert native.autoreset_mode == mode and native.metadata["autoreset_mode"] == mode
    n = native.num_envs
    rng = np.random.default_rng(5)
    out = [env.reset(seed=17) for env in (native, sync)]
    assert_same(out[0], out[1], "reset")
    ended_total = 0
    for k in range(120 if case.startswith("trunc") else 160):
        action = rng.uniform(-1, 1, size=(n, 1)).astype(np.float32)
        if case.startswith("terminations"):
            action[:] = 1.0  # full fins: dive through the envelope
        res = [env.step(action) for env in (native, sync)]
        assert_same(res[0], res[1], f"step {k}")
        ended = res[0][2] | res[0][3]
        ended_total += int(ended.sum())
        if mode == AutoresetMode.SAME_STEP and ended.any():
            assert res[0][4]["_final_obs"].tolist() == ended.tolist()
        if mode == AutoresetMode.DISABLED and ended.any():
            opts = {"reset_mask": ended.copy()}
            seed = 1000 + k if k % 2 else None  # seeded and unseeded partial resets
            res = [env.reset(seed=seed, options=dict(opts)) for env in (native, sync)]
            assert_same(res[0], res[1], f"reset_mask at step {k}")
    assert ended_total >= n  # every mode went through episode ends
    if case.startswith("terminations"):
        assert "termination_reason" not in res[0][4] and res[0][4]["termination_code"].dtype == np.int64


def test_disabled_mode_refuses_to_step_an_ended_sub_env_and_reset_mask_is_checked():
    native = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", autoreset_mode="disabled",
                          max_episode_steps=2)  # fmt: skip
    native.reset(seed=0)
    a = np.zeros((3, 1), dtype=np.float32)
    native.step(a)
    _, _, _, trunc, _ = native.step(a)
    assert trunc.all()
    with pytest.raises(ValueError, match=r"sub-env\(s\) 0, 1, 2 ended.*reset_mask"):
        native.step(a)
    for bad, err, msg in [
        ([True, False, True], TypeError, "numpy array"),
        (np.ones(2, dtype=bool), ValueError, r"shape \(3,\)"),
        (np.ones(3, dtype=int), TypeError, "dtype bool"),
        (np.zeros(3, dtype=bool), ValueError, "at least one True"),
    ]:
        with pytest.raises(err, match=msg):
            native.reset(options={"reset_mask": bad})
    native.reset(options={"reset_mask": np.array([True, False, False])})
    with pytest.raises(ValueError, match=r"sub-env\(s\) 1, 2 ended"):
        native.step(a)
    with pytest.raises(ValueError, match="autoreset_mode must be"):
        gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", autoreset_mode="sometimes")


def test_termination_code_numbers_the_reason():
    from buv_gym.envs.task import TERMINATION_REASONS

    env = gym.make(ENV_ID, scenario="constant", target_depth=1.2, max_depth=1.5)
    _, info = env.reset(seed=0)
    assert info["termination_code"] == 0 and info["termination_reason"] == ""
    for _ in range(2000):
        _, _, term, _, info = env.step(np.ones(1, dtype=np.float32))
        if term:
            break
    assert term and isinstance(info["termination_code"], int)
    assert TERMINATION_REASONS[info["termination_code"]] == info["termination_reason"] == "depth_envelope"
