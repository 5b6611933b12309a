"""The benchmark report of a suite: normalised scores over training seeds (rliable), a table per metric
family, where each controller fails, and the plots.

Normalised score of an episode: ``(IAE_zero - IAE) / (IAE_zero - IAE_oracle)``, with the 0-reference's
(the paper's SMC at the paper's gains) and the oracle's (``baselines.Oracle``) IAE on the same case and
seed: 0 is the paper's controller, 1 the oracle, below 0 worse than the paper.
Scores are aggregated the way Agarwal et al. (2021) ask, with the ``rliable`` library: a run is one
training seed of a controller (PID and SMC, deterministic, are one run each), a task one episode of
the suite; the interquartile mean (IQM) over runs x tasks with a 95 % stratified-bootstrap confidence
interval (runs resampled within tasks: only with two runs or more; one run is reported as one run),
and the probability of improvement of one controller over another.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

FAMILIES: dict[str, tuple[str, ...]] = {
    "Tracking": ("IAE", "ITAE", "RMSE"),
    "Steps": ("Overshoot", "SettlingTime"),
    "Hold quality": ("SteadyStateError", "HoldRMSE", "HoldPeakToPeak", "TimeOutsideBand", "Unsettled"),
    "Fins": ("FinEffort", "FinTotalVariation", "SwitchesPerSecond"),
    "Attitude and drift": ("MaxAbsTrim", "HorizontalDrift"),
}
BOOTSTRAP_REPS = 2000
BOOTSTRAP_SEED = 0  # rliable draws from NumPy's global generator: seeded here for a reproducible report


def mean_ci(values: Sequence[float]) -> tuple[float, float, int]:
    """Mean and half-width of the 95 % t confidence interval of the finite values, and their count."""
    from scipy import stats

    v = np.array([x for x in values if math.isfinite(x)], dtype=np.float64)
    if v.size == 0:
        return math.nan, math.nan, 0
    if v.size == 1:
        return float(v[0]), math.nan, 1
    half = float(stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size))
    return float(v.mean()), half, int(v.size)


def normalised_scores(
    rows: Sequence[Mapping[str, Any]], controller: str, zero: str, oracle: str
) -> dict[str, np.ndarray]:
    """Per run of ``controller``: the normalised score of each episode, keyed by run, in case order."""
    ref: dict[tuple[str, float, int], dict[str, float]] = {}
    for r in rows:
        if r["controller"] in (zero, oracle):
            ref.setdefault(_case(r), {})[r["controller"]] = float(r["IAE"])
    out: dict[str, list[float]] = {}
    for r in rows:
        if r["controller"] != controller:
            continue
        ref_case = ref.get(_case(r), {})
        lo, hi = ref_case.get(zero, math.nan), ref_case.get(oracle, math.nan)
        den = lo - hi
        score = (lo - float(r["IAE"])) / den if math.isfinite(den) and abs(den) > 1e-9 else math.nan
        out.setdefault(str(r.get("run", "")), []).append(score)
    return {k: np.array(v) for k, v in out.items()}


def _case(r: Mapping[str, Any]) -> tuple[str, float, int]:
    return (str(r["scenario"]), float(r["current"]), int(r["seed"]))


def score_matrix(runs: Mapping[str, np.ndarray]) -> np.ndarray:
    """(runs x tasks) matrix of one controller's scores (every run on the same tasks)."""
    mats = list(runs.values())
    n = min(m.size for m in mats)
    return np.vstack([m[:n] for m in mats])


def aggregate(scores: Mapping[str, np.ndarray]) -> dict[str, tuple[float, float, float, int]]:
    """IQM of each controller's (runs x tasks) scores with its 95 % stratified-bootstrap CI (NaN bounds
    for a single run) and the run count."""
    from rliable import library as rly
    from rliable import metrics

    def iqm(x: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_iqm(x)])

    out: dict[str, tuple[float, float, float, int]] = {}
    for name, m in scores.items():
        m = np.nan_to_num(m, nan=0.0)
        if m.shape[0] >= 2:
            np.random.seed(BOOTSTRAP_SEED)
            pe, ci = rly.get_interval_estimates({name: m}, iqm, reps=BOOTSTRAP_REPS)
            out[name] = (float(pe[name][0]), float(ci[name][0, 0]), float(ci[name][1, 0]), m.shape[0])
        else:
            out[name] = (float(metrics.aggregate_iqm(m)), math.nan, math.nan, 1)
    return out


def _poi(x: np.ndarray, y: np.ndarray) -> float:
    """rliable's probability of improvement, vectorised: per task the Mann-Whitney U of the runs over
    ``n_x n_y`` (pairs with X > Y, ties counting one half), averaged over the tasks. rliable's own
    (``metrics.probability_of_improvement``) calls SciPy once per task, 0.15 s for 95 tasks, which its
    2000 bootstrap draws per pair made hours for a report; this gives the same numbers
    (tests/test_suites.py) in 0.1 ms."""
    gt = (x[:, None, :] > y[None, :, :]).mean(axis=(0, 1))
    eq = (x[:, None, :] == y[None, :, :]).mean(axis=(0, 1))
    return float(np.mean(gt + 0.5 * eq))


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """P(X > Y) over the tasks, rliable's definition (Mann-Whitney per task, averaged)."""
    return _poi(np.nan_to_num(x), np.nan_to_num(y))


def probability_of_improvement_ci(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """P(X > Y) with its 95 % stratified-bootstrap interval (runs resampled within tasks, each side on its
    own; rliable's ``get_interval_estimates``, NumPy's generator seeded)."""
    from rliable import library as rly

    pair = {"x,y": (np.nan_to_num(x), np.nan_to_num(y))}
    np.random.seed(BOOTSTRAP_SEED)
    pe, ci = rly.get_interval_estimates(pair, _poi, reps=BOOTSTRAP_REPS)
    return float(np.ravel(pe["x,y"])[0]), float(np.ravel(ci["x,y"])[0]), float(np.ravel(ci["x,y"])[1])


def _fmt(mean: float, half: float) -> str:
    if not math.isfinite(mean):
        return "NaN"
    return f"{mean:.3g} +- {half:.2g}" if math.isfinite(half) else f"{mean:.3g}"


def family_tables(
    rows: Sequence[Mapping[str, Any]], controllers: Sequence[str], metrics: Mapping[str, tuple[str, str]]
) -> list[str]:
    """One markdown table per metric family: mean +- 95 % t-interval over the episodes of each
    controller (all its runs pooled); the best is bold only where its interval and the runner-up's
    do not overlap."""
    lines: list[str] = []
    for fam, names in FAMILIES.items():
        lines += [f"### {fam}", "", "| metric | unit | " + " | ".join(controllers) + " |",
                  "|---|---|" + "---|" * len(controllers)]  # fmt: skip
        for m in names:
            stats = {c: mean_ci([r[m] for r in rows if r["controller"] == c]) for c in controllers}
            order = sorted((s[0], c) for c, s in stats.items() if math.isfinite(s[0]))
            best = None
            if len(order) >= 2:
                (m0, c0), (m1, c1) = order[0], order[1]
                h0, h1 = stats[c0][1], stats[c1][1]
                if math.isfinite(h0) and math.isfinite(h1) and m0 + h0 < m1 - h1:
                    best = c0
            cells = []
            for c in controllers:
                mean, half, n = stats[c]
                txt = _fmt(mean, half)
                if m == "SettlingTime":
                    txt += f" (n={n})"
                cells.append(f"**{txt}**" if c == best else txt)
            unit = metrics[m][0]
            lines.append(f"| {m} | {unit} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


def group_table(rows: Sequence[Mapping[str, Any]], controllers: Sequence[str], metric: str) -> list[str]:
    """Mean of ``metric`` per suite group and controller; terminations marked."""
    groups = list(dict.fromkeys(str(r["scenario"]) for r in rows))
    lines = ["| group | " + " | ".join(controllers) + " |", "|---|" + "---|" * len(controllers)]
    for g in groups:
        cells = []
        for c in controllers:
            sel = [r for r in rows if r["controller"] == c and r["scenario"] == g]
            vals = [float(r[metric]) for r in sel if math.isfinite(float(r[metric]))]
            txt = f"{np.mean(vals):.3g}" if vals else "NaN"
            ended = [r["TerminationReason"] or "ended" for r in sel if r["Terminated"]]
            if ended:
                txt += f" ({len(ended)} ended: {', '.join(sorted(set(ended)))})"
            cells.append(txt)
        lines.append(f"| {g} | " + " | ".join(cells) + " |")
    return lines


def score_section(
    rows: Sequence[Mapping[str, Any]], controllers: Sequence[str], zero: str, oracle: str, source: str
) -> tuple[list[str], dict[str, np.ndarray]]:
    """The scores' markdown and each controller's (runs x tasks) matrix."""
    mats = {c: score_matrix(normalised_scores(rows, c, zero, oracle)) for c in controllers}
    agg = aggregate(mats)
    lines = [
        f"## Normalised score (0: `{zero}`, 1: the oracle)",
        "",
        f"References: `{zero}` and `{oracle}` ({source}). A run is one training seed (PID and SMC: one "
        "deterministic run), a task one episode; IQM over runs x tasks, 95 % stratified-bootstrap interval "
        f"over runs ({BOOTSTRAP_REPS} resamples) where there are two runs or more (rliable).",
        "",
        "| controller | runs | IQM score | 95 % CI | mean score | worst case (5th percentile) |",
        "|---|---|---|---|---|---|",
    ]
    for c in controllers:
        iqm, lo, hi, runs = agg[c]
        flat = mats[c][np.isfinite(mats[c])]
        ci = f"[{lo:.3f}, {hi:.3f}]" if math.isfinite(lo) else "one run: no interval"
        lines.append(
            f"| {c} | {runs} | {iqm:.3f} | {ci} | {np.mean(flat):.3f} | {np.percentile(flat, 5):.3f} |"
            if flat.size
            else f"| {c} | {runs} | NaN | | | |"
        )
    lines += ["", "Probability of improvement, P(row > column) over the tasks (rliable):", "",
              "| | " + " | ".join(controllers) + " |", "|---|" + "---|" * len(controllers)]  # fmt: skip
    for a in controllers:
        cells = []
        for b in controllers:
            if a == b:
                cells.append("-")
                continue
            n = min(mats[a].shape[1], mats[b].shape[1])
            cells.append(f"{probability_of_improvement(mats[a][:, :n], mats[b][:, :n]):.2f}")
        lines.append(f"| {a} | " + " | ".join(cells) + " |")
    multi = [c for c in controllers if mats[c].shape[0] >= 2]
    if multi:
        lines += ["", "With 95 % stratified-bootstrap intervals over runs (controllers with two runs or more "
                  "against every other):", ""]  # fmt: skip
        for a in multi:
            for b in controllers:
                if a == b:
                    continue
                n = min(mats[a].shape[1], mats[b].shape[1])
                pe, lo, hi = probability_of_improvement_ci(mats[a][:, :n], mats[b][:, :n])
                lines.append(f"- P({a} > {b}) = {pe:.3f} [{lo:.3f}, {hi:.3f}]")
    lines.append("")
    return lines, mats


def hold_and_score_plots(
    rows: Sequence[Mapping[str, Any]],
    traces: Mapping[tuple[str, str], list[dict[str, np.ndarray]]],
    controllers: Sequence[str],
    mats: Mapping[str, np.ndarray] | None,
    out: Path,
) -> list[Path]:
    """``hold_quality.png``: the depth error in the hold windows of every kept episode, per controller
    (box plot, m); ``score_distribution.png``: each controller's score profile (the fraction of tasks
    with a score above tau, rliable's performance profile)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from buv_gym.evaluation.rollout import setpoint_segments

    paths = []
    errs: dict[str, list[float]] = {c: [] for c in controllers}
    for (c, _key), trajs in traces.items():
        if c not in errs:
            continue
        for tr in trajs:
            dt = float(np.median(np.diff(tr["time"])))
            for a, b in setpoint_segments(tr):
                if (b - a) * dt >= 10.0:
                    h = a + (b - a) // 2
                    errs[c].extend((tr["depth"][h:b] - tr["setpoint"][h:b]).tolist())
    fig, ax = plt.subplots(figsize=(1.6 * len(controllers) + 2, 4))
    data = [np.array(errs[c]) * 100 for c in controllers]
    ax.boxplot([d if d.size else np.array([np.nan]) for d in data], showfliers=False)
    ax.set_xticks(range(1, len(controllers) + 1), controllers, rotation=15)
    ax.axhspan(-5, 5, color="0.9", zorder=0, label="+-5 cm band")
    ax.set_ylabel("depth error at hold [cm] (positive: too deep)")
    ax.set_title("hold quality: last half of every constant setpoint of 10 s or more")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    paths.append(_save(fig, out / "hold_quality.png"))
    if mats:
        taus = np.linspace(-0.5, 1.2, 171)
        fig, ax = plt.subplots(figsize=(6, 4))
        for c in controllers:
            if c not in mats:
                continue
            flat = mats[c][np.isfinite(mats[c])]
            if flat.size:
                ax.plot(taus, [(flat > t).mean() for t in taus], label=c)
        ax.set_xlabel("normalised score tau (0: hover, 1: oracle)")
        ax.set_ylabel("fraction of episodes with score > tau")
        ax.set_title("score distribution (performance profile)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        paths.append(_save(fig, out / "score_distribution.png"))
    return paths


def draw_case(
    ax: Any,
    traces: Mapping[tuple[str, str], list[dict[str, np.ndarray]]],
    controllers: Sequence[str],
    key: str,
    colors: Mapping[str, Any],
    lw: float = 1.0,
    step: bool = False,
) -> None:
    """The first kept episode of case ``key`` of every controller on ``ax``: its depth, and the setpoint
    once (dashed; ``step``: drawn as steps)."""
    drawn = False
    for c in controllers:
        trajs = traces.get((c, key))
        if not trajs:
            continue
        tr = trajs[0]
        if not drawn:
            style = {"color": "0.5", "ls": "--", "lw": 1, "label": "setpoint"}
            if step:
                ax.step(tr["time"], tr["setpoint"], where="post", **style)
            else:
                ax.plot(tr["time"], tr["setpoint"], **style)
            drawn = True
        ax.plot(tr["time"], tr["depth"], color=colors.get(c), lw=lw, label=c)


def trace_plot(
    traces: Mapping[tuple[str, str], list[dict[str, np.ndarray]]],
    controllers: Sequence[str],
    keys: Sequence[str],
    out: Path,
    name: str = "depth_traces.png",
) -> Path:
    """The first kept episode of each case (``keys``) for every controller, one panel per case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = 4
    rows_n = math.ceil(len(keys) / cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(4.2 * cols, 2.8 * rows_n), squeeze=False)
    colors = dict(zip(controllers, plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False))
    for ax, key in zip(axes.flat, keys, strict=False):
        draw_case(ax, traces, controllers, key, colors, lw=0.9)
        ax.set_title(key.split("|")[0] + ", " + key.split("|")[1].replace("current=", "current "), fontsize=9)
        ax.invert_yaxis()
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(keys) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    axes.flat[0].set_ylabel("depth [m]")
    return _save(fig, out / name, dpi=90)


def _save(fig: Any, path: Path, dpi: int = 100) -> Path:
    """Lay out, write and close a figure."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
