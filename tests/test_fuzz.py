"""Property-based fuzzing of the env's and the CLI's contract (hypothesis).

The contract, for actions, env kwargs, reset seeds and options, and CLI options: an accepted
input gives finite outputs inside the spaces and a deterministic env; a rejected one raises the
documented class (TypeError or ValueError; argparse's exit 2 with one line for the CLI) with
the offending name in the message, and changes nothing (state and random generators).

The default run draws a fixed set of examples (``derandomize``) within the test-time budget;
``pytest -m slow tests/test_fuzz.py`` draws many more, at random.
"""

from __future__ import annotations

import contextlib
import io
import math
import numbers

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from buv_gym import ENV_ID
from buv_gym.envs.config import SCENARIOS

FAST = settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
SLOW = settings(max_examples=3000, deadline=None, suppress_health_check=list(HealthCheck))


# -- helpers ----------------------------------------------------------------------------------------
def snapshot(env) -> dict:
    """Copies of everything a step or a reset may change: the task's arrays and the generators."""
    u = env.unwrapped
    task = u.task
    out = {k: v.copy() for k, v in vars(task).items() if isinstance(v, np.ndarray)}
    out.update({f"sim.{k}": v.copy() for k, v in vars(task.sim).items() if isinstance(v, np.ndarray)})
    out["rngs"] = [repr(r.bit_generator.state) for r in task.rngs]
    if isinstance(u, gym.Env):
        out["np_random"] = repr(u.np_random.bit_generator.state)
    return out


def same(a: dict, b: dict) -> bool:
    if a.keys() != b.keys():
        return False
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, np.ndarray):
            if x.shape != y.shape or not np.array_equal(x, y, equal_nan=True):
                return False
        elif x != y:
            return False
    return True


def assert_finite_step(env, obs, reward, info) -> None:
    space = env.observation_space
    assert np.all(np.isfinite(obs)) and space.contains(np.asarray(obs, dtype=np.float32)), obs
    assert np.all(np.isfinite(reward)), reward
    for k, v in info.items():
        if isinstance(v, (numbers.Real, np.ndarray)) and not isinstance(v, bool) and np.asarray(v).dtype.kind == "f":
            assert np.all(np.isfinite(v)), (k, v)


def is_real_number(v) -> bool:
    return isinstance(v, (numbers.Real, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def action_oracle(a, shape: tuple[int, ...]) -> np.ndarray | None:
    """What a valid action means after clipping (float64), or None if it must be refused."""
    if isinstance(a, np.ndarray):
        if a.dtype.kind not in "fiu" or a.shape != shape:
            return None
        vals = a.ravel().tolist()
    elif isinstance(a, (list, tuple)):
        arr = a
        for n in shape:  # nested lists of exactly this shape
            if not isinstance(arr, (list, tuple)) or len(arr) != n:
                return None
            arr = arr[0] if n else arr
        flat: list = []

        def walk(x, depth):
            if depth == len(shape):
                flat.append(x)
                return True
            if not isinstance(x, (list, tuple)) or len(x) != shape[depth]:
                return False
            return all(walk(y, depth + 1) for y in x)

        if not walk(a, 0) or not all(is_real_number(v) for v in flat):
            return None
        vals = flat
    else:
        return None
    out = []
    for v in vals:
        try:
            f = float(v)
        except OverflowError:
            return None
        if not math.isfinite(f):
            return None
        out.append(min(1.0, max(-1.0, f)))
    return np.array(out, dtype=np.float64).reshape(shape)


ELEMENT_DTYPES = [np.float16, np.float32, np.float64, np.longdouble, np.int8, np.int32, np.int64, np.uint8,
                  np.uint64, np.bool_, np.complex128]  # fmt: skip


def action_values(shape: tuple[int, ...]) -> st.SearchStrategy:
    shapes = st.sampled_from([shape, (), (1,), (2,), (1, 1), (0,), (3, 1), (2, 2)])
    arrays = st.sampled_from(ELEMENT_DTYPES).flatmap(lambda dt: hnp.arrays(dt, shapes))
    numbers_ = st.one_of(
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers(min_value=-(10**400), max_value=10**400),
        st.sampled_from([1e308, -1e308, 2**70, 10**400, 65504.0, 0.5, -0.25]),
    )
    lists = st.recursive(st.lists(numbers_, max_size=3), lambda inner: st.lists(inner, max_size=3), max_leaves=6)
    others = st.one_of(
        st.none(),
        st.text(max_size=3),
        st.binary(max_size=3),
        st.dictionaries(st.text(max_size=2), numbers_, max_size=2),
        st.complex_numbers(), numbers_, st.booleans(),
        st.builds(lambda v: np.array([v], dtype=object), numbers_),
        st.builds(lambda v: np.float32(v), st.floats(width=32)),
    )  # fmt: skip
    return st.one_of(arrays, lists, others)


# -- actions ------------------------------------------------------------------------------------------
_ENVS: dict = {}


def env_pair(n: int | None):
    """Two envs of the same kind (cached across examples); reset with the same seed before use."""
    if n not in _ENVS:
        if n is None:
            _ENVS[n] = tuple(gym.make(ENV_ID, task=None, current_speed=None) for _ in range(2))
        else:
            kw = dict(vectorization_mode="vector_entry_point", task=None, current_speed=None)
            _ENVS[n] = tuple(gym.make_vec(ENV_ID, n, **kw) for _ in range(2))
    return _ENVS[n]


def check_action_contract(n: int | None, action, seed: int) -> None:
    a_env, b_env = env_pair(n)
    shape = (1,) if n is None else (n, 1)
    a_env.reset(seed=seed)
    b_env.reset(seed=seed)
    for _ in range(3):
        a_env.step(np.zeros(shape, dtype=np.float32))
        b_env.step(np.zeros(shape, dtype=np.float32))
    expected = action_oracle(action, shape)
    before = snapshot(a_env)
    if expected is None:
        with pytest.raises((TypeError, ValueError), match="action"):
            a_env.step(action)
        assert same(snapshot(a_env), before), "a rejected action changed the env"
        return
    for _ in range(3):
        oa, ra, ta, _, ia = a_env.step(action)
        ob, rb, tb, _, _ = b_env.step(expected)
        assert_finite_step(a_env, oa, ra, ia)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(ta, tb)


@FAST
@given(action=action_values((1,)), seed=st.integers(0, 2**32))
def test_single_env_actions(action, seed):
    check_action_contract(None, action, seed)


@FAST
@given(action=action_values((3, 1)), seed=st.integers(0, 2**32))
def test_vector_env_actions(action, seed):
    check_action_contract(3, action, seed)


@pytest.mark.slow
@SLOW
@given(action=action_values((1,)), seed=st.integers(0, 2**63))
def test_single_env_actions_many(action, seed):
    check_action_contract(None, action, seed)


# -- env kwargs -----------------------------------------------------------------------------------------
def _as(kind):  # a valid float as a Python float or a NumPy scalar
    return (
        st.sampled_from([float, np.float64, np.float32])
        .map(lambda f: lambda v: f(v))
        .flatmap(lambda conv: kind.map(conv))
    )


def floats(lo, hi):
    return _as(st.floats(lo, hi, allow_nan=False))


def pair(lo, hi):
    return st.tuples(st.floats(lo, hi), st.floats(lo, hi)).map(lambda t: (min(t), max(t)))


BAD_NUMBER = st.sampled_from([math.nan, math.inf, -math.inf, "0.5", None, [1.0], True])
BAD_FLAG = st.sampled_from(["yes", 1, 0.0, None, "True"])


def bad_range(lo, hi):
    return st.one_of(BAD_NUMBER, st.sampled_from([lo - 1.0 - abs(lo), hi * 2 + 1.0]))


def bad_pair(lo, hi):
    return st.one_of(
        st.sampled_from(
            [
                (hi, lo + (hi - lo) / 4) if hi > lo else (hi, lo - 1),
                (lo - 1, hi),
                (lo, hi * 2 + 1),
                (math.nan, hi),
                "1,2",
                (1.0,),
                3.0,
            ]
        ),
    )


# name -> (valid values, values that must be refused)
KWARGS = {
    "scenario": (
        st.sampled_from(SCENARIOS),
        st.one_of(st.text(max_size=4).filter(lambda s: s not in SCENARIOS), st.just(3)),
    ),
    "target_depth": (floats(0.5, 8.5), bad_range(0.0, 1000.0)),
    # beyond max_depth is refused only where a random schedule draws from it (test_random_schedule_envelope)
    "depth_range": (pair(0.5, 8.5), bad_pair(0.0, 10.0).filter(lambda v: v != (0.0, 21.0))),
    "step_interval": (floats(5.0, 60.0), st.one_of(BAD_NUMBER, st.sampled_from([0.0, -1.0]))),
    "episode_duration": (floats(10.0, 80.0), st.one_of(BAD_NUMBER, st.sampled_from([0.0, -5.0, 1e7]))),
    "max_depth": (floats(9.5, 100.0), st.one_of(BAD_NUMBER, st.sampled_from([0.0, -1.0, 2000.0, 1.0, 10**400]))),
    "setpoints": (
        st.one_of(
            st.none(),
            st.lists(st.floats(0.5, 8.5), min_size=1, max_size=16).map(
                lambda ds: [(5.0 * k, d) for k, d in enumerate(ds)]
            ),
        ),
        st.sampled_from(
            [
                [],
                [(1.0, 2.0)],
                [(0.0, 2.0), (0.0, 3.0)],
                [(0.0, 2.0)] * 17,
                [(0.0, 2000.0)],
                "deep",
                [(0.0, math.nan)],
                [(0.0,)],
                5,
            ]
        ),
    ),
    "independent_fins": (st.sampled_from([True, False, np.bool_(True)]), BAD_FLAG),
    "trim_compensation": (st.sampled_from([True, False, np.bool_(False)]), BAD_FLAG),
    "fin_ripple": (st.booleans(), BAD_FLAG),
    "neutral_angle_step_deg": (floats(0.0, 44.0), bad_range(0.0, 45.0)),
    "current_speed": (
        st.one_of(st.none(), floats(0.0, 0.49)),
        st.one_of(bad_range(0.0, 0.5).filter(lambda v: v is not None)),
    ),
    "current_direction": (
        st.one_of(st.none(), floats(-10.0, 10.0)),
        st.sampled_from([math.nan, math.inf, "north", 5000.0]),
    ),
    "current_vertical": (floats(0.0, 0.49), bad_range(0.0, 0.5)),
    "current_vertical_fixed": (
        st.one_of(st.none(), floats(-0.49, 0.49)),
        bad_range(-0.5, 0.5).filter(lambda v: v is not None),
    ),
    "current_vertical_layer": (floats(0.0, 99.0), bad_range(0.0, 100.0)),
    "current_gm_mu": (floats(0.0, 9.9), bad_range(0.0, 10.0)),
    "current_gm_sigma": (floats(0.0, 0.99), bad_range(0.0, 1.0)),
    "buoyancy_margin_range": (st.one_of(st.none(), pair(1.0, 49.0)), bad_pair(0.5, 50.0)),
    "thrust_scale_range": (st.one_of(st.none(), pair(0.2, 9.0)), bad_pair(0.1, 10.0)),
    "added_mass_scale_range": (st.one_of(st.none(), pair(0.2, 9.0)), bad_pair(0.1, 10.0)),
    "depth_noise_std": (floats(0.0, 0.99), bad_range(0.0, 1.0)),
    "trim_noise_std": (floats(0.0, 0.49), bad_range(0.0, 0.5)),
    "init_noise": (floats(0.0, 0.49), bad_range(0.0, 0.5)),
    "w_track": (floats(0.0, 9.9e5), bad_range(0.0, 1e6)),
    "w_effort": (floats(0.0, 9.9e5), st.sampled_from([1e308, -1.0, math.inf])),
    "w_smooth": (floats(0.0, 9.9e5), st.sampled_from([1e308, -1.0, math.nan])),
    "termination_penalty": (floats(0.0, 9.9e5), bad_range(0.0, 1e6)),
    "depth_error_scale": (floats(0.01, 999.0), st.sampled_from([0.0, -1.0, 1e4, "5"])),
    "max_trim_deg": (floats(20.0, 79.0), st.sampled_from([0.0, 90.0, -5.0, math.nan])),
    "integral_limit": (floats(0.01, 9.9e5), st.sampled_from([0.0, 1e39, math.inf, -1.0])),
    "n_substeps": (
        st.integers(2, 6).flatmap(lambda k: st.sampled_from([k, np.int64(k), np.int32(k)])),
        st.sampled_from([0, -1, 1.5, 2.0, 10**9, True, "2", None]),
    ),
    "dt": (floats(0.02, 0.1), st.sampled_from([0.0, -0.1, 1.0, math.nan, "0.05", None])),
    "tail_fin_frequency": (floats(0.0, 2.9), bad_range(0.0, 3.0)),
    "tail_fin_angle": (floats(-1.5, 1.5), bad_range(-math.pi / 2, math.pi / 2)),
    "vehicle": (
        st.fixed_dictionaries(
            {},
            optional={
                "mass": floats(25.0, 35.0),
                "buoyancy_margin": floats(2.0, 30.0),
                "cb_above_cg": floats(0.01, 0.06),
                "cd_cross": floats(0.3, 2.0),
                "r3": floats(-0.2, 0.2),
                "fin_area": floats(0.005, 0.03),
            },
        ),
        st.sampled_from(
            [
                {"mass": "fat"},
                {"mass": -1.0},
                {"mass": 300.0},
                {"wings": 2},
                {"rho": math.nan},
                {"linear_damping": 5},
                {"linear_damping": [1.0] * 5},
                {"buoyancy_margin": -5.0},
                {"cb_above_cg": 0.5},
                {"side_fin_table": "no_such_table.csv"},
                7,
            ]
        ),
    ),
}


@st.composite
def kwargs_case(draw):
    names = draw(st.lists(st.sampled_from(sorted(KWARGS)), max_size=4, unique=True))
    kw = {name: draw(KWARGS[name][0]) for name in names}
    if "dt" in kw or "n_substeps" in kw:  # keep the valid pair inside the substep bound
        dt = float(kw.get("dt", 1 / 18))
        kw["n_substeps"] = max(int(kw.get("n_substeps", 2)), math.ceil(dt * 18 - 1e-9))
    bad = None
    if draw(st.booleans()):
        bad = draw(st.sampled_from([*sorted(KWARGS), "warp_drive"]))
        kw[bad] = draw(KWARGS[bad][1]) if bad in KWARGS else 1.0
    return kw, bad


def check_kwargs_contract(kw: dict, bad: str | None, seed: int) -> None:
    if bad is not None:
        with pytest.raises((TypeError, ValueError)) as info:
            gym.make(ENV_ID, task=None, **kw)
        name = "vehicle" if bad == "vehicle" else bad
        assert name in str(info.value), (bad, str(info.value))
        return
    envs = [gym.make(ENV_ID, task=None, **kw), gym.make(ENV_ID, task=None, **kw)]
    trajs = []
    for env in envs:
        obs, info = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(40):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            assert_finite_step(env, obs, r, info)
            out.append(obs)
            if term or trunc:
                obs, info = env.reset()
        trajs.append(np.array(out))
    np.testing.assert_array_equal(trajs[0], trajs[1])


@FAST
@given(case=kwargs_case(), seed=st.integers(0, 2**32))
def test_env_kwargs(case, seed):
    check_kwargs_contract(*case, seed)


@pytest.mark.slow
@SLOW
@given(case=kwargs_case(), seed=st.integers(0, 2**32))
def test_env_kwargs_many(case, seed):
    check_kwargs_contract(*case, seed)


def test_random_schedule_envelope():
    """depth_range must lie inside max_depth where the random schedule draws from it, at make and at reset."""
    with pytest.raises(ValueError, match="depth_range"):
        gym.make(ENV_ID, task=None, scenario="random_steps", depth_range=(1.0, 12.0))
    env = gym.make(ENV_ID, task=None, scenario="paper", max_depth=3.0)  # the default (1, 5) m range is not used
    with pytest.raises(ValueError, match="depth_range"):
        env.reset(options={"scenario": "random_steps"})
    with pytest.raises(ValueError, match="depth_range must be a \\(low, high\\) pair"):
        gym.make(ENV_ID, task=None, scenario="random_steps", depth_range=None)


# -- reset seeds and options -------------------------------------------------------------------------
MAX_DEPTH, DEPTH_RANGE = 6.0, (1.0, 4.0)  # an env whose own envelope differs from the defaults
VALID_SETPOINTS = (0.158, 5.4)  # below the floating depth .. max_depth less its 10 % margin


def setpoint_lists():
    times = st.lists(st.floats(0.1, 100.0), max_size=4, unique=True).map(sorted)
    depths = st.lists(st.floats(*VALID_SETPOINTS), min_size=5, max_size=5)
    return st.builds(lambda ts, ds: [(0.0, ds[0]), *zip(ts, ds[1:], strict=False)], times, depths)


OPTIONS = {
    "scenario": (st.sampled_from(SCENARIOS), st.sampled_from(["zigzag", 3, None])),
    "target_depth": (st.floats(*VALID_SETPOINTS), st.sampled_from([MAX_DEPTH + 1.0, -1.0, 0.0, 5.5, math.nan, "2"])),
    "setpoints": (
        setpoint_lists(),
        st.sampled_from(
            [
                [],
                [(1.0, 2.0)],
                [(0.0, 2.0), (0.0, 3.0)],
                [(0.0, 7.0)],
                [(0.0, 0.0)],
                [(0.0, 5.5)],
                "deep",
                [(0.0, math.nan)],
                [(0.0,)],
            ]
        ),
    ),
    "current_speed": (st.one_of(st.none(), st.floats(0.0, 0.5)), st.sampled_from([0.6, -0.1, math.inf, "slow"])),
    "current_direction": (st.one_of(st.none(), st.floats(-6.0, 6.0)), st.sampled_from([math.nan, "north", 1e4])),
    "current_vertical_fixed": (
        st.one_of(st.none(), st.floats(-0.5, 0.5)),
        st.sampled_from([0.6, -0.7, math.nan, "up"]),
    ),
}
GOOD_SEEDS = st.one_of(st.none(), st.integers(0, 2**70), st.integers(0, 2**31).map(np.int64))
BAD_SEEDS = st.sampled_from([-1, 1.5, True, "3", np.float64(2.0), [1], np.int64(-3)])


@st.composite
def reset_case(draw):
    names = draw(st.lists(st.sampled_from(sorted(OPTIONS)), max_size=3, unique=True))
    opts = {n: draw(OPTIONS[n][0]) for n in names}
    bad = None
    kind = draw(st.sampled_from(["ok", "ok", "option", "unknown", "not a mapping", "seed"]))
    seed = draw(GOOD_SEEDS)
    if kind == "option":
        bad = draw(st.sampled_from(sorted(OPTIONS)))
        opts[bad] = draw(OPTIONS[bad][1])
        if bad in ("scenario", "target_depth") and "setpoints" in opts:
            del opts["setpoints"]  # setpoints win over both: the bad value would go unused
    elif kind == "unknown":
        bad = "depth"
        opts["depth"] = 3.0
    elif kind == "not a mapping":
        bad = "options"
        opts = draw(st.sampled_from([[("scenario", "paper")], "paper", 3]))
    elif kind == "seed":
        bad = "seed"
        seed = draw(BAD_SEEDS)
    return opts if opts != {} or kind != "ok" else None, seed, bad


_RESET_ENVS: dict = {}


def reset_env(vector: bool):
    if vector not in _RESET_ENVS:
        kw = dict(max_depth=MAX_DEPTH, depth_range=DEPTH_RANGE, current_speed=None, scenario="random_steps")
        if vector:
            _RESET_ENVS[vector] = [gym.make_vec(ENV_ID, 3, vectorization_mode="vector_entry_point", task=None, **kw)
                                   for _ in range(2)]  # fmt: skip
        else:
            _RESET_ENVS[vector] = [gym.make(ENV_ID, task=None, **kw) for _ in range(2)]
    return _RESET_ENVS[vector]


def check_reset_contract(vector: bool, options, seed, bad: str | None) -> None:
    a, b = reset_env(vector)
    a.reset(seed=11)
    shape = (3, 1) if vector else (1,)
    for _ in range(5):
        a.step(np.full(shape, 0.3, dtype=np.float32))
    before = snapshot(a)
    if bad is not None:
        with pytest.raises((TypeError, ValueError)) as info:
            a.reset(seed=seed, options=options)
        assert bad in str(info.value) or (bad == "options" and "reset options" in str(info.value)), str(info.value)
        assert same(snapshot(a), before), "a rejected reset changed the env"
        return
    if seed is None:
        seed = 5  # determinism needs a seed
    oa, _ = a.reset(seed=seed, options=options)
    ob, _ = b.reset(seed=seed, options=options)
    assert np.all(np.isfinite(oa)) and a.observation_space.contains(oa)
    np.testing.assert_array_equal(oa, ob)
    for _ in range(20):
        oa, ra, *_ = a.step(np.full(shape, 0.5, dtype=np.float32))
        ob, rb, *_ = b.step(np.full(shape, 0.5, dtype=np.float32))
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
        assert np.all(np.isfinite(ra))


@FAST
@given(case=reset_case())
def test_single_env_reset(case):
    check_reset_contract(False, *case)


@FAST
@given(case=reset_case())
def test_vector_env_reset(case):
    check_reset_contract(True, *case)


@FAST
@given(bad_index=st.integers(0, 2), bad=BAD_SEEDS.filter(lambda s: s is not None))
def test_vector_reset_with_one_bad_seed_reseeds_nothing(bad_index, bad):
    a, _ = reset_env(True)
    a.reset(seed=3)
    before = snapshot(a)
    seeds: list = [7, 8, 9]
    seeds[bad_index] = bad
    with pytest.raises((TypeError, ValueError), match="seed"):
        a.reset(seed=seeds)
    assert same(snapshot(a), before)
    with pytest.raises(ValueError, match="seeds for 3 sub-envs"):
        a.reset(seed=[1, 2])
    assert same(snapshot(a), before)


@pytest.mark.slow
@SLOW
@given(case=reset_case(), vector=st.booleans())
def test_reset_many(case, vector):
    check_reset_contract(vector, *case)


# -- the CLI's options ---------------------------------------------------------------------------------
# option -> (command, inclusive range of accepted whole numbers)
CLI_NUMBERS = {
    "--n-envs": ("train", 1, 65_536),
    "--eval-episodes": ("train", 1, 100),
    "--eval-freq": ("train", 1, 10**10),
    "--checkpoint-freq": ("train", 1, 10**10),
    "--timesteps": ("train", 1, 10**10),
    "--seed": ("train", 0, 2**32 - 1 - 65_536),
    "--seeds": ("benchmark", 1, 1000),
    "--repeats": ("bench", 1, 1000),
}
CLI_TEXT = st.one_of(
    st.integers(-(10**12), 10**12).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(max_size=6),
    st.sampled_from(["1e6", "2.5", "1_000", "0x10", " 7", "-0", "inf"]),
)


def cli_oracle(text: str, lo: int, hi: int) -> int | None:
    try:
        v = int(text)
    except ValueError:
        try:
            f = float(text)
        except ValueError:
            return None
        if not (math.isfinite(f) and f.is_integer()):
            return None
        v = int(f)
    return v if lo <= v <= hi else None


def check_cli_number(option: str, text: str) -> None:
    from buv_gym.cli import build_parser

    command, lo, hi = CLI_NUMBERS[option]
    expected = cli_oracle(text, lo, hi)
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            ns = build_parser().parse_args([command, f"{option}={text}"])
            code = 0
        except SystemExit as exc:
            code = int(exc.code or 0)
    if expected is None:
        assert code == 2
        lines = err.getvalue().strip().splitlines()
        assert len(lines) == 1 and f"argument {option}" in lines[0], lines
    else:
        assert code == 0, err.getvalue()
        assert getattr(ns, option[2:].replace("-", "_")) == expected


@FAST
@given(option=st.sampled_from(sorted(CLI_NUMBERS)), text=CLI_TEXT)
def test_cli_numbers(option, text):
    check_cli_number(option, text)


@pytest.mark.slow
@SLOW
@given(option=st.sampled_from(sorted(CLI_NUMBERS)), text=CLI_TEXT)
def test_cli_numbers_many(option, text):
    check_cli_number(option, text)


@FAST
@given(case=kwargs_case())
def test_cli_env_kwargs_are_checked_like_the_env(case):
    """``--env-kwargs`` values go through the same checks as gym.make's (a ConfigError naming the key)."""
    from training.config import ConfigError, check_env_kwargs

    kw, bad = case
    if bad is None:
        assert check_env_kwargs(kw) == kw
    else:
        with pytest.raises(ConfigError) as info:
            check_env_kwargs(kw)
        assert bad in str(info.value)


# -- whole command lines: never a traceback -------------------------------------------------------------
def _argv_strategy(paths: dict[str, str]) -> st.SearchStrategy:
    numbers_text = st.one_of(st.integers(-5, 10**6).map(str), st.sampled_from(["0", "1e30", "2.5", "x", "", "-1", "8"]))
    path = st.sampled_from(list(paths.values()))
    options = {
        "reproduce": {"--out": path, "--seed": numbers_text},
        "train": {"--algo": st.sampled_from(["ppo", "sac", "td3", "a2c", "PPO"]), "--timesteps": numbers_text,
                  "--seed": numbers_text, "--n-envs": numbers_text, "--vec-env": st.sampled_from(["native", "x"]),
                  "--eval-freq": numbers_text, "--eval-episodes": numbers_text, "--checkpoint-freq": numbers_text,
                  "--out": path, "--resume": path, "--hyperparams": path,
                  "--env-kwargs": st.sampled_from(["current_speed=0.2", "warp=1", "dt=x", "=", "max_depth=1e400",
                                                   "vehicle={mass: 31}", "vehicle={mass: x}", "setpoints=[[0, 2]]"])},
        "benchmark": {"--out": path, "--model": path, "--seeds": numbers_text,
                      "--schedules": st.sampled_from(["surface_to_2m", "nope", "4m_to_1m"])},
        "bench": {"--repeats": numbers_text, "--json": path, "--vector-only": st.sampled_from(["8", "0", "x", "10**9",
                                                                                               "100000000", "8,16"])},
    }  # fmt: skip
    flags = {"train": ["--no-progress"], "benchmark": ["--no-progress", "--no-pretrained", "--no-baselines"],
             "bench": ["--quick"], "reproduce": []}  # fmt: skip

    @st.composite
    def argv(draw):
        command = draw(st.sampled_from([*options, "bogus"]))
        if command == "bogus":
            return ["bogus"]
        out = [command]
        for name in draw(st.lists(st.sampled_from(sorted(options[command])), max_size=4, unique=True)):
            out += [name, draw(options[command][name])]
        for flag in draw(st.lists(st.sampled_from(flags[command]), max_size=2, unique=True)) if flags[command] else []:
            out.append(flag)
        return out

    return argv()


def _cli_contract(argv: list[str]) -> None:
    """``main(argv)`` ends with 0 (the work itself stubbed out) or with 2 and one line; never a traceback."""
    from unittest import mock

    from buv_gym.cli import main

    reached = []
    summary = {"num_timesteps": 1, "requested_timesteps": 1, "rollout_steps": 1, "wall_time_s": 0.0, "fps": 1.0}
    stubs = [
        mock.patch("training.train.train", lambda *a, **k: reached.append("train") or summary),
        mock.patch("training.benchmark.run_benchmark", lambda *a, **k: reached.append("benchmark") or ([], "")),
        mock.patch("baselines.reproduce.reproduce", lambda *a, **k: reached.append("reproduce") or ({}, [], [])),
        mock.patch("buv_gym.cli.bench.run", lambda *a, **k: reached.append("bench") or {}),
        mock.patch("buv_gym.cli.bench.format_report", lambda res: ""),
        mock.patch("buv_gym.cli.bench.vector_only", lambda *a, **k: reached.append("vector") or ""),
    ]
    err, out = io.StringIO(), io.StringIO()
    with contextlib.ExitStack() as stack:
        for s in stubs:
            stack.enter_context(s)
        stack.enter_context(contextlib.redirect_stderr(err))
        stack.enter_context(contextlib.redirect_stdout(out))
        try:
            code = main(argv)
        except SystemExit as exc:
            code = int(exc.code or 0)
    lines = err.getvalue().strip().splitlines()
    event(f"{argv[0]}: exit {code}")
    if code == 0:
        assert reached, (argv, out.getvalue())
    else:
        assert code == 2, (argv, err.getvalue())
        assert len(lines) == 1 and "error" in lines[0], (argv, lines)
        assert not reached


@pytest.fixture(scope="module")
def cli_paths(tmp_path_factory) -> dict[str, str]:
    import shutil
    from pathlib import Path

    d = tmp_path_factory.mktemp("cli")
    (d / "a_file").write_text("x")
    (d / "binary.yml").write_bytes(b"\x00\xff\xfe")
    (d / "hp.yml").write_text("BUVDepth-v0:\n  n_envs: 2\n  n_steps: 64\n  batch_size: 64\n")
    run = d / "run"
    run.mkdir()
    from training.shipped import best_models

    shipped = Path(best_models()["PPO (pretrained)"][0]).parent
    shutil.copy(shipped / "config.yaml", run / "config.yaml")
    # copies: a command line may write to any path of the pool (bench --json MODEL overwrites it)
    shutil.copy(shipped / "best_model.zip", d / "model.zip")
    shutil.copy(shipped / "best_model_vecnormalize.pkl", d / "model_vecnormalize.pkl")
    return {
        "file": str(d / "a_file"), "below a file": str(d / "a_file" / "x"), "new dir": str(d / "new" / "dir"),
        "proc": "/proc/buv-gym-fuzz/x", "binary": str(d / "binary.yml"), "hp": str(d / "hp.yml"), "run": str(run),
        "missing": str(d / "missing.zip"), "model": str(d / "model.zip"),
        "json": str(d / "bench.json"),
    }  # fmt: skip


@pytest.fixture
def cli_case_runner(cli_paths, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # default output folders land here
    pytest.importorskip("stable_baselines3")
    return cli_paths


@FAST
@given(data=st.data())
def test_cli_command_lines_never_traceback(cli_case_runner, data):
    _cli_contract(data.draw(_argv_strategy(cli_case_runner)))


@pytest.mark.slow
@SLOW
@given(data=st.data())
def test_cli_command_lines_never_traceback_many(cli_case_runner, data):
    _cli_contract(data.draw(_argv_strategy(cli_case_runner)))


# -- the surfaces added last: snapshots, suite files, storage URLs, tuned files ----------------------
def _values():
    """Anything a mangled file or snapshot may hold in a key's place."""
    shapes = hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=5)
    arrays = st.one_of(
        hnp.arrays(st.sampled_from([np.float64, np.float32, np.int64, np.int8, np.bool_, np.uint16]), shapes),
        hnp.arrays(np.float64, shapes, elements=st.floats(allow_nan=True, allow_infinity=True, width=64)),
        hnp.arrays(np.int64, shapes, elements=st.integers(-(2**40), 2**40)),
    )
    scalars = st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70), st.floats(), st.text(max_size=8))
    return st.one_of(arrays, scalars, st.lists(scalars, max_size=4), st.dictionaries(st.text(max_size=4), scalars,
                                                                                    max_size=3))  # fmt: skip


@pytest.fixture(scope="module")
def snapshot_env():
    env = gym.make_vec(ENV_ID, task=None, num_envs=3, vectorization_mode="vector_entry_point", current_speed=0.2,
                       depth_noise_std=0.01, scenario="random_steps")  # fmt: skip
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros((3, 1), dtype=np.float32))
    return env


def _check_snapshot_case(env, mangle) -> None:
    from buv_gym.envs.snapshot import KEYS

    u = env.unwrapped
    good = u.get_state()
    key, value, scale = mangle
    bad = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in good.items()}
    if key == "drop":
        bad.pop(value if isinstance(value, str) and value in bad else "rng")
    elif key in ("noise_idx", "sp_idx", "sp_count", "sp_mode", "term") and scale is not None:
        bad[key] = np.full(3, scale, dtype=np.int64)  # an index anywhere, in a well-formed array
    else:
        bad[key] = value
    before = snapshot(env)
    try:
        u.set_state(bad)
    except (ValueError, TypeError) as exc:
        assert str(exc).startswith("set_state: "), exc
        assert same(before, snapshot(env)), "a refused set_state changed the env"
        event("refused")
        return
    event("accepted")
    assert key in (*KEYS, "elapsed", "autoreset", "drop")
    for _ in range(2):  # an accepted snapshot steps safely: nothing read out of bounds, nothing non-finite out
        obs, reward, *_ = env.step(np.zeros((3, 1), dtype=np.float32))
        assert np.isfinite(obs).all() and np.isfinite(reward).all()
    u.set_state(good)


def _snapshot_mangles():
    from buv_gym.envs.snapshot import KEYS

    keys = st.sampled_from([*KEYS, "elapsed", "autoreset", "drop"])
    return st.tuples(keys, _values(), st.one_of(st.none(), st.integers(-(2**40), 2**40)))


@FAST
@given(mangle=_snapshot_mangles())
def test_snapshots(snapshot_env, mangle):
    _check_snapshot_case(snapshot_env, mangle)


@pytest.mark.slow
@SLOW
@given(mangle=_snapshot_mangles())
def test_snapshots_many(snapshot_env, mangle):
    _check_snapshot_case(snapshot_env, mangle)


def _check_suite_case(tmp_path_factory, group, top) -> None:
    import yaml

    from buv_gym.evaluation.suites import SuiteError, load_suite

    path = tmp_path_factory.mktemp("suite") / "s.yml"
    try:
        path.write_text(yaml.safe_dump({"suite": "fuzz", "seeds": 1, **top, "groups": [group]}))
    except (yaml.YAMLError, ValueError, TypeError):
        return
    try:
        suite = load_suite(path)
    except SuiteError as exc:
        assert str(path) in str(exc)
        event("refused")
        return
    event("accepted")
    assert suite.scenarios


def _suite_groups():
    base = st.fixed_dictionaries({"name": st.just("g"), "setpoints": st.just([[0.0, 2.0]])})
    extra = st.dictionaries(
        st.sampled_from(["duration", "current", "env_kwargs", "interpolation", "initial_state", "generator"]),
        st.one_of(_values().filter(lambda v: not isinstance(v, np.ndarray)),
                  st.dictionaries(st.sampled_from(["max_episode_steps", "current_vertical", "depth_noise_std",
                                                   "name", "mean", "amplitude", "period", "duration", "depth"]),
                                  st.one_of(st.integers(-(2**70), 2**70), st.floats(-1e6, 1e6), st.text(max_size=6)),
                                  max_size=3)),
        max_size=3,
    )  # fmt: skip
    return st.tuples(base, extra).map(lambda t: {**t[0], **t[1]})


@FAST
@given(group=_suite_groups(), top=st.dictionaries(st.sampled_from(["seeds", "base_seed", "defaults"]),
                                                   _values().filter(lambda v: not isinstance(v, np.ndarray)),
                                                   max_size=2))  # fmt: skip
def test_suite_files(tmp_path_factory, group, top):
    pytest.importorskip("yaml")
    if "generator" in group:
        group.pop("setpoints")
    _check_suite_case(tmp_path_factory, group, top)


@FAST
@given(
    scheme=st.sampled_from(["postgresql+psycopg2", "mysql", "sqlite", "", "post gres", "postgresql"]),
    user=st.text("abc", max_size=5),
    password=st.text("xyz:@/!", max_size=6),
    host=st.text("h.0:/@", max_size=6),
    port=st.text("0123a:-", max_size=6),
    db=st.text("d/?=", max_size=5),
)
def test_storage_urls(scheme, user, password, host, port, db):  # fmt: skip
    pytest.importorskip("sqlalchemy")
    from training.tune import StorageError, check_storage_url

    url = f"{scheme}://{user}:{password}@{host}:{port}/{db}"
    try:
        check_storage_url(url)
        event("accepted")
    except StorageError as exc:
        msg = str(exc)
        assert msg.startswith("--storage")
        if len(password) >= 3:
            assert f":{password}@" not in msg, msg
        event("refused")


@FAST
@given(params=st.one_of(_values().filter(lambda v: not isinstance(v, np.ndarray)),
                        st.dictionaries(st.sampled_from(["kp", "ki", "kd", "kb", "anti_windup", "derivative_filter",
                                                         "lam", "gain"]),
                                        st.one_of(st.floats(), st.integers(-(2**70), 2**70), st.text(max_size=4),
                                                  st.sampled_from(["conditional", "none"]), st.none()),
                                        max_size=6)),
       name=st.sampled_from(["pid", "smc"]))  # fmt: skip
def test_tuned_files(tmp_path_factory, params, name):
    import json

    from baselines import PID, SMC

    path = tmp_path_factory.mktemp("tuned") / "best.json"
    path.write_text(json.dumps({"params": params}, allow_nan=True))
    cls = PID if name == "pid" else SMC
    try:
        ctrl = cls.tuned(path)
    except ValueError as exc:
        assert str(path) in str(exc)
        event("refused")
        return
    event("accepted")
    obs = np.zeros((1, 10), dtype=np.float32)
    obs[0, 1] = 0.5
    action, _ = ctrl.predict(obs)
    assert np.isfinite(action).all()


# -- hyperparameter sections against their schema (training/schema.py) ------------------------------
def _hyper_sections():
    from training.schema import HYPERPARAMS

    keys = sorted({k for m in HYPERPARAMS.values() for k in m.model_fields} | {"warp"})
    nested = st.dictionaries(st.sampled_from(["net_arch", "activation_fn", "n_critics", "ortho_init", "pi", "qq"]),
                             st.one_of(_values(), st.lists(st.integers(-3, 70_000), max_size=3),
                                       st.dictionaries(st.sampled_from(["pi", "vf", "qf", "x"]),
                                                       st.lists(st.integers(-3, 70_000), max_size=3), max_size=2)),
                             max_size=3)  # fmt: skip
    value = st.one_of(_values(), nested, st.sampled_from(["lin_3e-4", "lin_0", "auto", "auto_0.1", "MlpPolicy"]))
    return st.dictionaries(st.sampled_from(keys), value, max_size=4)


@FAST
@given(hp=_hyper_sections(), algo=st.sampled_from(["ppo", "sac", "td3", "ppo_lstm"]))
def test_hyperparameter_sections(hp, algo):
    """Any section is either taken (values of their kind, keys in the file's order) or refused in one
    line that names a key the section holds, with its location."""
    from training.config import ConfigError, check_hyperparams

    try:
        out = check_hyperparams(algo, hp, "f.yml")
    except ConfigError as exc:
        msg = str(exc)
        assert "\n" not in msg and msg
        assert any(str(k) in msg for k in hp), msg
        event("refused")
        return
    event("accepted")
    assert list(out) == [k for k in hp if k in out] and set(out) == set(hp)
    for k, v in out.items():
        assert not isinstance(v, np.generic), (k, v)
