"""SIGTERM (a scheduler's kill, a CI timeout) stops a command the way Ctrl-C does, and loses nothing."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from buv_gym.errors import deferred_signals, stop_on_signals

REPO = Path(__file__).resolve().parent.parent


def test_sigterm_raises_keyboardinterrupt_once_and_the_handlers_come_back():
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt), stop_on_signals():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises at once
    assert signal.getsignal(signal.SIGTERM) is before
    cleaned_up = False
    with stop_on_signals():
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        except KeyboardInterrupt:
            # the clean-up of the first interrupt is not interrupted by a second signal
            assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGTERM)
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.2)
            cleaned_up = True
    assert cleaned_up
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_signal_inside_deferred_signals_arrives_as_the_block_ends():
    finished = False
    with pytest.raises(KeyboardInterrupt), stop_on_signals():
        with deferred_signals():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.2)  # without the mask the handler would have raised here
            finished = True
        time.sleep(5)  # not reached: the held signal is delivered on leaving the block
    assert finished


def _self_signalling_lock(path: Path):
    """Optuna's file lock, which sends this process SIGTERM as it starts to release: the worst moment."""
    from optuna.storages.journal import JournalFileOpenLock

    class Lock(JournalFileOpenLock):
        def release(self) -> None:
            os.kill(os.getpid(), signal.SIGTERM)
            super().release()

    return Lock(str(path))


def test_an_interrupted_journal_write_finishes_and_releases_its_lock(tmp_path):
    optuna = pytest.importorskip("optuna")
    from optuna.storages.journal import JournalFileBackend

    from training.storage import journal_storage

    journal = tmp_path / "s.journal"
    lock_file = Path(str(journal) + ".lock")
    with pytest.raises(KeyboardInterrupt), stop_on_signals():
        journal_storage(journal, lock=_self_signalling_lock(journal)).create_new_study(
            [optuna.study.StudyDirection.MINIMIZE], "s"
        )
    assert not lock_file.exists()  # the next worker does not wait on a stale lock
    assert optuna.get_all_study_names(journal_storage(journal)) == ["s"]
    # Optuna's own backend, interrupted at the same moment, keeps the lock: what the wrapper is for
    plain = tmp_path / "p.journal"
    with pytest.raises(KeyboardInterrupt), stop_on_signals():
        JournalFileBackend(str(plain), lock_obj=_self_signalling_lock(plain)).append_logs([{"op_code": 0}])
    assert Path(str(plain) + ".lock").exists()


def _start(args: list[str], cwd: Path) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "buv_gym.cli", *args], cwd=cwd, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, "PYTHONPATH": str(REPO)})  # fmt: skip


def _wait_for(cond, proc: subprocess.Popen[str], timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if proc.poll() is not None:
            raise AssertionError(f"the command ended first: {proc.communicate()}")
        if time.monotonic() > deadline:
            proc.kill()
            raise AssertionError("timed out waiting for the command")
        time.sleep(0.2)


def _terminate(proc: subprocess.Popen[str], within: float = 60.0) -> tuple[str, str]:
    proc.send_signal(signal.SIGTERM)
    try:
        out, err = proc.communicate(timeout=within)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise AssertionError("the command did not stop on SIGTERM") from None
    assert proc.returncode == 130, (out, err)
    return out, err


def test_sigterm_on_train_saves_a_checkpoint_that_resumes(tmp_path):
    pytest.importorskip("stable_baselines3")
    run = tmp_path / "run"
    proc = _start(["train", "--algo", "ppo", "--n-envs", "4", "--timesteps", "10000000", "--eval-freq", "10000000",
                   "--checkpoint-freq", "10000000", "--no-progress", "--out", str(run)], tmp_path)  # fmt: skip
    _wait_for(lambda: (run / "tb").is_dir() and any((run / "tb").rglob("events*")), proc)
    time.sleep(2.0)
    out, err = _terminate(proc)
    assert "interrupted: last checkpoint saved" in out and "Traceback" not in err
    assert (run / "checkpoints" / "latest.zip").is_file() and not list(run.rglob("*.partial*"))


def test_sigterm_on_benchmark_leaves_no_half_written_folder(tmp_path):
    out_dir = tmp_path / "bench"
    # 200 seeds a case (3,800 episodes a controller): minutes of work on any machine, so that the signal
    # comes while the episodes run (at the suite's 5 seeds a fast machine finished within 8 s)
    args = ["benchmark", "--no-tuned", "--no-pretrained", "--no-progress", "--seeds", "200", "--out", str(out_dir)]
    proc = _start(args, tmp_path)
    _wait_for(out_dir.is_dir, proc)  # the folder is made when the episodes start
    time.sleep(1.0)
    assert proc.poll() is None
    _, err = _terminate(proc)
    assert err.strip().splitlines()[-1] == "buv-gym benchmark: interrupted"
    assert not out_dir.exists()


def test_sigterm_on_a_two_worker_study_fails_the_running_trials_and_it_resumes(tmp_path):
    optuna = pytest.importorskip("optuna")
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend
    from optuna.trial import TrialState

    out = tmp_path / "tune"
    journal = out / "pid.journal"

    def study():
        return optuna.load_study(study_name="pid", storage=JournalStorage(JournalFileBackend(str(journal))))

    def complete() -> int:
        if not journal.is_file():
            return 0
        try:
            return sum(t.state == TrialState.COMPLETE for t in study().trials)
        except (KeyError, ValueError):  # the study is being created
            return 0

    proc = _start(["tune", "--controller", "pid", "--trials", "1000", "--n-jobs", "2", "--out", str(out)], tmp_path)
    _wait_for(lambda: complete() >= 2, proc)
    _, err = _terminate(proc)
    assert err.strip().splitlines()[-1] == "buv-gym tune: interrupted" and "Traceback" not in err
    states = [t.state for t in study().trials]
    assert TrialState.RUNNING not in states  # nothing left for a heartbeat to find: the study resumes cleanly
    n = sum(s == TrialState.COMPLETE for s in states)
    done = subprocess.run([sys.executable, "-m", "buv_gym.cli", "tune", "--controller", "pid", "--trials", str(n + 2),
                           "--n-jobs", "2", "--out", str(out)], cwd=tmp_path, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert (out / "best.json").is_file()
