"""Helpers for the tests of the policy inputs (frame_stack, setpoint_rate, velocity_lowpass): a short PPO run
on a shipped-style file, and the objective its best model scores on the run's selection suite."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


def tiny_ppo_file(tmp_path: Path, run_section: dict[str, Any] | None = None, **section: Any) -> Path:
    """The shipped PPO file shrunk to a seconds-long run (n_steps 128, batch 256, 4 envs, a 16-unit
    network), with ``section`` over its env-id keys and ``run_section`` over its buv-gym keys."""
    data = yaml.safe_load(Path("training/hyperparams/ppo.yml").read_text())
    data["BUVDepth-v0"].update(n_steps=128, batch_size=256, n_envs=4, **section)
    data["BUVDepth-v0"]["policy_kwargs"] = "dict(net_arch=[16])"
    data.setdefault("buv-gym", {}).update(run_section or {})
    hp = tmp_path / "hp.yml"
    hp.write_text(yaml.safe_dump(data))
    return hp


def selection_objective(run: Path, policy: Any) -> float:
    """The tuning objective of ``policy`` on the selection suite of ``run`` (its config.yaml's)."""
    from training.benchmark import evaluate
    from training.config import load_run_config
    from training.objective import score
    from training.train import selection_suite

    cfg = load_run_config(run)
    suite = selection_suite(cfg.env_kwargs, cfg.eval_episodes)
    rows, _ = evaluate({"p": lambda: policy}, suite.scenarios, suite.seeds, progress=False)
    return float(score(rows))


def assert_run_key_stored(tmp_path: Path, file_text: str, key: str, value: Any, default: Any) -> Path:
    """A hyperparameter file ``file_text`` resolves ``key`` to ``value`` (same type), which a run's
    config.yaml keeps; a config.yaml written before the key existed reads ``default``. Returns the file's
    path, for the caller's checks of bad values."""
    from training.config import RunConfig, resolve_config

    def same(got: Any, want: Any) -> bool:
        return type(got) is type(want) and got == want

    hp = tmp_path / "hp.yml"
    hp.write_text(file_text)
    cfg = resolve_config("ppo", 0, None, hp, {})
    assert same(getattr(cfg, key), value)
    assert same(getattr(RunConfig.from_dict(cfg.to_dict(), "x"), key), value)
    old = cfg.to_dict()
    del old[key]  # a run directory written before the key existed
    assert same(getattr(RunConfig.from_dict(old, "x"), key), default)
    return hp


def train_tiny(hp: Path, run: Path, timesteps: int = 1024) -> Path:
    """``buv-gym train`` of PPO on ``hp`` into ``run``: an evaluation and a checkpoint every 512 steps,
    one episode a selection case; checked to succeed."""
    from buv_gym.cli import main

    args = ["--algo", "ppo", "--hyperparams", str(hp), "--eval-freq", "512", "--eval-episodes", "1",
            "--checkpoint-freq", "512", "--no-progress"]  # fmt: skip
    assert main(["train", *args, "--timesteps", str(timesteps), "--out", str(run)]) == 0
    return run
