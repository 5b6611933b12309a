"""Train stable-baselines3 depth controllers on BUVDepth-v0, reproducibly.

Every run directory holds what is needed to rerun it: ``config.yaml`` (the resolved
hyperparameters, env kwargs, seed, vec-env kind), ``args.json``, ``command.txt`` and
``git_rev.txt``; checkpoints are written atomically (a temporary file renamed over
the old one), so an interrupted run never leaves a half-written model.
"""

from __future__ import annotations

import json
import math
import os
import shlex
import subprocess
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from buv_gym import ENV_ID
from buv_gym.envs.config import TaskConfig

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
ALGOS = ("ppo", "sac", "td3", "a2c", "ddpg")
VEC_KINDS = ("native", "dummy", "subproc")
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")
EVAL_SEED = 1_000_000  # held-out seeds for the EvalCallback, disjoint from training seeds


class TrainingError(Exception):
    """A user mistake in the training request (bad algorithm, file, kwarg...)."""


@dataclass
class RunConfig:
    algo: str
    seed: int
    total_timesteps: int
    hyperparams: dict[str, Any]
    env_kwargs: dict[str, Any]
    n_envs: int
    vec_env: str
    normalize: dict[str, Any] | None
    eval_freq: int
    eval_episodes: int
    checkpoint_freq: int
    torch_threads: int

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def algo_class(name: str) -> Any:
    import stable_baselines3 as sb3

    if name not in ALGOS:
        raise TrainingError(f"unknown algorithm {name!r}; choose one of {', '.join(ALGOS)}")
    return getattr(sb3, name.upper())


def load_hyperparams(algo: str, path: str | Path | None = None, env_id: str = ENV_ID) -> dict[str, Any]:
    """Hyperparameters for ``env_id`` from a YAML file (default ``hyperparams/<algo>.yml``)."""
    p = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    if not p.is_file():
        raise TrainingError(f"hyperparameter file not found: {p}")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise TrainingError(f"malformed YAML in {p}{where}: {getattr(exc, 'problem', exc)}") from None
    if not isinstance(data, dict) or env_id not in data or not isinstance(data[env_id], dict):
        raise TrainingError(f"{p} has no mapping for {env_id!r} (top-level keys are env ids)")
    return dict(data[env_id])


def parse_env_kwargs(items: list[str] | None) -> dict[str, Any]:
    """``k=v`` pairs; values are parsed as YAML scalars/lists (numbers, true/false, null, [a, b])."""
    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise TrainingError(f"--env-kwargs takes key=value, got {item!r}")
        k, v = item.split("=", 1)
        try:
            out[k.strip()] = yaml.safe_load(v)
        except yaml.YAMLError:
            raise TrainingError(f"cannot parse the value of --env-kwargs {item!r}") from None
    return out


def check_env_kwargs(env_kwargs: Mapping[str, Any]) -> None:
    """Fail early, in one line, on an unknown or invalid env kwarg."""
    try:
        TaskConfig.from_kwargs(**dict(env_kwargs))
    except (TypeError, ValueError) as exc:
        raise TrainingError(str(exc)) from None


def _policy_kwargs(raw: Mapping[str, Any] | None) -> dict[str, Any]:
    import torch

    kw = dict(raw or {})
    act = kw.get("activation_fn")
    if act is not None:
        if act not in ACTIVATIONS:
            raise TrainingError(f"activation_fn must be one of {', '.join(ACTIVATIONS)}, got {act!r}")
        kw["activation_fn"] = {
            "tanh": torch.nn.Tanh,
            "relu": torch.nn.ReLU,
            "elu": torch.nn.ELU,
            "leaky_relu": torch.nn.LeakyReLU,
        }[act]
    return kw


def _schedule(value: Any) -> Any:
    """``lin_3e-4`` is a learning rate decaying linearly to 0 (rl-zoo style); numbers pass."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress_remaining: progress_remaining * start
    return value


def make_vec_env(kind: str, n_envs: int, seed: int, env_kwargs: Mapping[str, Any]) -> Any:
    """An SB3 VecEnv of ``n_envs`` BUVDepth-v0 copies, sub-env i seeded with seed + i."""
    from stable_baselines3.common.env_util import make_vec_env as sb3_make
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    from training.vec_env import NativeVecEnv

    if kind == "native":
        return VecMonitor(NativeVecEnv(n_envs, seed=seed, **dict(env_kwargs)))
    if kind not in VEC_KINDS:
        raise TrainingError(f"unknown vec_env {kind!r}; choose one of {', '.join(VEC_KINDS)}")
    cls = DummyVecEnv if kind == "dummy" else SubprocVecEnv
    return sb3_make(ENV_ID, n_envs=n_envs, seed=seed, vec_env_cls=cls, env_kwargs=dict(env_kwargs))


def git_revision() -> str:
    try:
        root = Path(__file__).resolve().parent.parent
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=root, capture_output=True, text=True, timeout=10)
        if rev.returncode != 0:
            return "unknown (not a git checkout)"
        return rev.stdout.strip() + (" (uncommitted changes)" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown (git not available)"


def atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def save_atomic(model: Any, vecnorm: Any, directory: Path, stem: str) -> Path:
    """Save ``stem.zip`` (and ``stem_vecnormalize.pkl``) so that readers see old or new, never half."""
    directory.mkdir(parents=True, exist_ok=True)
    final = directory / f"{stem}.zip"
    tmp = directory / f".{stem}.partial.zip"
    model.save(tmp)
    if vecnorm is not None:
        tmp_norm = directory / f".{stem}_vecnormalize.partial.pkl"
        vecnorm.save(tmp_norm)
        os.replace(tmp_norm, directory / f"{stem}_vecnormalize.pkl")
    os.replace(tmp, final)
    return final


def resolve_config(
    algo: str,
    seed: int,
    timesteps: int | None,
    hyperparams_file: str | None,
    env_kwargs_cli: Mapping[str, Any],
    n_envs: int | None = None,
    vec_env: str | None = None,
    eval_freq: int = 20_000,
    eval_episodes: int = 8,
    checkpoint_freq: int = 50_000,
) -> RunConfig:
    algo_class(algo)
    hp = load_hyperparams(algo, hyperparams_file)
    unknown_top = [k for k in hp if not isinstance(k, str)]
    if unknown_top:
        raise TrainingError(f"hyperparameter keys must be names, got {unknown_top}")
    env_kwargs = dict(hp.pop("env_kwargs", None) or {})
    env_kwargs.update(env_kwargs_cli)
    check_env_kwargs(env_kwargs)
    total = _as_int("n_timesteps", timesteps if timesteps is not None else hp.pop("n_timesteps", 1_000_000))
    hp.pop("n_timesteps", None)
    if total < 1:
        raise TrainingError(f"--timesteps must be >= 1, got {total}")
    kind = vec_env or hp.pop("vec_env", "native")
    hp.pop("vec_env", None)
    if kind not in VEC_KINDS:
        raise TrainingError(f"unknown vec_env {kind!r}; choose one of {', '.join(VEC_KINDS)}")
    n = _as_int("n_envs", n_envs or hp.pop("n_envs", 1))
    if n < 1:
        raise TrainingError(f"n_envs must be >= 1, got {n}")
    hp.pop("n_envs", None)
    normalize = hp.pop("normalize", None)
    if normalize is True:
        normalize = {}
    elif normalize is False:
        normalize = None
    elif normalize is not None and not isinstance(normalize, dict):
        raise TrainingError(f"normalize must be true, false or a mapping of VecNormalize arguments, got {normalize!r}")
    threads = _as_int("torch_threads", hp.pop("torch_threads", 1))
    return RunConfig(
        algo=algo,
        seed=seed,
        total_timesteps=total,
        hyperparams=hp,
        env_kwargs=env_kwargs,
        n_envs=n,
        vec_env=kind,
        normalize=normalize,
        eval_freq=eval_freq,
        eval_episodes=eval_episodes,
        checkpoint_freq=checkpoint_freq,
        torch_threads=threads,
    )


def _as_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise TrainingError(f"{name} must be an integer, got {value!r}")
    try:
        f = float(value)
    except ValueError:
        raise TrainingError(f"{name} must be an integer, got {value!r}") from None
    if not f.is_integer():
        raise TrainingError(f"{name} must be an integer, got {value!r}")
    return int(f)


def _build(cfg: RunConfig, run_dir: Path) -> tuple[Any, Any, Any]:
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(cfg.torch_threads)
    venv = make_vec_env(cfg.vec_env, cfg.n_envs, cfg.seed, cfg.env_kwargs)
    eval_env = make_vec_env("native", min(cfg.eval_episodes, 8), EVAL_SEED, cfg.env_kwargs)
    vecnorm = None
    if cfg.normalize is not None:
        venv = vecnorm = VecNormalize(venv, **cfg.normalize)
        eval_env = VecNormalize(
            eval_env,
            training=False,
            norm_reward=False,
            **{k: v for k, v in cfg.normalize.items() if k not in ("norm_reward", "training")},
        )
    return venv, eval_env, vecnorm


def _model(cfg: RunConfig, venv: Any, run_dir: Path) -> Any:
    cls = algo_class(cfg.algo)
    hp = dict(cfg.hyperparams)
    policy = hp.pop("policy", "MlpPolicy")
    policy_kwargs = _policy_kwargs(hp.pop("policy_kwargs", None))
    for key in ("learning_rate", "clip_range"):
        if key in hp:
            hp[key] = _schedule(hp[key])
    if cfg.algo in ("sac", "td3", "ddpg") and "action_noise_std" in hp:
        from stable_baselines3.common.noise import NormalActionNoise

        std = float(hp.pop("action_noise_std"))
        dim = venv.action_space.shape[0]
        hp["action_noise"] = NormalActionNoise(np.zeros(dim), std * np.ones(dim))
    try:
        return cls(policy, venv, seed=cfg.seed, policy_kwargs=policy_kwargs, tensorboard_log=str(run_dir / "tb"),
                   verbose=0, device="cpu", **hp)  # fmt: skip
    except (TypeError, ValueError, AssertionError) as exc:
        raise TrainingError(f"bad hyperparameter for {cfg.algo}: {exc}") from None


def _callbacks(cfg: RunConfig, run_dir: Path, eval_env: Any, vecnorm: Any) -> list[Any]:
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

    class SaveNormalizationWithBest(BaseCallback):
        """Keep the VecNormalize statistics that belong to best/best_model.zip beside it."""

        def _on_step(self) -> bool:
            if vecnorm is not None:
                tmp = run_dir / "best" / ".best_model_vecnormalize.partial.pkl"
                vecnorm.save(tmp)
                os.replace(tmp, run_dir / "best" / "best_model_vecnormalize.pkl")
            return True

    class AtomicCheckpoint(BaseCallback):
        """Every ``checkpoint_freq`` env steps: checkpoints/latest.zip (+ VecNormalize), atomically."""

        def __init__(self) -> None:
            super().__init__()
            self.next_at = cfg.checkpoint_freq

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_at:
                save_checkpoint(self.model, vecnorm, run_dir)
                self.next_at += cfg.checkpoint_freq
            return True

    eval_cb = EvalCallback(
        eval_env,
        n_eval_episodes=cfg.eval_episodes,
        eval_freq=max(1, cfg.eval_freq // cfg.n_envs),
        best_model_save_path=str(run_dir / "best"),
        log_path=str(run_dir / "eval"),
        deterministic=True,
        verbose=0,
        callback_on_new_best=SaveNormalizationWithBest(),
    )
    return [AtomicCheckpoint(), eval_cb]


def save_checkpoint(model: Any, vecnorm: Any, run_dir: Path) -> None:
    save_atomic(model, vecnorm, run_dir / "checkpoints", "latest")
    atomic_write_text(run_dir / "checkpoints" / "latest.json", json.dumps({"num_timesteps": int(model.num_timesteps)}))


def train(
    cfg: RunConfig,
    run_dir: Path,
    argv: list[str] | None = None,
    progress_bar: bool = True,
    resume: bool = False,
) -> dict[str, Any]:
    """Train (or continue) a run in ``run_dir``; returns a summary with wall time."""
    from stable_baselines3.common.vec_env import VecNormalize

    run_dir.mkdir(parents=True, exist_ok=True)
    venv, eval_env, vecnorm = _build(cfg, run_dir)
    done_steps = 0
    if resume:
        ckpt = run_dir / "checkpoints" / "latest.zip"
        if not ckpt.is_file():
            raise TrainingError(f"no checkpoint to resume in {run_dir} (expected {ckpt})")
        norm_path = run_dir / "checkpoints" / "latest_vecnormalize.pkl"
        if vecnorm is not None and norm_path.is_file():
            venv = vecnorm = VecNormalize.load(str(norm_path), venv.venv)
        model = algo_class(cfg.algo).load(ckpt, env=venv, device="cpu", tensorboard_log=str(run_dir / "tb"))
        done_steps = int(model.num_timesteps)
    else:
        model = _model(cfg, venv, run_dir)  # bad hyperparameters fail here, before any file is written
        atomic_write_text(run_dir / "config.yaml", yaml.safe_dump(cfg.to_dict(), sort_keys=False))
        atomic_write_text(run_dir / "args.json", json.dumps({"argv": argv or []}, indent=2))
        cmd = "buv-gym " + " ".join(shlex.quote(a) for a in (argv or []))
        atomic_write_text(run_dir / "command.txt", cmd + "\n")
        atomic_write_text(run_dir / "git_rev.txt", git_revision() + "\n")
    remaining = cfg.total_timesteps - done_steps
    t0 = time.perf_counter()
    interrupted = False
    if remaining > 0:
        try:
            model.learn(
                total_timesteps=remaining,
                callback=_callbacks(cfg, run_dir, eval_env, vecnorm),
                progress_bar=progress_bar,
                reset_num_timesteps=not resume,
                tb_log_name=cfg.algo,
            )
        except KeyboardInterrupt:
            interrupted = True
    wall = time.perf_counter() - t0
    save_checkpoint(model, vecnorm, run_dir)
    if not interrupted:
        save_atomic(model, vecnorm, run_dir, "final_model")
    summary = {
        "num_timesteps": int(model.num_timesteps),
        "wall_time_s": round(wall + _previous_wall(run_dir), 1),
        "this_session_s": round(wall, 1),
        "interrupted": interrupted,
        "fps": round((model.num_timesteps - done_steps) / wall, 1) if wall > 0 else math.nan,
    }
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    venv.close()
    eval_env.close()
    if interrupted:
        raise KeyboardInterrupt
    return summary


def _previous_wall(run_dir: Path) -> float:
    p = run_dir / "summary.json"
    if p.is_file():
        try:
            return float(json.loads(p.read_text()).get("wall_time_s", 0.0))
        except (ValueError, OSError):
            return 0.0
    return 0.0


def load_run_config(run_dir: Path) -> RunConfig:
    p = run_dir / "config.yaml"
    if not p.is_file():
        raise TrainingError(f"{run_dir} is not a run directory (no config.yaml)")
    data = yaml.safe_load(p.read_text())
    return RunConfig(**data)


def default_run_dir(algo: str, seed: int) -> Path:
    return Path("runs") / f"{algo}_seed{seed}_{time.strftime('%Y%m%d-%H%M%S')}"
