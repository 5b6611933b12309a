"""The ``buv-gym tune`` and ``buv-gym sweep`` commands.

Registering them imports nothing of the tune extra (so ``buv-gym --help`` works on the plain install);
running them checks the extra first and names it if it is missing.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from training.config import TRAIN_MODULES
from training.names import ALGOS

TUNE_MODULES = ("optuna", "yaml")


def _check_storage_and_hyperparams(args: argparse.Namespace, algos: Sequence[str]) -> None:
    """``--storage`` parsed (one line naming the URL, password masked) and, for RL, ``--hyperparams``
    read for every algorithm, before any worker starts."""
    from buv_gym.errors import UserError
    from training.config import ConfigError, resolve_config
    from training.tune import StorageError, check_storage_url

    if args.storage is not None:
        try:
            check_storage_url(args.storage)
        except StorageError as exc:
            raise UserError(str(exc)) from None
    for algo in algos:
        try:
            resolve_config(algo, 0, getattr(args, "timesteps", None), args.hyperparams, {})
        except ConfigError as exc:
            raise UserError(f"--hyperparams: {exc}") from None


def _cmd_tune(args: argparse.Namespace) -> int:
    from buv_gym.args import check_out_dir, require_extra
    from buv_gym.errors import UserError

    require_extra("tune", "tune", TUNE_MODULES)
    if args.controller in ALGOS:
        require_extra("tune", "train", TRAIN_MODULES)
    from buv_gym.evaluation.suites import SCHEDULES, SELECTION_SEEDS
    from training.tune import RecipeError, StorageError, tune

    out = check_out_dir(args.out)
    if args.schedules is not None and args.suite != "train":
        raise UserError("--schedules selects schedules of the train suite; give --suite train with it")
    if args.seeds is None:
        args.seeds = 1 if args.suite == "train" else SELECTION_SEEDS
    unknown = [s for s in (args.schedules or []) if s not in SCHEDULES]
    if unknown:
        raise UserError(f"unknown schedule(s) {', '.join(unknown)}; choose from {', '.join(SCHEDULES)}")
    _check_storage_and_hyperparams(args, [args.controller] if args.controller in ALGOS else [])
    try:
        result = tune(
            args.controller, args.trials, out, storage_url=args.storage, study_name=args.study, n_jobs=args.n_jobs,
            seed=args.seed, seeds=args.seeds, schedules=args.schedules, heartbeat=args.heartbeat, grace=args.grace,
            progress=not args.no_progress, argv=args.argv, timesteps=args.timesteps, evaluations=args.evaluations,
            hyperparams=args.hyperparams, storage_timeout=args.storage_timeout, suite_name=args.suite,
        )  # fmt: skip
    except (StorageError, RecipeError) as exc:
        raise UserError(str(exc)) from None
    except ImportError as exc:  # a database URL whose driver is missing
        raise UserError(
            f"tune: {exc} (is the database driver of --storage installed? pip install -e '.[tune]')"
        ) from None
    except Exception as exc:  # a database that cannot be reached, and the like
        if type(exc).__module__.startswith(("sqlalchemy", "optuna")):
            raise UserError(f"tune: {type(exc).__name__}: {str(exc).splitlines()[0]}") from None
        raise
    paper = result["paper_value"]
    line = f"best of {result['trials_complete']} trials: {result['value']:.4g} (trial {result['trial']}"
    print(line + (f"; the paper's gains {paper:.4g})" if paper is not None else ")"))
    print(f"params: {result['params']}")
    print(f"wrote best.json and the study's plots to {out}")
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from buv_gym.args import check_out_dir, require_extra
    from buv_gym.errors import UserError

    require_extra("sweep", "tune", TUNE_MODULES)
    require_extra("sweep", "train", TRAIN_MODULES)
    from training.tune import StorageError, sweep

    out = check_out_dir(args.out)
    if len(set(args.seeds)) != len(args.seeds):
        raise UserError("--seeds lists a seed twice")
    _check_storage_and_hyperparams(args, args.algos)
    try:
        done = sweep(args.algos, args.seeds, args.timesteps, out, storage_url=args.storage, study_name=args.study,
                     n_jobs=args.n_jobs, hyperparams=args.hyperparams, progress=not args.no_progress,
                     storage_timeout=args.storage_timeout)  # fmt: skip
    except StorageError as exc:
        raise UserError(str(exc)) from None
    print(f"{len(done)} runs complete in {out} (sweep.json); benchmark them with: buv-gym benchmark --sweep {out}")
    return 0


def register_cli(sub: Any, helps: dict[str, str]) -> None:
    from buv_gym.args import whole_number

    t = sub.add_parser("tune", help=helps["tune"], description=helps["tune"])
    t.add_argument(
        "--controller", choices=("pid", "smc", *ALGOS), required=True,
        help="pid or smc (their gains) or ppo, sac, td3, ppo_lstm (RL hyperparameters, each trial a training run "
        "with a median pruner on its evaluations); all scored by one objective on --suite (required, no default)",
    )  # fmt: skip
    t.add_argument("--suite", choices=("selection", "train"), default="selection",
                   help="selection: fixed held-out episodes of the training distribution (the shipped hyperparameter "
                   "file's env kwargs; learned policies are selected on the same episodes); train: the train suite "
                   "(RL trials always select on their run's selection suite) (default: selection)")  # fmt: skip
    t.add_argument("--timesteps", type=whole_number(1, 10**10), default=200_000,
                   help="RL only: training steps per trial (default: 200000)")  # fmt: skip
    t.add_argument("--evaluations", type=whole_number(1, 1000), default=8,
                   help="RL only: evaluations per trial, each reported to the pruner (default: 8)")  # fmt: skip
    t.add_argument("--hyperparams", default=None, help="RL only: the YAML file a trial's other hyperparameters come "
                   "from (default: training/hyperparams/ALGO.yml)")  # fmt: skip
    t.add_argument("--trials", type=whole_number(1, 100_000), default=50,
                   help="complete trials the study needs, all workers together (default: 50)")  # fmt: skip
    t.add_argument(
        "--out", default="runs/tune", help="folder of best.json, the plots and the journal file (default: runs/tune)"
    )
    t.add_argument("--storage", default=None, metavar="URL",
                   help="an SQLAlchemy URL shared by workers on many machines, e.g. postgresql+psycopg2://user@host/db "
                   "(default: the journal file OUT/STUDY.journal, for processes on one host)")  # fmt: skip
    t.add_argument("--study", default=None, help="study name (default: the controller's name)")
    t.add_argument(
        "--n-jobs", type=whole_number(1, 64), default=1, help="worker processes on this machine (default: 1)"
    )
    t.add_argument(
        "--seed", type=whole_number(0, 2**31), default=0, help="sampler seed; worker i uses seed + i (default: 0)"
    )
    t.add_argument(
        "--seeds",
        type=whole_number(1, 100),
        default=None,
        help="episodes per case of the suite (default: 4 on the selection suite, 1 on the train suite)",
    )
    t.add_argument("--schedules", nargs="+", default=None, metavar="NAME",
                   help="a subset of the train suite's schedules (default: all)")  # fmt: skip
    t.add_argument("--heartbeat", type=whole_number(1, 3600), default=10,
                   help="seconds between a worker's heartbeats, database storage only (default: 10)")  # fmt: skip
    t.add_argument("--grace", type=whole_number(1, 36000), default=30,
                   help="seconds without a heartbeat before a trial is failed and re-queued (default: 30)")  # fmt: skip
    t.add_argument("--storage-timeout", type=whole_number(1, 3600), default=10, metavar="S",
                   help="seconds a worker waits for the --storage database to answer before it gives up with one "
                   "line (default: 10)")  # fmt: skip
    t.add_argument("--no-progress", action="store_true", help="no line per trial (default: a line per trial)")
    t.set_defaults(func=_cmd_tune)

    s = sub.add_parser("sweep", help=helps["sweep"], description=helps["sweep"])
    s.add_argument("--algos", nargs="+", choices=ALGOS, default=["ppo"],
                   help="algorithms of the grid (default: ppo)")  # fmt: skip
    s.add_argument("--seeds", nargs="+", type=whole_number(0, 2**31), default=[0, 1, 2, 3, 4],
                   help="training seeds of the grid (default: 0 1 2 3 4)")  # fmt: skip
    s.add_argument("--timesteps", type=whole_number(1, 10**10), default=None,
                   help="training steps per run (default: the YAML file's n_timesteps)")  # fmt: skip
    s.add_argument(
        "--out", default="runs/sweep", help="folder of the runs ALGO_seedS and the journal (default: runs/sweep)"
    )
    s.add_argument(
        "--storage", default=None, metavar="URL",
        help="an SQLAlchemy URL shared by workers on many machines (default: the journal file OUT/STUDY.journal)",
    )  # fmt: skip
    s.add_argument("--study", default="sweep", help="study name (default: sweep)")
    s.add_argument(
        "--n-jobs", type=whole_number(1, 64), default=1, help="worker processes on this machine (default: 1)"
    )
    s.add_argument("--hyperparams", default=None, help="YAML file of the runs (default: training/hyperparams/ALGO.yml)")
    s.add_argument("--storage-timeout", type=whole_number(1, 3600), default=10, metavar="S",
                   help="seconds a worker waits for the --storage database to answer before it gives up with one "
                   "line (default: 10)")  # fmt: skip
    s.add_argument("--no-progress", action="store_true", help="no line per run (default: a line per run)")
    s.set_defaults(func=_cmd_sweep)
