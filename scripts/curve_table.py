"""A table of training runs' selection objectives at chosen env steps, for ablations of short runs.

    python scripts/curve_table.py RUN [RUN ...] [--at 375000 750000] [--ref ALGO] [--out FILE.md]

Each RUN is a training run's directory (``buv-gym train --out RUN``: its ``eval/evaluations.npz``) or a
shipped seed's (``training/pretrained/ALGO/seedS``: ``evaluations.npz``); ``--ref ALGO`` adds every shipped
seed of ALGO as reference rows. A row holds the run's objective on the selection suite (lower is better)
at the evaluation nearest each ``--at`` step (never beyond the run's last evaluation: a shorter run shows
"-"), its env kwargs and hyperparameters where they differ from the first reference row's (or from the
first run's), and the run's wall time to its last evaluation. The tuned PID's and SMC's objectives on the
same suite are printed below the table.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from training.shipped import PRETRAINED_DIR, read_index  # noqa: E402


def _curve(run: Path) -> dict[str, np.ndarray]:
    for name in ("evaluations.npz", "eval/evaluations.npz"):
        if (run / name).is_file():
            with np.load(run / name) as d:
                return {k: d[k].astype(np.float64) for k in ("timesteps", "objective", "wall_time")}
    raise SystemExit(f"curve_table: {run}: no evaluations.npz or eval/evaluations.npz (not a training run?)")


def _config(run: Path) -> dict[str, Any]:
    path = run / "config.yaml"
    if not path.is_file():
        raise SystemExit(f"curve_table: {run}: no config.yaml (not a training run?)")
    return yaml.safe_load(path.read_text())


def _flat(cfg: dict[str, Any]) -> dict[str, Any]:
    """The settings a row compares: hyperparameters (policy kwargs spread out) and env kwargs."""
    hyper = dict(cfg.get("hyperparams", {}))
    out = {f"policy_kwargs.{k}": v for k, v in dict(hyper.pop("policy_kwargs", {}) or {}).items()}
    out.update(hyper)
    out.update({f"env.{k}": v for k, v in dict(cfg.get("env_kwargs", {})).items()})
    return out


def _fmt(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def table(runs: list[tuple[str, Path]], at: list[int]) -> list[str]:
    """The markdown lines of the table of ``runs`` (label, directory)."""
    base = _flat(_config(runs[0][1]))
    head = "| run | seed | differs from the first row | " + " | ".join(f"at {a / 1e3:.0f}k" for a in at)
    lines = [head + " | wall time s |", "|---|---|---|" + "---|" * len(at) + "---|"]
    for label, run in runs:
        cfg = _config(run)
        flat = _flat(cfg)
        diff = [f"{k} = {_fmt(flat.get(k))}" for k in sorted(set(flat) | set(base)) if flat.get(k) != base.get(k)]
        curve = _curve(run)
        steps = curve["timesteps"]
        half = 0.5 * float(np.median(np.diff(steps))) if steps.size > 1 else 0.0  # half an evaluation interval
        cells = []
        for a in at:
            if a > steps[-1] + half:
                cells.append("-")
                continue
            i = int(np.argmin(np.abs(steps - a)))
            cells.append(f"{curve['objective'][i]:.1f}")
        lines.append(f"| {label} | {cfg.get('seed')} | {'; '.join(diff) or '-'} | " + " | ".join(cells)
                     + f" | {curve['wall_time'][-1]:.0f} |")  # fmt: skip
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="*", type=Path, help="training run directories")
    ap.add_argument("--at", nargs="+", type=int, default=[375000, 750000], help="env steps (default: 375000 750000)")
    ap.add_argument("--ref", help="add the shipped seeds of this algorithm first (training/pretrained/ALGO)")
    ap.add_argument("--out", type=Path, help="also write the table to this markdown file")
    args = ap.parse_args(argv)
    runs: list[tuple[str, Path]] = []
    if args.ref:
        rec = read_index()["algos"].get(args.ref)
        if rec is None:
            raise SystemExit(f"curve_table: no shipped algorithm {args.ref!r} in training/pretrained/index.json")
        runs += [(f"shipped {rec['name']}", PRETRAINED_DIR / args.ref / f"seed{s}") for s in rec["seeds"]]
    for run in args.runs:
        if not run.is_dir():
            raise SystemExit(f"curve_table: {run}: not a directory")
        runs.append((run.name, run))
    if not runs:
        raise SystemExit("curve_table: give run directories or --ref ALGO")
    shown = " ".join(sys.argv[1:] if argv is None else argv)
    lines = [f"Written by `python scripts/curve_table.py {shown}`.", "", *table(runs, args.at)]
    refs = {}
    for name in ("pid", "smc"):
        best = json.loads((ROOT / "baselines" / "data" / "tuned" / f"{name}_study" / "best.json").read_text())
        refs[name] = float(best["value"])
    lines += ["", f"Selection objective (lower is better) of tuned PID {refs['pid']:.1f}, tuned SMC {refs['smc']:.1f}."]
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
