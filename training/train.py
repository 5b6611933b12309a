"""Train stable-baselines3 depth controllers on BUVDepth-v0, reproducibly and without losing work.

A run directory holds what is needed to rerun it: ``config.yaml`` (the resolved and checked
configuration: hyperparameters, env kwargs, seed, vec-env kind, the total step count),
``args.json`` and ``command.txt`` (the command, and each resume's), ``git_rev.txt``;
``checkpoints/latest.zip`` (every ``checkpoint_freq`` steps, on a multiple of it, and on
Ctrl-C), the best model on held-out seeds ``best/best_model.zip`` with ``best/best.json``,
the evaluation history ``eval/evaluations.npz``, TensorBoard logs in ``tb/`` and
``summary.json``. Every model, VecNormalize, JSON and ``.npz`` file is written to a
temporary name and renamed over the old one, so a killed run never leaves a half-written
file: readers see the old file or the new one.

Resuming (``--resume``) continues from ``checkpoints/latest.zip``: the evaluation history
keeps its rows up to the checkpoint's step, the best model is kept unless a better one is
found, TensorBoard continues its one run, checkpoints and evaluations stay on the same
multiples of their frequencies, and the training envs are seeded from the checkpoint's step
(:func:`resumed_seed`). A run killed before its first checkpoint restarts from step 0 with its
recorded configuration.
"""

from __future__ import annotations

import io
import json
import math
import shutil
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from buv_gym import ENV_ID
from buv_gym.envs.config import class_defaults
from buv_gym.evaluation.suites import selection_suite
from buv_gym.provenance import git_revision, provenance
from training.config import (
    ConfigError,
    RunConfig,
    rollout_size,
    steps_to_train,
)
from training.models import (
    POLICY_INPUTS,
    SETPOINT_RATE_BOUND,
    ModelFileError,
    PolicyInput,
    SetpointRate,
    VelocityLowpass,
    algo_class,
    frame_stack,
    load_model,
    load_vecnormalize,
    setpoint_rate,
    velocity_lowpass,
)
from training.rundir import (  # noqa: F401  (a run directory's files; the CLI and tests reach them here)
    atomic_write_bytes,
    atomic_write_text,
    checkpoint_steps,
    clear_generated,
    default_run_dir,
    previous_wall,
    record_command,
    remove_partials,
    save_atomic,
    write_config,
)


class TrainingError(ConfigError):
    """A training request that cannot be carried out as asked (the message says why)."""


def _policy_kwargs(raw: Mapping[str, Any] | None) -> dict[str, Any]:
    import torch

    kw = dict(raw or {})
    act = kw.get("activation_fn")
    if act is not None:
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
    cls = DummyVecEnv if kind == "dummy" else SubprocVecEnv
    return sb3_make(ENV_ID, n_envs=n_envs, seed=seed, vec_env_cls=cls, env_kwargs=class_defaults(env_kwargs))


def finite_weights(model: Any) -> bool:
    """Whether every weight of the model's policy is finite (a diverging optimisation makes NaNs)."""
    import torch

    return all(bool(torch.isfinite(p).all()) for p in model.policy.parameters())


class DivergedError(TrainingError):
    """The optimisation diverged: the policy's weights are no longer finite."""


def diverged(model: Any, run_dir: Path, why: str) -> DivergedError:
    """The error that ends a diverged run, saying what is kept."""
    done = checkpoint_steps(run_dir)
    kept = f"the last checkpoint (step {done}) is kept" if done is not None else "no checkpoint had been written"
    return DivergedError(
        f"training diverged by step {model.num_timesteps}: {why} (learning rate too high?); {kept} in {run_dir}"
    )


def save_checkpoint(model: Any, vecnorm: Any, run_dir: Path) -> None:
    """``checkpoints/latest.zip`` and ``latest.json``; a model with NaN weights is never saved over it."""
    if not finite_weights(model):
        raise diverged(model, run_dir, "the policy's weights are NaN or inf")
    save_atomic(model, vecnorm, run_dir / "checkpoints", "latest")
    atomic_write_text(run_dir / "checkpoints" / "latest.json", json.dumps({"num_timesteps": int(model.num_timesteps)}))


# -- evaluation history -------------------------------------------------------------------
class EvalHistory:
    """``eval/evaluations.npz`` (SB3's EvalCallback layout: timesteps, results, ep_lengths)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.timesteps: list[int] = []
        self.results: list[list[float]] = []
        self.ep_lengths: list[list[int]] = []
        self.objective: list[float] = []  # the selection suite's objective at each evaluation (lower is better)
        self.wall_time: list[float] = []  # s of training (all sessions) when each evaluation started

    @classmethod
    def load(cls, path: Path, up_to: int) -> EvalHistory:
        """The rows up to step ``up_to`` (later rows came from training the checkpoint does not hold)."""
        h = cls(path)
        if not path.is_file():
            return h
        try:
            with np.load(path) as data:
                ts, res, lens = data["timesteps"], data["results"], data["ep_lengths"]
                # histories written before the objective and wall time were recorded have neither
                obj = data["objective"] if "objective" in data else np.full(ts.shape, np.nan)
                wall = data["wall_time"] if "wall_time" in data else np.full(ts.shape, np.nan)
        except Exception as exc:  # a file-format boundary
            raise ModelFileError(f"{path} is not an evaluation history ({type(exc).__name__}: {exc})") from None
        if ts.ndim != 1 or res.shape[:1] != ts.shape or lens.shape[:1] != ts.shape:
            raise ModelFileError(f"{path} is not an evaluation history (mismatched arrays)")
        if obj.shape != ts.shape or wall.shape != ts.shape:
            raise ModelFileError(f"{path} is not an evaluation history (mismatched arrays)")
        keep = ts <= up_to
        h.objective = [float(x) for x in obj[keep]]
        h.wall_time = [float(x) for x in wall[keep]]
        h.timesteps = [int(t) for t in ts[keep]]
        h.results = [list(map(float, r)) for r in res[keep]]
        h.ep_lengths = [list(map(int, r)) for r in lens[keep]]
        return h

    def append(self, step: int, rewards: list[float], lengths: list[int], objective: float = math.nan,
               wall_time: float = math.nan) -> None:  # fmt: skip
        self.timesteps.append(step)
        self.results.append(rewards)
        self.ep_lengths.append(lengths)
        self.objective.append(float(objective))
        self.wall_time.append(float(wall_time))
        self.save()

    def save(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        np.savez(buf, timesteps=np.array(self.timesteps, dtype=np.int64), results=np.array(self.results),
                 ep_lengths=np.array(self.ep_lengths, dtype=np.int64), objective=np.array(self.objective),
                 wall_time=np.array(self.wall_time))  # fmt: skip
        atomic_write_bytes(self.path, buf.getvalue())


def _read_best(run_dir: Path) -> float:
    """The selection objective of the saved best model (inf if none)."""
    p = run_dir / "best" / "best.json"
    if not (run_dir / "best" / "best_model.zip").is_file():
        return math.inf
    try:
        value = float(json.loads(p.read_text())["objective"])
        return value if math.isfinite(value) else math.inf
    except (OSError, ValueError, KeyError, TypeError):
        return math.inf


# -- callbacks ----------------------------------------------------------------------------
class LivePolicy:
    """The model being trained behind the benchmark's ``predict``: observations normalised with the
    training VecNormalize's current statistics (frozen while it plays), deterministic actions."""

    def __init__(self, model: Any, vecnorm: Any) -> None:
        self.model = model
        self.input = PolicyInput(vecnorm, frame_stack(model), setpoint_rate(model), velocity_lowpass(model))

    def reset(self) -> None:
        self.input.reset()

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> Any:  # fmt: skip
        obs = self.input(observation, episode_start)
        return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


def evaluate_live(model: Any, vecnorm: Any, suite: Any) -> tuple[float, list[float], list[int]]:
    """The model on ``suite``: the tuning objective (lower is better), each episode's return and length."""
    from training.benchmark import evaluate
    from training.objective import score

    policy = LivePolicy(model, vecnorm)
    rows, traces = evaluate({"policy": lambda: policy}, suite.scenarios, suite.seeds, progress=False,
                            keep_traces=lambda sc: True)  # fmt: skip
    lengths = [len(tr["time"]) - 1 for trs in traces.values() for tr in trs]
    return score(rows), [float(r["Return"]) for r in rows], lengths


def _callbacks(
    cfg: RunConfig, run_dir: Path, eval_suite: Any, vecnorm: Any, history: EvalHistory, best: float,
    clock: Any, on_evaluation: Any = None,
) -> list:  # fmt: skip
    """``clock()``: the run's training wall time so far (s), before this evaluation."""
    from stable_baselines3.common.callbacks import BaseCallback

    class AtomicCheckpoint(BaseCallback):
        """``checkpoints/latest.zip`` (+ VecNormalize) at each multiple of ``checkpoint_freq`` steps."""

        def _on_training_start(self) -> None:
            self.next_at = (self.num_timesteps // cfg.checkpoint_freq + 1) * cfg.checkpoint_freq

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_at:
                save_checkpoint(self.model, vecnorm, run_dir)
                self.next_at = (self.num_timesteps // cfg.checkpoint_freq + 1) * cfg.checkpoint_freq
            return True

    class Evaluation(BaseCallback):
        """At each multiple of ``eval_freq`` steps: the deterministic policy on the run's selection suite
        (:func:`buv_gym.evaluation.suites.selection_suite`: the same held-out episodes of the training distribution
        at every evaluation, ``eval_episodes`` seeds per case), scored with the tuning objective
        (:data:`training.objective.OBJECTIVE`, lower is better) and appended to the history; a new best
        (lower objective) is saved atomically."""

        def __init__(self) -> None:
            super().__init__()
            self.best = best

        def _on_training_start(self) -> None:
            self.next_at = (self.num_timesteps // cfg.eval_freq + 1) * cfg.eval_freq

        def _on_step(self) -> bool:
            if self.num_timesteps < self.next_at:
                return True
            self.next_at = (self.num_timesteps // cfg.eval_freq + 1) * cfg.eval_freq
            started = clock()
            value, rewards, lengths = evaluate_live(self.model, vecnorm, eval_suite)
            history.append(int(self.num_timesteps), rewards, lengths, value, started)
            self.logger.record("eval/objective", value)
            self.logger.record("eval/mean_reward", float(np.mean(rewards)))
            self.logger.record("eval/mean_ep_length", float(np.mean(lengths)))
            self.logger.dump(self.num_timesteps)
            if value < self.best and finite_weights(self.model):
                self.best = value
                save_atomic(self.model, vecnorm, run_dir / "best", "best_model")
                record = {"num_timesteps": int(self.num_timesteps), "objective": value,
                          "mean_reward": float(np.mean(rewards)), "selection": eval_suite.description,
                          "episodes": len(rewards)}  # fmt: skip
                atomic_write_text(run_dir / "best" / "best.json", json.dumps(record, indent=2) + "\n")
            # a tuner's pruner: False stops the run here
            return on_evaluation is None or bool(on_evaluation(int(self.num_timesteps), value))

    return [AtomicCheckpoint(), Evaluation()]


# -- building -----------------------------------------------------------------------------
def resumed_seed(cfg: RunConfig, step: int) -> int:
    """The training envs' seed when a run resumes from ``step``: beyond the seeds of the run's start
    (< 2**32) and of evaluation, and different for every checkpoint, so that a resumed run does not
    replay the episodes its start played; the same checkpoint resumed twice trains the same."""
    return cfg.seed + 2**32 + step


def _build_envs(cfg: RunConfig, seed: int | None = None) -> tuple[Any, Any, Any]:
    """The training envs (wrapped in VecNormalize if asked), the selection suite, the VecNormalize."""
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(cfg.torch_threads)
    try:
        venv = make_vec_env(cfg.vec_env, cfg.n_envs, cfg.seed if seed is None else seed, cfg.env_kwargs)
    except ValueError as exc:  # the kwargs are checked already: what is left is memory and the like
        raise TrainingError(f"cannot build the training envs: {exc}") from None
    if cfg.velocity_lowpass:
        venv = velocity_lowpass_env(venv, cfg.velocity_lowpass)
    if cfg.setpoint_rate:
        venv = setpoint_rate_env(venv)
    vecnorm = None
    if cfg.normalize is not None:
        venv = vecnorm = VecNormalize(venv, **cfg.normalize)
    return stacked(cfg, venv), selection_suite(cfg.env_kwargs, cfg.eval_episodes), vecnorm


def input_env(venv: Any, transform: Any, observation_space: Any = None) -> Any:
    """``venv`` with ``transform`` (a policy input of :mod:`training.models`: ``reset()``,
    ``transform(obs, episode_start)`` and ``terminal(obs, e)``) applied to its observations, each terminal
    observation by ``terminal`` against the state before it; ``observation_space``: the transformed
    observations' space, where it changes."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class _Input(VecEnvWrapper):
        def __init__(self, venv: Any) -> None:
            super().__init__(venv, observation_space=observation_space)
            self.transform = transform

        def reset(self) -> Any:
            self.transform.reset()
            return self.transform(self.venv.reset())

        def step_wait(self) -> Any:
            obs, rewards, dones, infos = self.venv.step_wait()
            for i in np.flatnonzero(dones):
                last = infos[i].get("terminal_observation")
                if last is not None:
                    infos[i]["terminal_observation"] = self.transform.terminal(last, int(i))
            return self.transform(obs, dones), rewards, dones, infos

    return _Input(venv)


def velocity_lowpass_env(venv: Any, tau: float) -> Any:
    """``venv`` with its velocity inputs low-passed (:class:`training.models.VelocityLowpass`, time constant
    ``tau`` s), a terminal observation's filtered on from the state before it; below the setpoint rate and
    VecNormalize."""
    return input_env(venv, VelocityLowpass(tau))


def setpoint_rate_env(venv: Any) -> Any:
    """``venv`` with the setpoint rate appended to its observations (:class:`training.models.SetpointRate`),
    a terminal observation's against the setpoint before it; under VecNormalize, which normalises it with
    the rest."""
    import gymnasium as gym

    space = venv.observation_space
    low = np.append(space.low, -SETPOINT_RATE_BOUND).astype(np.float32)
    high = np.append(space.high, SETPOINT_RATE_BOUND).astype(np.float32)
    return input_env(venv, SetpointRate(), gym.spaces.Box(low, high, dtype=np.float32))


def stacked(cfg: RunConfig, venv: Any) -> Any:
    """``venv`` under SB3's VecFrameStack when the run stacks observations (``frame_stack`` > 1), on top of
    VecNormalize as rl-zoo3 builds it: each observation is normalised alone, then stacked."""
    if cfg.frame_stack == 1:
        return venv
    from stable_baselines3.common.vec_env import VecFrameStack

    return VecFrameStack(venv, cfg.frame_stack)


def _new_model(cfg: RunConfig, venv: Any, run_dir: Path) -> Any:
    cls = algo_class(cfg.algo)
    hp = dict(cfg.hyperparams)
    policy = hp.pop("policy", "MlpPolicy")
    policy_kwargs = _policy_kwargs(hp.pop("policy_kwargs", None))
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        if key in hp:
            hp[key] = _schedule(hp[key])
    std = hp.pop("action_noise_std", None)
    if std is not None:
        from stable_baselines3.common.noise import NormalActionNoise

        dim = venv.action_space.shape[0]
        hp["action_noise"] = NormalActionNoise(np.zeros(dim), std * np.ones(dim))
    try:
        model = cls(policy, venv, seed=cfg.seed, policy_kwargs=policy_kwargs, tensorboard_log=str(run_dir / "tb"),
                    verbose=0, device="cpu", **hp)  # fmt: skip
    except (TypeError, ValueError, AssertionError) as exc:
        raise TrainingError(f"bad hyperparameter for {cfg.algo}: {exc}") from None
    # saved in the model's file with its other attributes: what load_model's users feed it
    inputs = {"setpoint_rate": bool(cfg.setpoint_rate), "velocity_lowpass": float(cfg.velocity_lowpass)}
    setattr(model, POLICY_INPUTS, inputs)
    return model


def train(
    cfg: RunConfig,
    run_dir: Path,
    argv: list[str] | None = None,
    progress_bar: bool = True,
    resume: bool = False,
    log: Any = None,
    on_evaluation: Any = None,
) -> dict[str, Any]:
    """Train (``resume``: continue) a run in ``run_dir``; returns the summary written to summary.json.

    A new run's model and envs are built before ``run_dir`` is made, so bad hyperparameters
    leave nothing behind. ``log`` (a callable taking one line) reports what will be trained.
    ``on_evaluation(step, mean_return)`` is called after each evaluation; returning False stops the
    run there (an Optuna pruner, ``buv-gym tune --algo``).
    """
    say = log or (lambda line: None)
    done = checkpoint_steps(run_dir) if resume else None
    event = "start" if not resume else ("resume" if done is not None else "restart")
    train_seed = resumed_seed(cfg, max(done or 0, 0)) if event == "resume" else None
    venv, eval_suite, vecnorm = _build_envs(cfg, train_seed)
    created = not run_dir.exists()
    try:
        if event == "resume":
            ckpt = run_dir / "checkpoints" / "latest.zip"
            norm_path = run_dir / "checkpoints" / "latest_vecnormalize.pkl"
            if vecnorm is not None:
                if not norm_path.is_file():
                    raise ModelFileError(f"{norm_path} is missing: the checkpoint's normalisation cannot be restored")
                vecnorm = load_vecnormalize(norm_path, vecnorm.venv)
                venv = stacked(cfg, vecnorm)
            model = load_model(ckpt, algo=cfg.algo, env=venv, tensorboard_log=str(run_dir / "tb"))
            done = int(model.num_timesteps)
            if cfg.total_timesteps <= done:
                raise TrainingError(
                    f"the checkpoint in {run_dir} has {done} steps already, the run asks for {cfg.total_timesteps}: "
                    f"give --timesteps above {done} to train further"
                )
            history = EvalHistory.load(run_dir / "eval" / "evaluations.npz", up_to=done)
            best = _read_best(run_dir)
        else:
            model = _new_model(cfg, venv, run_dir)  # bad hyperparameters fail here, before any file is written
            done = 0
            history = EvalHistory(run_dir / "eval" / "evaluations.npz")
            best = math.inf
        target = steps_to_train(cfg, done)
        size = rollout_size(cfg)
        say(
            f"{cfg.algo.upper()} {'from step ' + str(done) + ' ' if done else ''}to {cfg.total_timesteps} steps: "
            f"it collects {size} env steps between budget checks, so it will stop at {target}"
            + ("" if target == cfg.total_timesteps else f" ({target - cfg.total_timesteps} more than asked)")
        )
        # from here on the run directory is written
        run_dir.mkdir(parents=True, exist_ok=True)
        remove_partials(run_dir)
        if event == "restart":
            clear_generated(run_dir)
        if event in ("start", "restart"):
            write_config(run_dir, cfg)
            atomic_write_text(run_dir / "git_rev.txt", git_revision() + "\n")
        else:
            write_config(run_dir, cfg)  # the new total
            history.save()
        record_command(run_dir, argv, cfg, event, done)
    except BaseException as exc:
        venv.close()
        if created and event == "start":
            shutil.rmtree(run_dir, ignore_errors=True)
        if isinstance(exc, OSError):
            raise TrainingError(f"cannot write the run directory {run_dir}: {exc.strerror or exc}") from None
        raise
    t0 = time.perf_counter()
    before = previous_wall(run_dir) if event == "resume" else 0.0
    interrupted = False
    try:
        model.learn(
            total_timesteps=cfg.total_timesteps - done,
            callback=_callbacks(
                cfg,
                run_dir,
                eval_suite,
                vecnorm,
                history,
                best,
                lambda: before + time.perf_counter() - t0,
                on_evaluation,
            ),
            progress_bar=progress_bar,
            reset_num_timesteps=event != "resume",  # a resume continues the step count and its TensorBoard run
            tb_log_name=cfg.algo,
        )
    except KeyboardInterrupt:
        interrupted = True
    except (ValueError, RuntimeError) as exc:
        venv.close()
        if isinstance(exc, DivergedError):
            raise
        text = str(exc)
        if not finite_weights(model):
            raise diverged(model, run_dir, "the policy's weights are NaN or inf") from None
        if "Expected parameter" in text or "action must be finite" in text:
            # torch refuses its action distribution (a zero or non-finite scale or mean), or the
            # policy handed the env a NaN action: the optimisation has broken down
            raise diverged(
                model, run_dir, f"the policy's action distribution broke down ({text.splitlines()[0]})"
            ) from None
        raise
    wall = time.perf_counter() - t0
    save_checkpoint(model, vecnorm, run_dir)
    if not interrupted:
        save_atomic(model, vecnorm, run_dir, "final_model")
    summary = {
        "requested_timesteps": cfg.total_timesteps,
        "num_timesteps": int(model.num_timesteps),
        "rollout_steps": size,
        "note": f"learn() stops at the first multiple of {size} env steps (rollout) at or beyond the request",
        "wall_time_s": round(wall + (previous_wall(run_dir) if event == "resume" else 0.0), 1),
        "this_session_s": round(wall, 1),
        "interrupted": interrupted,
        "fps": round((model.num_timesteps - done) / wall, 1) if wall > 0 else math.nan,
        "provenance": provenance(),
    }
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    venv.close()
    if interrupted:
        raise KeyboardInterrupt
    return summary
