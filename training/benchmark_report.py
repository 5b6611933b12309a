"""The benchmark's files: ``results.csv`` (written and read back), the stored references of the suites,
the report of one suite (``report.md``, with the statistics and plots of ``buv_gym/evaluation/report.py``)
and the train suite's depth plots. :mod:`training.benchmark` runs the controllers.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from buv_gym.evaluation.report import draw_case, mean_ci
from buv_gym.evaluation.suites import CURRENTS, SUITES_DIR, Scenario, Suite

# metric name -> (column, unit, description); lower is better for every one
METRICS: dict[str, tuple[str, str]] = {
    "IAE": ("m s", "integral of |depth error|"),
    "ITAE": ("m s^2", "time-weighted IAE"),
    "RMSE": ("m", "root-mean-square depth error"),
    "Overshoot": ("%", "largest overshoot over the episode's steps of 5 cm or more"),
    "SettlingTime": ("s", "mean 5 % settling time of the steps of 5 cm or more (NaN: not settled)"),
    "SteadyStateError": ("m", "mean |error| over the last 5 s of each step"),
    "HoldRMSE": ("m", "RMS depth error over the hold window (the last half of each step of 10 s or more)"),
    "HoldPeakToPeak": ("m", "range of the depth over the hold window, mean over the steps"),
    "TimeOutsideBand": ("s", "time outside +-5 cm after first settling in the band (2 s inside), summed over steps"),
    "Unsettled": ("-", "steps never settled in the +-5 cm band"),
    "FinEffort": ("-", "mean (f / 3 Hz)^2, f the fin's actual frequency"),
    "FinTotalVariation": ("Hz", "sum |c(k) - c(k-1)| over the episode, c the commanded frequency"),
    "SwitchesPerSecond": ("1/s", "0 <-> 3 Hz transitions of the command per second"),
    "MaxAbsTrim": ("deg", "largest |trim|"),
    "HorizontalDrift": ("m", "largest horizontal distance from the start"),
}


def write_csv(rows: Sequence[Mapping[str, Any]], path: Path) -> None:
    keys = list(rows[0].keys())
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    tmp.replace(path)


def summary_table(rows: Sequence[Mapping[str, Any]], controllers: Sequence[str]) -> dict[str, dict[str, tuple]]:
    out: dict[str, dict[str, tuple]] = {}
    for c in controllers:
        sel = [r for r in rows if r["controller"] == c]
        out[c] = {m: mean_ci([r[m] for r in sel]) for m in METRICS}
    return out


def write_plots(
    rows: Sequence[Mapping[str, Any]],
    traces: Mapping[tuple[str, str], list[dict[str, np.ndarray]]],
    controllers: Sequence[str],
    suite: Sequence[Scenario],
    out: Path,
) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    colors = dict(zip(controllers, plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False))
    names = list(dict.fromkeys(sc.name for sc in suite))
    for name in names:
        fig, axes = plt.subplots(1, len(CURRENTS), figsize=(4.2 * len(CURRENTS), 3.4), sharey=True)
        for ax, cur in zip(np.atleast_1d(axes), CURRENTS, strict=True):
            draw_case(ax, traces, controllers, f"{name}|current={cur}|dr=0", colors, step=True)
            ax.set_title(f"{name}, current {cur} m/s")
            ax.set_xlabel("time [s]")
            ax.grid(alpha=0.3)
        ax0 = np.atleast_1d(axes)[0]
        ax0.invert_yaxis()
        ax0.set_ylabel("depth [m] (positive down)")
        ax0.legend(fontsize=8)
        fig.tight_layout()
        p = out / f"depth_{name}.png"
        fig.savefig(p, dpi=100)
        plt.close(fig)
        paths.append(p)
    table = summary_table(rows, controllers)
    show = ["IAE", "Overshoot", "SettlingTime", "SteadyStateError", "FinTotalVariation", "SwitchesPerSecond"]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6))
    for ax, m in zip(axes.flat, show, strict=True):
        means = [table[c][m][0] for c in controllers]
        errs = [table[c][m][1] if math.isfinite(table[c][m][1]) else 0.0 for c in controllers]
        ax.bar(controllers, means, yerr=errs, color=[colors[c] for c in controllers], capsize=4)
        ax.set_title(f"{m} [{METRICS[m][0]}]")
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle("mean and 95 % CI over the suite (lower is better)")
    fig.tight_layout()
    p = out / "metrics_comparison.png"
    fig.savefig(p, dpi=100)
    plt.close(fig)
    paths.append(p)
    return paths


TRIVIAL = "Hover (trivial)"
ORACLE = "Oracle (MPPI)"
ZERO = "SMC"  # the score's 0: the paper's SMC at the paper's gains (the better of its two controllers)
# the stored references of the suites: per episode the oracle's and the 0-reference's IAE and hold RMSE
REFERENCES = {"test": SUITES_DIR / "test_references.csv", "train": SUITES_DIR / "train_references.csv"}
REFERENCE_NAMES = {"oracle": ORACLE, "zero": ZERO}
REFERENCE_KEYS = ("reference", "scenario", "current", "seed", "IAE", "HoldRMSE")


def reference_rows(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The stored form of a run's references: the oracle's and the 0-reference's episodes."""
    names = {v: k for k, v in REFERENCE_NAMES.items()}
    return [{"reference": names[r["controller"]], **{k: r[k] for k in REFERENCE_KEYS[1:]}}
            for r in rows if r["controller"] in names]  # fmt: skip


def read_references(path: Path) -> list[dict[str, Any]]:
    """Stored references as benchmark rows (``controller`` the oracle's or the 0-reference's name)."""
    rows = read_csv(path)
    bad = [r.get("reference") for r in rows if r.get("reference") not in REFERENCE_NAMES]
    if bad:
        raise ValueError(f"{path}: reference must be one of {', '.join(REFERENCE_NAMES)}, got {bad[0]!r}")
    return [dict(r, controller=REFERENCE_NAMES[r["reference"]]) for r in rows]


def training_distribution() -> str:
    """A sentence stating the shipped policies' training distribution (the recorded env kwargs of the first
    shipped algorithm's best seed; every shipped hyperparameter file holds the same, tested)."""
    import yaml

    from training.shipped import PRETRAINED_DIR, ShippedError, read_index

    try:
        algo, rec = next(iter(read_index()["algos"].items()))
        path = PRETRAINED_DIR / algo / f"seed{rec['best_seed']}" / "config.yaml"
        kw = yaml.safe_load(path.read_text()).get("env_kwargs", {})
    except (ShippedError, StopIteration, OSError, yaml.YAMLError, AttributeError, KeyError):
        return "The shipped policies' training distribution is not recorded (training/pretrained/index.json)."
    shown = "; ".join(f"{k} = {v}" for k, v in kw.items())
    return (
        f"The shipped policies were trained on (training/pretrained/{algo}/seed{rec['best_seed']}/config.yaml, "
        f"env_kwargs): {shown}."
    )


def read_csv(path: Path) -> list[dict[str, Any]]:
    """Rows of a results.csv-like file, numbers as floats where they parse."""
    out = []
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            conv: dict[str, Any] = {}
            for k, v in row.items():
                try:
                    conv[k] = float(v)
                except (TypeError, ValueError):
                    conv[k] = v
            out.append(conv)
    return out


def suite_report(
    rows: Sequence[Mapping[str, Any]],
    ref_rows: Sequence[Mapping[str, Any]],
    ref_source: str,
    controllers: Sequence[str],
    header: str,
    suite: Suite,
    oracle: Any,
    traces: Mapping[tuple[str, str], list[dict[str, np.ndarray]]],
    out: Path,
) -> str:
    """The report of one suite (buv_gym/evaluation/report.py: scores, family tables, groups, plots)."""
    from buv_gym.evaluation import report as R

    n_ep = {c: sum(1 for r in rows if r["controller"] == c) for c in controllers}
    n_runs = {c: len({r.get("run", "") for r in rows if r["controller"] == c}) for c in controllers}
    lines = [
        f"# Depth-control benchmark: the {suite.name} suite",
        "",
        header,
        "",
        f"Suite `{suite.name}` ({suite.source}): {suite.description.rstrip('.')}. "
        f"{len(suite.scenarios)} cases x {suite.seeds} "
        f"seeds = {n_ep[controllers[0]] // max(1, n_runs[controllers[0]])} episodes per run; runs per controller: "
        + ", ".join(f"{c} {n_runs[c]}" for c in controllers)
        + ".",
        "",
        training_distribution(),
        "",
    ]
    if oracle is not None:
        st = oracle.stats()
        lines += [
            f"Oracle: `{oracle!r}`, {st['ms_per_control_step']:.1f} ms of wall time per control step for all the "
            f"episodes of a case together ({suite.seeds} side by side; {st['planning_env_steps_per_control_step']:.0f} "
            f"planning env-steps per episode and step), {st['control_steps']:.0f} control steps in all.",
            "",
        ]
    mats = None
    scored = [c for c in controllers if c != ORACLE]
    if ref_rows:
        all_rows = [r for r in rows if r["controller"] not in (ORACLE, ZERO)] + list(ref_rows)
        sec, mats = R.score_section(all_rows, scored, ZERO, ORACLE, ref_source)
        lines += sec
    else:
        lines += ["No oracle references for this suite: run with `--oracle` for normalised scores.", ""]
    lines += [
        "## Metrics by family",
        "",
        "Mean +- half-width of the 95 % t-interval over the episodes (all runs pooled: evaluation noise, not "
        "seed variation); lower is better for every metric. The best is bold only where its interval does not "
        "overlap the runner-up's. NaN settling times (never within 5 %) are left out; n counts the settled.",
        "",
    ]
    lines += R.family_tables(rows, controllers, METRICS)
    lines += ["## Where each controller fails", "", "IAE (m s) by group, mean over seeds and currents:", ""]
    lines += R.group_table(rows, controllers, "IAE")
    lines += ["", "Hold RMSE (m) by group:", ""]
    lines += R.group_table(rows, controllers, "HoldRMSE")
    term = {c: [r for r in rows if r["controller"] == c and r["Terminated"]] for c in controllers}
    lines += ["", "Episodes that ended early: " + ", ".join(
        f"{c}: {len(v)}" + (f" ({', '.join(sorted({r['TerminationReason'] for r in v}))})" if v else "")
        for c, v in term.items())]  # fmt: skip
    if suite.name == "train":
        lines += ["", "## IAE by current speed (m s)", "", "| current [m/s] | " + " | ".join(controllers) + " |",
                  "|---|" + "---|" * len(controllers)]  # fmt: skip
        for cur in CURRENTS:
            cells = []
            for c in controllers:
                mean, half, _ = mean_ci([r["IAE"] for r in rows if r["controller"] == c and r["current"] == cur])
                cells.append(f"{mean:.3g} +- {half:.2g}")
            lines.append(f"| {cur} | " + " | ".join(cells) + " |")
    plots = R.hold_and_score_plots(rows, traces, [c for c in controllers if c != TRIVIAL], mats, out)
    if suite.name != "train":
        keys = list(dict.fromkeys(sc.key for sc in suite.scenarios))
        plots.append(R.trace_plot(traces, [c for c in controllers if c != TRIVIAL], keys, out))
    lines += ["", "## Plots", ""] + [f"![{p.stem}]({p.name})" for p in plots]
    lines += ["", "## Metrics", ""] + [f"- **{m}** [{u}]: {d}" for m, (u, d) in METRICS.items()]
    lines += [
        f"- **score**: (IAE of `{ZERO}` at the paper's gains - IAE) / (IAE of `{ZERO}` - IAE of the oracle), "
        "per episode (same case and seed): 0 is the paper's controller, 1 the oracle",
    ]
    return "\n".join(lines) + "\n"
