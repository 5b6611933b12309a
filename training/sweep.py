"""``buv-gym sweep``: a grid of algorithms x seeds trained over an Optuna study, so that workers on one
machine or many share it (each pulls the next grid point that no live worker holds)."""

from __future__ import annotations

import json
import math
import multiprocessing
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from buv_gym.errors import interrupted_worker, join_workers
from training.storage import DEFAULT_STORAGE_TIMEOUT, quiet_interrupts, storage_for

STALE_AFTER = 1800.0  # s: a sweep point's run directory unwritten this long is a dead worker's


def last_write(run_dir: Path) -> float:
    """The latest modification time of anything in ``run_dir`` (s since the epoch)."""
    times = [p.stat().st_mtime for p in run_dir.rglob("*") if p.is_file()]
    return max(times, default=run_dir.stat().st_mtime)


def sweep_worker(
    storage_url: str | None, journal: str, study_name: str, grid: dict[str, list[Any]], timesteps: int,
    out: str, hyperparams: str | None, heartbeat: int, grace: int, progress: bool,
    timeout: float = DEFAULT_STORAGE_TIMEOUT,
) -> None:  # fmt: skip
    """One sweep worker: train the grid's next (algo, seed) point, each in its own run directory."""
    import optuna
    import torch
    from optuna.trial import TrialState

    from training.config import resolve_config
    from training.rundir import clear_generated
    from training.train import train

    torch.set_num_threads(1)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    quiet_interrupts()
    storage = storage_for(storage_url, Path(journal), heartbeat, grace, timeout)
    study = optuna.create_study(
        study_name=study_name, storage=storage, direction="minimize", load_if_exists=True,
        sampler=optuna.samplers.GridSampler(grid, seed=0),  # one sampler seed for every worker
    )  # fmt: skip

    def objective(trial: Any) -> float:
        algo = trial.suggest_categorical("algo", grid["algo"])
        seed = trial.suggest_categorical("seed", grid["seed"])
        cfg = resolve_config(algo, int(seed), timesteps, hyperparams, {})
        run_dir = Path(out) / f"{algo}_seed{seed}"
        trial.set_user_attr("run_dir", str(run_dir))
        # When every point has started, Optuna's GridSampler hands out the points still running, so that
        # a dead worker's point is not lost. A point another worker is training now (its run directory
        # written within STALE_AFTER s) is left to it: training it twice in one directory would clobber
        # the run. A stale one (its worker killed) starts over, its directory cleared.
        if any(t.state == TrialState.COMPLETE and t.params == trial.params for t in study.get_trials(deepcopy=False)):
            # handed out again once the whole grid has finished (a race with another worker): never retrain
            raise optuna.TrialPruned(f"{algo} seed {seed} is trained already")
        others = [
            t for t in study.get_trials(deepcopy=False)
            if t.number != trial.number and t.params == trial.params and t.state == TrialState.RUNNING
        ]  # fmt: skip
        if others and run_dir.is_dir():
            if time.time() - last_write(run_dir) < STALE_AFTER:
                trial.set_user_attr("duplicate_of", others[0].number)
                raise optuna.TrialPruned(f"{algo} seed {seed} is being trained by trial {others[0].number}")
            clear_generated(run_dir)
        # the point's run, recorded as the train command that gives it (its own command.txt and args.json)
        argv = ["train", "--algo", algo, "--seed", str(seed), "--out", str(run_dir), "--no-progress"]
        if hyperparams is not None:
            argv[1:1] = ["--hyperparams", str(hyperparams)]
        if timesteps is not None:
            argv[1:1] = ["--timesteps", str(timesteps)]
        # an interrupted point (its trial failed, queued again by requeue_failed) goes on from its
        # checkpoint when that was made with this very configuration; otherwise it trains from the start
        resume = resumable(run_dir, cfg)
        if resume:
            argv = ["train", "--resume", str(run_dir), "--no-progress"]
        summary = train(cfg, run_dir, argv=argv, progress_bar=False, resume=resume)
        best = json.loads((run_dir / "best" / "best.json").read_text())["objective"] if (
            run_dir / "best" / "best.json").is_file() else math.inf  # fmt: skip
        if progress:
            print(f"{algo} seed {seed}: {summary['num_timesteps']} steps, best objective {best:.4g}", flush=True)
        return float(best)

    # queued points first, one at a time: the GridSampler stops a worker's loop once no grid point is
    # unvisited, and a failed point counts as visited, so a plain loop would leave all but one of them
    while any(t.state == TrialState.WAITING for t in study.get_trials(deepcopy=False)):
        study.optimize(objective, n_trials=1, gc_after_trial=False)
    grid_sampler: Any = study.sampler
    if not grid_sampler.is_exhausted(study):  # every point finished: nothing to hand out
        study.optimize(objective, n_trials=None, gc_after_trial=False)


def resumable(run_dir: Path, cfg: Any) -> bool:
    """Whether ``run_dir`` holds a checkpoint short of ``cfg``'s total, made by a run of exactly ``cfg``."""
    from training.config import ConfigError, load_run_config
    from training.rundir import checkpoint_steps

    done = checkpoint_steps(run_dir)
    if done is None or done < 0 or done >= cfg.total_timesteps:
        return False
    try:
        return bool(load_run_config(run_dir) == cfg)
    except ConfigError:
        return False


def requeue_failed(study: Any) -> list[dict[str, Any]]:
    """Queue again the grid points whose trials all failed (a run interrupted by Ctrl-C or SIGTERM, or one
    that crashed) and that no trial holds now (running or waiting): Optuna's GridSampler counts a failed
    point as visited, so without this a resumed sweep would never train it. Returns the points queued."""
    from optuna.trial import TrialState

    def point(t: Any) -> tuple[Any, Any]:
        params = t.params or t.system_attrs.get("fixed_params", {})
        return params.get("algo"), params.get("seed")

    trials = study.get_trials(deepcopy=False)
    held = {point(t) for t in trials if t.state in (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING)}
    failed = {point(t) for t in trials if t.state == TrialState.FAIL} - held
    queued = [{"algo": a, "seed": sd} for a, sd in sorted(failed, key=str) if a is not None]
    for params in queued:
        study.enqueue_trial(params)
    return queued


def sweep(
    algos: Sequence[str], seeds: Sequence[int], timesteps: int, out: Path, storage_url: str | None = None,
    study_name: str = "sweep", n_jobs: int = 1, hyperparams: str | None = None, heartbeat: int = 10,
    grace: int = 30, progress: bool = True, storage_timeout: float = DEFAULT_STORAGE_TIMEOUT,
) -> list[dict[str, Any]]:  # fmt: skip
    """A grid of algorithm x seed over the study's storage: every point one training run in ``out``.
    Workers started anywhere with the same storage and study share the grid; each point runs once."""
    import optuna
    from optuna.trial import TrialState

    grid: dict[str, list[Any]] = {"algo": list(algos), "seed": [int(s) for s in seeds]}
    journal = out / f"{study_name}.journal"
    args: tuple[Any, ...] = (
        storage_url, str(journal), study_name, grid, timesteps, str(out), hyperparams, heartbeat, grace, progress,
        storage_timeout,
    )  # fmt: skip
    if storage_url is not None:  # a bad database fails here, before any folder or worker
        storage_for(storage_url, journal, heartbeat, grace, storage_timeout)
    out.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    resumed = optuna.create_study(
        study_name=study_name, storage=storage_for(storage_url, journal, heartbeat, grace, storage_timeout),
        direction="minimize", load_if_exists=True, sampler=optuna.samplers.GridSampler(grid, seed=0),
    )  # fmt: skip
    for params in requeue_failed(resumed):
        if progress:
            print(f"{params['algo']} seed {params['seed']}: interrupted or failed before, queued again", flush=True)
    if n_jobs <= 1:
        sweep_worker(*args)
    else:
        ctx = multiprocessing.get_context("spawn")
        procs = [ctx.Process(target=interrupted_worker, args=(sweep_worker, *args)) for _ in range(n_jobs)]
        for p in procs:
            p.start()
        join_workers(procs)  # interrupted: each worker checkpoints its run and stops
    study = optuna.load_study(
        study_name=study_name, storage=storage_for(storage_url, journal, heartbeat, grace, storage_timeout)
    )
    rows = [{"algo": t.params.get("algo"), "seed": t.params.get("seed"), "state": t.state.name.lower(),
             "best_objective": t.value, "run_dir": t.user_attrs.get("run_dir")}
            for t in study.get_trials(deepcopy=False)]  # fmt: skip
    done = [r for r in rows if r["state"] == TrialState.COMPLETE.name.lower()]
    (out / "sweep.json").write_text(json.dumps({"grid": grid, "timesteps": timesteps, "runs": rows}, indent=2) + "\n")
    return done


def sweep_models(folder: Path) -> dict[str, list[str]]:
    """The best models of a sweep folder grouped by algorithm: {"PPO": [seed paths...], ...}."""
    out: dict[str, list[str]] = {}
    for d in sorted(folder.glob("*_seed*")):
        model = d / "best" / "best_model.zip"
        if model.is_file():
            out.setdefault(d.name.split("_seed")[0].upper(), []).append(str(model))
    return out
