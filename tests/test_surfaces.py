"""The contract on the surfaces added last: suite files, setpoint generators, tuning storage URLs and
hyperparameter files, resumed tuning workers, tuned gain files and the vehicle's documented ranges.
Every user mistake is one line (exit 2) in the CLI or a ValueError naming the file and key in Python,
and nothing is changed by a refused call."""

from __future__ import annotations

import json
import math
import re
import socket
import threading
import time
from pathlib import Path

import pytest
from test_cli import assert_one_line_error, run

from buv_gym.dynamics.params import _RANGES, VehicleParams

ROOT = Path(__file__).resolve().parent.parent


def one_line(code: int, err: str, *fragments: str) -> str:
    assert_one_line_error(code, err, *fragments)
    return err.strip()


# -- suites and generators ------------------------------------------------------------------------
SUITE = """suite: mine
seeds: 1
groups:
  - name: g
    setpoints: [[0.0, 2.0]]
{extra}
"""


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        ("    env_kwargs: {max_episode_steps: 0}", "max_episode_steps"),
        ("    env_kwargs: [1, 2]", "env_kwargs must be a mapping"),
        ("    duration: " + "9" * 401, "duration must be a number"),
        ("    current: []", "current must be"),
    ],
)
def test_a_suite_case_that_would_fail_at_run_time_fails_at_load(tmp_path, capsys, extra, fragment):
    path = tmp_path / "s.yml"
    path.write_text(SUITE.format(extra=extra))
    out = tmp_path / "out"
    code, _, err = run(["benchmark", "--suite", str(path), "--out", str(out), "--no-pretrained", "--no-progress"],
                       capsys)  # fmt: skip
    line = one_line(code, err, fragment)
    assert len(line) < 400  # a 401-digit number is not echoed whole
    assert not out.exists()


def test_a_huge_generator_is_refused_from_its_arguments_at_once(tmp_path, capsys):
    from buv_gym.envs.setpoints import generate

    sine = {"name": "sinusoid", "mean": 3, "amplitude": 1, "period": 1.0, "points_per_period": 10_000}
    cases = (({**sine, "duration": 1e5}, "1e+09"), ({**sine, "duration": 3600}, "3.6e+07"),
             ({"name": "random_smooth", "low": 1, "high": 2, "duration": 1e5}, "4e+05"))  # fmt: skip
    for spec, count in cases:
        t0 = time.perf_counter()
        with pytest.raises(ValueError, match=re.escape(f"would make {count} points")):
            generate(spec)
        assert time.perf_counter() - t0 < 0.5
    path = tmp_path / "s.yml"
    path.write_text("suite: big\nseeds: 1\ngroups:\n  - name: g\n    generator: {name: sinusoid, mean: 3, "
                    "amplitude: 1, period: 1, duration: 100000, points_per_period: 10000}\n")  # fmt: skip
    t0 = time.perf_counter()
    code, _, err = run(["benchmark", "--suite", str(path), "--out", str(tmp_path / "o"), "--no-pretrained",
                        "--no-progress"], capsys)  # fmt: skip
    one_line(code, err, "would make 1e+09 points")
    assert time.perf_counter() - t0 < 20


# -- tuning storage and hyperparameters --------------------------------------------------------------
@pytest.fixture
def silent_server():
    """A loopback port that accepts connections and never answers (bounded: closes after the test)."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    held: list[socket.socket] = []
    stop = threading.Event()

    def accept():
        srv.settimeout(0.2)
        while not stop.is_set():
            try:
                conn, _ = srv.accept()
                held.append(conn)
            except OSError:
                continue

    t = threading.Thread(target=accept, daemon=True)
    t.start()
    yield srv.getsockname()[1]
    stop.set()
    t.join(2)
    for c in held:
        c.close()
    srv.close()


def _closed_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


@pytest.mark.parametrize("command", ["tune", "sweep"])
def test_storage_urls_are_one_line_naming_the_url_with_the_password_masked(tmp_path, capsys, command):
    pytest.importorskip("optuna")
    pytest.importorskip("psycopg2")
    base = ["tune", "--controller", "pid", "--trials", "1"] if command == "tune" else ["sweep", "--timesteps", "64"]
    cases = [
        ("postgresql+psycopg2://me:s3cret@127.0.0.1:notaport/db", "not a valid SQLAlchemy URL"),
        (f"postgresql+psycopg2://me:s3cret@127.0.0.1:{_closed_port()}/db", "did not answer within"),
        ("sqlite:///x.db", "SQLite"),
        ("nourl", "must be an SQLAlchemy URL"),
    ]
    for url, fragment in cases:
        out = tmp_path / f"o{abs(hash(url))}"
        code, _, err = run([*base, "--out", str(out), "--storage", url, "--storage-timeout", "2", "--no-progress"],
                           capsys)  # fmt: skip
        line = one_line(code, err, fragment)
        assert "s3cret" not in line
        if "me:" in url:
            assert "me:***@" in line
        assert not out.exists()


def test_a_database_that_accepts_and_never_answers_times_out(tmp_path, capsys, silent_server):
    pytest.importorskip("optuna")
    pytest.importorskip("psycopg2")
    url = f"postgresql+psycopg2://me:pw@127.0.0.1:{silent_server}/db"
    t0 = time.perf_counter()
    code, _, err = run(["tune", "--controller", "pid", "--trials", "1", "--out", str(tmp_path / "o"), "--storage",
                        url, "--storage-timeout", "2", "--no-progress"], capsys)  # fmt: skip
    took = time.perf_counter() - t0
    one_line(code, err, "did not answer within 2 s", "me:***@")
    assert took < 15, took


@pytest.mark.parametrize("command", ["tune", "sweep"])
def test_a_missing_or_broken_hyperparameter_file_is_one_line(tmp_path, capsys, command):
    pytest.importorskip("optuna")
    pytest.importorskip("stable_baselines3")
    bad = tmp_path / "bad.yml"
    bad.write_text("BUVDepth-v0: {n_steps: [1, 2\n")
    base = ["tune", "--controller", "ppo", "--trials", "1"] if command == "tune" else ["sweep", "--timesteps", "64"]
    for path, fragment in ((tmp_path / "missing.yml", "missing.yml"), (bad, "bad.yml")):
        out = tmp_path / "o"
        code, _, err = run([*base, "--out", str(out), "--hyperparams", str(path), "--no-progress"], capsys)
        one_line(code, err, "--hyperparams", fragment)
        assert not out.exists()


def test_a_resumed_worker_does_not_replay_completed_parameter_sets(tmp_path):
    optuna = pytest.importorskip("optuna")
    from training.tune import storage_for, tune

    out = tmp_path / "study"
    tune("pid", 4, out, seeds=1, schedules=["surface_to_1m"], progress=False, suite_name="train")
    storage = storage_for(None, out / "pid.journal")
    first = optuna.load_study(study_name="pid", storage=storage).get_trials()
    tune(
        "pid", 7, out, seeds=1, schedules=["surface_to_1m"], progress=False, suite_name="train"
    )  # the same command, resumed
    trials = optuna.load_study(study_name="pid", storage=storage).get_trials()
    assert len(trials) == 7
    seen = [tuple(sorted(t.params.items())) for t in trials]
    assert len(set(seen)) == len(seen), "a resumed worker repeated a completed parameter set"
    assert [t.params for t in trials[: len(first)]] == [t.params for t in first]


def test_a_fresh_study_keeps_its_seeded_sampler():
    """Seeding by the study's trial count leaves a fresh study's suggestions as the seed gives them (the
    shipped studies' recorded commands reproduce), the paper's enqueued gains not counting."""
    from training.tune import resumed_seed

    class T:
        def __init__(self, paper):
            self.user_attrs = {"paper_gains": True} if paper else {}

    class S:
        def __init__(self, trials):
            self._t = trials

        def get_trials(self, deepcopy=False):
            return self._t

    assert resumed_seed(5, S([])) == 5 and resumed_seed(5, S([T(True)])) == 5
    assert resumed_seed(5, S([T(True), T(False)])) == 5 + 1_000_003
    assert resumed_seed(2**32 - 1, S([T(False)])) < 2**32


# -- tuned files ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        ("{not json", "not a JSON file"),
        ("[1, 2]", "a JSON object"),
        ('{"value": 1}', "'params' must be a non-empty mapping"),
        ('{"params": {}}', "'params' must be a non-empty mapping"),
        ('{"params": {"kp": 1, "ki": 1, "kd": 1, "gain": 3}}', "params.gain is not a PID gain"),
        ('{"params": {"kp": NaN, "ki": 1, "kd": 1}}', "params.kp must be a finite number"),
        ('{"params": {"kp": "2", "ki": 1, "kd": 1}}', "params.kp must be a finite number"),
        ('{"params": {"kp": 1, "ki": 1, "kd": 1, "anti_windup": "yes"}}', "params.anti_windup must be one of"),
        ('{"params": {"kp": 1, "ki": 1}}', "params lacks kd"),
        ('{"params": {"kp": -1, "ki": 1, "kd": 1}}', "params:"),
    ],
)
def test_a_corrupt_tuned_file_is_refused_by_file_and_key(tmp_path, content, fragment):
    from baselines import PID

    path = tmp_path / "best.json"
    path.write_text(content)
    with pytest.raises(ValueError, match=str(path).replace("\\", "\\\\")) as info:
        PID.tuned(path)
    assert fragment in str(info.value)


def test_the_shipped_tuned_files_load_and_a_corrupt_one_is_one_line_in_the_cli(tmp_path, capsys, monkeypatch):
    from baselines import PID, SMC
    from baselines import tuned as tuned_mod

    assert PID.tuned().kp > 0 and SMC.tuned().lam > 0
    for name in ("pid", "smc"):
        (tmp_path / f"{name}_study").mkdir()
        (tmp_path / f"{name}_study" / "best.json").write_text(
            (ROOT / "baselines" / "data" / "tuned" / f"{name}_study" / "best.json").read_text()
        )
    (tmp_path / "smc_study" / "best.json").write_text('{"params": {"lam": 0.1, "phi": 0.01}}')
    monkeypatch.setattr(tuned_mod, "TUNED_DIR", tmp_path)
    out = tmp_path / "out"
    code, _, err = run(["benchmark", "--tuned", "--out", str(out), "--no-pretrained", "--no-progress"], capsys)
    one_line(code, err, "--tuned", "smc_study", "params lacks k_s")
    assert not out.exists()


# -- the vehicle's documented ranges ------------------------------------------------------------------
def test_every_vehicle_range_is_the_accepted_one_at_both_ends():
    """For each field: its documented bound (the same table) is accepted where closed and refused where
    open, and just beyond it refused; the docs' table is the generated one."""
    base = VehicleParams()
    ranges = base.accepted_ranges()
    assert set(ranges) == set(_RANGES)
    for name, (lo, hi, lo_open, hi_open) in ranges.items():
        # a field another's bound refers to: keep that other field inside its range at this bound
        extra = {"cb_above_cg": 0.0} if name == "diameter" else {}
        for value, is_open, step in ((lo, lo_open, -1), (hi, hi_open, 1)):
            if is_open:
                with pytest.raises(ValueError, match=f"vehicle.{name}"):
                    VehicleParams(**{name: value, **extra})
            else:
                assert getattr(VehicleParams(**{name: value, **extra}), name) == value
            beyond = value + step * max(1e-9, 1e-9 * abs(value))
            with pytest.raises(ValueError, match=f"vehicle.{name}"):
                VehicleParams(**{name: beyond, **extra})
    assert ranges["r3"][:2] == (-0.8, 0.8)  # |r3| within half the 1.6 m length, as the spec says
    docs = (ROOT / "docs" / "design.md").read_text()
    assert VehicleParams.range_table() in docs
    assert not math.isnan(ranges["diameter"][1])


def test_the_tuned_files_are_what_the_module_reads():
    for name in ("pid", "smc"):
        data = json.loads((ROOT / "baselines" / "data" / "tuned" / f"{name}_study" / "best.json").read_text())
        assert set(data["params"]) <= set(__import__("baselines.tuned", fromlist=["GAINS"]).GAINS[name])
