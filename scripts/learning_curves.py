"""Learning curves of the shipped learned policies against the tuned classical controllers.

    python scripts/learning_curves.py [--out docs/learning_curves.png]

For every algorithm in training/pretrained/index.json: each training seed's evaluations (the objective
on the selection suite, lower is better, at each evaluation: ``evaluations.npz``), drawn against the
run's wall time and its env steps, the geometric mean over seeds with its 95 % t-interval (of log10 of
the objective, which spans decades), beside the objectives
of tuned PID and SMC on the same suite (baselines/data/tuned/*/best.json, "value") and of the paper's gains.
Prints, per seed, the wall time and the steps at which the run first reached tuned SMC's objective
(the issue's target: at most 10 minutes), and writes the figures to ``OUT`` with ``.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from training.shipped import PRETRAINED_DIR, read_index  # noqa: E402


def _reference(name: str) -> tuple[float, float]:
    best = json.loads((ROOT / "baselines" / "data" / "tuned" / f"{name}_study" / "best.json").read_text())
    return float(best["value"]), float(best["paper_value"])


def _curve(path: Path) -> dict[str, np.ndarray]:
    with np.load(path) as d:
        return {k: d[k].astype(np.float64) for k in ("timesteps", "objective", "wall_time")}


def first_reach(curve: dict[str, np.ndarray], level: float) -> tuple[float, float]:
    """(wall time s, steps) of the first evaluation at or below ``level`` (NaN, NaN if none)."""
    hit = np.flatnonzero(curve["objective"] <= level)
    if hit.size == 0:
        return math.nan, math.nan
    return float(curve["wall_time"][hit[0]]), float(curve["timesteps"][hit[0]])


def _band(xs: list[np.ndarray], ys: list[np.ndarray], grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Geometric mean and its 95 % t-interval over seeds (the mean and interval of log10 of the objective,
    which spans decades) of curves interpolated on ``grid`` (where every seed has data)."""
    from scipy import stats

    vals = np.array([np.interp(grid, x, np.log10(y), left=np.nan, right=np.nan) for x, y in zip(xs, ys, strict=True)])
    mean = np.nanmean(vals, axis=0)
    n = np.sum(np.isfinite(vals), axis=0)
    sd = np.nanstd(vals, axis=0, ddof=1) if len(xs) > 1 else np.zeros_like(mean)
    half = np.where(n > 1, stats.t.ppf(0.975, np.maximum(n - 1, 1)) * sd / np.sqrt(np.maximum(n, 1)), 0.0)
    return 10**mean, 10 ** (mean - half), 10 ** (mean + half)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "learning_curves.png")
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    smc, smc_paper = _reference("smc")
    pid, pid_paper = _reference("pid")
    index = read_index()
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    record: dict[str, object] = {"tuned_smc": smc, "tuned_pid": pid, "paper_smc": smc_paper, "paper_pid": pid_paper,
                                 "algos": {}}  # fmt: skip
    print(f"objective on the selection suite (lower is better): tuned PID {pid:.4g}, tuned SMC {smc:.4g}, "
          f"paper PID {pid_paper:.4g}, paper SMC {smc_paper:.4g}")  # fmt: skip
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (algo, rec) in enumerate(index["algos"].items()):
        curves = [_curve(PRETRAINED_DIR / algo / f"seed{s}" / "evaluations.npz") for s in rec["seeds"]]
        rows = {}
        for s, c in zip(rec["seeds"], curves, strict=True):
            wall, steps = first_reach(c, smc)
            rows[str(s)] = {
                "best_objective": float(np.min(c["objective"])),
                "reach_smc_wall_s": wall,
                "reach_smc_steps": steps,
                "run_wall_s": float(rec["runs"][str(s)]["wall_time_s"]),
            }
            shown = f"{wall:.0f} s ({steps / 1e6:.2f} M steps)" if math.isfinite(wall) else "not reached"
            print(f"{rec['name']} seed {s}: best {rows[str(s)]['best_objective']:.4g}; tuned SMC's objective: {shown}; "
                  f"run {rows[str(s)]['run_wall_s']:.0f} s")  # fmt: skip
        walls = [r["reach_smc_wall_s"] for r in rows.values()]
        reached = [w for w in walls if math.isfinite(w)]
        med = float(np.median(walls)) if len(reached) == len(walls) else math.nan
        print(f"{rec['name']}: {len(reached)}/{len(walls)} seeds reached tuned SMC's objective"
              + (f", median wall time {med:.0f} s" if math.isfinite(med) else ""))  # fmt: skip
        record["algos"][algo] = {"name": rec["name"], "seeds": rows, "median_reach_smc_wall_s": med}  # type: ignore[index]
        color = colors[k % len(colors)]
        for ax, key in zip(axes, ("wall_time", "timesteps"), strict=True):
            xs = [c[key] for c in curves]
            ys = [c["objective"] for c in curves]
            for x, y in zip(xs, ys, strict=True):
                ax.plot(x, y, color=color, alpha=0.25, lw=0.8)
            grid = np.linspace(max(x[0] for x in xs), min(x[-1] for x in xs), 200)
            mean, lo, hi = _band(xs, ys, grid)
            ax.plot(grid, mean, color=color, lw=2, label=f"{rec['name']} ({len(curves)} seeds)")
            ax.fill_between(grid, lo, hi, color=color, alpha=0.2)
    for ax in axes:
        refs = ((smc, "SMC (tuned)", "--"), (pid, "PID (tuned)", ":"), (smc_paper, "SMC (paper)", "-."),
                (pid_paper, "PID (paper)", (0, (3, 1, 1, 1, 1, 1))))  # fmt: skip
        for level, name, style in refs:
            ax.axhline(level, color="k", ls=style, lw=1, label=name)
        ax.set_yscale("log")
        ax.set_ylabel("objective on the selection suite (lower is better)")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_xlabel("training wall time [s] (2-core machine, two runs side by side)")
    axes[1].set_xlabel("env steps")
    axes[1].legend(fontsize=8)
    fig.suptitle("learning curves: geometric mean and its 95 % t-interval over training seeds; thin lines: each seed")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=100)
    args.out.with_suffix(".json").write_text(json.dumps(record, indent=2) + "\n")
    print(f"wrote {args.out} and {args.out.with_suffix('.json')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
