"""``buv-gym tune``: tune the gains of PID and SMC with Optuna on the train suite.

Each trial evaluates one controller through the one benchmark path (``training.benchmark.evaluate``
on the seeded train suite, ``seeds`` episodes per case) and scores it with :data:`OBJECTIVE`,
lower is better. The paper's gains are enqueued as the first trial of a new study. Trials are
reproducible from their parameters (the suite is seeded, the controllers deterministic); the order
of suggestions in a parallel study is not.

Storage: by default a journal file (Optuna's ``JournalFileBackend``, safe for several processes on
one host; Optuna advises against SQLite for parallel workers), or any SQLAlchemy URL
(``postgresql+psycopg2://...``) for workers on many machines. N workers started anywhere with the
same ``--storage URL --study NAME`` share the study, each pulling the next trial, until ``--trials``
trials are complete. With a database URL, workers send heartbeats: a trial whose worker died is
marked failed after the grace period and re-queued (``RetryHeartbeatStaleTrialCallback``), so it is
not lost; the journal file has no heartbeats (a killed worker's trial stays "running").
"""

from __future__ import annotations

import contextlib
import json
import math
import multiprocessing
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from buv_gym.errors import interrupted_worker, join_workers
from buv_gym.provenance import provenance
from training.names import ALGOS  # ppo, sac, td3, ppo_lstm
from training.objective import OBJECTIVE, OBJECTIVE_TEXT, score  # noqa: F401  (re-exported)
from training.storage import (  # noqa: F401  (re-exported)
    DEFAULT_STORAGE_TIMEOUT,
    StorageError,
    check_storage_url,
    mask_url,
    quiet_interrupts,
    storage_for,
)
from training.sweep import STALE_AFTER, last_write, sweep, sweep_models, sweep_worker  # noqa: F401  (re-exported)

CONTROLLERS = ("pid", "smc")
NET_ARCH = {"small": [64, 64], "medium": [128, 128], "large": [256, 256]}
PAPER = {
    "pid": {"kp": 286.0, "ki": 0.11, "kd": 24.0, "anti_windup": "none", "derivative_filter": 0.0},
    "smc": {"lam": 0.021, "phi": 0.001, "k_s": 3.0},
}


def suggest(trial: Any, controller: str) -> dict[str, Any]:
    """The search space (documented in the README): log-uniform gains, PID's anti-windup and filter."""
    if controller == "pid":
        p: dict[str, Any] = {
            "kp": trial.suggest_float("kp", 10.0, 1000.0, log=True),
            "ki": trial.suggest_float("ki", 1e-3, 1.0, log=True),
            "kd": trial.suggest_float("kd", 1.0, 300.0, log=True),
            "anti_windup": trial.suggest_categorical("anti_windup", ["none", "conditional", "back_calculation"]),
            "derivative_filter": trial.suggest_float("derivative_filter", 0.0, 0.5),
        }
        if p["anti_windup"] == "back_calculation":
            p["kb"] = trial.suggest_float("kb", 0.1, 2.0)
        return p
    return {
        "lam": trial.suggest_float("lam", 0.003, 0.3, log=True),
        "phi": trial.suggest_float("phi", 1e-4, 1.0, log=True),
        "k_s": trial.suggest_float("k_s", 1.0, 10.0),
    }


def suggest_rl(trial: Any, algo: str) -> dict[str, Any]:
    """rl-zoo3-style spaces (sampled in convenient units, logged as SB3 kwargs in the trial's user attrs)."""
    gamma = 1.0 - trial.suggest_float("one_minus_gamma", 1e-3, 0.05, log=True)
    arch = NET_ARCH[trial.suggest_categorical("net_arch", list(NET_ARCH))]
    hp: dict[str, Any] = {"gamma": gamma, "learning_rate": trial.suggest_float("learning_rate", 1e-5, 2e-3, log=True)}
    if algo in ("ppo", "ppo_lstm"):
        hp.update(
            n_steps=trial.suggest_categorical("n_steps", [64, 128, 256, 512]),
            batch_size=trial.suggest_categorical("batch_size", [256, 512, 1024]),
            n_epochs=trial.suggest_categorical("n_epochs", [3, 5, 10]),
            gae_lambda=trial.suggest_float("gae_lambda", 0.9, 0.99),
            clip_range=trial.suggest_float("clip_range", 0.1, 0.3),
            ent_coef=trial.suggest_float("ent_coef", 1e-8, 1e-2, log=True),
            policy_kwargs={"net_arch": arch, "activation_fn": "tanh", "log_std_init": 0.0},
        )
        if algo == "ppo_lstm":
            hp["policy_kwargs"]["lstm_hidden_size"] = trial.suggest_categorical("lstm_hidden_size", [32, 64, 128])
    else:
        hp.update(
            batch_size=trial.suggest_categorical("batch_size", [128, 256, 512]),
            tau=trial.suggest_float("tau", 0.002, 0.05, log=True),
            policy_kwargs={"net_arch": arch},
        )
    for k, v in hp.items():
        trial.set_user_attr(f"hp_{k}", v)
    return hp


# the SB3 keyword arguments suggest_rl sets: a trial's own, not the study's recipe
SUGGESTED = {
    "ppo": ("gamma", "learning_rate", "n_steps", "batch_size", "n_epochs", "gae_lambda", "clip_range", "ent_coef",
            "policy_kwargs"),
    "sac": ("gamma", "learning_rate", "batch_size", "tau", "policy_kwargs"),
    "td3": ("gamma", "learning_rate", "batch_size", "tau", "policy_kwargs"),
}  # fmt: skip
SUGGESTED["ppo_lstm"] = SUGGESTED["ppo"]


# recipe keys added after studies were recorded, with the value every study before them had
RECIPE_SINCE = {"setpoint_rate": False, "velocity_lowpass": 0.0}


class RecipeError(ValueError):
    """A study resumed with settings other than those its trials were run with."""


def study_recipe(
    controller: str, seeds: int, suite_name: str = "selection", schedules: Sequence[str] | None = None,
    timesteps: int = 0, evaluations: int = 0, hyperparams: str | None = None,
) -> dict[str, Any]:  # fmt: skip
    """What a study's objective depends on besides the sampled parameters, so that every trial of a study
    answers the same question: for PID and SMC the suite, its seeds and schedules; for an RL algorithm
    the training budget, the evaluations and the base file's settings that no trial samples (the task's
    env_kwargs, the vector env, the normalisation, the fixed SB3 keywords). JSON-plain, as stored."""
    if controller in ALGOS:
        cfg = trial_config(controller, {}, 0, timesteps, evaluations, hyperparams, seeds)
        recipe: dict[str, Any] = {
            "timesteps": timesteps, "evaluations": evaluations, "eval_seeds": seeds, "n_envs": cfg.n_envs,
            "vec_env": cfg.vec_env, "normalize": cfg.normalize, "frame_stack": cfg.frame_stack,
            "setpoint_rate": cfg.setpoint_rate, "velocity_lowpass": cfg.velocity_lowpass, "env_kwargs": cfg.env_kwargs,
            "fixed_hyperparams": {k: v for k, v in cfg.hyperparams.items() if k not in SUGGESTED[controller]},
        }  # fmt: skip
    else:
        recipe = {"suite": suite_name, "seeds": seeds, "schedules": sorted(schedules) if schedules else None}
    return json.loads(json.dumps(recipe, default=str))


def differences(stored: Any, now: Any, path: str = "") -> list[str]:
    if isinstance(stored, dict) and isinstance(now, dict):
        return [d for k in sorted(set(stored) | set(now), key=str)
                for d in differences(stored.get(k, "(absent)"), now.get(k, "(absent)"), f"{path}{k}.")]  # fmt: skip
    return [] if stored == now else [f"{path.rstrip('.')}: {stored!r} in the study, {now!r} now"]


def check_recipe(study: Any, recipe: dict[str, Any], where: str) -> str | None:
    """Record ``recipe`` in a new study; in a resumed one, raise RecipeError naming what differs from the
    recipe it was started with. A study from before recipes were recorded takes this one, and the
    returned note says that its earlier trials could not be checked."""
    stored = study.user_attrs.get("recipe")
    if stored is None:
        study.set_user_attr("recipe", recipe)
        if study.get_trials(deepcopy=False):
            return (f"the study {study.study_name!r} in {where} holds no recipe (it predates them): its earlier "
                    "trials are taken to have run with this one, which is recorded now")  # fmt: skip
        return None
    if any(k in recipe for k in ("timesteps", "evaluations")):  # an RL study's
        stored = {**RECIPE_SINCE, **stored}
    diffs = differences(stored, recipe)
    if diffs:
        more = f" (and {len(diffs) - 3} more)" if len(diffs) > 3 else ""
        raise RecipeError(
            f"the study {study.study_name!r} in {where} was run with another recipe: {'; '.join(diffs[:3])}{more}; "
            "resume it with the settings it was started with (--hyperparams, --timesteps, --evaluations, "
            "--seeds, --suite, --schedules) or start another study (--out or --study)"
        )
    return None


def trial_hyperparams(trial: Any) -> dict[str, Any]:
    """The SB3 keyword arguments an RL trial ran with (logged by :func:`suggest_rl` as ``hp_*`` user attrs)."""
    return {k[3:]: v for k, v in trial.user_attrs.items() if k.startswith("hp_")}


def trial_config(
    algo: str, hp: dict[str, Any], seed: int, timesteps: int, evaluations: int, hyperparams: str | None,
    eval_seeds: int = 4, where: str = "trial",
) -> Any:  # fmt: skip
    """The run of one trial: the base file's configuration with the trial's hyperparameters ``hp`` over it,
    ``evaluations`` evaluations on ``eval_seeds`` episodes per case of the selection suite, trained with
    ``seed`` (a PPO batch larger than a rollout is cut to the rollout). ``scripts/rerank_trials.py`` trains a
    study's trials on further seeds with it."""
    from training.config import check_hyperparams, resolve_config

    cfg = resolve_config(
        algo, seed, timesteps, hyperparams, {}, eval_freq=max(1, timesteps // evaluations),
        eval_episodes=eval_seeds, checkpoint_freq=timesteps,
    )  # fmt: skip
    merged = {**cfg.hyperparams, **hp}
    if algo in ("ppo", "ppo_lstm") and merged["batch_size"] > merged["n_steps"] * cfg.n_envs:
        merged["batch_size"] = merged["n_steps"] * cfg.n_envs
    cfg.hyperparams = check_hyperparams(algo, merged, where)
    return cfg


def rl_objective(
    trial: Any,
    algo: str,
    timesteps: int,
    evaluations: int,
    seed: int,
    out: Path,
    hyperparams: str | None,
    eval_seeds: int = 4,
) -> float:
    """Train one trial (seed fixed by the trial's number) and return its best evaluation's objective on
    the selection suite (the objective PID and SMC are tuned with, lower is better); the evaluations
    are reported to the pruner, which may stop the run early."""
    import optuna

    from training.train import train

    hp = suggest_rl(trial, algo)
    cfg = trial_config(algo, hp, seed + trial.number, timesteps, evaluations, hyperparams, eval_seeds,
                       f"trial {trial.number}")  # fmt: skip
    trial.set_user_attr("seed", cfg.seed)
    best = math.inf
    pruned = False

    def on_eval(step: int, value: float) -> bool:
        nonlocal best, pruned
        best = min(best, value)
        trial.report(value, step)
        if trial.should_prune():
            pruned = True
            return False
        return True

    train(cfg, out / "trials" / f"{trial.study.study_name}_{trial.number:04d}", progress_bar=False,
          on_evaluation=on_eval)  # fmt: skip
    if pruned:
        raise optuna.TrialPruned()
    return best


def make_controller(controller: str, params: dict[str, Any]) -> Any:
    from baselines import PID, SMC

    return PID(**params) if controller == "pid" else SMC(**params)


def evaluate_params(
    controller: str, params: dict[str, Any], seeds: int, schedules: Sequence[str] | None, suite_name: str = "selection"
) -> float:
    """The objective of a controller on the selection suite (the training distribution's fixed held-out
    episodes, on which learned policies are selected too) or, ``suite_name="train"``, the train suite."""
    from buv_gym.evaluation.suites import selection_suite, train_suite
    from training.benchmark import evaluate

    suite = selection_suite(None, seeds) if suite_name == "selection" else train_suite(seeds, schedules)
    rows, _ = evaluate({controller: lambda: make_controller(controller, params)}, suite.scenarios, seeds,
                       progress=False)  # fmt: skip
    return score(rows)


def resumed_seed(seed: int, study: Any) -> int:
    """The sampler seed of a worker joining ``study``: ``seed`` on a fresh study (the paper's enqueued
    gains do not count), else ``seed + 1,000,003 x`` the trials already there, so that a worker resumed
    after a kill does not replay the suggestions of the run it resumes."""
    done = sum(1 for t in study.get_trials(deepcopy=False) if not t.user_attrs.get("paper_gains"))
    return (seed + 1_000_003 * done) % 2**32


def run_worker(
    target: str, storage_url: str | None, journal: str, study_name: str, n_trials: int, seed: int, seeds: int,
    schedules: Sequence[str] | None, heartbeat: int, grace: int, progress: bool, rl: dict[str, Any] | None = None,
    timeout: float = DEFAULT_STORAGE_TIMEOUT, suite_name: str = "selection",
) -> None:  # fmt: skip
    """One worker: pull trials from the shared study until ``n_trials`` are complete (or pruned, for RL)."""
    import optuna
    from optuna.study import MaxTrialsCallback
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    quiet_interrupts()
    if rl is not None:
        import torch

        torch.set_num_threads(1)  # workers x threads <= cores
    storage = storage_for(storage_url, Path(journal), heartbeat, grace, timeout)
    study = _create(study_name, storage, seed, target, rl["timesteps"] if rl is not None else 0)
    study.sampler = _sampler(resumed_seed(seed, study))

    def objective(trial: Any) -> float:
        if rl is not None:
            return rl_objective(trial, target, rl["timesteps"], rl["evaluations"], seed, Path(rl["out"]),
                                rl.get("hyperparams"), seeds)  # fmt: skip
        params = suggest(trial, target)
        trial.set_user_attr("controller", target)
        return evaluate_params(target, params, seeds, schedules, suite_name)

    counted = (TrialState.COMPLETE, TrialState.PRUNED) if rl is not None else (TrialState.COMPLETE,)

    def report(study: Any, trial: Any) -> None:
        if not progress:
            return
        done = [t for t in study.get_trials(deepcopy=False) if t.state in counted]
        complete = [t for t in done if t.state == TrialState.COMPLETE]
        value = f"{trial.value:.4g}" if trial.value is not None else trial.state.name.lower()
        best = f"; best {study.best_value:.4g} #{study.best_trial.number}" if complete else ""
        print(f"trial {trial.number}: {value}  ({len(done)}/{n_trials}{best})", flush=True)

    done = len([t for t in study.get_trials(deepcopy=False) if t.state in counted])
    if done >= n_trials:
        return
    study.optimize(objective, callbacks=[MaxTrialsCallback(n_trials, states=counted), report], gc_after_trial=False)


def pruner_warmup(timesteps: int) -> int:
    """Training steps before a trial may be pruned: half its budget. An off-policy learner's first
    evaluations say little of its last (SAC trials at 25k of 100k steps sat at 500-600 whether they
    ended at 94 or at 580), so an early median prunes the trials that would have won."""
    return int(timesteps) // 2


def _create(study_name: str, storage: Any, seed: int, target: str, timesteps: int = 0) -> Any:
    import optuna

    rl = target in ALGOS
    pruner = (
        optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=pruner_warmup(timesteps), n_min_trials=3)
        if rl else None
    )  # fmt: skip
    return optuna.create_study(
        study_name=study_name, storage=storage, direction="minimize", load_if_exists=True,
        sampler=_sampler(seed), pruner=pruner,
    )  # fmt: skip


def _sampler(seed: int) -> Any:
    import optuna

    return optuna.samplers.TPESampler(seed=seed, n_startup_trials=10)


def tune(
    controller: str, n_trials: int, out: Path, storage_url: str | None = None, study_name: str | None = None,
    n_jobs: int = 1, seed: int = 0, seeds: int = 1, schedules: Sequence[str] | None = None, heartbeat: int = 10,
    grace: int = 30, progress: bool = True, argv: Sequence[str] = (), timesteps: int = 200_000,
    evaluations: int = 8, hyperparams: str | None = None, storage_timeout: float = DEFAULT_STORAGE_TIMEOUT,
    suite_name: str = "selection",
) -> dict[str, Any]:  # fmt: skip
    """Run (or join) a study with ``n_jobs`` worker processes; write ``best.json`` and the study's plots.

    ``controller``: ``pid`` or ``smc`` (their gains on the train suite), or ``ppo``, ``sac``, ``td3``
    (RL hyperparameters: each trial trains ``timesteps`` steps with ``evaluations`` evaluations
    reported to a median pruner, in ``out/trials``)."""
    import optuna
    from optuna.trial import TrialState

    if controller not in CONTROLLERS + ALGOS:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLERS + ALGOS)}, got {controller!r}")
    if suite_name not in ("selection", "train"):
        raise ValueError(f"suite_name must be 'selection' or 'train', got {suite_name!r}")
    if schedules and suite_name != "train":
        raise ValueError("schedules select cases of the train suite: give suite_name='train' with them")
    rl = controller in ALGOS
    study_name = study_name or f"{controller}"
    journal = out / f"{study_name}.journal"
    storage = storage_for(storage_url, journal, heartbeat, grace, storage_timeout)
    study = _create(study_name, storage, seed, controller, timesteps if rl else 0)
    recipe = study_recipe(controller, seeds, suite_name, schedules, timesteps, evaluations, hyperparams)
    note = check_recipe(study, recipe, mask_url(storage_url) if storage_url else str(journal))
    if note:
        print(f"note: {note}", file=sys.stderr)
    if not rl and not study.get_trials(deepcopy=False):
        study.enqueue_trial(PAPER[controller], user_attrs={"paper_gains": True}, skip_if_exists=True)
        _one_paper_trial(study)
    t0 = time.perf_counter()
    rl_args = {"timesteps": timesteps, "evaluations": evaluations, "out": str(out), "hyperparams": hyperparams}
    args = (controller, storage_url, str(journal), study_name, n_trials)
    rest: tuple[Any, ...] = (seeds, list(schedules) if schedules else None, heartbeat, grace, progress,
                             rl_args if rl else None, storage_timeout, suite_name)  # fmt: skip
    if n_jobs <= 1:
        run_worker(*args, seed, *rest)
    else:
        ctx = multiprocessing.get_context("spawn")
        procs = [ctx.Process(target=interrupted_worker, args=(run_worker, *args, seed + i, *rest))
                 for i in range(n_jobs)]  # fmt: skip
        for p in procs:
            p.start()
        join_workers(procs)  # interrupted: each worker ends its trial (failed, in the study) and stops
        if any(p.exitcode != 0 for p in procs):
            raise RuntimeError(f"tune: a worker failed (exit codes {[p.exitcode for p in procs]})")
    study = optuna.load_study(study_name=study_name, storage=storage)
    trials = study.get_trials(deepcopy=False)
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    best = study.best_trial
    paper = next((t for t in complete if t.user_attrs.get("paper_gains")), None)
    params = dict(best.params)
    if rl:
        params = trial_hyperparams(best)
    result = {
        "controller": controller,
        "params": params,
        "value": best.value,
        "trial": best.number,
        "paper_value": paper.value if paper else None,
        "trials_complete": len(complete),
        "trials_pruned": sum(t.state == TrialState.PRUNED for t in trials),
        "trials_failed": sum(t.state == TrialState.FAIL for t in trials),
        "objective": OBJECTIVE_TEXT + (" (the best of the run's evaluations)" if rl else ""),
        "budget": (f"{timesteps} steps per trial, {evaluations} evaluations, median pruner from step "
                   f"{pruner_warmup(timesteps)} on; " if rl else "")
        + (f"{suite_name} suite, {seeds} seed(s) per case" + (f", schedules {', '.join(schedules)}"
                                                             if schedules and suite_name == "train" else "")),
        "study": study_name,
        "storage": storage_url or str(journal),
        "command": "buv-gym " + " ".join(argv),
        "wall_time_s": round(time.perf_counter() - t0, 1),
        "provenance": provenance(),
    }  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "best.json.tmp"
    tmp.write_text(json.dumps(result, indent=2) + "\n")
    tmp.replace(out / "best.json")
    if rl:
        write_best_hyperparams(controller, params, hyperparams, out / "hyperparams.yml", result)
    write_plots(study, out)
    return result


def write_best_hyperparams(
    algo: str, params: dict[str, Any], base: str | None, path: Path, result: dict[str, Any],
    header: str | None = None,
) -> Path:  # fmt: skip
    """The base hyperparameter file (default: the shipped one) with the best trial's values put in, as a
    file ``buv-gym train/sweep --hyperparams`` takes; its header (``header``, comment lines, or one made
    from the study's ``result``) says where the values come from."""
    import yaml

    from training.config import RUN_KEYS, check_hyperparams, load_hyperparams, zoo_document

    hp = load_hyperparams(algo, base)
    merged = {**hp, **{k: v for k, v in params.items() if k != "policy_kwargs"}}
    merged["policy_kwargs"] = {**(hp.get("policy_kwargs") or {}), **(params.get("policy_kwargs") or {})}
    # the trials ran with the base file's normalize (its VecNormalize gamma included): kept as it was
    run_keys = set(RUN_KEYS) - {"policy", "policy_kwargs"}  # the rest is the algorithm's, checked here
    check_hyperparams(algo, {k: v for k, v in merged.items() if k not in run_keys}, str(path))
    header = header or (
        f"# {algo} for BUVDepth-v0: the best trial ({result['trial']}, objective {result['value']:.4g}) of the study "
        f"{result['study']!r}\n# ({result['trials_complete']} complete, {result['trials_pruned']} pruned trials; "
        f"{result['budget']}),\n# written by: {result['command']}\n"
    )
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(header + yaml.safe_dump(zoo_document(merged), sort_keys=False))
    tmp.replace(path)
    return path


def _one_paper_trial(study: Any) -> None:
    """Workers started together may each enqueue the paper's gains: the earliest enqueued one runs, the
    later ones (still waiting) are failed, so that no trial runs twice. Trial numbers grow with their
    creation, so the creator of each later copy sees the earlier one here."""
    from optuna.trial import TrialState

    copies = sorted((t for t in study.get_trials(deepcopy=False) if t.user_attrs.get("paper_gains")),
                    key=lambda t: t.number)  # fmt: skip
    for t in copies[1:]:
        if t.state == TrialState.WAITING:
            with contextlib.suppress(RuntimeError):  # taken by a worker in the meantime
                study._storage.set_trial_state_values(t._trial_id, TrialState.FAIL)


def write_plots(study: Any, out: Path) -> list[Path]:
    """The study's optimisation history and parameter importances as PNGs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as ovm

    paths = []
    plots: list[tuple[str, Callable[..., Any]]] = [("optimization_history", ovm.plot_optimization_history)]
    if len(study.trials) >= 4:
        plots.append(("param_importances", ovm.plot_param_importances))
    import warnings

    for name, fn in plots:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # Optuna marks its matplotlib plots experimental
                ax = fn(study)
        except (ValueError, RuntimeError) as exc:  # too few complete trials for importances
            print(f"tune: no {name} plot: {exc}", file=sys.stderr)
            continue
        fig = ax.figure if hasattr(ax, "figure") else plt.gcf()
        fig.set_size_inches(7, 4.5)
        fig.tight_layout()
        p = out / f"{name}.png"
        fig.savefig(p, dpi=90)
        plt.close(fig)
        paths.append(p)
    return paths
