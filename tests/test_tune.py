"""``buv-gym tune`` on Optuna with real storages: the journal file shared by two processes, a real
PostgreSQL server (started here in a temporary directory on a loopback port) shared by two workers,
and a worker killed mid-trial whose trial is failed by its missing heartbeat and retried."""

from __future__ import annotations

import glob
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna", reason="the tune extra is not installed")
from optuna.trial import TrialState  # noqa: E402

from training.tune import PAPER, score  # noqa: E402

FAST = ["--suite", "train", "--schedules", "surface_to_1m", "--no-progress"]


def _tune(*args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "buv_gym.cli", "tune", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)  # fmt: skip


def _wait(procs, timeout=240):
    for p in procs:
        _, err = p.communicate(timeout=timeout)
        assert p.returncode == 0, err


def _check_each_trial_once(study, trials: int, workers: int) -> None:
    all_trials = study.get_trials(deepcopy=False)
    complete = [t for t in all_trials if t.state == TrialState.COMPLETE]
    assert trials <= len(complete) <= trials + workers - 1  # a worker may finish one more in flight
    assert not [t for t in all_trials if t.state == TrialState.RUNNING]
    assert len({t.number for t in all_trials}) == len(all_trials)
    params = [tuple(sorted(t.params.items())) for t in complete]
    assert len(set(params)) == len(params)  # no trial ran twice
    assert complete[0].params == PAPER["smc"]  # the paper's gains first


def test_objective_weights_by_hand():
    rows = [
        {"IAE": 10.0, "HoldRMSE": 0.1, "Overshoot": 5.0, "FinTotalVariation": 100.0, "Terminated": 0.0},
        {"IAE": 20.0, "HoldRMSE": float("nan"), "Overshoot": 15.0, "FinTotalVariation": 300.0, "Terminated": 1.0},
    ]
    # the NaN hold RMSE of an episode that ended early counts as the worst (0.1): 15 + 100*0.1 + 0.1*10 +
    # 0.01*200 + 50*0.5
    assert score(rows) == pytest.approx(15 + 10 + 1 + 2 + 25)
    # one that does not apply (a hold of its own setpoint: no step, so no overshoot) is left out of its mean
    rows[1].update(Terminated=0.0, Overshoot=float("nan"))
    assert score(rows) == pytest.approx(15 + 100 * 0.1 + 0.1 * 5 + 2 + 0)
    rows[0]["Overshoot"] = float("nan")
    assert score(rows) == pytest.approx(15 + 100 * 0.1 + 0 + 2 + 0)


def test_journal_file_shared_by_two_processes(tmp_path):
    procs = [_tune("--controller", "smc", "--trials", "6", "--out", str(tmp_path), "--seed", str(i), *FAST)
             for i in range(2)]  # fmt: skip
    _wait(procs)
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    storage = JournalStorage(JournalFileBackend(str(tmp_path / "smc.journal")))
    study = optuna.load_study(study_name="smc", storage=storage)
    _check_each_trial_once(study, 6, 2)
    best = json.loads((tmp_path / "best.json").read_text())
    assert best["value"] <= best["paper_value"] and best["trials_complete"] >= 6
    assert (tmp_path / "optimization_history.png").is_file()


def _pg_bin(name: str) -> str | None:
    found = shutil.which(name)
    if found:
        return found
    cands = sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"))
    return cands[-1] if cands else None


@pytest.fixture(scope="module")
def postgres_url():
    pytest.importorskip("psycopg2", reason="the PostgreSQL driver (tune extra) is not installed")
    initdb, pg_ctl = _pg_bin("initdb"), _pg_bin("pg_ctl")
    if not initdb or not pg_ctl:
        pytest.skip("no PostgreSQL binaries (initdb, pg_ctl) on this machine")
    root = os.geteuid() == 0
    if root and shutil.which("runuser") is None:
        pytest.skip("running as root without runuser: PostgreSQL refuses to run as root")
    d = Path(tempfile.mkdtemp(prefix="buvgym-pg-", dir="/tmp"))
    if root:
        shutil.chown(d, "postgres", "postgres")
    as_pg = ["runuser", "-u", "postgres", "--"] if root else []
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    data = d / "data"
    subprocess.run([*as_pg, initdb, "-D", str(data), "-A", "trust", "-U", "postgres"], check=True,
                   capture_output=True)  # fmt: skip
    subprocess.run([*as_pg, pg_ctl, "-D", str(data), "-l", str(d / "log"), "-w", "-o",
                    f"-p {port} -k {d} -h 127.0.0.1", "start"], check=True, capture_output=True)  # fmt: skip
    try:
        yield f"postgresql+psycopg2://postgres@127.0.0.1:{port}/postgres"
    finally:
        subprocess.run([*as_pg, pg_ctl, "-D", str(data), "-m", "immediate", "stop"], capture_output=True)
        shutil.rmtree(d, ignore_errors=True)


def _rdb(url: str):
    # the tuner's own constructor: it retries while a worker creates the tables of the new database
    from training.tune import storage_for

    return storage_for(url, Path("unused.journal"))


def test_two_workers_share_a_study_on_postgresql(postgres_url, tmp_path):
    procs = [_tune("--controller", "smc", "--trials", "6", "--out", str(tmp_path / f"w{i}"), "--storage", postgres_url,
                   "--study", "pg_two", "--seed", str(i), *FAST) for i in range(2)]  # fmt: skip
    _wait(procs)
    study = optuna.load_study(study_name="pg_two", storage=_rdb(postgres_url))
    _check_each_trial_once(study, 6, 2)


def test_a_killed_worker_trial_is_failed_and_retried(postgres_url, tmp_path):
    # trials of about 3 s (54 episodes), so that the kill lands inside one
    args = ["--controller", "smc", "--trials", "3", "--storage", postgres_url, "--study", "pg_kill",
            "--heartbeat", "1", "--grace", "2", "--suite", "train", "--seeds", "3", "--schedules", "surface_to_1m",
            "4m_to_1m", "5m_to_2m", "--no-progress"]  # fmt: skip
    a = _tune(*args, "--out", str(tmp_path / "a"), start_new_session=True)
    storage = _rdb(postgres_url)
    deadline = time.time() + 120
    running = []
    while time.time() < deadline and not running:
        try:
            study = optuna.load_study(study_name="pg_kill", storage=storage)
            # a trial under way: running, its parameters suggested
            running = [t for t in study.get_trials() if t.state == TrialState.RUNNING and t.params]
        except KeyError:
            pass
        time.sleep(0.05)
    assert running, "worker A never started a trial"
    os.killpg(a.pid, signal.SIGKILL)
    a.wait()
    time.sleep(3)  # past the grace period
    b = _tune(*args, "--out", str(tmp_path / "b"))
    _wait([b])
    study = optuna.load_study(study_name="pg_kill", storage=storage)
    trials = study.get_trials(deepcopy=False)
    failed = [t for t in trials if t.state == TrialState.FAIL]
    assert running[0].number in [t.number for t in failed]
    retried = [t for t in trials if t.system_attrs.get("failed_trial") == running[0].number]
    assert retried and retried[0].state == TrialState.COMPLETE and retried[0].params == failed[0].params
    assert len([t for t in trials if t.state == TrialState.COMPLETE]) == 3


def test_rl_tuning_reports_evaluations_to_the_pruner(tmp_path):
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    from buv_gym.cli import main

    assert main(["tune", "--controller", "ppo", "--trials", "2", "--timesteps", "16384", "--evaluations", "2",
                 "--seeds", "1", "--out", str(tmp_path), "--no-progress"]) == 0  # fmt: skip
    from training.tune import _create

    storage = JournalStorage(JournalFileBackend(str(tmp_path / "ppo.journal")))
    study = optuna.load_study(study_name="ppo", storage=storage)
    # the pruner is not stored with the study: the workers' study object carries it
    assert isinstance(_create("ppo", storage, 0, "ppo").pruner, optuna.pruners.MedianPruner)
    assert _create("pid", storage, 0, "pid").direction == optuna.study.StudyDirection.MINIMIZE
    trials = [t for t in study.get_trials() if t.state == TrialState.COMPLETE]
    assert len(trials) == 2
    for t in trials:
        assert len(t.intermediate_values) == 2  # every evaluation reported
        assert t.user_attrs["seed"] == t.number  # the seed fixed by the trial's number
    best = json.loads((tmp_path / "best.json").read_text())
    assert "learning_rate" in best["params"] and best["objective"].startswith("mean IAE")
    assert "selection suite, 1 seed(s) per case" in best["budget"]
    # each trial's value is the best (lowest) objective its evaluations reported
    for t in trials:
        assert t.value == pytest.approx(min(t.intermediate_values.values()))
    # the study keeps its recipe; resuming it under another one is refused, in one line, before any trial
    assert study.user_attrs["recipe"]["env_kwargs"]["w_smooth"] == _shipped_w_smooth()
    assert main(["tune", "--controller", "ppo", "--trials", "3", "--timesteps", "16384", "--evaluations", "2",
                 "--seeds", "2", "--out", str(tmp_path), "--no-progress"]) == 2  # fmt: skip
    assert len(optuna.load_study(study_name="ppo", storage=storage).trials) == 2


def _shipped_w_smooth() -> float:
    from training.config import load_hyperparams

    return float(load_hyperparams("ppo", None)["env_kwargs"]["w_smooth"])


def _ppo_file(tmp_path, **changes):
    import yaml

    from training.config import HYPERPARAMS_DIR

    doc = yaml.safe_load((HYPERPARAMS_DIR / "ppo.yml").read_text())
    section = doc["BUVDepth-v0"]
    for key, value in changes.items():
        target = section["env_kwargs"] if key in section["env_kwargs"] else section
        target[key] = value
    path = tmp_path / f"ppo_{'_'.join(changes)}.yml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def test_a_study_recipe_holds_what_no_trial_samples(tmp_path):
    from training.tune import SUGGESTED, RecipeError, check_recipe, differences, study_recipe, suggest_rl

    for algo in SUGGESTED:  # the keys a trial samples are the ones left out of the recipe
        trial = optuna.create_study().ask()
        assert set(suggest_rl(trial, algo)) == set(SUGGESTED[algo]), algo
    base = study_recipe("ppo", 4, timesteps=1000, evaluations=2)
    assert (
        study_recipe(
            "ppo", 4, timesteps=1000, evaluations=2, hyperparams=_ppo_file(tmp_path, learning_rate=0.5, n_epochs=3)
        )
        == base
    )
    ws = _shipped_w_smooth()
    smooth = study_recipe("ppo", 4, timesteps=1000, evaluations=2, hyperparams=_ppo_file(tmp_path, w_smooth=ws + 1))
    assert differences(base, smooth) == [f"env_kwargs.w_smooth: {ws!r} in the study, {ws + 1!r} now"]
    g = base["fixed_hyperparams"]["max_grad_norm"]
    grad = study_recipe("ppo", 4, timesteps=1000, evaluations=2, hyperparams=_ppo_file(tmp_path, max_grad_norm=g * 2))
    assert differences(base, grad) == [f"fixed_hyperparams.max_grad_norm: {g!r} in the study, {g * 2!r} now"]
    assert differences(base, study_recipe("ppo", 4, timesteps=2000, evaluations=2)) == [
        "timesteps: 1000 in the study, 2000 now"
    ]
    pid = study_recipe("pid", 1, "train", ["surface_to_1m"])
    assert pid == {"suite": "train", "seeds": 1, "schedules": ["surface_to_1m"]}

    study = optuna.create_study()
    assert check_recipe(study, pid, "mem") is None and study.user_attrs["recipe"] == pid
    assert check_recipe(study, pid, "mem") is None
    with pytest.raises(RecipeError, match=r"seeds: 1 in the study, 2 now.*--seeds"):
        check_recipe(study, study_recipe("pid", 2, "train", ["surface_to_1m"]), "mem")
    # a study recorded before setpoint_rate was part of the recipe had it off
    older = optuna.create_study()
    older.set_user_attr("recipe", {k: v for k, v in base.items() if k != "setpoint_rate"})
    assert check_recipe(older, {**base, "setpoint_rate": False}, "mem") is None
    with pytest.raises(RecipeError, match="setpoint_rate: False in the study, True now"):
        check_recipe(older, {**base, "setpoint_rate": True}, "mem")
    legacy = optuna.create_study()
    legacy.enqueue_trial({"kp": 1.0})
    note = check_recipe(legacy, pid, "mem")
    assert note is not None and "predates" in note and legacy.user_attrs["recipe"] == pid


def test_a_pruned_trial_stops_its_training_run(tmp_path):
    from training.tune import rl_objective

    class Study:
        study_name = "fake"

    class PruneAtOnce:
        number = 0
        study = Study()

        def __init__(self):
            self.reports, self.attrs = [], {}

        def suggest_float(self, name, lo, hi, log=False):
            return lo if name != "gae_lambda" else 0.95

        def suggest_categorical(self, name, choices):
            return choices[0]

        def set_user_attr(self, k, v):
            self.attrs[k] = v

        def report(self, value, step):
            self.reports.append(step)

        def should_prune(self):
            return True

    trial = PruneAtOnce()
    with pytest.raises(optuna.TrialPruned):
        rl_objective(trial, "ppo", 81920, 10, 0, tmp_path, None, eval_seeds=1)
    assert trial.reports == [8192]  # stopped after the first of ten evaluations
    summary = json.loads((tmp_path / "trials" / "fake_0000" / "summary.json").read_text())
    assert summary["num_timesteps"] < 81920


def test_sweep_runs_each_grid_point_once_and_benchmark_groups_its_seeds(tmp_path, capsys):
    from buv_gym.cli import main

    out = tmp_path / "sweep"
    assert main(["sweep", "--algos", "ppo", "--seeds", "3", "4", "--timesteps", "8192", "--out", str(out),
                 "--no-progress"]) == 0  # fmt: skip
    record = json.loads((out / "sweep.json").read_text())
    points = sorted((r["algo"], r["seed"]) for r in record["runs"] if r["state"] == "complete")
    assert points == [("ppo", 3), ("ppo", 4)]
    assert (out / "ppo_seed3" / "best" / "best_model.zip").is_file()
    suite = tmp_path / "s.yml"
    suite.write_text("seeds: 1\ngroups:\n  - {name: hold, setpoints: [[0.0, 2.0]], duration: 12}\n")
    bench = tmp_path / "bench"
    assert main(["benchmark", "--sweep", str(out), "--suite", str(suite), "--no-baselines", "--no-progress",
                 "--out", str(bench)]) == 0  # fmt: skip
    rows = (bench / "results.csv").read_text().splitlines()
    assert sum(line.startswith("PPO,") for line in rows) == 2  # two seeds of one controller
    assert main(["sweep", "--seeds", "1", "1", "--out", str(tmp_path / "x")]) == 2
    assert "twice" in capsys.readouterr().err


def test_an_interrupted_sweep_point_is_queued_again_and_resumes_from_its_checkpoint(tmp_path):
    """Ctrl-C or SIGTERM fails a sweep point's trial (Optuna), which the GridSampler then counts as
    visited: resuming the sweep queues it again, and it goes on from its checkpoint, recorded as a resume."""
    from optuna.trial import TrialState

    from training.config import resolve_config
    from training.sweep import requeue_failed, sweep
    from training.train import train
    from training.tune import storage_for

    hp = tmp_path / "hp.yml"
    hp.write_text("BUVDepth-v0:\n  n_timesteps: 1024\n  n_envs: 4\n  n_steps: 128\n  batch_size: 256\n"
                  "  policy_kwargs: dict(net_arch=[16])\n")  # fmt: skip
    out = tmp_path / "sweep"
    run_dir = out / "ppo_seed0"
    cfg = resolve_config("ppo", 0, None, hp, {})

    def interrupt(step: int, value: float) -> bool:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):  # the point's run, stopped at its first evaluation
        train(cfg, run_dir, argv=["train"], progress_bar=False, on_evaluation=interrupt)
    stopped = json.loads((run_dir / "checkpoints" / "latest.json").read_text())["num_timesteps"]
    assert 0 < stopped < 1024
    grid = {"algo": ["ppo"], "seed": [0]}
    study = optuna.create_study(study_name="sweep", storage=storage_for(None, out / "sweep.journal", 10, 30),
                                direction="minimize", sampler=optuna.samplers.GridSampler(grid, seed=0))  # fmt: skip
    trial = study.ask()
    trial.suggest_categorical("algo", grid["algo"])
    trial.suggest_categorical("seed", grid["seed"])
    # what Optuna records for the interrupted objective (told through a plain sampler: the GridSampler's
    # after_trial may only run inside optimize)
    plain = optuna.load_study(study_name="sweep", storage=storage_for(None, out / "sweep.journal", 10, 30),
                              sampler=optuna.samplers.RandomSampler())  # fmt: skip
    plain.tell(trial.number, state=TrialState.FAIL)
    assert sweep(["ppo"], [0], None, out, hyperparams=str(hp), progress=False)
    states = [t.state for t in study.get_trials(deepcopy=False)]
    assert states == [TrialState.FAIL, TrialState.COMPLETE]
    record = json.loads((run_dir / "args.json").read_text())
    assert [r["event"] for r in record["resumes"]] == ["resume"] and record["resumes"][0]["from_step"] == stopped
    assert json.loads((run_dir / "summary.json").read_text())["num_timesteps"] >= 1024  # whole rollouts
    assert requeue_failed(study) == []  # done: nothing to queue when the sweep is resumed again
    assert sweep(["ppo"], [0], None, out, hyperparams=str(hp), progress=False)
    assert len(study.get_trials(deepcopy=False)) == 2


@pytest.mark.parametrize("stale", [False, True])
def test_a_sweep_worker_leaves_a_running_point_to_its_worker_and_restarts_a_stale_one(tmp_path, monkeypatch, stale):
    """Optuna's GridSampler hands a running point to a second worker once the grid has started. A point whose
    run directory was written within STALE_AFTER is another worker's: pruned as a duplicate, its directory
    untouched. A stale one (its worker killed long ago) is cleared and trained again."""
    import training.train as T
    from training.tune import STALE_AFTER, storage_for, sweep_worker

    out = tmp_path / "sweep"
    out.mkdir()
    journal = out / "sweep.journal"
    grid = {"algo": ["ppo"], "seed": [0]}
    study = optuna.create_study(study_name="sweep", storage=storage_for(None, journal, 10, 30), direction="minimize",
                                sampler=optuna.samplers.GridSampler(grid, seed=0))  # fmt: skip
    first = study.ask()  # the first worker's trial: started, never told (still RUNNING)
    first.suggest_categorical("algo", grid["algo"])
    first.suggest_categorical("seed", grid["seed"])
    run_dir = out / "ppo_seed0"
    (run_dir / "best").mkdir(parents=True)
    marker = run_dir / "best" / "best_model.zip"
    marker.write_bytes(b"the first worker's model")
    if stale:
        old = time.time() - STALE_AFTER - 60
        for p in (marker, marker.parent, run_dir):
            os.utime(p, (old, old))
    trained = []

    def fake_train(cfg, rd, argv=None, progress_bar=False, resume=False):
        trained.append(Path(rd))
        (Path(rd) / "best").mkdir(parents=True, exist_ok=True)
        (Path(rd) / "best" / "best.json").write_text(json.dumps({"objective": 12.5}))
        return {"num_timesteps": 1}

    monkeypatch.setattr(T, "train", fake_train)
    sweep_worker(None, str(journal), "sweep", grid, 512, str(out), None, 10, 30, False)
    trials = optuna.load_study(study_name="sweep", storage=storage_for(None, journal, 10, 30)).get_trials()
    second = [t for t in trials if t.number != first.number]
    assert len(second) == 1
    if stale:
        assert trained == [run_dir] and second[0].state == TrialState.COMPLETE and second[0].value == 12.5
        assert not marker.exists()  # the dead worker's files were cleared before the restart
    else:
        assert trained == [] and second[0].state == TrialState.PRUNED
        assert second[0].user_attrs["duplicate_of"] == first.number
        assert marker.read_bytes() == b"the first worker's model"


def test_the_rl_pruner_waits_for_half_the_budget():
    """An early median prunes nothing: a trial far behind the others at a quarter of its budget runs on,
    and is pruned only from half the budget on (off-policy learners' first evaluations say little)."""
    import optuna

    from training.tune import _create, pruner_warmup

    assert pruner_warmup(100_000) == 50_000
    study = _create("warmup", optuna.storages.InMemoryStorage(), 0, "sac", timesteps=100_000)
    for _ in range(5):
        t = study.ask()
        for step in (25_000, 50_000, 75_000, 100_000):
            t.report(100.0, step)
        study.tell(t, 100.0)
    slow = study.ask()
    slow.report(1000.0, 25_000)
    assert not slow.should_prune()
    slow.report(1000.0, 50_000)
    assert slow.should_prune()


def test_rerank_trains_the_best_trials_on_more_seeds_and_resumes(tmp_path, capsys):
    import yaml

    from buv_gym.cli import main
    from training.config import load_hyperparams
    from training.rerank import RerankError, rerank

    study_dir = tmp_path / "study"
    assert main(["tune", "--controller", "ppo", "--trials", "2", "--timesteps", "16384", "--evaluations", "2",
                 "--seeds", "1", "--out", str(study_dir), "--no-progress"]) == 0  # fmt: skip
    out = tmp_path / "rerank"
    with pytest.raises(RerankError, match="seed 1 is trial 1's own"):
        rerank(study_dir, "ppo", 2, [1], out)
    with pytest.raises(RerankError, match="distinct"):
        rerank(study_dir, "ppo", 2, [5, 5], out)
    with pytest.raises(RerankError, match=r"best\.json is missing"):
        rerank(tmp_path, "ppo", 2, [5], out)
    with pytest.raises(RerankError, match="the study tuned 'ppo', not 'sac'"):
        rerank(study_dir, "sac", 2, [5], out)
    with pytest.raises(RerankError, match=r"another recipe: env_kwargs\.w_smooth: "):
        rerank(study_dir, "ppo", 2, [5], out, hyperparams=_ppo_file(tmp_path, w_smooth=_shipped_w_smooth() + 1))
    record = rerank(study_dir, "ppo", 2, [101], out, log=lambda line: None)
    assert json.loads((out / "rerank.json").read_text()) == json.loads(json.dumps(record))
    rows = record["ranking"]
    assert len(rows) == 2 and [len(r["runs"]) for r in rows] == [2, 2]
    assert rows[0]["mean"] <= rows[1]["mean"]
    for r in rows:  # the study's own run and the new seed, both counted in the mean
        assert [x["seed"] for x in r["runs"]] == [r["trial"], 101]
        assert r["mean"] == pytest.approx(sum(x["objective"] for x in r["runs"]) / 2)
        assert r["worst"] == max(x["objective"] for x in r["runs"])
        cfg = yaml.safe_load((out / "runs" / f"trial{r['trial']:04d}_seed101" / "config.yaml").read_text())
        assert cfg["seed"] == 101 and cfg["total_timesteps"] == 16384  # the study's budget
        assert cfg["eval_freq"] == 8192 and cfg["eval_episodes"] == 1
        assert cfg["hyperparams"]["learning_rate"] == pytest.approx(r["hyperparams"]["learning_rate"])
    winner = load_hyperparams("ppo", out / "hyperparams.yml")
    assert winner["learning_rate"] == pytest.approx(rows[0]["hyperparams"]["learning_rate"])
    assert f"trial {rows[0]['trial']} of the study" in (out / "hyperparams.yml").read_text().splitlines()[0]
    assert len((out / "rerank.md").read_text().splitlines()) == 4 + 2
    # a second call reads the finished runs instead of training them again
    model = out / "runs" / f"trial{rows[0]['trial']:04d}_seed101" / "best" / "best_model.zip"
    stamp = model.stat().st_mtime_ns
    assert rerank(study_dir, "ppo", 2, [101], out, log=lambda line: None)["ranking"] == json.loads(json.dumps(rows))
    assert model.stat().st_mtime_ns == stamp
    # the same folder asked for runs of another length: refused, not read as if they were
    with pytest.raises(RerankError, match="trained for 16384 steps, not 24576"):
        rerank(study_dir, "ppo", 1, [101], out, log=lambda line: None, timesteps=24576)
    # longer runs than the study's trials: the study's own run is left out of the mean
    longer = rerank(study_dir, "ppo", 1, [101], tmp_path / "longer", log=lambda line: None, timesteps=24576)
    row = longer["ranking"][0]
    assert not longer["study_run_counted"] and longer["budget"]["steps"] == 24576
    assert row["mean"] == row["worst"] == row["runs"][1]["objective"]
    assert "not in the mean" in (tmp_path / "longer" / "rerank.md").read_text()
