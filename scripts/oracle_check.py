"""Is the oracle an upper reference? Per group of a suite, its mean IAE and hold RMSE against every
controller's, from benchmark results and the suite's stored references.

    python scripts/oracle_check.py --results docs/benchmark_test --suite test --out docs/oracle.md
    python scripts/oracle_check.py --results docs/benchmark --suite train --out docs/oracle.md --append

A group is a case name of the suite (its currents and seeds pooled), a controller's figure the mean over
its episodes (every run pooled). Writes a markdown table per suite: the oracle's figures, the best other
controller's, and where the oracle is not the best, by how much.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from training.benchmark import ORACLE, REFERENCES, TRIVIAL, ZERO, read_csv, read_references  # noqa: E402


def group_means(rows: list[dict], metric: str) -> dict[tuple[str, str], float]:
    acc: dict[tuple[str, str], list[float]] = {}
    for r in rows:
        v = float(r[metric]) if r.get(metric) not in (None, "") else math.nan
        acc.setdefault((r["controller"], r["scenario"]), []).append(v)
    return {k: float(np.nanmean(v)) if np.isfinite(v).any() else math.nan for k, v in acc.items()}


def check(rows: list[dict], refs: list[dict], suite: str) -> list[str]:
    rows = [r for r in rows if r["controller"] not in (ORACLE, ZERO, TRIVIAL)] + refs
    groups = list(dict.fromkeys(r["scenario"] for r in rows))
    others = [c for c in dict.fromkeys(r["controller"] for r in rows) if c != ORACLE]
    lines = [f"## The {suite} suite", "",
             "| group | oracle IAE, m s | best other IAE (who) | oracle hold RMSE, m | best other hold RMSE (who) |",
             "|---|---|---|---|---|"]  # fmt: skip
    misses = []
    for metric in ("IAE", "HoldRMSE"):
        means = group_means(rows, metric)
        for g in groups:
            o = means.get((ORACLE, g), math.nan)
            best = min(((means.get((c, g), math.nan), c) for c in others), key=lambda t: (math.isnan(t[0]), t[0]))
            if math.isfinite(o) and math.isfinite(best[0]) and o > best[0]:
                misses.append(f"- {g}: {metric} {o:.4g} against {best[1]}'s {best[0]:.4g} ({o / best[0]:.2f}x)")
    iae, hold = group_means(rows, "IAE"), group_means(rows, "HoldRMSE")
    for g in groups:
        cells = []
        for means in (iae, hold):
            o = means.get((ORACLE, g), math.nan)
            v, c = min(((means.get((c, g), math.nan), c) for c in others), key=lambda t: (math.isnan(t[0]), t[0]))
            mark = "" if not (math.isfinite(o) and math.isfinite(v)) or o <= v else " **not best**"
            cells += [f"{o:.4g}{mark}", f"{v:.4g} ({c})"]
        lines.append(f"| {g} | " + " | ".join(cells) + " |")
    lines += ["", f"Groups where the oracle is not the best: {len(misses)} of {2 * len(groups)} (group, metric)."]
    lines += ["", *misses, ""] if misses else [""]
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, nargs="+", required=True, help="benchmark folders (results.csv)")
    ap.add_argument("--suite", choices=sorted(REFERENCES), required=True)
    ap.add_argument("--out", type=Path, default=None, help="markdown file (default: print)")
    ap.add_argument("--append", action="store_true", help="append to --out instead of replacing it")
    args = ap.parse_args(argv)
    stored = REFERENCES[args.suite]
    if not stored.is_file():
        print(f"oracle_check: no stored references for the {args.suite} suite ({stored})", file=sys.stderr)
        return 2
    rows = [r for d in args.results for r in read_csv(d / "results.csv")]
    body = check(rows, read_references(stored), args.suite)
    command = "python scripts/oracle_check.py " + " ".join(sys.argv[1:] if argv is None else argv)
    text = "\n".join(body) + "\n"
    if args.out is None:
        print(text)
    elif args.append and args.out.is_file():
        args.out.write_text(args.out.read_text() + f"\n`{command}`\n\n" + text)
    else:
        head = ("# Is the oracle an upper reference?\n\nPer group, the oracle's mean IAE and hold RMSE against the "
                "best of every other controller's (episodes of every run pooled), from the stored references "
                "and the benchmark results.\n\n")  # fmt: skip
        args.out.write_text(head + f"`{command}`\n\n" + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
