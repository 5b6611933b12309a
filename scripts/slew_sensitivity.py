"""The benchmark's classical controllers at both ends of the fin drive's plausible slew rate.

    python scripts/slew_sensitivity.py [--suite train|test] [--rates 3,9,30]

The drive's slew rate (``VehicleParams.fin_slew_rate``, 9 Hz/s by default) is assumed, not measured
(docs/design.md, "The fin drive and the thrust build-up"). This runs PID and SMC, at the paper's and
at the shipped tuned gains, on a benchmark suite with the rate at each value given and prints the
mean IAE, hold RMSE, steady-state error and command total variation (95 % t-intervals over the
episodes). Needs the train extra (the benchmark's suites and metrics). About 1 minute per rate on
the train suite.
"""

from __future__ import annotations

import argparse
import dataclasses

from baselines import PID, SMC
from buv_gym.evaluation.report import mean_ci
from buv_gym.evaluation.suites import suite_by_name
from training.benchmark import evaluate

METRICS = ("IAE", "HoldRMSE", "SteadyStateError", "FinTotalVariation")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="train", help="train or test (default: train)")
    ap.add_argument("--rates", default="3,9,30", help="slew rates in Hz/s, comma-separated (default: 3,9,30)")
    args = ap.parse_args()
    rates = [float(r) for r in args.rates.split(",")]
    suite = suite_by_name(args.suite, "full", None, None)
    policies = {"PID": PID, "SMC": SMC, "PID (tuned)": PID.tuned, "SMC (tuned)": SMC.tuned}
    print(f"suite {suite.name}: {len(suite.scenarios)} cases x {suite.seeds} seeds")
    print("| slew rate (Hz/s) | controller | " + " | ".join(METRICS) + " |")
    print("|---|---|" + "---|" * len(METRICS))
    for rate in rates:
        cases = []
        for sc in suite.scenarios:
            extra = dict(sc.env_extra)
            vehicle = dict(extra.get("vehicle") or {})
            vehicle["fin_slew_rate"] = rate
            extra["vehicle"] = vehicle
            cases.append(dataclasses.replace(sc, env_extra=extra))
        rows, _ = evaluate(policies, cases, suite.seeds, progress=False)
        for name in policies:
            mine = [r for r in rows if r["controller"] == name]
            cells = []
            for metric in METRICS:
                mean, half, _ = mean_ci([float(r[metric]) for r in mine])
                cells.append(f"{mean:.4g} +- {half:.2g}")
            print(f"| {rate:g} | {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
