"""Rank an RL tuning study's best trials again over training seeds (``scripts/rerank_trials.py``).

A trial of ``buv-gym tune --controller ALGO`` is one training run on one seed, and an RL run's outcome
depends on its seed about as much as on its hyperparameters (docs/ablation_ppo_seeds.md: one setting's
five PPO seeds score 65 to 340 on the selection suite at 750 k steps), so the study's best trial is in
part its luckiest seed. :func:`rerank` trains each of the study's best complete trials again on further
seeds (the same seeds for every trial, so that the comparison is paired), with the study's budget (its
steps and evaluations per trial, read from its ``best.json``) and the selection suite only, and ranks
the trials by the mean of their best objectives over all their seeds (the study's own run included).
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from training.storage import journal_storage
from training.tune import RECIPE_SINCE, differences, study_recipe, trial_hyperparams


class RerankError(ValueError):
    """A study folder or a request that cannot be re-ranked; the message is one line naming it."""


def _journal(study_dir: Path) -> Path:
    found = sorted(study_dir.glob("*.journal"))
    if len(found) != 1:
        raise RerankError(f"{study_dir}: expected one *.journal file, found {len(found)}")
    return found[0]


def study_budget(study_dir: Path, algo: str | None = None) -> tuple[int, int, int]:
    """(steps, evaluations, episodes per case) of the study's trials, from its best.json; with ``algo``,
    the study must have tuned that algorithm."""
    path = study_dir / "best.json"
    if not path.is_file():
        raise RerankError(f"{path} is missing (written by buv-gym tune)")
    best = json.loads(path.read_text())
    if algo is not None and best.get("controller") != algo:
        raise RerankError(f"{path}: the study tuned {best.get('controller')!r}, not {algo!r}")
    budget = best.get("budget", "")
    words = budget.replace(",", " ").replace(";", " ").split()
    try:
        steps = int(words[words.index("steps") - 1])
        evaluations = int(words[words.index("evaluations") - 1])
        seeds = int(words[words.index("seed(s)") - 1])
    except (ValueError, IndexError):
        raise RerankError(f"{path}: cannot read the trials' budget from {budget!r}") from None
    return steps, evaluations, seeds


def _study(study_dir: Path) -> Any:
    import optuna

    storage = journal_storage(_journal(study_dir))
    names = optuna.get_all_study_names(storage)
    if len(names) != 1:
        raise RerankError(f"{study_dir}: expected one study in the journal, found {names}")
    return optuna.load_study(study_name=names[0], storage=storage)


def top_trials(study_dir: Path, top: int, recipe: dict[str, Any] | None = None) -> list[Any]:
    """The ``top`` complete trials of the study in ``study_dir``, best first. With ``recipe``
    (:func:`training.tune.study_recipe`), the study's recorded recipe must match it but for the budget
    of steps, which a re-ranking may change."""
    from optuna.trial import TrialState

    study = _study(study_dir)
    stored = study.user_attrs.get("recipe")
    if recipe is not None and stored is not None:
        diffs = differences({**RECIPE_SINCE, **stored, "timesteps": None}, {**recipe, "timesteps": None})
        if diffs:
            raise RerankError(f"{study_dir}: the study ran with another recipe: {'; '.join(diffs[:3])}; give the "
                              "--hyperparams file it was run with")  # fmt: skip
    complete = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    if not complete:
        raise RerankError(f"{study_dir}: the study has no complete trial")
    return sorted(complete, key=lambda t: math.inf if t.value is None else t.value)[:top]


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """One (trial, seed) run; its result is read back if the run finished before."""
    run_dir = Path(job["run_dir"])
    done = run_dir / "best" / "best.json"
    if not done.is_file() or not (run_dir / "summary.json").is_file():
        from training.train import train
        from training.tune import trial_config

        cfg = trial_config(job["algo"], job["hp"], job["seed"], job["steps"], job["evaluations"], job["base"],
                           job["episodes"], f"trial {job['trial']} seed {job['seed']}")  # fmt: skip
        if run_dir.exists():  # an interrupted run: trained again from its start
            import shutil

            shutil.rmtree(run_dir)
        train(cfg, run_dir, progress_bar=False)
    summary = json.loads((run_dir / "summary.json").read_text())
    if summary.get("requested_timesteps") != job["steps"]:  # a finished run of another request in this folder
        raise RerankError(f"{run_dir} was trained for {summary.get('requested_timesteps')} steps, not {job['steps']}: "
                          "give another output folder")  # fmt: skip
    best = json.loads(done.read_text())
    return {"trial": job["trial"], "seed": job["seed"], "objective": float(best["objective"]),
            "wall_time_s": float(summary["wall_time_s"]), "run": str(run_dir)}  # fmt: skip


def rerank(
    study_dir: Path, algo: str, top: int, seeds: Sequence[int], out: Path, hyperparams: str | None = None,
    n_jobs: int = 1, command: str = "", log: Any = print, timesteps: int | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Train the study's ``top`` best complete trials on every seed of ``seeds`` and rank them by the mean
    objective over their seeds (the study's own run included). Writes ``out/rerank.json`` (every run's
    objective, wall time and seed), ``out/rerank.md`` (the table) and ``out/hyperparams.yml`` (the winner,
    as ``buv-gym train --hyperparams`` and ``scripts/adopt_hyperparams.py`` take it); runs go to
    ``out/runs``, and a run already finished there is read, not trained again (an interrupted rerank
    resumes). ``n_jobs`` runs side by side, one torch thread each. ``timesteps`` trains the new runs longer
    (or shorter) than the study's trials, with as many evaluations per run as a trial had (a study whose
    short trials rank hyperparameters poorly for the shipped run's length is re-ranked at that length);
    the study's own run then keeps its shorter length and is left out of the mean. Returns the record of
    rerank.json."""
    if top < 1 or n_jobs < 1:
        raise RerankError(f"top and n_jobs must be at least 1, got {top} and {n_jobs}")
    if not seeds or len(set(seeds)) != len(seeds):
        raise RerankError(f"seeds must be distinct and at least one, got {list(seeds)}")
    steps, evaluations, episodes = study_budget(study_dir, algo)
    if timesteps is not None and timesteps < 1:
        raise RerankError(f"timesteps must be at least 1, got {timesteps}")
    own_counts = timesteps is None or timesteps == steps  # the study's run is comparable with the new ones
    steps = steps if timesteps is None else timesteps
    trials = top_trials(study_dir, top, study_recipe(algo, episodes, timesteps=steps, evaluations=evaluations,
                                                     hyperparams=hyperparams))  # fmt: skip
    for t in trials:
        if t.user_attrs.get("seed") in seeds:
            raise RerankError(f"seed {t.user_attrs['seed']} is trial {t.number}'s own; give others")
    jobs = [{"algo": algo, "hp": trial_hyperparams(t), "seed": s, "steps": steps, "evaluations": evaluations,
             "episodes": episodes, "base": hyperparams, "trial": t.number,
             "run_dir": str(out / "runs" / f"trial{t.number:04d}_seed{s}")}
            for t in trials for s in seeds]  # fmt: skip
    t0 = time.perf_counter()
    log(f"{len(trials)} trials x {len(seeds)} seeds, {steps} steps each, {n_jobs} worker(s)")
    results = []

    def done(r: dict[str, Any]) -> None:
        log(f"trial {r['trial']} seed {r['seed']}: {r['objective']:.4g} ({r['wall_time_s']:.0f} s)")
        results.append(r)

    if n_jobs == 1:
        for job in jobs:
            done(run_job(job))
    else:
        os.environ.setdefault("OMP_NUM_THREADS", "1")
        with ProcessPoolExecutor(max_workers=n_jobs, initializer=_one_thread) as pool:
            for r in pool.map(run_job, jobs):
                done(r)
    rows = []
    for t in trials:
        own = {"trial": t.number, "seed": t.user_attrs.get("seed"), "objective": float(t.value), "study": True}
        runs = [own] + [r for r in results if r["trial"] == t.number]
        vals = [r["objective"] for r in (runs if own_counts else runs[1:])]
        hp = trial_hyperparams(t)
        rows.append({"trial": t.number, "study_value": float(t.value), "runs": runs,
                     "mean": sum(vals) / len(vals), "worst": max(vals), "hyperparams": hp})  # fmt: skip
    rows.sort(key=lambda r: r["mean"])
    wall = round(time.perf_counter() - t0, 1)
    record = {
        "command": command,
        "study": str(study_dir),
        "budget": {"steps": steps, "evaluations": evaluations, "episodes_per_case": episodes},
        "study_run_counted": own_counts,
        "seeds": list(seeds),
        "wall_time_s": wall,
        "ranking": rows,
    }
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "rerank.json.tmp"
    tmp.write_text(json.dumps(record, indent=2) + "\n")
    tmp.replace(out / "rerank.json")
    (out / "rerank.md").write_text("\n".join(table(record)) + "\n")
    from training.tune import write_best_hyperparams

    best = rows[0]
    header = (
        f"# {algo} for BUVDepth-v0: trial {best['trial']} of the study in {study_dir}, the best of its {len(trials)} "
        f"best trials\n# by the mean objective over {len(best['runs']) - (not own_counts)} training seeds "
        f"({best['mean']:.4g}; the "
        f"study's own run {best['study_value']:.4g}{'' if own_counts else ', shorter, not counted'}; {steps} steps, "
        f"{evaluations} evaluations a run),\n"
        f"# written by: {command or 'training.rerank.rerank'}\n"
    )
    write_best_hyperparams(algo, best["hyperparams"], hyperparams, out / "hyperparams.yml", {}, header)
    return record


def _one_thread() -> None:
    import torch

    torch.set_num_threads(1)


def table(record: dict[str, Any]) -> list[str]:
    """The markdown lines of a rerank record: one row per trial, best mean first."""
    b, seeds = record["budget"], record["seeds"]
    lines = [
        f"Written by `{record['command']}` ({record['wall_time_s']:.0f} s; {b['steps']} steps, {b['evaluations']} "
        "evaluations per run; objective on the selection suite, lower is better).",
        "",
        f"| rank | trial | the study's run (its seed{'' if record['study_run_counted'] else '; not in the mean'}) | "
        + " | ".join(f"seed {s}" for s in seeds)
        + " | mean | worst |",
        "|---|---|---|" + "---|" * len(seeds) + "---|---|",
    ]
    for k, r in enumerate(record["ranking"], 1):
        by_seed = {x["seed"]: x["objective"] for x in r["runs"][1:]}
        cells = " | ".join(f"{by_seed[s]:.1f}" for s in seeds)
        lines.append(f"| {k} | {r['trial']} | {r['study_value']:.1f} ({r['runs'][0]['seed']}) | {cells} | "
                     f"{r['mean']:.1f} | {r['worst']:.1f} |")  # fmt: skip
    return lines
