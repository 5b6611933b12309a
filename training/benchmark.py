"""Benchmark depth controllers on a fixed, seeded scenario suite.

``buv-gym benchmark --out DIR [--model NAME=PATH ...]`` scores PID, SMC and any
trained SB3 models through one code path (:func:`buv_gym.evaluation.run_episodes`)
and writes ``results.csv`` (one row per episode and controller), ``report.md`` (mean
and 95 % confidence interval per controller and metric, the best marked) and PNG plots.

The suite: 9 setpoint schedules (surface to 1..5 m; 2 -> 4, 4 -> 1, 1 -> 3, 5 -> 2 m),
current speeds 0, 0.25 and 0.5 m/s with seeded directions, with and without domain
randomisation, 5 seeds each: 270 episodes of 60 s per controller.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from buv_gym.evaluation import episode_metrics, run_episodes, segment_metrics
from buv_gym.evaluation.report import mean_ci
from buv_gym.evaluation.suites import (  # noqa: F401  (re-exported: the suites' home is buv_gym/evaluation/suites.py)
    BASE_SEED,
    CURRENTS,
    N_SEEDS,
    RANDOMISATION,
    REPO_ROOT,
    SCHEDULES,
    SUITES_DIR,
    Scenario,
    Suite,
    suite_by_name,
    train_suite,
)
from buv_gym.provenance import provenance, provenance_line

MIN_STEP = 0.05  # m: the smallest step whose overshoot and settling (per cent of the step) count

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


def scenario_suite(
    n_seeds: int = N_SEEDS, schedules: Iterable[str] | None = None, preset: str = "full"
) -> list[Scenario]:
    """The train suite's cases (:func:`buv_gym.evaluation.suites.train_suite`)."""
    return list(train_suite(n_seeds, schedules, preset).scenarios)


class SB3Policy:
    """A saved SB3 model (and its VecNormalize statistics, if any) behind ``predict``.

    Raises :class:`training.models.ModelFileError` (a ValueError) naming the file for a
    missing, corrupt or foreign model or statistics file, and for a model with two fin
    actions (``independent_fins``), which the suite's env does not take.

    ``env_overrides`` holds the env's policy-interface arguments of the model's training (its
    run's ``config.yaml``, :func:`training.models.trained_interface`): every evaluation runs
    the model with them over the case's env kwargs, so it observes what it learned on.
    """

    def __init__(self, path: str | Path, act_dim: int = 1) -> None:
        from training.models import ModelFileError, load_model, read_vecnormalize, trained_interface

        path = Path(path)
        self.model = load_model(path)
        # the observation it learned on: run with the integral band/limit, fins and control period
        # of its training (config.yaml beside it), whatever the case (buv_gym.evaluation)
        self.env_overrides, self.config_path = trained_interface(path)
        if self.model.action_space.shape != (act_dim,):
            raise ModelFileError(
                f"{path}: the model takes {self.model.action_space.shape[0]} fin actions, this env {act_dim} "
                "(trained with independent_fins?)"
            )
        self.obs_rms = None
        self.clip_obs = 10.0
        self.epsilon = 1e-8
        norm = path.with_name(path.stem + "_vecnormalize.pkl")
        if not norm.is_file():
            norm = path.parent / "vecnormalize.pkl"
        if norm.is_file():
            vn = read_vecnormalize(norm)
            if getattr(vn, "norm_obs", False):
                self.obs_rms = vn.obs_rms
                self.clip_obs = vn.clip_obs
                self.epsilon = vn.epsilon
        self.path = path

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        obs = np.asarray(observation, dtype=np.float32)
        if self.obs_rms is not None:
            obs = np.clip(
                (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon), -self.clip_obs, self.clip_obs
            ).astype(np.float32)
        return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


def episode_row(traj: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The benchmark metrics of one episode (definitions: METRICS)."""
    ep = episode_metrics(traj)
    segs = segment_metrics(traj)
    # overshoot and settling are per cent of the step: only steps of MIN_STEP or more count (a hold that
    # starts at its own setpoint, a 0 m step, has no meaningful percentage)
    steps = [s for s in segs if abs(s["Step"]) >= MIN_STEP]
    st = [s["SettlingTime5"] for s in steps]

    def seg_mean(key: str) -> float:
        vals = [s[key] for s in segs if math.isfinite(s[key])]
        return float(np.mean(vals)) if vals else math.nan

    settled = [s for s in segs if math.isfinite(s["SettledAt"])]
    return {
        "IAE": ep["IAE"],
        "ITAE": ep["ITAE"],
        "RMSE": ep["RMSE"],
        "Overshoot": max(s["Overshoot"] for s in steps) if steps else math.nan,
        "SettlingTime": float(np.mean(st)) if st and all(math.isfinite(x) for x in st) else math.nan,
        "SteadyStateError": float(np.mean([abs(s["SteadyStateError"]) for s in segs])) if segs else math.nan,
        "HoldRMSE": seg_mean("HoldRMSE"),
        "HoldPeakToPeak": seg_mean("HoldPeakToPeak"),
        "TimeOutsideBand": float(sum(s["TimeOutsideBand"] for s in settled)) if segs else math.nan,
        "Unsettled": float(len(segs) - len(settled)) if segs else math.nan,
        "FinEffort": ep["FinEffort"],
        "FinTotalVariation": ep["TotalVariation"],
        "SwitchesPerSecond": ep["SwitchesPerSecond"],
        "MaxAbsTrim": ep["MaxAbsTrimDeg"],
        "HorizontalDrift": ep["HorizontalDrift"],
        "Return": ep["Return"],
        "Terminated": float(traj["terminated"][0]),
        "TerminationReason": str(traj["termination_reason"][0]) if "termination_reason" in traj else "",
    }


def evaluate(
    policies: Mapping[str, Callable[[], Any]],
    suite: Sequence[Scenario],
    n_seeds: int = N_SEEDS,
    progress: bool = True,
    keep_traces: Callable[[Scenario], bool] | None = None,
) -> tuple[list[dict[str, Any]], dict[tuple[str, str], list[dict[str, np.ndarray]]]]:
    """Run every policy on every scenario group; returns rows and the traces kept."""
    rows: list[dict[str, Any]] = []
    traces: dict[tuple[str, str], list[dict[str, np.ndarray]]] = {}
    total = len(policies) * len(suite)
    with _progress_bar(total, progress) as bar:
        for pname, factory in policies.items():
            policy = factory()
            for sc in suite:
                trajs = run_episodes(
                    policy, n_seeds, env_kwargs=sc.env_kwargs(), seed=sc.seed, options=sc.reset_options()
                )
                for i, tr in enumerate(trajs):
                    row = {"controller": pname, "scenario": sc.name, "current": sc.current,
                           "randomised": int(sc.randomised), "seed": sc.seed + i}  # fmt: skip
                    row.update(episode_row(tr))
                    rows.append(row)
                if keep_traces is not None and keep_traces(sc):
                    traces[(pname, sc.key)] = trajs
                bar.update(1)
    return rows, traces


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass


def _progress_bar(total: int, show: bool) -> Any:
    """A tqdm bar, or (``show=False``: PID/SMC on the plain install, without tqdm) one that shows nothing."""
    if not show:
        return contextlib.nullcontext(_NoBar())
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="benchmark", unit="group")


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
            key = f"{name}|current={cur}|dr=0"
            sp_drawn = False
            for c in controllers:
                trajs = traces.get((c, key))
                if not trajs:
                    continue
                tr = trajs[0]
                if not sp_drawn:
                    ax.step(tr["time"], tr["setpoint"], where="post", color="0.5", ls="--", lw=1, label="setpoint")
                    sp_drawn = True
                ax.plot(tr["time"], tr["depth"], color=colors[c], lw=1, label=c)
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


def model_run_name(model: Any) -> str:
    """A run's name in results.csv: the model file's path (an SB3Policy's, or the path given), relative to
    the repository when it lies inside it."""
    path = Path(str(getattr(model, "path", model)))
    root = Path(__file__).resolve().parent.parent
    try:
        return str(path.resolve().relative_to(root))
    except ValueError:
        return str(path)


def interface_text(policies: Sequence[Any]) -> str:
    """The policy-interface arguments of one controller's runs, as one phrase."""
    texts = []
    for p in policies:
        over = dict(getattr(p, "env_overrides", None) or {})
        texts.append(", ".join(f"{k} = {v}" for k, v in over.items()) or "the env's defaults")
    distinct = list(dict.fromkeys(texts))
    return distinct[0] if len(distinct) == 1 else " / ".join(f"run {i}: {t}" for i, t in enumerate(texts))


def _constant(policy: Any) -> Callable[[], Any]:
    def factory() -> Any:
        return policy

    return factory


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


KEEP_TRACES = 2  # episodes kept per case for the plots


def run_benchmark(
    out: Path,
    models: Mapping[str, Any] | None = None,
    include_baselines: bool = True,
    n_seeds: int = N_SEEDS,
    schedules: Iterable[str] | None = None,
    progress: bool = True,
    header: str = "",
    preset: str = "full",
    suite: str = "train",
    oracle: bool = False,
    oracle_kwargs: Mapping[str, Any] | None = None,
    tuned: bool = False,
) -> tuple[list[dict[str, Any]], str]:
    """Evaluate PID, SMC (``tuned``: also at the shipped tuned gains), the trivial hover controller,
    ``models`` (name -> an SB3 model path, a list of
    paths (one run per training seed) or loaded policies) and, with ``oracle``, the MPPI oracle on a
    suite (``train``, ``test`` or a suite file); write results.csv, report.md and plots into ``out``.

    Without ``oracle``, the normalised scores use the stored oracle references of the suite
    (``REFERENCES``) where they exist."""
    from baselines import PID, SMC, Hover, Oracle

    the_suite = suite_by_name(suite, preset, n_seeds, schedules)
    n_seeds = the_suite.seeds
    runs: dict[str, list[tuple[str, Callable[[], Any]]]] = {}
    if include_baselines:
        runs["PID"] = [("", PID)]
        runs["SMC"] = [("", SMC)]
        if tuned:  # the shipped tuning studies' gains (baselines/data/tuned)
            runs["PID (tuned)"] = [("", PID.tuned)]
            runs["SMC (tuned)"] = [("", SMC.tuned)]
    interfaces: list[str] = []
    for name, model in (models or {}).items():
        items = model if isinstance(model, (list, tuple)) else [model]
        # loaded now: a bad file fails before any work
        loaded = [m if hasattr(m, "predict") else SB3Policy(m) for m in items]
        names = [model_run_name(m) if len(items) > 1 else "" for m in items]
        runs[name] = [(n, _constant(p)) for n, p in zip(names, loaded, strict=True)]
        interfaces.append(f"{name}: {interface_text(loaded)}")
    if interfaces:
        header = (header + "\n\n" if header else "") + (
            "Each model observes what it was trained on (buv_gym.evaluation): its policy-interface arguments (for a "
            "saved model, those of its training run's config.yaml) are laid over every case's ("
            + "; ".join(interfaces)
            + ")."
        )
    if not runs:
        raise ValueError("nothing to evaluate: no baselines and no models")
    runs[TRIVIAL] = [("", Hover)]
    oracle_policy = Oracle(**dict(oracle_kwargs or {})) if oracle else None
    if oracle_policy is not None:
        runs[ORACLE] = [("", _constant(oracle_policy))]
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    traces: dict[tuple[str, str], list[dict[str, np.ndarray]]] = {}
    keep = (lambda sc: not sc.randomised) if the_suite.name == "train" else (lambda sc: True)
    for name, items in runs.items():
        for run_id, factory in items:
            r, t = evaluate({name: factory}, the_suite.scenarios, n_seeds, progress=progress, keep_traces=keep)
            for row in r:
                row["run"] = run_id
            rows += r
            for k, v in t.items():
                traces.setdefault(k, v[:KEEP_TRACES])
    controllers = list(runs)
    record = provenance()
    for row in rows:
        row["model_digest"] = record["model_digest"]
    write_csv(rows, out / "results.csv")
    (out / "provenance.json").write_text(json.dumps(record, indent=2) + "\n")
    header = (header + "\n\n" if header else "") + provenance_line(record)
    # the references: this run's oracle and paper SMC where it ran them, else the suite's stored ones
    ref_rows = [r for r in rows if r["controller"] in (ORACLE, ZERO)]
    sources = [f"`{c}` run with this report" for c in (ZERO, ORACLE) if any(r["controller"] == c for r in rows)]
    stored = REFERENCES.get(the_suite.name)
    if stored is not None and stored.is_file() and preset == "full" and n_seeds == N_SEEDS:
        have = {r["controller"] for r in ref_rows}
        extra = [r for r in read_references(stored) if r["controller"] not in have]
        if extra:
            ref_rows += extra
            sources.append(f"the stored references of {stored.relative_to(REPO_ROOT)}")
    ref_source = "; ".join(sources)
    if {r["controller"] for r in ref_rows} != {ORACLE, ZERO}:
        ref_rows = []  # a score needs both references
    if oracle_policy is not None and ref_rows:
        write_csv(reference_rows(ref_rows), out / "oracle_references.csv")
    md = suite_report(rows, ref_rows, ref_source, controllers, header, the_suite, oracle_policy, traces, out)
    (out / "report.md").write_text(md)
    if the_suite.name == "train":
        write_plots(rows, traces, controllers, list(the_suite.scenarios), out)
    return rows, md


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
