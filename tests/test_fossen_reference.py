"""Our Fossen building blocks against reference vectors from Fossen's own implementation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from buv_gym.dynamics import fossen

# A copy of the team's reference vectors (shared/reference/fossen_vectors.json), so the
# tests run from a bare clone too; test_copy_matches_shared keeps it honest.
REFERENCE = Path(__file__).resolve().parent / "data" / "fossen_vectors.json"
SHARED = Path(__file__).resolve().parents[2] / "shared" / "reference" / "fossen_vectors.json"
VECTORS = json.loads(REFERENCE.read_text())
TOL = 1e-9


@pytest.mark.parametrize("case", VECTORS["skew"])
def test_skew(case):
    S = fossen.skew(np.array(case["a"]))
    np.testing.assert_allclose(S, case["S"], atol=TOL, rtol=0)


@pytest.mark.parametrize("case", VECTORS["rotation_zyx"])
def test_rotation_zyx(case):
    R = fossen.rotation_zyx(case["phi"], case["theta"], case["psi"])
    np.testing.assert_allclose(R, case["R"], atol=TOL, rtol=0)


@pytest.mark.parametrize("case", VECTORS["euler_rate_zyx"])
def test_euler_rate_zyx(case):
    T = fossen.euler_rate_zyx(case["phi"], case["theta"])
    np.testing.assert_allclose(T, case["T"], atol=TOL, rtol=0)


@pytest.mark.parametrize("case", VECTORS["coriolis_from_mass"])
def test_coriolis_from_mass(case):
    C = fossen.coriolis_from_mass(np.array(case["M"]), np.array(case["nu"]))
    np.testing.assert_allclose(C, case["C"], atol=TOL, rtol=0)


@pytest.mark.parametrize("case", VECTORS["coriolis_from_mass"])
def test_coriolis_times_nu_matches_matrix(case):
    """The allocation-free C(nu) nu the kernel uses equals the reference matrix times nu."""
    out = np.empty(6)
    nu = np.array(case["nu"])
    fossen.coriolis_times_nu_into(np.array(case["M"]), nu, out)
    np.testing.assert_allclose(out, np.array(case["C"]) @ nu, atol=TOL, rtol=0)


@pytest.mark.parametrize("case", VECTORS["restoring"])
def test_restoring(case):
    g = fossen.restoring(case["W"], case["B"], case["phi"], case["theta"], case["r_bg"], case["r_bb"])
    np.testing.assert_allclose(g, case["g"], atol=TOL, rtol=0)


def test_reference_file_has_twenty_cases_each():
    assert {k: len(v) for k, v in VECTORS.items()} == {
        "skew": 20,
        "rotation_zyx": 20,
        "euler_rate_zyx": 20,
        "coriolis_from_mass": 20,
        "restoring": 20,
    }


@pytest.mark.skipif(not SHARED.exists(), reason="shared/ is not beside this clone")
def test_copy_matches_shared():
    assert json.loads(SHARED.read_text()) == VECTORS
