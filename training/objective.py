"""The one objective that tunes PID/SMC gains and RL hyperparameters and selects learned policies: a weighted
sum of suite means of benchmark rows (lower is better)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

# the objective: weights on the suite means (lower is better); a termination costs as much as 50 m s of IAE
OBJECTIVE = {"IAE": 1.0, "HoldRMSE": 100.0, "Overshoot": 0.1, "FinTotalVariation": 0.01, "Terminated": 50.0}
OBJECTIVE_TEXT = (
    "mean IAE [m s] + 100 mean hold RMSE [m] + 0.1 mean overshoot [%] + 0.01 mean command total variation [Hz] "
    "+ 50 x the fraction of episodes that ended early (each mean over the episodes the metric applies to; a NaN "
    "metric of an episode that ended early counts as the worst)"
)


def score(rows: Sequence[dict[str, Any]]) -> float:
    """OBJECTIVE of a list of benchmark rows."""
    total = 0.0
    for metric, weight in OBJECTIVE.items():
        vals = [float(r[metric]) for r in rows]
        finite = [v for v in vals if math.isfinite(v)]
        worst = max(finite) if finite else 0.0
        # a NaN metric of an episode that ended early counts as the worst; one that does not apply to its
        # episode (no step of 5 cm or more for the overshoot, no hold window for the hold RMSE) is left out
        used = [v if math.isfinite(v) else worst for v, r in zip(vals, rows, strict=True)
                if math.isfinite(v) or float(r.get("Terminated", 0.0))]  # fmt: skip
        total += weight * (float(sum(used) / len(used)) if used else 0.0)
    return total
