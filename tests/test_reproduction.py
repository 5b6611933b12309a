"""The paper's results as regression tests: a model change that breaks them fails here."""

from __future__ import annotations

import json

import numpy as np
import pytest

from baselines import PID, SMC
from baselines.reproduce import check_targets, reproduce, run_paper_scenario
from buv_gym.evaluation import run_episode

# The one reproduction target (docs/design.md) our calibrated model does not meet (docs/paper/metrics.md;
# closing note of issue 3): under the paper's high-gain PID the vehicle holds depth in a
# relay-like limit cycle, so PID's Z ripple is as large as SMC's.
KNOWN_MISSES = {"Z ripples with the fins, more under SMC"}


@pytest.fixture(scope="module")
def results():
    return run_paper_scenario(seed=0)


@pytest.fixture(scope="module")
def checks(results):
    return {c.target: c for c in check_targets(results)}


def test_every_target_is_checked(checks):
    assert len(checks) == 11


@pytest.mark.parametrize(
    "target",
    [
        "SMC: no overshoot",
        "SMC settling 0 -> 2 m (paper 7.8 s)",
        "SMC settling 2 -> 1 m (paper 6.0 s)",
        "PID: quite large first overshoot",
        "PID: decreasing oscillations",
        "SMC settles sooner than PID",
        "SMC fins switch often between 0 and 3 Hz",
        "SMC's frequency varies more than PID's",
        "Trim of a few degrees; neutral angle in 2 deg steps",
        "notC displaces the vehicle",
    ],
)
def test_reproduction_target_holds(checks, target):
    c = checks[target]
    assert c.passed, f"{c.target}: measured {c.measured}, rule {c.rule}"


@pytest.mark.parametrize("target", sorted(KNOWN_MISSES))
def test_known_miss_still_missed(checks, target):
    """If this starts to pass, move the target to the list above and update the docs."""
    assert not checks[target].passed


def test_smc_settling_figures(results):
    smc = results["SMC"]["segments"]
    assert smc[0]["SettlingTime10"] == pytest.approx(7.8, rel=0.2)
    assert smc[1]["SettlingTime10"] == pytest.approx(6.0, rel=0.2)
    # the 2 % band is not reachable in 7.8 s: lambda = 0.021 per step is a 2.65 s time constant
    assert smc[0]["SettlingTime2"] > 10.0


def test_z_force_ripples_under_both_controllers(results):
    for name in ("PID", "SMC"):
        z = results[name]["trajectory"]["fin_force_z"]
        zm = results[name]["trajectory"]["fin_force_z_mean"]
        hold = results[name]["trajectory"]["time"] > 20
        assert np.std(z[hold] - zm[hold]) > 3.0  # visible ripple, N


@pytest.mark.parametrize(
    ("cls", "preset", "band"), [(SMC, "paper", 0.03), (PID, "paper", 0.3), (SMC, "full", 0.05), (PID, "full", 0.5)]
)
@pytest.mark.parametrize("depth", [1.0, 3.0, 5.0])
def test_holds_every_depth_in_a_half_metre_per_second_current(cls, preset, band, depth):
    """The paper's robustness test: 1..5 m with a 0.5 m/s current (random direction).

    Measured (seeds 0, 1; last 30 s of 60), paper preset: SMC within 2 cm at every depth; PID
    within 4.5 cm at 1 m growing to 26 cm at 5 m, the integral wound up during the descent (the
    paper's PID has no anti-windup). Full model (fin drive, lift, inflow): SMC within 3.5 cm, PID
    13 cm at 1 m growing to 41 cm at 5 m.
    """
    for seed in (0, 1):
        traj = run_episode(
            cls(),
            env_kwargs=dict(
                scenario="constant", target_depth=depth, current_speed=0.5, current_direction=None, preset=preset
            ),
            seed=seed,
        )
        assert not traj["terminated"][0]
        hold = traj["time"] >= 30.0
        err = np.abs(traj["setpoint"][hold] - traj["depth"][hold])
        assert err.max() < band
        drift = np.hypot(traj["x"][-1], traj["y"][-1])
        assert drift > 20.0  # the current really carried it away (no horizontal control)


def test_reproduce_writes_figures_and_metrics(tmp_path):
    _, checks, figures = reproduce(tmp_path)
    names = sorted(p.name for p in figures)
    assert len(names) == 7 and names[0].startswith("fig05") and names[-1].startswith("fig11")
    assert all(p.stat().st_size > 10_000 for p in figures)
    payload = json.loads((tmp_path / "metrics.json").read_text())
    assert set(payload["controllers"]) == {"PID", "SMC", "SMC_notC"}
    assert len(payload["targets"]) == len(checks)
    md = (tmp_path / "metrics.md").read_text()
    assert "| SMC | 0 -> 2 m |" in md and "settling 7.8 s" in md
