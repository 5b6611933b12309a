"""Per run (training seed) IQM normalised score of benchmark results against a suite's stored references.

    python scripts/rescore.py docs/benchmark_test docs/ablation_budget docs/ablation_smooth docs/ablation_smooth_seeds

Scores results made before the references or the 0-reference changed (the ablation reports of 2026-12-19
were scored with Hover as 0) on today's scale: 0 the paper's SMC, 1 the oracle.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from buv_gym.evaluation import report as R  # noqa: E402
from training.benchmark import ORACLE, REFERENCES, TRIVIAL, ZERO, read_csv, read_references  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, nargs="+", help="benchmark folders (results.csv)")
    ap.add_argument("--suite", choices=sorted(REFERENCES), default="test", help="whose references (default: test)")
    args = ap.parse_args(argv)
    refs = read_references(REFERENCES[args.suite])
    for folder in args.results:
        rows = [r for r in read_csv(folder / "results.csv") if r["controller"] not in (ORACLE, ZERO, TRIVIAL)]
        for c in dict.fromkeys(r["controller"] for r in rows):
            runs = R.normalised_scores(rows + refs, c, ZERO, ORACLE)
            agg = R.aggregate({run: v[None, :] for run, v in runs.items()})
            per = ", ".join(f"{run or 'one run'}: {v[0]:.3f}" for run, v in agg.items())
            iqm, lo, hi, n = R.aggregate({c: R.score_matrix(runs)})[c]
            ci = f" [{lo:.3f}, {hi:.3f}]" if n > 1 else ""
            print(f"{folder.name}: {c}: IQM {iqm:.3f}{ci} over {n} run(s); per run: {per}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
