"""scripts/curve_table.py: the ablation table read from training runs' evaluations."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent


def _script():
    spec = importlib.util.spec_from_file_location("curve_table", ROOT / "scripts" / "curve_table.py")
    mod = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(mod)
    return mod


def _run(path: Path, seed: int, steps: list[int], objective: list[float], **env) -> Path:
    (path / "eval").mkdir(parents=True)
    cfg = {
        "algo": "ppo",
        "seed": seed,
        "hyperparams": {"learning_rate": 3e-4, "policy_kwargs": {"log_std_init": 0.0}},
        "env_kwargs": {"w_smooth": 0.1, **env},
    }
    (path / "config.yaml").write_text(yaml.safe_dump(cfg))
    np.savez(
        path / "eval" / "evaluations.npz",
        timesteps=np.array(steps),
        objective=np.array(objective),
        wall_time=np.arange(1, len(steps) + 1) * 10.0,
    )
    return path


def test_rows_differences_and_short_runs(tmp_path, capsys):
    mod = _script()
    a = _run(tmp_path / "a", 1, [100, 200, 300], [9.0, 5.0, 4.0])
    b = _run(tmp_path / "b", 4, [100, 200], [8.0, 7.5], w_smooth=0.3)
    out = tmp_path / "t.md"
    assert mod.main([str(a), str(b), "--at", "200", "300", "--out", str(out)]) == 0
    text = out.read_text()
    assert text == capsys.readouterr().out
    rows = [line for line in text.splitlines() if line.startswith("| a") or line.startswith("| b")]
    assert rows[0] == "| a | 1 | - | 5.0 | 4.0 | 30 |"
    # the second run differs in one env kwarg and has no evaluation at 300 steps
    assert rows[1] == "| b | 4 | env.w_smooth = 0.3 | 7.5 | - | 20 |"
    assert "tuned PID" in text and "tuned SMC" in text


def test_the_shipped_seeds_as_reference(capsys):
    mod = _script()
    assert mod.main(["--ref", "ppo", "--at", "750000"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| shipped PPO")]
    assert len(rows) == 5


def test_bad_input_names_the_problem(tmp_path):
    mod = _script()
    with pytest.raises(SystemExit, match="not a directory"):
        mod.main([str(tmp_path / "missing")])
    (tmp_path / "empty").mkdir()
    with pytest.raises(SystemExit, match=r"no config\.yaml"):
        mod.main([str(tmp_path / "empty")])
    with pytest.raises(SystemExit, match="no shipped algorithm 'xyz'"):
        mod.main(["--ref", "xyz"])
