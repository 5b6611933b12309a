"""The ``buv-gym train`` and ``buv-gym benchmark`` commands (``tune`` and ``sweep``: :mod:`buv_gym.cli.tuning`).

Registering them imports nothing of the train extra (so ``buv-gym --help`` works on the
plain install); running them checks the extra first and names it if it is missing.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from training.config import TRAIN_MODULES
from training.names import ALGOS, MAX_N_ENVS, MAX_SEED, MAX_TIMESTEPS, VEC_KINDS

# what a resumed run keeps from its config.yaml (the option, its value in args)
FIXED_BY_RUN = (
    ("--algo", "algo"),
    ("--seed", "seed"),
    ("--env-kwargs", "env_kwargs"),
    ("--hyperparams", "hyperparams"),
    ("--n-envs", "n_envs"),
    ("--vec-env", "vec_env"),
    ("--eval-freq", "eval_freq"),
    ("--eval-episodes", "eval_episodes"),
    ("--checkpoint-freq", "checkpoint_freq"),
    ("--out", "out"),
)
DEFAULT_EVAL_EPISODES = 4
DEFAULT_CHECKPOINT_FREQ = 50_000


def _cmd_train(args: argparse.Namespace) -> int:
    from buv_gym.args import check_out_dir, require_extra
    from buv_gym.errors import UserError

    require_extra("train", "train", TRAIN_MODULES)
    from training import train as T
    from training.config import ConfigError, load_run_config, parse_env_kwargs, resolve_config

    run_dir: Path | None = None
    try:
        if args.resume:
            fixed = [opt for opt, attr in FIXED_BY_RUN if getattr(args, attr) is not None]
            if fixed:
                raise UserError(
                    f"--resume continues a run with the configuration it recorded: {', '.join(fixed)} cannot be "
                    "given with it (start a new run to change them)"
                )
            run_dir = Path(args.resume)
            if run_dir.exists() and not run_dir.is_dir():
                raise UserError(f"--resume {run_dir} is a file, not a run directory")
            cfg = load_run_config(run_dir)
            done = T.checkpoint_steps(run_dir)
            if args.timesteps is not None:
                if done is not None and done >= 0 and args.timesteps <= done:
                    raise UserError(
                        f"--timesteps {args.timesteps} is not above the {done} steps the run has done; "
                        f"give a larger total to train further"
                    )
                cfg.total_timesteps = args.timesteps
            elif done is not None and done >= cfg.total_timesteps:
                raise UserError(
                    f"the run in {run_dir} is complete ({done} of {cfg.total_timesteps} steps); "
                    f"give --timesteps above {done} to train further"
                )
            resume = True
        else:
            cfg = resolve_config(
                args.algo or "ppo", args.seed if args.seed is not None else 0, args.timesteps, args.hyperparams,
                parse_env_kwargs(args.env_kwargs), n_envs=args.n_envs, vec_env=args.vec_env,
                eval_freq=args.eval_freq,
                eval_episodes=args.eval_episodes or DEFAULT_EVAL_EPISODES,
                checkpoint_freq=args.checkpoint_freq or DEFAULT_CHECKPOINT_FREQ,
            )  # fmt: skip
            run_dir = check_out_dir(Path(args.out) if args.out else T.default_run_dir(cfg.algo, cfg.seed))
            resume = _restartable(run_dir, cfg)
        summary = T.train(cfg, run_dir, argv=args.argv, progress_bar=not args.no_progress, resume=resume, log=print)
    except ConfigError as exc:
        raise UserError(str(exc)) from None
    except KeyboardInterrupt:
        where = f" in {run_dir / 'checkpoints'}; continue with: buv-gym train --resume {run_dir}" if run_dir else ""
        print(f"interrupted: last checkpoint saved{where}")
        return 130
    print(
        f"trained {summary['num_timesteps']} steps ({summary['requested_timesteps']} asked, whole rollouts of "
        f"{summary['rollout_steps']}) in {summary['wall_time_s']} s ({summary['fps']} steps/s): {run_dir}"
    )
    return 0


def _restartable(run_dir: Path, cfg: Any) -> bool:
    """Whether a new run may go into ``run_dir``: True to restart a run there that stopped before its
    first checkpoint with this same configuration, False for a new or empty folder; else UserError."""
    from buv_gym.errors import UserError
    from training import train as T
    from training.config import ConfigError, load_run_config

    if not run_dir.exists():
        return False
    if (run_dir / "config.yaml").exists():
        if T.checkpoint_steps(run_dir) is not None:
            raise UserError(
                f"{run_dir} already holds a run; continue it with --resume {run_dir}, or choose another --out"
            )
        try:
            same = load_run_config(run_dir).to_dict() == cfg.to_dict()
        except ConfigError:
            same = False
        if not same:
            raise UserError(
                f"{run_dir} holds a run that stopped before its first checkpoint, with another configuration: "
                f"--resume {run_dir} restarts it as recorded; or choose another --out"
            )
        return True  # the same command again: start it over
    if any(run_dir.iterdir()):
        raise UserError(f"{run_dir} exists and is not a run directory; choose another --out")
    return False


def _cmd_benchmark(args: argparse.Namespace) -> int:
    import time

    from buv_gym.args import check_out_dir, output_dir, require_extra
    from buv_gym.errors import UserError

    require_extra("benchmark", "train", TRAIN_MODULES)
    import torch

    torch.set_num_threads(args.torch_threads)
    from training.benchmark import SCHEDULES, SB3Policy, model_run_name, run_benchmark
    from training.models import ModelFileError

    out = check_out_dir(args.out)
    paths: dict[str, list[str]] = {}
    for item in args.model or []:
        name, sep, spec = item.partition("=")
        if not sep:
            name, spec = Path(item).stem, item
        if not name.strip() or not spec.strip():
            raise UserError(f"--model takes NAME=PATH[,PATH...] (or a glob), got {item!r}")
        files: list[str] = []
        for part in spec.split(","):
            if any(ch in part for ch in "*?["):
                matched = sorted(str(p) for p in Path().glob(part)) if not Path(part).is_absolute() else sorted(
                    str(p) for p in Path("/").glob(part.lstrip("/")))  # fmt: skip
                if not matched:
                    raise UserError(f"--model {name}: no file matches {part!r}")
                files += matched
            else:
                files.append(part)
        paths.setdefault(name, [])
        for f in files:
            if f in paths[name]:
                raise UserError(f"--model {name}: {f} given twice")
            paths[name].append(f)
    if args.sweep is not None:
        from training.tune import sweep_models

        found = sweep_models(Path(args.sweep))
        if not found:
            raise UserError(f"--sweep {args.sweep}: no ALGO_seedS/best/best_model.zip in it")
        for name, ps in found.items():
            if name in paths:
                raise UserError(f"--sweep {args.sweep}: {name} is also given with --model")
            paths[name] = ps
    if args.pretrained_seeds and args.best_seed:
        raise UserError("--pretrained-seeds (every seed) and --best-seed (one per algorithm): give one of them")
    if not args.model and not args.no_pretrained and args.sweep is None:
        from training.shipped import ShippedError, best_models, seed_models

        try:
            shipped = best_models() if args.best_seed else seed_models()
        except ShippedError as exc:
            raise UserError(str(exc)) from None
        paths.update(shipped)
    elif args.pretrained_seeds or args.best_seed:
        flag = "--pretrained-seeds" if args.pretrained_seeds else "--best-seed"
        raise UserError(f"{flag} selects the shipped policies: leave out --model, --sweep and --no-pretrained")
    if args.no_baselines and not paths and not args.controller:
        raise UserError("nothing to evaluate: --no-baselines without any --model (and no pretrained policy)")
    if args.schedules is not None and not args.schedules:
        raise UserError(f"--schedules needs at least one name: {', '.join(SCHEDULES)}")
    unknown = [s for s in (args.schedules or []) if s not in SCHEDULES]
    if unknown:
        raise UserError(f"unknown schedule(s) {', '.join(unknown)}; choose from {', '.join(SCHEDULES)}")
    try:  # every file checked before any work
        models = {name: [SB3Policy(p) for p in ps] if len(ps) > 1 else SB3Policy(ps[0]) for name, ps in paths.items()}
    except ModelFileError as exc:
        raise UserError(str(exc)) from None
    from training.custom import ControllerError, load_controller

    for item in args.controller or []:
        try:
            name, controller = load_controller(item)
        except ControllerError as exc:
            raise UserError(str(exc)) from None
        if name in models or name in ("PID", "SMC", "PID (tuned)", "SMC (tuned)"):
            raise UserError(f"--controller {name}: that name is already taken; choose another")
        models[name] = controller
    if args.schedules is not None and args.suite != "train":
        raise UserError("--schedules selects schedules of the train suite; leave it out with --suite " + args.suite)
    if args.tuned:  # the shipped tuned files, checked before any work
        from baselines import PID, SMC

        for cls in (PID, SMC):
            try:
                cls.tuned()
            except (OSError, ValueError) as exc:
                raise UserError(f"--tuned: {exc}") from None
    if args.suite not in ("train", "test", "selection"):
        from buv_gym.evaluation.suites import SuiteError, load_suite

        try:
            load_suite(args.suite)
        except SuiteError as exc:
            raise UserError(str(exc)) from None
    t0 = time.perf_counter()
    names = (
        (["PID (paper gains)", "SMC (paper gains)"] if not args.no_baselines else [])
        + (["PID (tuned)", "SMC (tuned)"] if args.tuned and not args.no_baselines else [])
        + [f"{name} ({', '.join(model_run_name(p) for p in ps)})" for name, ps in paths.items()]
        + [f"{item.partition('=')[0].strip()} ({item.partition('=')[2].strip()})" for item in args.controller or []]
        + ["Hover (trivial: fins at the hover frequency)"]
        + (["Oracle (MPPI)"] if args.oracle else [])
    )
    header = (
        "Command: `buv-gym " + " ".join(args.argv) + "`. Controllers: " + ", ".join(names) + f". Physics preset: "
        f"`{args.preset}`."
    )
    with output_dir(out):
        rows, md = run_benchmark(
            out, models, include_baselines=not args.no_baselines, n_seeds=args.seeds,
            schedules=args.schedules, progress=not args.no_progress, header=header, preset=args.preset,
            suite=args.suite, oracle=args.oracle, tuned=args.tuned,
        )  # fmt: skip
    print(md)
    print(f"{len(rows)} episodes in {time.perf_counter() - t0:.1f} s; results.csv, report.md and plots in {out}")
    return 0


def register_cli(sub: Any, helps: dict[str, str]) -> None:
    from buv_gym.args import whole_number

    p = sub.add_parser("train", help=helps["train"], description=helps["train"])
    p.add_argument("--algo", choices=ALGOS, default=None, help=f"algorithm: {', '.join(ALGOS)} (default: ppo)")
    p.add_argument(
        "--timesteps",
        type=whole_number(1, MAX_TIMESTEPS),
        default=None,
        help="total env steps; with --resume the new total, above the steps done "
        "(default: n_timesteps of the YAML file)",
    )
    p.add_argument(
        "--seed", type=whole_number(0, MAX_SEED), default=None, help=f"training seed, 0..{MAX_SEED} (default: 0)"
    )
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="K=V",
        help="BUVDepth-v0 arguments on top of the YAML file's env_kwargs, values in YAML (default: none)",
    )
    p.add_argument(
        "--hyperparams",
        default=None,
        metavar="FILE",
        help="YAML file keyed by env id (default: training/hyperparams/ALGO.yml)",
    )
    p.add_argument(
        "--n-envs",
        type=whole_number(1, MAX_N_ENVS),
        default=None,
        help="parallel envs (default: n_envs of the YAML file)",
    )
    p.add_argument(
        "--vec-env", choices=VEC_KINDS, default=None, help="vec-env kind (default: vec_env of the YAML file)"
    )
    p.add_argument(
        "--eval-freq",
        type=whole_number(1, MAX_TIMESTEPS),
        default=None,
        help="env steps between evaluations on the selection suite (default: the run's steps / 20)",
    )
    p.add_argument(
        "--eval-episodes",
        type=whole_number(1, 100),
        default=None,
        help="episodes per case of the selection suite at each evaluation (12 cases for the mission scenario) "
        f"(default: {DEFAULT_EVAL_EPISODES})",
    )
    p.add_argument(
        "--checkpoint-freq",
        type=whole_number(1, MAX_TIMESTEPS),
        default=None,
        help=f"env steps between checkpoints (default: {DEFAULT_CHECKPOINT_FREQ})",
    )
    p.add_argument("--out", default=None, help="run directory (default: runs/ALGO_seedS_DATE-TIME)")
    p.add_argument(
        "--resume",
        default=None,
        metavar="RUN_DIR",
        help="continue a run from its last checkpoint with its recorded configuration; only --timesteps "
        "(a new total) and --no-progress may be given with it (default: a new run)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar (default: a progress bar)")
    p.set_defaults(func=_cmd_train)

    from training.benchmark import SCHEDULES

    b = sub.add_parser("benchmark", help=helps["benchmark"], description=helps["benchmark"])
    b.add_argument("--out", default="results/benchmark", help="output folder (default: results/benchmark)")
    b.add_argument(
        "--model",
        nargs="+",
        action="extend",
        default=None,
        metavar="NAME=PATH",
        help="SB3 model files to evaluate: NAME=PATH, NAME=PATH,PATH,... or NAME=GLOB (the runs of one controller, "
        "one per training seed, aggregated over seeds), or PATH; repeat it or list several (default: the shipped "
        "learned policies)",
    )
    b.add_argument(
        "--controller",
        nargs="+",
        action="extend",
        default=None,
        metavar="NAME=module:factory",
        help="your own controller: a Python object with SB3's predict, made by calling module.factory() (the "
        "current folder is importable); repeat it or list several; evaluated with the same statistics "
        "(training/custom.py) (default: none)",
    )
    b.add_argument(
        "--no-pretrained",
        action="store_true",
        help="leave out the shipped learned policies (default: every seed of each shipped algorithm, "
        "training/pretrained)",
    )
    b.add_argument(
        "--pretrained-seeds",
        action="store_true",
        help="each shipped algorithm with all its training seeds, one run per seed: the statistics over seeds "
        "(default: on, unless --best-seed, --model, --sweep or --no-pretrained)",
    )
    b.add_argument(
        "--best-seed",
        action="store_true",
        help="each shipped algorithm's best seed only (selected on the selection suite; index.json), a quicker "
        "run without the spread over seeds (default: every seed)",
    )
    b.add_argument(
        "--sweep", default=None, metavar="DIR",
        help="a buv-gym sweep folder: each algorithm's seeds (ALGO_seedS/best/best_model.zip) as one controller "
        "(default: none)",
    )  # fmt: skip
    b.add_argument("--no-baselines", action="store_true", help="leave out PID and SMC (default: included)")
    b.add_argument(
        "--tuned", action=argparse.BooleanOptionalAction, default=True,
        help="also PID and SMC at the shipped tuned gains (baselines/data/tuned, buv-gym tune) (default: on; "
        "--no-tuned leaves them out)",
    )  # fmt: skip
    b.add_argument(
        "--suite",
        default="test",
        metavar="SUITE",
        help="train (setpoint steps from the surface and between 1..5 m, currents, randomisation off and on), "
        "selection (the fixed held-out episodes of the training distribution that learned policies are selected "
        "and PID/SMC tuned on), test (the held-out suite, buv_gym/evaluation/data/test.yml) or the path of a "
        "suite file in that format (default: test, the verdict; train gives the in-distribution table)",
    )
    b.add_argument(
        "--oracle",
        action="store_true",
        help="also run the MPPI oracle (the score's upper reference; minutes on the test suite) (default: off, "
        "the test suite's stored references)",
    )
    b.add_argument(
        "--seeds", type=whole_number(1, 1000), default=None,
        help="seeds per case (default: the suite's, 5)",
    )  # fmt: skip
    b.add_argument(
        "--schedules",
        nargs="*",
        default=None,
        metavar="NAME",
        help=f"a subset of the setpoint schedules: {', '.join(SCHEDULES)} (default: all)",
    )
    b.add_argument(
        "--preset",
        choices=("full", "paper"),
        default="full",
        help="physics preset of the env: 'full' (BUVDepth-v0's default model) or 'paper' (the paper's "
        "assumptions: instant fin frequency, quasi-steady thrust, no lift or waterplane) (default: full)",
    )
    b.add_argument(
        "--torch-threads", type=whole_number(1, 256), default=1,
        help="torch threads for the learned policies' forward passes (default: 1: the results do not depend on "
        "the machine's cores, and two benchmarks side by side on 2 cores do not oversubscribe them)",
    )  # fmt: skip
    b.add_argument("--no-progress", action="store_true", help="no progress bar (default: a progress bar)")
    b.set_defaults(func=_cmd_benchmark)
