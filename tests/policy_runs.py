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
