"""The noise blocks drawn in compiled code: NumPy's values from the vehicle's own generator, on the stepping
threads as on one, and the generator table kept true when generators are assigned, pickled or copied."""

from __future__ import annotations

import copy
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import buv_gym  # noqa: F401  (registers BUVDepth-v0)
from buv_gym.envs import task as task_module
from buv_gym.envs.layout import N_NOISE, NOISE_BLOCK
from buv_gym.envs.noise import Generators, choice_cdf, choose, draw_blocks, uniform

BIT_GENERATORS = (np.random.PCG64, np.random.PCG64DXSM, np.random.MT19937, np.random.Philox, np.random.SFC64)


def _numpy_block(rng: np.random.Generator, cols: list[int], out: np.ndarray) -> None:
    """The block as NumPy draws it: (NOISE_BLOCK, len(cols)) standard normals, row by row."""
    values = rng.standard_normal((NOISE_BLOCK, len(cols)))
    for j, c in enumerate(cols):
        out[:, c] = values[:, j]


@pytest.mark.parametrize("kind", BIT_GENERATORS, ids=lambda k: k.__name__)
@pytest.mark.parametrize("cols", [[0, 1, 2], [1], [0, 2], []])
def test_draw_blocks_gives_numpys_values_and_leaves_the_generator_where_numpy_does(kind, cols):
    n = 9
    ours = Generators(np.random.Generator(kind(s)) for s in range(n))
    theirs = [np.random.Generator(kind(s)) for s in range(n)]
    got = np.full((n, NOISE_BLOCK, N_NOISE), 7.0)
    want = got.copy()
    idx = np.array([4, 0, 8, 2, 6, 1, 7, 3, 5])
    noise_idx = np.full(n, NOISE_BLOCK)
    for _ in range(12):  # ~28k values a generator: the ziggurat's rare wedge and tail draws among them
        draw_blocks(idx, ours.table, got, noise_idx, np.array(cols, dtype=np.int64))
        for e in idx:
            _numpy_block(theirs[e], cols, want[e])
        np.testing.assert_array_equal(got, want)
        assert (noise_idx == 0).all()
    for a, b in zip(ours, theirs, strict=True):  # the generators' states advanced alike
        np.testing.assert_array_equal(a.integers(0, 2**62, 5), b.integers(0, 2**62, 5))


def test_the_generator_table_follows_assignment_pickling_and_copies():
    gens = Generators(np.random.default_rng(s) for s in range(3))
    table = gens.table.copy()
    gens[1] = np.random.default_rng(99)
    assert (gens.table[[0, 2]] == table[[0, 2]]).all() and (gens.table[1] != table[1]).any()
    for make_copy in (lambda g: pickle.loads(pickle.dumps(g)), copy.deepcopy):
        clone = make_copy(gens)
        assert isinstance(clone, Generators)
        assert (clone.table[:, 0] != gens.table[:, 0]).all()  # its own bit generators' states
        noise = np.zeros((2, 3, NOISE_BLOCK, N_NOISE))
        for k, g in enumerate((gens, clone)):
            draw_blocks(np.arange(3), g.table, noise[k], np.zeros(3, dtype=np.int64), np.arange(3))
        np.testing.assert_array_equal(noise[0], noise[1])


def test_the_generator_list_refuses_what_it_cannot_draw_from():
    gens = Generators([np.random.default_rng(0)])
    with pytest.raises(TypeError, match=r"numpy\.random\.Generator, got RandomState"):
        gens[0] = np.random.RandomState(0)
    with pytest.raises(TypeError, match="assign them by index"):
        gens.append(np.random.default_rng(1))
    with pytest.raises(TypeError, match="one at a time"):
        gens[0:1] = [np.random.default_rng(1)]
    assert len(gens) == 1


def test_no_two_vehicles_draw_from_one_bit_generator():
    shared = np.random.default_rng(5)
    with pytest.raises(ValueError, match="vehicles 0 and 2 would share one bit generator"):
        Generators([shared, np.random.default_rng(1), shared])
    gens = Generators(np.random.default_rng(s) for s in range(3))
    table = gens.table.copy()
    with pytest.raises(ValueError, match="vehicles 0 and 1 would share"):
        gens[1] = gens[0]
    with pytest.raises(ValueError, match="vehicles 2 and 1 would share"):  # the same bit generator, another Generator
        gens[1] = np.random.Generator(gens[2].bit_generator)
    np.testing.assert_array_equal(gens.table, table)  # refused: nothing changed
    old = gens[1]
    gens[1] = np.random.default_rng(9)
    gens[2] = old  # vehicle 1's former generator is free again
    gens[-1] = gens[2]  # the same vehicle, the same generator: no change
    with pytest.raises(IndexError):
        gens[3] = np.random.default_rng(10)


def test_the_single_env_refills_its_noise_with_numpys_draws():
    """After NOISE_BLOCK steps the block the step drew equals NumPy's next block from the same generator."""
    env = gym.make("BUVDepth-v0", max_episode_steps=None)
    env.reset(seed=3)
    task = env.unwrapped.task
    for _ in range(NOISE_BLOCK - 2):  # the reset used the first row
        env.step(np.zeros(1, dtype=np.float32))
    assert task.noise_idx[0] == NOISE_BLOCK - 1
    clone = copy.deepcopy(task.rngs[0])
    env.step(np.zeros(1, dtype=np.float32))
    assert task.noise_idx[0] == 0
    want = np.zeros((NOISE_BLOCK, N_NOISE))
    _numpy_block(clone, list(task._noise_cols), want)
    np.testing.assert_array_equal(task.noise[0], want)


def test_threaded_refills_and_a_pickled_vector_env_go_on_as_one_thread(monkeypatch):
    """Past a refill (NOISE_BLOCK steps) on the worker threads, and from a pickled copy, the same numbers."""
    n = task_module.PARALLEL_MIN_ENVS + 5
    runs = []
    for threads in (1, 2, "pickled"):
        monkeypatch.setattr(task_module, "step_threads", lambda t=threads: 1 if t == 1 else 2)
        venv = gym.make_vec("BUVDepth-v0", num_envs=n, vectorization_mode="vector_entry_point")
        venv.reset(seed=5)
        rng = np.random.default_rng(2)
        out = []
        for k in range(NOISE_BLOCK + 20):
            if threads == "pickled" and k == 30:
                venv = pickle.loads(pickle.dumps(venv))
            obs, rew, *_ = venv.step(rng.uniform(-1, 1, (n, 1)).astype(np.float32))
            out.append(np.concatenate([obs, rew[:, None]], axis=1))
        runs.append(np.array(out))
    np.testing.assert_array_equal(runs[0], runs[1])
    np.testing.assert_array_equal(runs[0], runs[2])


@pytest.mark.parametrize("kind", BIT_GENERATORS, ids=lambda k: k.__name__)
def test_scalar_uniform_and_choose_draw_what_numpy_draws(kind):
    ours, theirs = np.random.Generator(kind(4)), np.random.Generator(kind(4))
    bounds = [(0.0, 0.5), (-np.pi, np.pi), (0.3, 8.5), (-0.1, 0.1), (2.0, 2.0), (-0.0, 0.0), (math.log(0.05), 1.4)]
    weights = [(0.4, 0.25, 0.2, 0.15), (1.0,), (0.0, 3.0, 1.0), (1e-6, 1.0, 2.0, 5.0, 0.5)]
    for _ in range(300):
        for lo, hi in bounds:
            got, want = uniform(ours, lo, hi), theirs.uniform(lo, hi)
            assert got == want and type(got) is type(want)
        for w in weights:
            p = np.array(w) / np.sum(w)
            assert choose(ours, choice_cdf(w)) == int(theirs.choice(len(w), p=p))
    assert ours.random() == theirs.random()


def test_a_uniform_draw_with_reversed_or_infinite_bounds_is_refused():
    rng = np.random.default_rng(0)
    for lo, hi in ((1.0, 0.5), (0.0, np.inf), (np.nan, 1.0)):
        with pytest.raises(ValueError, match="low <= high"):
            uniform(rng, lo, hi)
