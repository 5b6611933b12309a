"""The snapshot contract (get_state / set_state): a refused snapshot changes nothing and says which key is
wrong; an accepted one can never make the compiled step read out of bounds; a snapshot of an env with
other settings is refused by name; a single env's snapshot copies into a vector env."""

from __future__ import annotations

import copy
import re

import gymnasium as gym
import numpy as np
import pytest

import buv_gym  # noqa: F401  (registers the env)
from buv_gym.envs import snapshot as SN
from buv_gym.envs.task import NOISE_BLOCK

ENV_ID = "BUVDepth-v0"
KW = dict(current_speed=0.3, depth_noise_std=0.01, scenario="random_steps")


def _vec(n: int = 4, **kw):
    env = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **{**KW, **kw})
    env.reset(seed=1)
    for _ in range(5):
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    return env.unwrapped


def _single(**kw):
    env = gym.make(ENV_ID, **{**KW, **kw})
    env.reset(seed=2)
    for _ in range(5):
        env.step(np.zeros(1, dtype=np.float32))
    return env.unwrapped


def assert_same_state(a: dict, b: dict) -> None:
    assert set(a) == set(b)
    for k in a:
        if isinstance(a[k], np.ndarray):
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)
        else:
            assert a[k] == b[k], k


def _mangled(snap: dict, how: str) -> dict:
    s = copy.deepcopy(snap)
    n = s["n"]
    if how.startswith("drop:"):
        del s[how[5:]]
    elif how == "noise shape":
        s["noise"] = s["noise"][:, :10]
    elif how == "M_inv shape":
        s["M_inv"] = s["M_inv"][:, :30]
    elif how == "info shape":
        s["info"] = s["info"][:, :3]
    elif how == "3-D sp_times":
        s["sp_times"] = s["sp_times"][:, :, None]
    elif how == "bad rng":
        s["rng"] = [{"bit_generator": "PCG64", "state": {"state": "x"}}] * n
    elif how == "rng too short":
        s["rng"] = s["rng"][:1]
    elif how == "noise_idx beyond the block":
        s["noise_idx"] = np.full(n, NOISE_BLOCK + 10_000)
    elif how == "negative noise_idx":
        s["noise_idx"] = np.full(n, -1)
    elif how == "sp_count beyond the points":
        s["sp_count"] = np.full(n, s["sp_times"].shape[1] + 5)
    elif how == "negative sp_idx":
        s["sp_idx"] = np.full(n, -1)
    elif how == "sp_idx beyond sp_count":
        s["sp_idx"] = s["sp_count"].copy()
    elif how == "sp_mode 2":
        s["sp_mode"] = np.full(n, 2)
    elif how == "term 9":
        s["term"] = np.full(n, 9)
    elif how == "float noise_idx":
        s["noise_idx"] = s["noise_idx"].astype(float)
    elif how == "list state":
        s["state"] = s["state"].tolist()
    elif how == "decreasing times":
        s["sp_times"][:, :2] = [5.0, 1.0]
        s["sp_count"] = np.maximum(s["sp_count"], 2)
    elif how == "NaN trajectory":
        s["sp_depths"][:, 0] = np.nan
    elif how == "n zero":
        s["n"] = 0
    elif how == "n string":
        s["n"] = "4"
    elif how == "other settings":
        s["config"] = s["config"].__class__.from_kwargs(independent_fins=True)
    elif how == "not a config":
        s["config"] = {"dt": 0.05}
    elif how == "autoreset length":
        s["autoreset"] = np.zeros(n + 1, dtype=bool)
    elif how == "elapsed floats":
        s["elapsed"] = s["elapsed"].astype(float)
    else:
        raise AssertionError(how)
    return s


MANGLED = [
    "drop:rng", "drop:sp_times", "drop:elapsed", "drop:config", "drop:noise", "drop:n", "noise shape", "M_inv shape",
    "info shape", "3-D sp_times", "bad rng", "rng too short", "noise_idx beyond the block", "negative noise_idx",
    "sp_count beyond the points", "negative sp_idx", "sp_idx beyond sp_count", "sp_mode 2", "term 9",
    "float noise_idx", "list state", "decreasing times", "NaN trajectory", "n zero", "n string", "other settings",
    "not a config", "autoreset length", "elapsed floats",
]  # fmt: skip


@pytest.mark.parametrize("how", MANGLED)
def test_a_refused_snapshot_changes_nothing_and_names_the_problem(how):
    u = _vec()
    good = u.get_state()
    bad = _mangled(good, how)
    before = u.get_state()
    with pytest.raises((ValueError, TypeError), match=r"^set_state: "):
        u.set_state(bad)
    assert_same_state(before, u.get_state())
    # and the env still steps from its own state
    u.step(np.zeros((4, 1), dtype=np.float32))


def test_a_snapshot_of_an_env_with_other_settings_is_refused_by_name():
    u = _vec()
    for kw, name in (
        ({"independent_fins": True}, "independent_fins"), ({"depth_noise_std": 0.05}, "depth_noise_std"),
        ({"w_track": 2.0}, "w_track"), ({"vehicle": {"mass": 31.0}}, "vehicle (mass)"),
        ({"n_substeps": 3}, "n_substeps"),
    ):  # fmt: skip
        other = _vec(**kw).get_state()
        before = u.get_state()
        with pytest.raises(ValueError, match=rf"other settings: .*{re.escape(name.split(' ')[0])}"):
            u.set_state(other)
        assert_same_state(before, u.get_state())
    with pytest.raises(ValueError, match=r"vehicle \(mass\)"):
        u.set_state(_vec(vehicle={"mass": 31.0}).get_state())


def test_indices_are_checked():
    u = _vec()
    snap = u.get_state()
    before = u.get_state()
    for dst, src, match in (
        ([1.5], [0], "dst must be integers"), ([0], [0.5], "src must be integers"), ([0, 0], [1, 2], "twice"),
        ([7], [0], "out of range"), ([-1], [0], "out of range"), ([0], [9], "out of range"),
        ([True], [0], "dst must be integers"), ([[0, 1]], [[0, 1]], "1-D"), ([0, 1], [0], "source vehicles for"),
    ):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            u.set_state(snap, dst=dst, src=src)
        assert_same_state(before, u.get_state())
    with pytest.raises(ValueError, match="vehicle indices"):
        u.set_state(snap, dst=True)
    u.set_state(snap, dst=np.int64(2), src=np.int32(1))  # NumPy integers are fine
    with pytest.raises(TypeError, match="must be a dict"):
        u.set_state([1, 2, 3])


def test_a_single_envs_snapshot_copies_into_one_or_many_sub_envs():
    single = _single()
    snap = single.get_state()
    assert "elapsed" not in snap
    u = _vec(n=6)
    u.set_state(snap)  # one into many
    st = u.get_state()
    for k in range(6):
        np.testing.assert_array_equal(st["state"][k], snap["state"][0])
    assert (u._elapsed == round(snap["t"][0] / u.task.cfg.dt)).all() and not u._autoreset.any()
    ref = [single.step(np.full(1, 0.3, dtype=np.float32))[0] for _ in range(20)]
    got = [u.step(np.full((6, 1), 0.3, dtype=np.float32))[0] for _ in range(20)]
    for r, g in zip(ref, got, strict=True):
        assert np.all(g == r)
    u2 = _vec(n=6)
    u2.set_state(snap, dst=[4])  # into one sub-env
    np.testing.assert_array_equal(u2.get_state()["state"][4], snap["state"][0])
    # and a vector env's vehicle into a single env
    vsnap = _vec(n=4).get_state()
    one = _single()
    with pytest.raises(ValueError, match="give src=k"):
        one.set_state(vsnap)
    one.set_state(vsnap, src=3)
    np.testing.assert_array_equal(one.get_state()["state"][0], vsnap["state"][3])


def test_an_accepted_snapshot_at_the_bounds_steps_safely():
    """Every index at the largest value the check accepts: the step runs and stays finite."""
    u = _vec()
    snap = u.get_state()
    s = copy.deepcopy(snap)
    s["noise_idx"][:] = NOISE_BLOCK - 1
    s["sp_idx"][:] = s["sp_count"] - 1
    u.set_state(s)
    for _ in range(3):
        obs, *_ = u.step(np.zeros((4, 1), dtype=np.float32))
        assert np.isfinite(obs).all()
    assert (u.task.noise_idx < NOISE_BLOCK).all()


def test_snapshot_keys_are_documented_in_one_place():
    assert set(SN.KEYS) <= set(_vec().get_state())
    assert {"elapsed", "autoreset"} <= set(_vec().get_state())
