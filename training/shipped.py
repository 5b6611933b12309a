"""The shipped learned policies: ``training/pretrained/ALGO/seedS/`` per training seed, and the index.

Each seed folder holds one sweep run's best model (``best_model.zip`` with its VecNormalize statistics
``best_model_vecnormalize.pkl``), chosen during training on the selection suite, and the run's record:
``config.yaml`` (the whole configuration the run was built from), ``command.txt`` (the command that
trained it, to rerun at the commit of ``git_rev.txt``), ``summary.json`` (steps, wall time),
``best.json`` (the selected step and objective) and ``evaluations.npz`` (the learning curve).
``index.json`` names, per algorithm, the seeds and the best seed (lowest selection objective:
selected on the training side, never on the test suite).

``buv-gym benchmark`` runs every seed of each algorithm by default, as one controller with a run per
seed (``--best-seed``: each algorithm's best seed only). ``python scripts/ship_pretrained.py SWEEP_DIR...`` fills the
folder from ``buv-gym sweep`` folders.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"
INDEX = PRETRAINED_DIR / "index.json"
NAMES = {"ppo": "PPO", "sac": "SAC", "td3": "TD3", "ppo_lstm": "RecurrentPPO"}
RUN_FILES = ("config.yaml", "command.txt", "git_rev.txt", "summary.json", "args.json")


class ShippedError(ValueError):
    """A missing or inconsistent shipped-policy folder; the message names the file."""


def read_index(path: Path = INDEX) -> dict[str, Any]:
    """The index of the shipped policies: {algo: {"best_seed", "seeds": {seed: record}}}."""
    if not path.is_file():
        raise ShippedError(f"the index of the shipped policies is missing: {path}")
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ShippedError(f"{path} is not a JSON index of shipped policies: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("algos"), dict):
        raise ShippedError(f"{path} is not an index of shipped policies (no 'algos' mapping)")
    return data


def model_path(algo: str, seed: int, root: Path = PRETRAINED_DIR) -> Path:
    return root / algo / f"seed{seed}" / "best_model.zip"


def best_models(root: Path = PRETRAINED_DIR) -> dict[str, list[str]]:
    """{"PPO (pretrained)": [path of the best seed's model], ...}, in the index's order; files checked."""
    out: dict[str, list[str]] = {}
    for algo, rec in read_index(root / "index.json")["algos"].items():
        p = model_path(algo, int(rec["best_seed"]), root)
        if not p.is_file():
            raise ShippedError(f"the shipped {NAMES.get(algo, algo)} policy is missing: {p}")
        out[f"{NAMES.get(algo, algo)} (pretrained)"] = [str(p)]
    return out


def seed_models(root: Path = PRETRAINED_DIR) -> dict[str, list[str]]:
    """{"PPO (5 seeds)": [every seed's model], ...}: each algorithm as one controller, a run per seed."""
    out: dict[str, list[str]] = {}
    for algo, rec in read_index(root / "index.json")["algos"].items():
        paths = [model_path(algo, int(s), root) for s in rec["seeds"]]
        missing = [p for p in paths if not p.is_file()]
        if missing:
            raise ShippedError(f"a shipped {NAMES.get(algo, algo)} policy is missing: {missing[0]}")
        out[f"{NAMES.get(algo, algo)} ({len(paths)} seeds)"] = [str(p) for p in paths]
    return out


def ship(sweep_dirs: list[Path], algos: list[str] | None = None, root: Path = PRETRAINED_DIR) -> dict[str, Any]:
    """Copy the best model and record of every finished ``ALGO_seedS`` run of the sweep folders into
    ``root/ALGO/seedS`` and update the index (an algorithm's entry is replaced whole)."""
    runs: dict[str, list[tuple[int, Path]]] = {}
    for sweep_dir in sweep_dirs:
        for d in sorted(sweep_dir.glob("*_seed*")):
            algo, _, seed_text = d.name.rpartition("_seed")
            if not seed_text.isdigit() or (algos and algo not in algos):
                continue
            if (d / "best" / "best_model.zip").is_file() and (d / "summary.json").is_file():
                if any(s == int(seed_text) for s, _ in runs.get(algo, [])):
                    raise ShippedError(f"{d}: {algo} seed {seed_text} is in two sweep folders")
                runs.setdefault(algo, []).append((int(seed_text), d))
    if not runs:
        raise ShippedError(f"{', '.join(map(str, sweep_dirs))}: no finished ALGO_seedS run (best/best_model.zip "
                           "and summary.json)")  # fmt: skip
    index = read_index(root / "index.json") if (root / "index.json").is_file() else {"algos": {}}
    for algo, items in runs.items():
        target = root / algo
        if target.exists():
            shutil.rmtree(target)
        seeds: dict[str, Any] = {}
        for seed, d in sorted(items):
            dst = target / f"seed{seed}"
            dst.mkdir(parents=True)
            for name in ("best_model.zip", "best_model_vecnormalize.pkl", "best.json"):
                if (d / "best" / name).is_file():
                    shutil.copy2(d / "best" / name, dst / name)
            for name in RUN_FILES:
                if (d / name).is_file():
                    shutil.copy2(d / name, dst / name)
            cmd = (dst / "command.txt").read_text().strip() if (dst / "command.txt").is_file() else ""
            if cmd in ("", "buv-gym"):  # a sweep point recorded before sweeps wrote their points' commands
                (dst / "command.txt").write_text(
                    f"buv-gym train --algo {algo} --seed {seed} --out {d} --no-progress"
                    f"   # a point of: buv-gym sweep --out {sweep_dir_of(d)}\n"
                )
            shutil.copy2(d / "eval" / "evaluations.npz", dst / "evaluations.npz")
            best = json.loads((d / "best" / "best.json").read_text())
            summary = json.loads((d / "summary.json").read_text())
            seeds[str(seed)] = {
                "objective": best["objective"],
                "selected_at_step": best["num_timesteps"],
                "num_timesteps": summary["num_timesteps"],
                "wall_time_s": summary["wall_time_s"],
            }
        best_seed = min(seeds, key=lambda s: seeds[s]["objective"])
        index["algos"][algo] = {
            "name": NAMES.get(algo, algo),
            "best_seed": int(best_seed),
            "seeds": [int(s) for s in seeds],
            "runs": seeds,
            "selection": "the lowest objective on the selection suite (training side)",
        }
    tmp = root / "index.json.tmp"
    tmp.write_text(json.dumps(index, indent=2) + "\n")
    tmp.replace(root / "index.json")
    (root / "README.md").write_text(readme(index, root))
    return index


def sweep_dir_of(run_dir: Path) -> Path:
    return run_dir.parent


def readme(index: dict[str, Any], root: Path = PRETRAINED_DIR) -> str:
    """The folder's README: what each algorithm's seeds are, how they were trained, their figures."""
    lines = [
        "# Shipped learned depth controllers",
        "",
        "Written by `python scripts/ship_pretrained.py` from `buv-gym sweep` folders (training/shipped.py).",
        "Each `ALGO/seedS/` holds one training run's best model, `best_model.zip` with its VecNormalize",
        "statistics `best_model_vecnormalize.pkl`: the evaluation with the lowest tuning objective on the",
        'selection suite (fixed held-out episodes of the training distribution; docs/design.md, "Training',
        "with equal care\"), and the run's record: `config.yaml` (everything it was built from),",
        "`command.txt`, `git_rev.txt`, `summary.json`, `best.json` and `evaluations.npz` (the learning",
        "curve: objective and wall time at each evaluation). `index.json` names each algorithm's best seed,",
        "the one `buv-gym benchmark --best-seed` runs; by default the benchmark runs every seed.",
        "",
        "To run one by hand, load it with `training.benchmark.SB3Policy(path)`: it normalises the observation",
        "with the VecNormalize statistics, after low-passing its velocity entries for a run with",
        "`velocity_lowpass` and appending the setpoint's rate over the last control period for a run with",
        "`setpoint_rate` (the shipped PPO has both), and stacks the last ones for a run with",
        "`frame_stack` (both remember the episode: call its `reset()` before a new one); it holds",
        "`env_overrides`, the env's policy-interface arguments of its training",
        "(`buv_gym.envs.config.POLICY_INTERFACE`; for these policies `integral_band` = 0.3 m).",
        '`gym.make("BUVDepth-v0")` is their training task and has them already; over a case\'s own arguments,',
        'make the env as `gym.make("BUVDepth-v0", task=None, **case, **policy.env_overrides)`',
        "(`buv_gym.evaluation.run_episodes` does this): without the band the error integral winds up on every",
        "large step, an input the policy never saw in training.",
        "",
        "| algorithm | seed | objective at selection (lower is better) | selected at step | steps trained | "
        "wall time, s | command |",
        "|---|---|---|---|---|---|---|",
    ]
    for algo, rec in index["algos"].items():
        for seed in rec["seeds"]:
            r = rec["runs"][str(seed)]
            cmd_path = root / algo / f"seed{seed}" / "command.txt"
            cmd = cmd_path.read_text().strip().splitlines()[0] if cmd_path.is_file() else ""
            best = " (best)" if seed == rec["best_seed"] else ""
            lines.append(f"| {rec['name']} | {seed}{best} | {r['objective']:.4g} | {r['selected_at_step']:,} | "
                         f"{r['num_timesteps']:,} | {r['wall_time_s']:.0f} | `{cmd}` |")  # fmt: skip
    total = sum(r["wall_time_s"] for rec in index["algos"].values() for r in rec["runs"].values())
    lines += [
        "",
        f"Training wall time of all {sum(len(rec['seeds']) for rec in index['algos'].values())} runs: "
        f"{total:.0f} s of worker time (two workers side by side on 2 cores, one torch thread each).",
        "A sweep point's command is `buv-gym sweep`'s: the run is `buv-gym train --algo ALGO --seed S` with",
        "the shipped hyperparameter file (`training/hyperparams/ALGO.yml`), 20 evaluations of 4 seeds per",
        "case. Its `config.yaml` is the exact configuration (everything resolved): `git_rev.txt` is the",
        "commit the run started from, and the working tree may have held hyperparameter files adopted",
        "from a tuning study and committed just after (`scripts/adopt_hyperparams.py`).",
        "",
    ]
    return "\n".join(lines)
