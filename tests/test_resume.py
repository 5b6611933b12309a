"""Training runs that lose nothing: resume, restart, atomic files, SIGKILL at random moments."""

from __future__ import annotations

import json
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import yaml

from buv_gym.cli import main
from training import train as T
from training.benchmark import SB3Policy
from training.models import load_model, read_vecnormalize

TINY = ["--algo", "ppo", "--n-envs", "4", "--eval-freq", "512", "--eval-episodes", "2",
        "--checkpoint-freq", "1024", "--no-progress"]  # fmt: skip


def cli(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0)
    return code, capsys.readouterr()


def evaluations(run: Path) -> np.ndarray:
    with np.load(run / "eval" / "evaluations.npz") as d:
        return d["timesteps"].copy()


@pytest.fixture
def run_2048(tmp_path, capsys) -> Path:
    run = tmp_path / "run"
    code, cap = cli(["train", *TINY, "--timesteps", "2048", "--seed", "1", "--out", str(run)], capsys)
    assert code == 0, cap.err
    return run


def test_resume_keeps_history_best_tensorboard_and_records_itself(run_2048, capsys, monkeypatch):
    run = run_2048
    assert list(evaluations(run)) == [512, 1024, 1536, 2048]
    best_before = json.loads((run / "best" / "best.json").read_text())
    saved = []
    real_save = T.save_checkpoint
    monkeypatch.setattr(T, "save_checkpoint", lambda m, v, d: (saved.append(int(m.num_timesteps)), real_save(m, v, d)))
    code, cap = cli(["train", "--resume", str(run), "--timesteps", "4096", "--no-progress"], capsys)
    assert code == 0, cap.err
    # the history keeps its rows and goes on at the same multiples of eval_freq
    assert list(evaluations(run)) == [512, 1024, 1536, 2048, 2560, 3072, 3584, 4096]
    with np.load(run / "eval" / "evaluations.npz") as d:
        # each evaluation: the selection suite's 12 cases x --eval-episodes 2
        assert d["results"].shape == (8, 24) and d["ep_lengths"].shape == (8, 24)
        assert d["objective"].shape == (8,) and d["wall_time"].shape == (8,) and np.all(np.diff(d["wall_time"]) > 0)
    # checkpoints continue on multiples of checkpoint_freq (not a burst from step 0), then the final one
    assert saved == [3072, 4096, 4096]
    # the best model is kept unless a better one came
    best_after = json.loads((run / "best" / "best.json").read_text())
    assert best_after["objective"] <= best_before["objective"]
    if best_after["num_timesteps"] == best_before["num_timesteps"]:
        assert best_after == best_before
    # one TensorBoard run, continued
    assert [p.name for p in (run / "tb").iterdir()] == ["ppo_1"]
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    assert cfg["total_timesteps"] == 4096
    args = json.loads((run / "args.json").read_text())
    argv = ["train", "--resume", str(run), "--timesteps", "4096", "--no-progress"]
    assert args["resumes"] == [{"argv": argv, "event": "resume", "from_step": 2048, "total_timesteps": 4096}]
    assert "--resume" in (run / "command.txt").read_text().splitlines()[-1]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["num_timesteps"] == 4096 and summary["requested_timesteps"] == 4096


def test_resume_refuses_options_the_run_fixed_and_totals_not_above_the_done_steps(run_2048, capsys):
    run = run_2048
    before = {p: p.read_bytes() for p in run.rglob("*") if p.is_file()}
    for extra, fragment in (
        (["--seed", "4"], "--seed cannot be given"),
        (["--algo", "sac"], "--algo cannot be given"),
        (["--env-kwargs", "current_speed=0.1"], "--env-kwargs cannot be given"),
        (["--timesteps", "2048"], "--timesteps 2048 is not above the 2048 steps"),
        (["--timesteps", "100"], "--timesteps 100 is not above the 2048 steps"),
        ([], "is complete (2048 of 2048 steps)"),
    ):
        code, cap = cli(["train", "--resume", str(run), *extra], capsys)
        assert code == 2 and fragment in cap.err and len(cap.err.strip().splitlines()) == 1, cap.err
    after = {p: p.read_bytes() for p in run.rglob("*") if p.is_file()}
    assert after == before  # a rejected resume changes nothing


def test_corrupt_resume_inputs_give_one_line_and_change_nothing(run_2048, capsys):
    run = run_2048
    good = {p.relative_to(run): p.read_bytes() for p in run.rglob("*") if p.is_file()}
    noise = random.Random(0).randbytes
    ckpt, norm = good[Path("checkpoints/latest.zip")], good[Path("checkpoints/latest_vecnormalize.pkl")]
    cases = {
        "checkpoints/latest.zip": [b"", b"PK\x03\x04 truncated", noise(2000), ckpt[:3000]],
        "checkpoints/latest_vecnormalize.pkl": [b"", noise(100), norm[:50]],
        "config.yaml": [b"", b"algo: [", noise(200), b"algo: ppo\n", b"- a list\n"],
        "eval/evaluations.npz": [b"", noise(300)],
    }  # fmt: skip
    for name, contents in cases.items():
        for content in contents:
            (run / name).write_bytes(content)
            code, cap = cli(["train", "--resume", str(run), "--timesteps", "4096"], capsys)
            assert code == 2 and "Traceback" not in cap.err, (name, cap.err)
            assert len(cap.err.strip().splitlines()) == 1, cap.err
            assert Path(name).name in cap.err or name in cap.err, (name, cap.err)
            now = {p.relative_to(run): p.read_bytes() for p in run.rglob("*") if p.is_file()}
            assert now == {**good, Path(name): content}, name
        (run / name).write_bytes(good[Path(name)])


def test_run_killed_before_its_first_checkpoint_restarts(run_2048, capsys):
    run = run_2048
    argv = json.loads((run / "args.json").read_text())["argv"]
    shutil.rmtree(run / "checkpoints")  # as if killed before the first checkpoint
    (run / "final_model.zip").unlink()
    # the same command again starts it over in place
    code, cap = cli(argv, capsys)
    assert code == 0, cap.err
    assert list(evaluations(run)) == [512, 1024, 1536, 2048]
    assert [p.name for p in (run / "tb").iterdir()] == ["ppo_1"]
    # so does --resume, with the recorded configuration
    shutil.rmtree(run / "checkpoints")
    code, cap = cli(["train", "--resume", str(run), "--no-progress"], capsys)
    assert code == 0, cap.err
    assert json.loads((run / "args.json").read_text())["resumes"][-1]["event"] == "restart"
    # another configuration into it is refused in one line
    shutil.rmtree(run / "checkpoints")
    other = [a if a != "1" else "2" for a in argv]  # --seed 2
    code, cap = cli(other, capsys)
    assert code == 2 and "stopped before its first checkpoint, with another configuration" in cap.err


def test_best_model_write_interrupted_leaves_the_old_best_loadable(run_2048):
    """A crash while the best model is being written: the old best/best_model.zip stays whole."""
    best = run_2048 / "best" / "best_model.zip"
    before = best.read_bytes()
    model = load_model(best)

    class CrashError(Exception):
        pass

    def crashing_save(path, *args, **kwargs):
        Path(path).write_bytes(before[: len(before) // 3])  # half a file...
        raise CrashError  # ...and the process dies

    model.save = crashing_save
    with pytest.raises(CrashError):
        T.save_atomic(model, None, best.parent, "best_model")
    assert best.read_bytes() == before
    load_model(best)


def test_summary_states_the_rollout_rounding(tmp_path, capsys):
    run = tmp_path / "r"
    code, cap = cli(["train", *TINY, "--timesteps", "1000", "--out", str(run)], capsys)
    assert code == 0
    assert "it collects 1024 env steps between budget checks, so it will stop at 1024 (24 more than asked)" in cap.out
    s = json.loads((run / "summary.json").read_text())
    assert (s["requested_timesteps"], s["num_timesteps"], s["rollout_steps"]) == (1000, 1024, 1024)


# -- SIGKILL at random moments ------------------------------------------------------------------
def _files(run: Path, pattern: str) -> list[Path]:
    """The run's files (a killed write may leave a hidden ``.NAME.partial`` temporary: not a file of the run)."""
    return [p for p in run.rglob(pattern) if not p.name.startswith(".")]


def _check_every_file_loads(run: Path) -> None:
    for z in _files(run, "*.zip"):
        load_model(z)
    for pkl in _files(run, "*.pkl"):
        read_vecnormalize(pkl)
    for js in _files(run, "*.json"):
        json.loads(js.read_text())
    for npz in _files(run, "*.npz"):
        with np.load(npz) as d:
            assert d["timesteps"].ndim == 1
    if (run / "config.yaml").exists():
        from training.config import load_run_config

        load_run_config(run)
    if (run / "final_model.zip").exists():
        SB3Policy(run / "final_model.zip")


def _kill_at_random(argv: list[str], delay: float) -> None:
    proc = subprocess.Popen([sys.executable, "-m", "buv_gym.cli", *argv], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)  # fmt: skip
    time.sleep(delay)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)


def _sigkill_cycle(tmp_path: Path, rng: random.Random, kills: int, total: int) -> None:
    run = tmp_path / "killed"
    first = ["train", *TINY[:-1], "--checkpoint-freq", "1024", "--timesteps", str(total), "--out", str(run),
             "--no-progress"]  # fmt: skip

    def complete() -> bool:
        p = run / "checkpoints" / "latest.json"
        return p.is_file() and json.loads(p.read_text())["num_timesteps"] >= total

    for k in range(kills):
        if complete():
            break
        # startup (imports, cached compile) takes ~5 s; kill somewhere between before the first
        # checkpoint and well into training
        argv = first if k == 0 or not (run / "config.yaml").exists() else ["train", "--resume", str(run)]
        _kill_at_random(argv, rng.uniform(3.0, 12.0))
        if run.exists():
            _check_every_file_loads(run)
    if not complete():
        argv = ["train", "--resume", str(run), "--no-progress"] if (run / "config.yaml").exists() else first
        out = subprocess.run([sys.executable, "-m", "buv_gym.cli", *argv], capture_output=True, text=True, timeout=900)
        assert out.returncode == 0, out.stderr
    _check_every_file_loads(run)
    assert not [p for p in run.rglob(".*partial*")]  # a resume clears what a killed write left
    assert json.loads((run / "summary.json").read_text())["num_timesteps"] == total
    steps = evaluations(run)
    assert list(steps) == sorted(set(steps.tolist())) and steps[-1] == total  # no duplicates, in order


def test_sigkill_at_random_moments_leaves_loadable_files_and_resume_finishes(tmp_path):
    _sigkill_cycle(tmp_path, random.Random(2026), kills=2, total=16384)


@pytest.mark.slow
def test_sigkill_many_times(tmp_path):
    _sigkill_cycle(tmp_path, random.Random(7), kills=8, total=65536)


def test_resuming_a_checkpoint_is_deterministic_and_plays_new_episodes(run_2048, tmp_path, capsys):
    import torch

    copies = [tmp_path / "a", tmp_path / "b"]
    for c in copies:
        shutil.copytree(run_2048, c)
        code, cap = cli(["train", "--resume", str(c), "--timesteps", "3072", "--no-progress"], capsys)
        assert code == 0, cap.err
    params = [list(load_model(c / "final_model.zip").policy.parameters()) for c in copies]
    assert all(torch.equal(x, y) for x, y in zip(*params, strict=True))
    with np.load(copies[0] / "eval" / "evaluations.npz") as a, np.load(copies[1] / "eval" / "evaluations.npz") as b:
        np.testing.assert_array_equal(a["results"], b["results"])
    cfg = yaml.safe_load((run_2048 / "config.yaml").read_text())
    assert T.resumed_seed(T.RunConfig(**cfg), 2048) == cfg["seed"] + 2**32 + 2048  # not the start's seeds


def test_the_shipped_policies_run_configurations_are_valid_and_match_the_index():
    from training.config import load_run_config
    from training.shipped import PRETRAINED_DIR, read_index

    index = read_index()
    assert {"ppo", "sac", "td3", "ppo_lstm"} <= set(index["algos"])
    for algo, rec in index["algos"].items():
        runs = rec["runs"]
        assert rec["best_seed"] == min(rec["seeds"], key=lambda s: runs[str(s)]["objective"])
        for seed in rec["seeds"]:
            d = PRETRAINED_DIR / algo / f"seed{seed}"
            cfg = load_run_config(d)
            assert (cfg.algo, cfg.seed) == (algo, seed)
            best = json.loads((d / "best.json").read_text())
            with np.load(d / "evaluations.npz") as ev:
                assert best["objective"] == pytest.approx(float(ev["objective"].min()))
            assert best["objective"] == pytest.approx(runs[str(seed)]["objective"])
            for name in ("best_model.zip", "best_model_vecnormalize.pkl", "command.txt", "git_rev.txt"):
                assert (d / name).is_file(), d / name


def test_a_diverging_run_ends_in_one_line_and_saves_no_broken_model(tmp_path, capsys):
    hp = tmp_path / "diverge.yml"
    hp.write_text(
        "BUVDepth-v0:\n  n_envs: 4\n  n_steps: 64\n  batch_size: 64\n  learning_rate: 1000\n"
        "  max_grad_norm: 1000000\n  normalize: {norm_obs: true, norm_reward: true}\n"
    )
    run = tmp_path / "run"
    code, cap = cli(["train", "--hyperparams", str(hp), "--timesteps", "20000", "--out", str(run), "--no-progress",
                     "--checkpoint-freq", "256"], capsys)  # fmt: skip
    assert code == 2 and "training diverged by step" in cap.err, cap.err
    assert len(cap.err.strip().splitlines()) == 1
    for z in run.rglob("*.zip"):
        assert T.finite_weights(load_model(z))  # whatever was saved before is usable
