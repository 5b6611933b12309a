"""Benchmark suites (train, the held-out test suite, users' files), the normalised score and its
statistics over seeds, the trivial and oracle references, and the benchmark command on a suite."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from baselines import PID, SMC, Hover, Oracle
from baselines.oracle import hover_frequency
from buv_gym.dynamics.params import VehicleModel, VehicleParams
from buv_gym.envs.config import REWARD_ARGS
from buv_gym.evaluation import episode_metrics, run_episodes
from buv_gym.evaluation import report as R
from buv_gym.evaluation.suites import SuiteError, load_suite, suite_by_name, train_suite
from training.config import training_env_kwargs
from training.shipped import best_models

ROOT = Path(__file__).resolve().parent.parent
SHIPPED_PPO = Path(best_models()["PPO (pretrained)"][0]).parent


def test_the_test_suite_is_held_out_from_the_training_distribution():
    suite = suite_by_name("test")
    assert suite.seeds == 5 and len(suite.scenarios) == 19 and len(suite.groups) == 18
    from training.shipped import PRETRAINED_DIR, read_index

    for algo, rec in read_index()["algos"].items():
        for seed in rec["seeds"]:
            train_cfg = yaml.safe_load((PRETRAINED_DIR / algo / f"seed{seed}" / "config.yaml").read_text())
            # every shipped policy trained on its file's env kwargs, and all of them on one distribution
            assert train_cfg["env_kwargs"] == training_env_kwargs(algo)
            task = {k: v for k, v in train_cfg["env_kwargs"].items() if k not in REWARD_ARGS}
            assert task == {k: v for k, v in training_env_kwargs().items() if k not in REWARD_ARGS}
    kw = training_env_kwargs()
    lo_b, hi_b = kw["buoyancy_margin_range"]
    by = {sc.name: sc for sc in suite.scenarios}
    assert by["light_vehicle"].env_extra["buoyancy_margin_range"][1] < lo_b
    assert by["buoyant_vehicle"].env_extra["buoyancy_margin_range"][0] > hi_b
    assert by["weak_fins_heavy_water"].env_extra["thrust_scale_range"][1] < kw["thrust_scale_range"][0]
    assert by["strong_fins_light_water"].env_extra["added_mass_scale_range"][1] < kw["added_mass_scale_range"][0]
    assert by["depth_noise_2cm"].env_extra["depth_noise_std"] > 3 * kw["depth_noise_std"]
    assert by["long_rise"].options["initial_state"]["depth"] == 8.0  # starts submerged, beyond 1..5 m
    assert by["deep_step"].schedule == ((0.0, 8.0),)
    assert {"ramp", "sinusoid", "random_smooth", "staircase"} <= {
        sc.options["setpoint_generator"]["name"] for sc in suite.scenarios if "setpoint_generator" in sc.options
    }
    # the test suite's vertical currents (0.2 m/s, fixed) lie beyond the training's (drawn in +-0.1 m/s)
    assert kw["current_vertical"] < by["downwelling"].env_extra["current_vertical_fixed"] == 0.2
    assert len({sc.seed for sc in suite.scenarios}) == len(suite.scenarios)  # seeded, case by case
    assert not ({sc.seed for sc in suite.scenarios} & {sc.seed for sc in train_suite().scenarios})


def _write(tmp_path: Path, data: object) -> Path:
    p = tmp_path / "suite.yml"
    p.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return p


ONE = {"suite": "mine", "seeds": 1, "groups": [{"name": "hold", "setpoints": [[0.0, 2.0]], "duration": 15}]}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"colour": "red"}, "unknown key"),
        ({"groups": []}, "groups must be a non-empty list"),
        ({"groups": [{"name": "a", "setpoints": [[0.0, 2.0]], "generator": {"name": "ramp"}}]}, "exactly one of"),
        ({"groups": [{"name": "a", "setpoints": [[0.0, 0.0]]}]}, "group 'a'.*depth must be in"),
        ({"groups": [{"name": "a", "setpoints": [[0.0, 2.0]]}, {"name": "a", "setpoints": [[0.0, 2.0]]}]}, "twice"),
        ({"groups": [{"name": "a", "setpoints": [[0.0, 2.0]], "current": 0.7}]}, "current must be"),
        ({"groups": [{"name": "a", "setpoints": [[0.0, 2.0]], "env_kwargs": {"warp": 1}}]}, "group 'a'.*warp"),
        ({"groups": [{"name": "a", "generator": {"name": "spiral"}}]}, "unknown setpoint generator"),
        ({"groups": [{"name": "a", "setpoints": [[0.0, 2.0]], "initial_state": {"depth": 50.0}}]}, "initial_state"),
        ({"seeds": 0}, "seeds must be"),
    ],
)
def test_a_bad_suite_file_is_refused_naming_the_group_and_key(tmp_path, change, message):
    with pytest.raises(SuiteError, match=message):
        load_suite(_write(tmp_path, {**ONE, **change}))


def test_suite_file_that_is_not_yaml_or_missing(tmp_path):
    with pytest.raises(SuiteError, match="not a YAML file"):
        load_suite(_write(tmp_path, "groups: [unclosed"))
    with pytest.raises(SuiteError, match="the key 'seeds' is given twice"):
        load_suite(_write(tmp_path, "seeds: 2\nseeds: 3\ngroups: []\n"))
    with pytest.raises(SuiteError, match="not found"):
        load_suite(tmp_path / "nope.yml")


def test_normalised_score_and_its_statistics_by_hand():
    rows = []
    for seed, (h, o, c) in enumerate([(100.0, 20.0, 60.0), (50.0, 10.0, 10.0), (80.0, 40.0, 80.0)]):
        for name, iae in (("hover", h), ("oracle", o), ("ctrl", c)):
            rows.append({"controller": name, "scenario": "s", "current": 0.0, "seed": seed, "IAE": iae, "run": ""})
    scores = R.normalised_scores(rows, "ctrl", "hover", "oracle")
    np.testing.assert_allclose(scores[""], [0.5, 1.0, 0.0])
    one = R.aggregate({"ctrl": R.score_matrix(scores)})["ctrl"]
    assert one[0] == pytest.approx(0.5) and math.isnan(one[1]) and one[3] == 1  # one run: no interval
    rng = np.random.default_rng(0)
    two = R.aggregate({"x": rng.uniform(0.4, 0.6, size=(3, 40))})["x"]
    assert two[1] < two[0] < two[2] and two[3] == 3
    assert R.probability_of_improvement(np.ones((1, 5)), np.zeros((1, 5))) == 1.0
    assert R.probability_of_improvement(np.zeros((1, 5)), np.zeros((1, 5))) == 0.5


def test_hover_frequency_balances_the_buoyancy_margin():
    f = hover_frequency()
    model = VehicleModel.from_params(VehicleParams())
    assert 2 * float(model.side_thrust(f)) == pytest.approx(model.buoyancy - model.weight, rel=1e-9)
    assert 1.9 < f < 2.0
    a, _ = Hover().predict(np.zeros((3, 10)))
    assert a.shape == (3, 1) and np.all(a == np.float32(2 * f / 3 - 1))


def test_the_oracle_plans_with_the_true_simulator_and_beats_smc():
    kw = dict(scenario="constant", current_speed=0.25, current_direction=None, max_episode_steps=540)
    opts = {"setpoints": [(0.0, 2.0), (15.0, 1.0)]}
    oracle = Oracle(horizon=24, samples=32, seed=1)
    with pytest.raises(RuntimeError, match="attach"):
        oracle.predict(np.zeros((2, 10)))
    iae = {}
    for name, pol in (("SMC", SMC()), ("PID (tuned)", PID.tuned()), ("Oracle", oracle)):
        iae[name] = np.mean([episode_metrics(t)["IAE"] for t in run_episodes(pol, 2, kw, seed=3, options=opts)])
    assert iae["Oracle"] < iae["SMC"] and iae["Oracle"] < iae["PID (tuned)"]
    st = oracle.stats()
    # per vehicle and step: 32 samples, the two guides' closed-loop rollouts (the tuned PID and SMC) and
    # the rollout of MPPI's weighted mean, 24 steps each
    assert st["control_steps"] == 540 and st["planning_env_steps_per_control_step"] == 24 * (32 + 2 + 1)
    assert st["ms_per_control_step"] > 0
    with pytest.raises(ValueError, match="samples"):
        Oracle(samples=3)
    with pytest.raises(ValueError, match="guide"):
        Oracle(guides=[object()])


def test_the_oracles_hold_windows_are_the_benchmarks():
    """The hold term of the oracle's cost covers what segment_metrics scores: the last half of each constant
    setpoint held 10 s or more, in step and in linear interpolation."""
    from baselines.oracle import hold_windows
    from buv_gym.envs.buv_depth_vector import BUVDepthVectorEnv

    venv = BUVDepthVectorEnv(2, max_episode_steps=720, scenario="constant", current_speed=0.0)
    venv.reset(seed=0, options={"setpoints": [(0.0, 2.0), (20.0, 3.0), (25.0, 2.5)]})
    mask = hold_windows(venv.task, venv.task.cfg.dt, 720)
    t = np.arange(721) / 18.0
    expected = ((t >= 10.0) & (t < 20.0)) | (t >= 25.0 + 7.5)  # the 5 s step is not a hold
    assert mask.shape == (2, 721)
    assert np.mean(mask[0] == expected) > 0.99 and np.array_equal(mask[0], mask[1])
    venv.reset(
        seed=0, options={"setpoints": [(0.0, 2.0), (20.0, 2.0), (40.0, 3.0)], "setpoint_interpolation": "linear"}
    )
    mask = hold_windows(venv.task, venv.task.cfg.dt, 720)
    assert mask[0, (15 * 18)] and not mask[0, (5 * 18)] and not mask[0, (30 * 18)]


def test_benchmark_on_a_user_suite_with_the_oracle_and_seed_groups(tmp_path, capsys):
    from buv_gym.cli import main

    suite = _write(tmp_path, {**ONE, "seeds": 2, "groups": [
        {"name": "hold", "setpoints": [[0.0, 1.5], [8.0, 2.0]], "duration": 16, "current": [0.0, 0.25]}]})  # fmt: skip
    models = tmp_path / "models"
    for s in (1, 2):
        d = models / f"seed{s}"
        d.mkdir(parents=True)
        for f in ("best_model.zip", "best_model_vecnormalize.pkl"):
            shutil.copy(SHIPPED_PPO / f, d / f)
    out = tmp_path / "out"
    code = main(["benchmark", "--suite", str(suite), "--oracle", "--no-progress", "--out", str(out),
                 "--model", f"PPO={models}/seed*/best_model.zip"])  # fmt: skip
    assert code == 0
    md = (out / "report.md").read_text()
    assert "## Normalised score" in md and "### Hold quality" in md and "## Where each controller fails" in md
    row = next(line for line in md.splitlines() if line.startswith("| PPO | 2 |"))  # two runs: an interval
    assert "[" in row.split("|")[4]
    assert "| SMC | 1 |" in md and "one run: no interval" in md
    assert (out / "hold_quality.png").is_file() and (out / "score_distribution.png").is_file()
    assert (out / "oracle_references.csv").is_file()
    code = main(["benchmark", "--suite", str(tmp_path / "missing.yml"), "--out", str(tmp_path / "x")])
    assert code == 2 and "not found" in capsys.readouterr().err and not (tmp_path / "x").exists()


@pytest.mark.parametrize("name", ["test", "train"])
def test_the_stored_references_cover_their_suite_with_both_references(name):
    """Every episode of the suite has the oracle's and the 0-reference's (the paper SMC's) IAE and hold RMSE,
    and the oracle's IAE is the lower of the two on nearly every episode."""
    from training.benchmark import ORACLE, REFERENCES, ZERO, read_references

    if not REFERENCES[name].is_file():
        pytest.skip(f"no stored references for the {name} suite yet")
    rows = read_references(REFERENCES[name])
    suite = suite_by_name(name)
    cases = {(sc.name, float(sc.current), sc.seed + i) for sc in suite.scenarios for i in range(suite.seeds)}
    by = {c: {(r["scenario"], float(r["current"]), int(float(r["seed"]))): r for r in rows if r["controller"] == c}
          for c in (ORACLE, ZERO)}  # fmt: skip
    assert set(by[ORACLE]) == set(by[ZERO]) == cases
    better = [float(by[ORACLE][k]["IAE"]) < float(by[ZERO][k]["IAE"]) for k in cases]
    assert np.mean(better) > 0.9


def test_a_hold_that_starts_at_its_setpoint_has_no_overshoot_percentage():
    from training.benchmark import episode_row

    kw = dict(scenario="constant", current_speed=0.0, max_episode_steps=360)
    traj = run_episodes(SMC(), 1, kw, seed=0, options={"setpoints": [(0.0, 2.0)],
                        "initial_state": {"depth": 2.0, "fin_frequency": hover_frequency()}})[0]  # fmt: skip
    row = episode_row(traj)
    assert math.isnan(row["Overshoot"]) and math.isnan(row["SettlingTime"])  # a 0 m step: no percentage
    assert math.isfinite(row["HoldRMSE"]) and row["HoldRMSE"] < 0.05  # but its hold quality counts


def test_probability_of_improvement_interval_brackets_its_estimate_and_narrows_with_runs():
    rng = np.random.default_rng(0)
    y = rng.normal(0.5, 0.1, (1, 40))
    few = rng.normal(0.6, 0.1, (2, 40))
    many = rng.normal(0.6, 0.1, (12, 40))
    pe, lo, hi = R.probability_of_improvement_ci(few, y)
    assert pe == pytest.approx(R.probability_of_improvement(few, y)) and lo <= pe <= hi
    pe2, lo2, hi2 = R.probability_of_improvement_ci(many, y)
    assert lo2 <= pe2 <= hi2 and pe2 > 0.5 and hi2 - lo2 < hi - lo
    assert R.probability_of_improvement_ci(y, y)[0] == pytest.approx(0.5)


def test_the_benchmark_runs_every_shipped_seed_by_default_and_the_best_seeds_when_asked(tmp_path, capsys):
    import csv

    from buv_gym.cli import main
    from training.shipped import NAMES, read_index

    index = read_index()["algos"]
    suite = _write(tmp_path, {**ONE, "groups": [{"name": "hold", "setpoints": [[0.0, 2.0]], "duration": 3}]})
    out = tmp_path / "best"
    assert main(["benchmark", "--suite", str(suite), "--no-baselines", "--no-progress", "--best-seed",
                 "--out", str(out)]) == 0  # fmt: skip
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["controller"] for r in rows} == {f"{NAMES[a]} (pretrained)" for a in index} | {"Hover (trivial)"}
    out = tmp_path / "seeds"  # the default: every shipped seed
    assert main(["benchmark", "--suite", str(suite), "--no-baselines", "--no-progress", "--out", str(out)]) == 0
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    for algo, rec in index.items():
        name = f"{NAMES[algo]} ({len(rec['seeds'])} seeds)"
        runs = {r["run"] for r in rows if r["controller"] == name}
        assert len(runs) == len(rec["seeds"]), name
        assert all(r.endswith("best_model.zip") for r in runs), runs  # each run named by its model file
    capsys.readouterr()
    assert main(["benchmark", "--pretrained-seeds", "--no-pretrained", "--out", str(tmp_path / "x")]) == 2
    assert "--pretrained-seeds selects the shipped policies" in capsys.readouterr().err
    assert main(["benchmark", "--pretrained-seeds", "--best-seed", "--out", str(tmp_path / "x")]) == 2
    assert "give one of them" in capsys.readouterr().err


CUSTOM = '''
import numpy as np


class Bang:
    """Full fins below the setpoint, none above."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.where(np.asarray(obs)[..., 1:2] > 0, 1.0, -1.0).astype(np.float32), None


def make():
    return Bang()


def broken():
    raise RuntimeError("no licence")


class WrongShape:
    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros(3), None
'''


def test_the_benchmark_scores_your_own_controller_and_names_a_bad_one(tmp_path, monkeypatch, capsys):
    import csv

    from buv_gym.cli import main

    (tmp_path / "my_controllers.py").write_text(CUSTOM)
    monkeypatch.chdir(tmp_path)
    suite = _write(tmp_path, {**ONE, "groups": [{"name": "hold", "setpoints": [[0.0, 2.0]], "duration": 4}]})
    out = tmp_path / "out"
    assert main(["benchmark", "--suite", str(suite), "--no-pretrained", "--no-progress", "--out", str(out),
                 "--controller", "Bang-bang=my_controllers:make"]) == 0  # fmt: skip
    with open(out / "results.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if r["controller"] == "Bang-bang"]
    assert len(rows) == 1 and float(rows[0]["FinEffort"]) > 0.5  # full fins all the way down
    assert "Bang-bang (my_controllers:make)" in (out / "report.md").read_text()
    capsys.readouterr()
    for spec, fragment in [
        ("b=my_controllers:broken", "my_controllers:broken() raised RuntimeError: no licence"),
        ("w=my_controllers:WrongShape", "predict gave an action of shape (3,) for 2 observations"),
        ("x=no_such_module:make", "cannot import 'no_such_module'"),
        ("y=my_controllers:nothere", "has no attribute 'nothere'"),
        ("PID=my_controllers:make", "that name is already taken"),
        ("justaname", "--controller takes NAME=module:factory"),
    ]:
        bad_out = tmp_path / "bad"
        assert main(["benchmark", "--suite", str(suite), "--no-pretrained", "--out", str(bad_out),
                     "--controller", spec]) == 2  # fmt: skip
        err = capsys.readouterr().err
        assert fragment in err and len(err.strip().splitlines()) == 1, err
        assert not bad_out.exists()


def test_the_vectorised_probability_of_improvement_is_rliables():
    pytest.importorskip("rliable")
    from rliable import metrics

    from buv_gym.evaluation import report as R

    rng = np.random.default_rng(3)
    for nx, ny in ((5, 1), (3, 4), (1, 1)):
        x = np.round(rng.normal(size=(nx, 30)), 1)  # rounded: ties between runs
        y = np.round(rng.normal(size=(ny, 30)), 1)
        assert R.probability_of_improvement(x, y) == pytest.approx(metrics.probability_of_improvement(x, y))
