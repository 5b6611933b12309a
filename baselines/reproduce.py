"""Reproduce the paper's results (Figs. 5-11) with our model and the paper's controllers.

``buv-gym reproduce --out DIR`` runs the paper scenario (0 -> 2 m, then 2 -> 1 m at
30 s, no current) for PID, SMC and SMC without trim correction ("notC"), writes
PNG figures, ``metrics.json`` and ``metrics.md`` (our figures beside the paper's and
a pass/fail line for each reproduction target of docs/design.md).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines import PID, SMC
from buv_gym.evaluation import episode_metrics, run_episode, segment_metrics
from buv_gym.provenance import provenance

PAPER_SMC_SETTLING = (7.8, 6.0)  # s, for 0 -> 2 m and 2 -> 1 m
RUNS = {
    "PID": (PID, {}),
    "SMC": (SMC, {}),
    "SMC_notC": (SMC, {"trim_compensation": False}),
}
STEP_NAMES = ("0 -> 2 m", "2 -> 1 m")


@dataclass(frozen=True)
class Check:
    """One reproduction target: what, the figure we measure, the rule, and whether it holds."""

    target: str
    measured: str
    rule: str
    passed: bool


def run_paper_scenario(seed: int = 0, preset: str = "paper") -> dict[str, dict[str, Any]]:
    """Trajectories and metrics of the three runs on the paper scenario, under the physics ``preset``
    (``"paper"``: the paper's assumptions, the reproduction's default; ``"full"``: the env's default)."""
    results: dict[str, dict[str, Any]] = {}
    for name, (cls, kwargs) in RUNS.items():
        traj = run_episode(cls(), env_kwargs={"scenario": "paper", "preset": preset, **kwargs}, seed=seed)
        results[name] = {
            "trajectory": traj,
            "segments": segment_metrics(traj),
            "episode": episode_metrics(traj),
        }
    return results


def check_targets(results: Mapping[str, Mapping[str, Any]]) -> list[Check]:
    """The reproduction targets of docs/design.md, evaluated on :func:`run_paper_scenario` output."""
    pid, smc = results["PID"]["segments"], results["SMC"]["segments"]
    checks = []
    os_smc = [s["Overshoot"] for s in smc]
    checks.append(
        Check(
            "SMC: no overshoot",
            f"{os_smc[0]:.2f} %, {os_smc[1]:.2f} %",
            "< 3 % both steps",
            all(o < 3.0 for o in os_smc),
        )
    )
    for i, paper in enumerate(PAPER_SMC_SETTLING):
        ts = smc[i]["SettlingTime10"]
        checks.append(
            Check(
                f"SMC settling {STEP_NAMES[i]} (paper {paper} s)",
                f"{ts:.2f} s (10 % band)",
                f"within 20 % of {paper} s",
                abs(ts - paper) <= 0.2 * paper,
            )
        )
    first = pid[0]["FirstOvershoot"]
    checks.append(Check("PID: quite large first overshoot", f"{first:.1f} %", ">= 10 %", first >= 10.0))
    second = pid[0]["SecondPeak"]
    checks.append(
        Check(
            "PID: decreasing oscillations",
            f"peaks {first:.1f} % then {second:.1f} %",
            "second peak < first",
            second < first,
        )
    )
    ts_p = [s["SettlingTime5"] for s in pid]
    ts_s = [s["SettlingTime5"] for s in smc]
    checks.append(
        Check(
            "SMC settles sooner than PID",
            f"SMC {ts_s[0]:.1f}/{ts_s[1]:.1f} s, PID {ts_p[0]:.1f}/{ts_p[1]:.1f} s",
            "5 % band, both steps",
            all(s < p for s, p in zip(ts_s, ts_p, strict=True)),
        )
    )
    lim = smc[0]["HoldFractionAtLimits"]
    sw = smc[0]["HoldSwitchesPerSecond"]
    checks.append(
        Check(
            "SMC fins switch often between 0 and 3 Hz",
            f"{100 * lim:.0f} % of steps at a limit, {sw:.1f} switches/s",
            "> 50 % at a limit, >= 1 switch/s (hold at 2 m)",
            lim > 0.5 and sw >= 1.0,
        )
    )
    tv_s, tv_p = smc[0]["HoldTotalVariation"], pid[0]["HoldTotalVariation"]
    checks.append(
        Check(
            "SMC's frequency varies more than PID's",
            f"total variation {tv_s:.0f} vs {tv_p:.0f} Hz",
            "SMC > PID (hold at 2 m)",
            tv_s > tv_p,
        )
    )
    zr_s, zr_p = smc[0]["HoldZRipple"], pid[0]["HoldZRipple"]
    checks.append(
        Check(
            "Z ripples with the fins, more under SMC",
            f"ripple RMS {zr_s:.2f} vs {zr_p:.2f} N",
            "ripple > 1 N; SMC > PID (hold at 2 m)",
            zr_s > 1.0 and zr_p > 1.0 and zr_s > zr_p,
        )
    )
    trim = max(s["MaxAbsTrimDeg"] for s in smc)
    neutral = np.degrees(results["SMC"]["trajectory"]["neutral_angle"])
    quantised = bool(np.allclose(neutral, 2.0 * np.round(neutral / 2.0), atol=1e-6))
    checks.append(
        Check(
            "Trim of a few degrees; neutral angle in 2 deg steps",
            f"max abs trim {trim:.1f} deg, quantised: {quantised}",
            "1 < max abs trim < 15 deg, quantised",
            1.0 < trim < 15.0 and quantised,
        )
    )
    d_s = results["SMC"]["episode"]["HorizontalDrift"]
    d_n = results["SMC_notC"]["episode"]["HorizontalDrift"]
    checks.append(
        Check(
            "notC displaces the vehicle",
            f"drift {d_n:.2f} m without vs {d_s:.2f} m with correction",
            "notC drift > 1.5 x corrected",
            d_n > 1.5 * d_s,
        )
    )
    return checks


def _depth_axis(ax: Any) -> None:
    ax.invert_yaxis()
    ax.set_ylabel("depth [m] (positive down)")
    ax.grid(alpha=0.3)


def write_figures(results: Mapping[str, Mapping[str, Any]], out: Path) -> list[Path]:
    """PNG figures in the order of the paper's Figs. 5-11."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths: list[Path] = []

    def save(fig: Any, name: str) -> None:
        fig.tight_layout()
        p = out / name
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)

    for fig_no, name in ((5, "PID"), (7, "SMC")):
        tr = results[name]["trajectory"]
        fig, ax = plt.subplots(figsize=(7, 3.6))
        ax.step(tr["time"], tr["setpoint"], where="post", color="tab:green", ls="--", label="Z_set")
        ax.plot(tr["time"], tr["depth"], color="k", label="Z_real")
        _depth_axis(ax)
        ax.set_xlabel("time [s]")
        ax.set_title(f"Fig. {fig_no}: desired and real depth, {name}")
        ax.legend(loc="lower right")
        save(fig, f"fig{fig_no:02d}_{name.lower()}_depth.png")

        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
        a1.plot(tr["time"], tr["fin_frequency_left"], color="tab:orange", lw=0.8)
        a1.set_ylabel("F1 [Hz]")
        a1.set_ylim(-0.1, 3.2)
        a1.grid(alpha=0.3)
        a2.plot(tr["time"], tr["fin_force_z"], color="tab:blue", lw=0.6, label="Z (instantaneous)")
        a2.plot(tr["time"], tr["fin_force_z_mean"], color="k", lw=0.8, alpha=0.7, label="Z (cycle mean)")
        a2.set_ylabel("Z, side fins [N] (body z, down)")
        a2.set_xlabel("time [s]")
        a2.legend(loc="upper right", fontsize=8)
        a2.grid(alpha=0.3)
        a1.set_title(f"Fig. {fig_no + 1}: left side-fin frequency F1 and vertical fin force Z, {name}")
        save(fig, f"fig{fig_no + 1:02d}_{name.lower()}_f1_z.png")

    tr = results["SMC"]["trajectory"]
    m = (tr["time"] >= 32.0) & (tr["time"] <= 38.0)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    a1.step(tr["time"][m], tr["fin_frequency_left"][m], where="pre", color="tab:orange")
    a1.set_ylabel("F1 [Hz]")
    a1.grid(alpha=0.3)
    a2.plot(tr["time"][m], tr["fin_force_z"][m], "o-", color="tab:blue", ms=3, lw=0.8)
    a2.set_ylabel("Z [N]")
    a2.set_xlabel("time [s]")
    a2.grid(alpha=0.3)
    a1.set_title("Fig. 9: SMC, F1 and Z from 32 to 38 s")
    save(fig, "fig09_smc_zoom_32_38s.png")

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for name, color in (("PID", "tab:purple"), ("SMC", "tab:red")):
        tr = results[name]["trajectory"]
        a1.plot(tr["time"], np.degrees(tr["trim"]), color=color, lw=0.8, label=name)
        a2.step(tr["time"], np.degrees(tr["neutral_angle"]), where="post", color=color, lw=0.8, label=name)
    a1.set_ylabel("trim theta [deg] (bow up +)")
    a1.legend()
    a1.grid(alpha=0.3)
    a2.set_ylabel("left fin neutral angle [deg]")
    a2.set_xlabel("time [s]")
    a2.grid(alpha=0.3)
    a1.set_title("Fig. 10: trim and side-fin neutral angle (90 deg + trim, 2 deg steps)")
    save(fig, "fig10_trim_neutral_angle.png")

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.8))
    for name, color, label in (("SMC", "tab:red", "SMC, trim-corrected"), ("SMC_notC", "tab:blue", "notC")):
        tr = results[name]["trajectory"]
        a1.plot(tr["time"], tr["depth"], color=color, label=label)
        a2.plot(tr["x"], tr["depth"], color=color, label=label)
    _depth_axis(a1)
    a1.set_xlabel("time [s]")
    a1.legend()
    _depth_axis(a2)
    a2.set_xlabel("horizontal position x [m]")
    a2.set_title("vertical plane")
    a1.set_title("Fig. 11: without trim correction (notC)")
    save(fig, "fig11_notc_displacement.png")
    return paths


def _fmt(v: float, spec: str = ".2f") -> str:
    return "NaN" if not math.isfinite(v) else format(v, spec)


PRESET_TEXT = {
    "paper": "physics preset `paper` (the paper's assumptions: the commanded fin frequency and its cycle-averaged "
    "thrust act at once, thrust independent of the inflow, no hull or tail lift, no waterplane stiffness or "
    "radiation damping)",
    "full": "physics preset `full` (BUVDepth-v0's default: fin drive and thrust build-up, inflow-dependent thrust, "
    "hull and tail lift, the hull spheroid's surface hydrostatics and radiation damping, the water's acceleration "
    "through a vertical current's profile)",
}


def metrics_markdown(results: Mapping[str, Mapping[str, Any]], checks: list[Check], preset: str = "paper") -> str:
    """The metrics table (our figures beside the paper's) and the target checks."""
    lines = [
        "# Paper scenario: PID, SMC and SMC without trim correction",
        "",
        "Scenario: start floating at the surface, setpoint 2 m from t = 0, 1 m from t = 30 s; no current;",
        "paper gains (PID Kp=286, Ki=0.11, Kd=24; SMC lambda=0.021, phi=0.001, k_s=3);",
        f"{PRESET_TEXT[preset]}.",
        f"Regenerate: `buv-gym reproduce --preset {preset} --out DIR`.",
        "",
        "| controller | step | rise time [s] | settling 2/5/10 % [s] | overshoot [%] | steady-state error [mm] "
        "| IAE [m s] | fin TV [Hz] | limit switches | max abs trim [deg] | paper |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    paper = {
        ("SMC", 0): "settling 7.8 s, no overshoot",
        ("SMC", 1): "settling 6 s, no overshoot",
        ("PID", 0): "quite large first overshoot, decreasing oscillations",
        ("PID", 1): "decreasing oscillations",
        ("SMC_notC", 0): "quite large displacement (Fig. 11)",
        ("SMC_notC", 1): "",
    }
    for name in RUNS:
        for i, s in enumerate(results[name]["segments"]):
            lines.append(
                f"| {name} | {STEP_NAMES[i]} | {_fmt(s['RiseTime'])} | {_fmt(s['SettlingTime2'])} / "
                f"{_fmt(s['SettlingTime5'])} / {_fmt(s['SettlingTime10'])} | {_fmt(s['Overshoot'], '.1f')} | "
                f"{_fmt(1000 * s['SteadyStateError'], '.1f')} | {_fmt(s['IAE'])} | "
                f"{_fmt(s['TotalVariation'], '.0f')} | "
                f"{s['LimitSwitches']:.0f} | {_fmt(s['MaxAbsTrimDeg'], '.1f')} | {paper[(name, i)]} |"
            )
    lines += [
        "",
        "## Reproduction targets (docs/design.md)",
        "",
        "| target | measured | rule | holds |",
        "|---|---|---|---|",
    ]
    for c in checks:
        lines.append(f"| {c.target} | {c.measured} | {c.rule} | {'yes' if c.passed else '**no**'} |")
    lines += [
        "",
        "Settling bands are % of the step, from the first observation of the new setpoint. Fin TV is the",
        "total variation of the left fin frequency over the segment; limit switches count transitions",
        "between 0 and 3 Hz. Z ripple is the RMS of the instantaneous minus the cycle-averaged fin force.",
    ]
    return "\n".join(lines) + "\n"


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def reproduce(out: Path, seed: int = 0, preset: str = "paper") -> tuple[dict[str, Any], list[Check], list[Path]]:
    """Run, check, and write figures, metrics.json and metrics.md into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    results = run_paper_scenario(seed, preset)
    checks = check_targets(results)
    figures = write_figures(results, out)
    record = provenance()
    payload = {
        # the package and the model, not the git revision: the same model gives byte-identical files
        "provenance": {k: record[k] for k in ("env_id", "buv_gym_version", "model_digest")},
        "scenario": f"paper (2 m at t=0, 1 m at t=30 s), no current, seed {seed}",
        "preset": preset,
        "paper": {"SMC_settling_s": list(PAPER_SMC_SETTLING), "SMC_overshoot": "none"},
        "controllers": {k: {"segments": v["segments"], "episode": v["episode"]} for k, v in results.items()},
        "targets": [asdict(c) for c in checks],
    }
    (out / "metrics.json").write_text(json.dumps(_jsonable(payload), indent=2) + "\n")
    (out / "metrics.md").write_text(metrics_markdown(results, checks, preset))
    return results, checks, figures
