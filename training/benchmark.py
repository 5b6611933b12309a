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
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from buv_gym.evaluation import episode_metrics, run_episodes, segment_metrics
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
from training.benchmark_report import (  # noqa: F401  (re-exported: the benchmark's names in one place)
    METRICS,
    ORACLE,
    REFERENCE_KEYS,
    REFERENCE_NAMES,
    REFERENCES,
    TRIVIAL,
    ZERO,
    read_csv,
    read_references,
    reference_rows,
    suite_report,
    summary_table,
    training_distribution,
    write_csv,
    write_plots,
)

MIN_STEP = 0.05  # m: the smallest step whose overshoot and settling (per cent of the step) count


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
        from training.models import (
            ModelFileError,
            PolicyInput,
            frame_stack,
            input_dim,
            load_model,
            read_vecnormalize,
            setpoint_rate,
            trained_interface,
            velocity_lowpass,
        )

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
        norm = path.with_name(path.stem + "_vecnormalize.pkl")
        if not norm.is_file():
            norm = path.parent / "vecnormalize.pkl"
        rate = setpoint_rate(self.model)
        vecnorm = read_vecnormalize(norm) if norm.is_file() else None
        self.input = PolicyInput(vecnorm, frame_stack(self.model), rate, velocity_lowpass(self.model))
        width, wanted = self.input.width, input_dim(rate)
        if width is not None and width != wanted:
            raise ModelFileError(f"{norm}: VecNormalize statistics of {width} values, the model takes {wanted}")
        self.path = path

    def reset(self) -> None:
        """Before a new batch of episodes: forget the last episode's stacked observations, setpoint and filter."""
        self.input.reset()

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        obs = self.input(observation, episode_start)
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
    # the checkout that runs, taken before anything is written (a sibling run's outputs in the same tree
    # would otherwise mark this one's code "uncommitted")
    record = provenance()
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
