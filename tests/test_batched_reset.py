"""Resets in one pass over the vehicles give the numbers of resets one vehicle at a time."""

from __future__ import annotations

import numpy as np
import pytest

from buv_gym.dynamics import kernel as K
from buv_gym.dynamics.simulator import Simulator, as_rows


@pytest.mark.parametrize("spheroid", [True, False])
def test_reset_vehicles_equals_reset_params_one_vehicle_at_a_time(spheroid):
    n = 45  # more than one block of floating modes (8 vehicles a block), not a multiple of it
    kw = {} if spheroid else {"surface_effects": False}
    together, alone = Simulator(n=n, **kw), Simulator(n=n, **kw)
    rng = np.random.default_rng(0)
    idx = rng.permutation(n)[:37]
    m = together.model
    margins = rng.uniform(-0.5, 3.0, idx.size)  # some below zero: vehicles that sink (no floating modes)
    margins[:3] = m.buoyancy - m.weight  # the nominal vehicle, three times (the cache's case)
    thrusts = rng.uniform(0.8, 1.2, idx.size)
    added = np.where(rng.random(idx.size) < 0.3, 1.0, rng.uniform(0.8, 1.2, idx.size))
    together.reset_vehicles(idx, margins, thrusts, added)
    for k, e in enumerate(idx):
        alone.reset_params(int(e), buoyancy_margin=margins[k], thrust_scale=thrusts[k], added_mass_scale=added[k])
    np.testing.assert_array_equal(together.envp, alone.envp)
    np.testing.assert_array_equal(together.M_lanes, alone.M_lanes)
    if spheroid:
        # the floating ones got radiation constants
        assert (together.envp[idx[margins > 0], K.E_RADH : K.E_RADH + 6] != 0).all()


def test_rows_of_consecutive_vehicles_are_a_slice():
    assert as_rows(np.arange(5, 9)) == slice(5, 9)
    assert as_rows(np.array([3])) == slice(3, 4)
    for idx in (np.array([0, 2, 3]), np.array([1, 0]), np.array([0, 2, 1, 3]), np.array([], dtype=np.int64)):
        assert as_rows(idx) is idx


def test_the_rest_block_of_the_floating_modes_is_load_blocks():
    """The numpy-written block of vehicles at rest (the floating modes') equals kernel.load_block's."""
    sim = Simulator(n=3)
    rng = np.random.default_rng(1)
    for k in (1, 4, K.LANES):
        x = rng.normal(size=(k, 12))
        envp = rng.normal(size=(k, K.N_ENVP))
        lanes = rng.normal(size=(1, 36 * K.LANES))
        ours = sim._rest_block(x, envp, lanes)
        theirs = np.zeros(K.BLOCK_SIZE)
        zeros = np.zeros((k, 2))
        K.load_block(theirs, 0, k, x, zeros, zeros, zeros, np.full((k, 2), 0.5 * np.pi), np.zeros((k, 4)), envp,
                     lanes, sim.p)  # fmt: skip
        np.testing.assert_array_equal(ours, theirs)
