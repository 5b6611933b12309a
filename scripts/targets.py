"""The learned controllers' targets, checked per algorithm on benchmark results against tuned PID and SMC.

    python scripts/targets.py --test docs/benchmark_test --train docs/benchmark \
        --curves docs/learning_curves.json --out targets.md

Reads the ``results.csv`` of two ``buv-gym benchmark --tuned --pretrained-seeds`` runs (the held-out test
suite, scored against the oracle's stored IAE, and the train suite) and the learning curves' figures
(``scripts/learning_curves.py``), and writes one table per suite: for every controller the IQM normalised
score with its 95 % interval over seeds (test suite only: the train suite has no oracle references),
IAE, hold RMSE, command total variation and early terminations, then each learned controller's targets:
its IQM above the best tuned classical controller's (with the probability of improvement and its
interval), IAE no worse than that controller's, hold RMSE no worse than tuned SMC's and within 2x tuned
PID's, total variation no more than tuned PID's, no early termination on a case where the tuned
controllers have none, and the median wall time per seed to reach tuned SMC's selection objective at
most 10 minutes.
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

from buv_gym.evaluation import report as R  # noqa: E402
from buv_gym.evaluation.report import mean_ci  # noqa: E402
from training.benchmark import ORACLE, REFERENCES, ZERO, read_csv, read_references  # noqa: E402

CLASSICAL = ("PID (tuned)", "SMC (tuned)")


def _mean(rows: list[dict], metric: str) -> tuple[float, float]:
    m, h, _ = mean_ci([float(r[metric]) for r in rows])
    return m, h


def suite_table(rows: list[dict], refs: list[dict] | None, curves: dict | None, name: str) -> list[str]:
    controllers = list(dict.fromkeys(r["controller"] for r in rows if r["controller"] != ORACLE))
    learned = [c for c in controllers if c not in ("PID", "SMC", *CLASSICAL)]
    mats: dict[str, np.ndarray] = {}
    agg: dict[str, tuple[float, float, float, int]] = {}
    if refs:
        all_rows = [r for r in rows if r["controller"] not in (ORACLE, ZERO)] + refs
        mats = {c: R.score_matrix(R.normalised_scores(all_rows, c, ZERO, ORACLE)) for c in controllers}
        agg = R.aggregate(mats)
    by = {c: [r for r in rows if r["controller"] == c] for c in controllers}
    ended_cases = {c: {r["scenario"] for r in by[c] if float(r["Terminated"])} for c in controllers}
    header = ("| controller | runs | IQM score [95 % CI] | IAE, m s | hold RMSE, m | command total variation, Hz | "
              "episodes ended early (cases) |")  # fmt: skip
    lines = [f"## The {name} suite", "", header, "|---|---|---|---|---|---|---|"]
    for c in controllers:
        runs = len({r.get("run", "") for r in by[c]})
        if c in agg:
            iqm, lo, hi, _ = agg[c]
            score = f"{iqm:.3f}" + (f" [{lo:.3f}, {hi:.3f}]" if math.isfinite(lo) else "")
        else:
            score = "-"
        iae, hold, tv = (_mean(by[c], m) for m in ("IAE", "HoldRMSE", "FinTotalVariation"))
        n_end = sum(1 for r in by[c] if float(r["Terminated"]))
        cases = ", ".join(sorted(ended_cases[c]))
        ended = f"{n_end} ({cases})" if cases else f"{n_end}"
        lines.append(f"| {c} | {runs} | {score} | {iae[0]:.3g} +- {iae[1]:.2g} | {hold[0]:.3g} +- {hold[1]:.2g} | "
                     f"{tv[0]:.3g} +- {tv[1]:.2g} | {ended} |")  # fmt: skip
    present = [c for c in CLASSICAL if c in by]
    if len(present) < 2 or not learned:
        return [*lines, "", "(no tuned PID and SMC, or no learned controller: no targets)", ""]
    # the best tuned classical controller: by IQM score, or by IAE where the suite has no scores
    best = max(present, key=lambda c: agg[c][0]) if agg else min(present, key=lambda c: _mean(by[c], "IAE")[0])
    pid, smc = (_mean(by[c], "HoldRMSE")[0] for c in CLASSICAL)
    pid_tv = _mean(by["PID (tuned)"], "FinTotalVariation")[0]
    best_iae = _mean(by[best], "IAE")[0]
    classical_ended = ended_cases["PID (tuned)"] | ended_cases["SMC (tuned)"]
    lines += ["", f"Targets against the best tuned classical controller, {best}"
              + (" (by IQM score)" if agg else " (by IAE: no scores on this suite)") + ":", "",
              "| learned controller | IQM above | P(learned > best) [95 % CI] | IAE <= | hold RMSE <= SMC tuned, "
              "<= 2x PID tuned | total variation <= PID tuned | no new early terminations | seed wall time to "
              "SMC's objective <= 10 min (median) |", "|---|---|---|---|---|---|---|---|"]  # fmt: skip

    def mark(ok: bool) -> str:
        return "yes" if ok else "**no**"

    for c in learned:
        iae = _mean(by[c], "IAE")[0]
        hold = _mean(by[c], "HoldRMSE")[0]
        tv = _mean(by[c], "FinTotalVariation")[0]
        if agg:
            above = mark(agg[c][0] > agg[best][0]) + f" ({agg[c][0]:.3f} vs {agg[best][0]:.3f})"
            n = min(mats[c].shape[1], mats[best].shape[1])
            pe, lo, hi = R.probability_of_improvement_ci(mats[c][:, :n], mats[best][:, :n])
            poi = f"{pe:.3f} [{lo:.3f}, {hi:.3f}]"
        else:
            above, poi = "-", "-"
        new_end = sorted(ended_cases[c] - classical_ended)
        wall = "-"
        if curves is not None:
            for rec in curves["algos"].values():
                if c.startswith(rec["name"] + " "):
                    med = rec["median_reach_smc_wall_s"]
                    wall = mark(math.isfinite(med) and med <= 600) + (f" ({med:.0f} s)" if math.isfinite(med) else
                                                                    " (not reached by every seed)")  # fmt: skip
        lines.append(
            f"| {c} | {above} | {poi} | {mark(iae <= best_iae)} ({iae:.3g} vs {best_iae:.3g}) | "
            f"{mark(hold <= smc and hold <= 2 * pid)} ({hold:.3g} vs {smc:.3g}, {2 * pid:.3g}) | "
            f"{mark(tv <= pid_tv)} ({tv:.3g} vs {pid_tv:.3g}) | "
            f"{mark(not new_end)}{(' (' + ', '.join(new_end) + ')') if new_end else ''} | {wall} |"
        )
    return [*lines, ""]


def merged_rows(folders: list[Path]) -> list[dict]:
    """The rows of several benchmark runs of one suite: each controller from the first folder that has it."""
    rows: list[dict] = []
    seen: set[str] = set()
    for folder in folders:
        mine = read_csv(folder / "results.csv")
        names = {r["controller"] for r in mine} - seen
        rows += [r for r in mine if r["controller"] in names]
        seen |= names
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--test", type=Path, nargs="+", default=[ROOT / "docs" / "benchmark_test"],
                    help="test-suite benchmark folders (merged: each controller from the first with it)")  # fmt: skip
    ap.add_argument("--train", type=Path, nargs="+", default=[ROOT / "docs" / "benchmark"],
                    help="train-suite benchmark folders (merged as --test)")  # fmt: skip
    ap.add_argument("--curves", type=Path, default=ROOT / "docs" / "learning_curves.json")
    ap.add_argument("--out", type=Path, default=Path("targets.md"))
    args = ap.parse_args(argv)
    curves = json.loads(args.curves.read_text()) if args.curves.is_file() else None
    refs = {s: read_references(p) if p.is_file() else None for s, p in REFERENCES.items()}
    tests = ", ".join(f"`{t.name}`" for t in args.test)
    trains = ", ".join(f"`{t.name}`" for t in args.train)
    lines = ["# The learned controllers' targets", "", f"`python scripts/targets.py` on {tests} and "
             f"{trains} (and `{args.curves.name}`). Means +- 95 % t-intervals over the "
             "episodes.", ""]  # fmt: skip
    lines += suite_table(merged_rows(args.test), refs["test"], curves, "test")
    lines += suite_table(merged_rows(args.train), refs["train"], curves, "train")
    text = "\n".join(lines) + "\n"
    args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
