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
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from buv_gym.evaluation import episode_metrics, run_episodes, segment_metrics

SCHEDULES: dict[str, tuple[tuple[float, float], ...]] = {
    "surface_to_1m": ((0.0, 1.0),),
    "surface_to_2m": ((0.0, 2.0),),
    "surface_to_3m": ((0.0, 3.0),),
    "surface_to_4m": ((0.0, 4.0),),
    "surface_to_5m": ((0.0, 5.0),),
    "2m_to_4m": ((0.0, 2.0), (30.0, 4.0)),
    "4m_to_1m": ((0.0, 4.0), (30.0, 1.0)),
    "1m_to_3m": ((0.0, 1.0), (30.0, 3.0)),
    "5m_to_2m": ((0.0, 5.0), (30.0, 2.0)),
}
CURRENTS = (0.0, 0.25, 0.5)
RANDOMISATION = {
    "buoyancy_margin_range": (9.0, 15.0),
    "thrust_scale_range": (0.85, 1.15),
    "added_mass_scale_range": (0.9, 1.1),
    "depth_noise_std": 0.005,
    "trim_noise_std": 0.002,
}
N_SEEDS = 5
BASE_SEED = 20_000

# metric name -> (column, unit, description); lower is better for every one
METRICS: dict[str, tuple[str, str]] = {
    "IAE": ("m s", "integral of |depth error|"),
    "ITAE": ("m s^2", "time-weighted IAE"),
    "RMSE": ("m", "root-mean-square depth error"),
    "Overshoot": ("%", "largest overshoot over the episode's steps"),
    "SettlingTime": ("s", "mean 5 % settling time of the steps (NaN: not settled)"),
    "SteadyStateError": ("m", "mean |error| over the last 5 s of each step"),
    "FinEffort": ("-", "mean (f / 3 Hz)^2, f the fin's actual frequency"),
    "FinTotalVariation": ("Hz", "sum |c(k) - c(k-1)| over the episode, c the commanded frequency"),
    "SwitchesPerSecond": ("1/s", "0 <-> 3 Hz transitions of the command per second"),
    "MaxAbsTrim": ("deg", "largest |trim|"),
    "HorizontalDrift": ("m", "largest horizontal distance from the start"),
}


@dataclass(frozen=True)
class Scenario:
    name: str
    schedule: tuple[tuple[float, float], ...]
    current: float
    randomised: bool
    seed: int
    preset: str = "full"

    @property
    def key(self) -> str:
        return f"{self.name}|current={self.current}|dr={int(self.randomised)}"

    def env_kwargs(self) -> dict[str, Any]:
        kw: dict[str, Any] = {
            "scenario": "constant", "current_speed": self.current, "current_direction": None, "preset": self.preset
        }  # fmt: skip
        if self.randomised:
            kw.update(RANDOMISATION)
        return kw


def scenario_suite(
    n_seeds: int = N_SEEDS, schedules: Iterable[str] | None = None, preset: str = "full"
) -> list[Scenario]:
    """The fixed suite; each (schedule, current, randomisation) group holds ``n_seeds`` seeds.

    ``preset``: the env's physics preset (``"full"``, the default model, or ``"paper"``).
    """
    names = list(schedules) if schedules is not None else list(SCHEDULES)
    out = []
    for g, (name, current, dr) in enumerate((n, c, d) for n in names for c in CURRENTS for d in (False, True)):
        out.append(Scenario(name, SCHEDULES[name], current, dr, BASE_SEED + 100 * g, preset))
    return out


class SB3Policy:
    """A saved SB3 model (and its VecNormalize statistics, if any) behind ``predict``.

    Raises :class:`training.models.ModelFileError` (a ValueError) naming the file for a
    missing, corrupt or foreign model or statistics file, and for a model with two fin
    actions (``independent_fins``), which the suite's env does not take.
    """

    def __init__(self, path: str | Path, act_dim: int = 1) -> None:
        from training.models import ModelFileError, load_model, read_vecnormalize

        path = Path(path)
        self.model = load_model(path)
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


def episode_row(traj: Mapping[str, np.ndarray]) -> dict[str, float]:
    """The benchmark metrics of one episode."""
    ep = episode_metrics(traj)
    segs = segment_metrics(traj)
    st = [s["SettlingTime5"] for s in segs]
    return {
        "IAE": ep["IAE"],
        "ITAE": ep["ITAE"],
        "RMSE": ep["RMSE"],
        "Overshoot": max(s["Overshoot"] for s in segs) if segs else math.nan,
        "SettlingTime": float(np.mean(st)) if st and all(math.isfinite(x) for x in st) else math.nan,
        "SteadyStateError": float(np.mean([abs(s["SteadyStateError"]) for s in segs])) if segs else math.nan,
        "FinEffort": ep["FinEffort"],
        "FinTotalVariation": ep["TotalVariation"],
        "SwitchesPerSecond": ep["SwitchesPerSecond"],
        "MaxAbsTrim": ep["MaxAbsTrimDeg"],
        "HorizontalDrift": ep["HorizontalDrift"],
        "Return": ep["Return"],
        "Terminated": float(traj["terminated"][0]),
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
                    policy, n_seeds, env_kwargs=sc.env_kwargs(), seed=sc.seed, options={"setpoints": sc.schedule}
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


def report_markdown(
    rows: Sequence[Mapping[str, Any]], controllers: Sequence[str], header: str = "", n_seeds: int = N_SEEDS
) -> str:
    table = summary_table(rows, controllers)
    n_ep = {c: sum(1 for r in rows if r["controller"] == c) for c in controllers}
    lines = [
        "# Depth-control benchmark",
        "",
        header,
        "",
        f"Suite: {len(SCHEDULES)} setpoint schedules x currents {', '.join(str(c) for c in CURRENTS)} m/s "
        f"(seeded directions) x domain randomisation off/on x {n_seeds} seeds = "
        f"{n_ep[controllers[0]]} episodes of 60 s per controller.",
        "Mean +- half-width of the 95 % confidence interval (t distribution); lower is better for every",
        "metric; the best mean per metric is in bold. NaN settling times (a step that never settles",
        "within 5 %) are left out of the mean; the count of settled episodes is given.",
        "",
        "| metric | unit | " + " | ".join(controllers) + " |",
        "|---|---|" + "---|" * len(controllers),
    ]
    for m, (unit, _) in METRICS.items():
        means = [table[c][m][0] for c in controllers]
        finite = [x for x in means if math.isfinite(x)]
        best = min(finite) if finite else math.nan
        cells = []
        for c in controllers:
            mean, half, n = table[c][m]
            txt = (
                "NaN"
                if not math.isfinite(mean)
                else f"{mean:.3g} +- {half:.2g}"
                if math.isfinite(half)
                else f"{mean:.3g}"
            )
            if m == "SettlingTime":
                txt += f" (n={n})"
            cells.append(f"**{txt}**" if math.isfinite(mean) and mean == best else txt)
        lines.append(f"| {m} | {unit} | " + " | ".join(cells) + " |")
    lines += ["", "## IAE by current speed (m s)", "", "| current [m/s] | " + " | ".join(controllers) + " |",
              "|---|" + "---|" * len(controllers)]  # fmt: skip
    for cur in CURRENTS:
        cells = []
        for c in controllers:
            mean, half, _ = mean_ci([r["IAE"] for r in rows if r["controller"] == c and r["current"] == cur])
            cells.append(f"{mean:.3g} +- {half:.2g}")
        lines.append(f"| {cur} | " + " | ".join(cells) + " |")
    term = {c: int(sum(r["Terminated"] for r in rows if r["controller"] == c)) for c in controllers}
    lines += ["", "Episodes that ended early (left the envelope): " + ", ".join(f"{c}: {n}" for c, n in term.items())]
    lines += ["", "## Metrics", ""] + [f"- **{m}** [{u}]: {d}" for m, (u, d) in METRICS.items()]
    return "\n".join(lines) + "\n"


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


def _constant(policy: Any) -> Callable[[], Any]:
    def factory() -> Any:
        return policy

    return factory


def run_benchmark(
    out: Path,
    models: Mapping[str, str | Path | Any] | None = None,
    include_baselines: bool = True,
    n_seeds: int = N_SEEDS,
    schedules: Iterable[str] | None = None,
    progress: bool = True,
    header: str = "",
    preset: str = "full",
) -> tuple[list[dict[str, Any]], str]:
    """Evaluate PID, SMC and ``models`` (name -> SB3 model path or loaded policy); write results into ``out``."""
    from baselines import PID, SMC

    policies: dict[str, Callable[[], Any]] = {}
    if include_baselines:
        policies["PID"] = PID
        policies["SMC"] = SMC
    for name, model in (models or {}).items():
        # loaded now: a bad file fails before any work
        policies[name] = _constant(model if hasattr(model, "predict") else SB3Policy(model))
    if not policies:
        raise ValueError("nothing to evaluate: no baselines and no models")
    suite = scenario_suite(n_seeds, schedules, preset)
    out.mkdir(parents=True, exist_ok=True)
    rows, traces = evaluate(policies, suite, n_seeds, progress=progress, keep_traces=lambda sc: not sc.randomised)
    controllers = list(policies)
    write_csv(rows, out / "results.csv")
    md = report_markdown(rows, controllers, header, n_seeds)
    (out / "report.md").write_text(md)
    write_plots(rows, traces, controllers, suite, out)
    return rows, md
