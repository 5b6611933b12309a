"""Rank an RL tuning study's best trials again over training seeds, and write the winner's hyperparameters.

    python scripts/rerank_trials.py STUDY_DIR --algo ppo [--top 4] [--seeds 7001 7002] [--n-jobs 2]
        [--out STUDY_DIR/rerank]

STUDY_DIR is a ``buv-gym tune --controller ALGO --out`` folder (its journal and best.json). Each of the
study's ``--top`` complete trials is trained again on every seed of ``--seeds`` with the study's budget,
and the trials are ranked by the mean of their best selection-suite objectives over all their seeds
(``training.rerank``: why, and what is written to ``OUT``). Then
``python scripts/adopt_hyperparams.py OUT/hyperparams.yml --algo ALGO --timesteps N`` adopts the winner.
Needs the tune and train extras.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study_dir", type=Path, help="a buv-gym tune --out folder (its journal and best.json)")
    ap.add_argument("--algo", required=True, choices=("ppo", "sac", "td3", "ppo_lstm"))
    ap.add_argument("--top", type=int, default=4, help="complete trials to train again (default: 4)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[7001, 7002], help="training seeds (default: 7001 7002)")
    ap.add_argument("--hyperparams", help="the study's base file (default: training/hyperparams/ALGO.yml)")
    ap.add_argument("--n-jobs", type=int, default=1, help="runs side by side, one torch thread each (default: 1)")
    ap.add_argument("--out", type=Path, help="output folder (default: STUDY_DIR/rerank)")
    ap.add_argument("--timesteps", type=int, help="steps per new run (default: the study's trials'); another length "
                    "leaves the study's own run out of the mean")  # fmt: skip
    args = ap.parse_args(argv)
    try:
        import optuna  # noqa: F401
        import stable_baselines3  # noqa: F401
    except ImportError as exc:
        print(f"rerank_trials: needs the tune and train extras (pip install -e '.[train,tune]'): {exc}",
              file=sys.stderr)  # fmt: skip
        return 2
    from training.rerank import RerankError, rerank, table

    shown = " ".join(sys.argv[1:] if argv is None else argv)
    try:
        record = rerank(args.study_dir, args.algo, args.top, args.seeds, args.out or args.study_dir / "rerank",
                        args.hyperparams, args.n_jobs, f"python scripts/rerank_trials.py {shown}",
                        log=lambda line: print(line, flush=True), timesteps=args.timesteps)  # fmt: skip
    except RerankError as exc:
        print(f"rerank_trials: {exc}", file=sys.stderr)
        return 2
    best = record["ranking"][0]
    print("\n".join(table(record)))
    print(f"best by the mean over seeds: trial {best['trial']} ({best['mean']:.4g})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
