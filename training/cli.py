"""``buv-gym train`` and ``buv-gym benchmark`` sub-commands."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def _cmd_train(args: argparse.Namespace) -> int:
    from buv_gym.errors import UserError
    from training import train as T

    try:
        if args.resume:
            run_dir = Path(args.resume)
            cfg = T.load_run_config(run_dir)
            if args.timesteps is not None:  # continue up to a new total
                cfg.total_timesteps = args.timesteps
            resume = True
        else:
            cfg = T.resolve_config(
                args.algo, args.seed, args.timesteps, args.hyperparams, T.parse_env_kwargs(args.env_kwargs),
                n_envs=args.n_envs, vec_env=args.vec_env, eval_freq=args.eval_freq,
                eval_episodes=args.eval_episodes, checkpoint_freq=args.checkpoint_freq,
            )  # fmt: skip
            run_dir = Path(args.out) if args.out else T.default_run_dir(args.algo, args.seed)
            if (run_dir / "config.yaml").exists():
                raise UserError(f"{run_dir} already holds a run; use --resume {run_dir} or another --out")
            resume = False
        summary = T.train(cfg, run_dir, argv=args.argv, progress_bar=not args.no_progress, resume=resume)
    except T.TrainingError as exc:
        raise UserError(str(exc)) from None
    except KeyboardInterrupt:
        print(f"interrupted: last checkpoint saved in {run_dir / 'checkpoints'}; continue with --resume {run_dir}")
        return 130
    print(
        f"trained {summary['num_timesteps']} steps in {summary['wall_time_s']} s ({summary['fps']} steps/s): {run_dir}"
    )
    return 0


PRETRAINED = Path(__file__).resolve().parent / "pretrained" / "ppo_buvdepth.zip"


def _cmd_benchmark(args: argparse.Namespace) -> int:
    import time

    from buv_gym.errors import UserError
    from training.benchmark import SCHEDULES, run_benchmark

    models: dict[str, str] = {}
    for item in args.model or []:
        name, sep, path = item.partition("=")
        if not sep:
            name, path = Path(item).stem, item
        if not Path(path).is_file():
            raise UserError(f"model file not found: {path}")
        models[name] = path
    if not args.model and not args.no_pretrained:
        if not PRETRAINED.is_file():
            raise UserError(f"the shipped pretrained policy is missing: {PRETRAINED}")
        models["PPO (pretrained)"] = str(PRETRAINED)
    unknown = [s for s in (args.schedules or []) if s not in SCHEDULES]
    if unknown:
        raise UserError(f"unknown schedule(s) {', '.join(unknown)}; choose from {', '.join(SCHEDULES)}")
    if args.seeds < 1:
        raise UserError(f"--seeds must be >= 1, got {args.seeds}")
    t0 = time.perf_counter()
    root = PRETRAINED.parent.parent.parent

    def shown(path: str) -> str:
        p = Path(path).resolve()
        return str(p.relative_to(root)) if p.is_relative_to(root) else str(path)

    names = (["PID (paper gains)", "SMC (paper gains)"] if not args.no_baselines else []) + [
        f"{name} ({shown(path)})" for name, path in models.items()
    ]
    header = "Command: `buv-gym " + " ".join(args.argv) + "`. Controllers: " + ", ".join(names) + "."
    try:
        rows, md = run_benchmark(
            Path(args.out), models, include_baselines=not args.no_baselines, n_seeds=args.seeds,
            schedules=args.schedules, progress=not args.no_progress, header=header,
        )  # fmt: skip
    except (ValueError, FileNotFoundError) as exc:
        raise UserError(str(exc)) from None
    print(md)
    print(f"{len(rows)} episodes in {time.perf_counter() - t0:.1f} s; results.csv, report.md and plots in {args.out}")
    return 0


def register_cli(sub: Any) -> None:
    from training.train import ALGOS, VEC_KINDS

    p = sub.add_parser("train", help="train a stable-baselines3 depth controller")
    p.add_argument("--algo", default="ppo", help=f"one of {', '.join(ALGOS)} (default ppo)")
    p.add_argument("--timesteps", type=int, default=None, help="total env steps (default: from the YAML file)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--env-kwargs", nargs="*", default=None, metavar="K=V", help="BUVDepth-v0 kwargs, override the YAML")
    p.add_argument(
        "--hyperparams", default=None, help="YAML file keyed by env id (default training/hyperparams/ALGO.yml)"
    )
    p.add_argument("--n-envs", type=int, default=None)
    p.add_argument("--vec-env", choices=VEC_KINDS, default=None)
    p.add_argument("--eval-freq", type=int, default=20_000, help="env steps between evaluations on held-out seeds")
    p.add_argument("--eval-episodes", type=int, default=8)
    p.add_argument("--checkpoint-freq", type=int, default=50_000, help="env steps between checkpoints")
    p.add_argument("--out", default=None, help="run directory (default runs/ALGO_seedS_TIME)")
    p.add_argument(
        "--resume",
        default=None,
        metavar="RUN_DIR",
        help="continue an interrupted run from its last checkpoint (with --timesteps: up to that total)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_train)

    b = sub.add_parser("benchmark", help="score PID, SMC and trained models on the seeded scenario suite")
    b.add_argument("--out", default="results/benchmark", help="output folder (default results/benchmark)")
    b.add_argument("--model", nargs="*", default=None, metavar="NAME=PATH", help="SB3 model files to evaluate")
    b.add_argument("--no-pretrained", action="store_true", help="leave out the shipped pretrained policy")
    b.add_argument("--no-baselines", action="store_true", help="leave out PID and SMC")
    b.add_argument("--seeds", type=int, default=5, help="seeds per scenario group (default 5)")
    b.add_argument("--schedules", nargs="*", default=None, help="a subset of the setpoint schedules")
    b.add_argument("--no-progress", action="store_true")
    b.set_defaults(func=_cmd_benchmark)
