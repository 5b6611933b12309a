"""A training run's configuration: the hyperparameter YAML files, checked whole, and ``config.yaml``.

The YAML files are rl-baselines3-zoo style: top-level keys are env ids, and under
``BUVDepth-v0`` every key is either a run-level key (:data:`RUN_KEYS`) or an argument of
the stable-baselines3 algorithm that this project supports. Every key, at every level
(``normalize``, ``policy_kwargs``, ``net_arch``), is checked against the pydantic models of
:mod:`training.schema`, and ``env_kwargs`` (``vehicle`` included) by building the env's task,
before anything is built or written, so a typo fails in one line that names the key by its
location instead of being ignored or failing an hour later.

Only the standard library is imported at module level (the CLI lists :data:`ALGOS` on a
plain install); PyYAML and pydantic are imported where a file is read.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from training.files import (  # noqa: F401  (re-exported: the configuration's public names)
    RUN_SECTION,
    RUN_SECTION_KEYS,
    ZOO_ACTIVATIONS,
    ZOO_NOISE,
    ConfigError,
    from_zoo,
    parse_env_kwargs,
    parse_policy_kwargs,
    parse_value,
    policy_kwargs_text,
    read_yaml,
    yaml_loader,
    zoo_document,
)
from training.names import ALGOS, ENV_ID, MAX_SEED, MAX_TIMESTEPS

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
EVALUATIONS = 20  # evaluations over a run unless --eval-freq says otherwise
# the packages of the train extra that the commands import (checked by buv_gym.args.missing_modules)
TRAIN_MODULES = ("yaml", "torch", "stable_baselines3", "tqdm", "rich", "pydantic")
# run-level keys of a hyperparameter file (the rest go to the algorithm): training.schema.RunKeys's and the policy's
RUN_KEYS = (
    "n_timesteps", "n_envs", "vec_env", "torch_threads", "normalize", "frame_stack", "setpoint_rate",
    "velocity_lowpass", "env_kwargs",
    "policy", "policy_kwargs",
)  # fmt: skip


def count(name: str, value: Any, lo: int = 0, hi: int = 2**62) -> int:
    """A whole number in [lo, hi]; YAML and the CLI may spell it ``1e6`` (a whole float)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a whole number, got {value!r}")
    if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
        raise ValueError(f"{name} must be a whole number, got {value!r}")
    v = int(value)
    if not lo <= v <= hi:
        raise ValueError(f"{name} must be a whole number in [{lo}, {hi}], got {v}")
    return v


def validated(model: Any, value: Any, where: str, valid_extra: tuple[str, ...] = ()) -> Any:
    """``value`` validated by the pydantic ``model`` (training.schema); its first problem as one ConfigError line."""
    from buv_gym.schema import validate

    return validate(model, value, where, ConfigError, valid_extra)


def check_env_kwargs(env_kwargs: Any, where: str = "env_kwargs") -> dict[str, Any]:
    """The env kwargs, checked by building the env's task as ``gym.make`` does (unknown names, bad
    values and vehicles that do not float or are too stiff for the integration all fail)."""
    from buv_gym.envs.config import TaskConfig
    from buv_gym.envs.task import DepthTask

    if not isinstance(env_kwargs, Mapping):
        raise ConfigError(f"{where} must be a mapping of BUVDepth-v0 arguments, got {env_kwargs!r}")
    bad = [k for k in env_kwargs if not isinstance(k, str)]
    if bad:
        raise ConfigError(f"{where} keys must be argument names, got {bad!r}")
    try:
        DepthTask(TaskConfig.from_kwargs(**dict(env_kwargs)), 1)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: {exc}") from None
    return dict(env_kwargs)


def check_hyperparams(algo: str, hp: Any, where: str) -> dict[str, Any]:
    """The algorithm part of a hyperparameter set (policy, policy_kwargs and algorithm keys), checked
    against ``training.schema.HYPERPARAMS[algo]``; the keys given, in their order."""
    from training.schema import HYPERPARAMS

    if not isinstance(hp, Mapping):
        raise ConfigError(f"{where} must be a mapping, got {hp!r}")
    return validated(HYPERPARAMS[algo], hp, where, RUN_KEYS).given(hp)


# -- the run's configuration --------------------------------------------------------------
@dataclass
class RunConfig:
    """Everything a run is built from; ``config.yaml`` in the run directory holds it."""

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
    frame_stack: int = 1  # the policy sees the last frame_stack observations (SB3's VecFrameStack); 1: none
    setpoint_rate: bool = False  # each observation with the setpoint's rate appended (training.models.SetpointRate)
    velocity_lowpass: float = 0.0  # s: the velocity inputs low-passed (training.models.VelocityLowpass); 0: not

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Any, where: str) -> RunConfig:
        """A config read back from ``config.yaml``, checked like a new one."""
        from training.schema import StoredRun

        if not isinstance(data, Mapping):
            raise ConfigError(f"{where} is not a run configuration (expected a mapping, got {type(data).__name__})")
        run = validated(StoredRun, data, where).given(data)
        run["hyperparams"] = check_hyperparams(run["algo"], run["hyperparams"], f"{where}: hyperparams")
        run["env_kwargs"] = check_env_kwargs(run["env_kwargs"], f"{where}: env_kwargs")
        return cls(**{f.name: run[f.name] for f in fields(cls) if f.name in run})  # older runs: no frame_stack


def check_seed(value: Any, name: str = "seed") -> int:
    try:
        return count(name, value, 0, MAX_SEED)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def load_hyperparams(algo: str, path: str | Path | None = None, env_id: str = ENV_ID) -> dict[str, Any]:
    """The ``env_id`` section of a hyperparameter file (default ``hyperparams/<algo>.yml``), unchecked."""
    p = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    data = read_yaml(p, "hyperparameter file")
    if not isinstance(data, dict) or env_id not in data or not isinstance(data[env_id], dict):
        raise ConfigError(f"{p} has no mapping for {env_id!r} (top-level keys are env ids)")
    section = from_zoo(data[env_id], str(p))
    run = data.get(RUN_SECTION)
    if run is None:
        return section
    # the keys checked here, their values where the run is resolved (resolve_config)
    from training.schema import RunSection

    run = validated(RunSection, run, f"{p}: {RUN_SECTION}").given(run)
    both = sorted(k for k in run if k in section)
    if both:
        raise ConfigError(f"{p}: {', '.join(both)} given both under {env_id} and under {RUN_SECTION}")
    return {**section, **run}


def resolve_config(
    algo: str,
    seed: int,
    timesteps: int | None,
    hyperparams_file: str | Path | None,
    env_kwargs_cli: Mapping[str, Any],
    n_envs: int | None = None,
    vec_env: str | None = None,
    eval_freq: int | None = None,
    eval_episodes: int = 4,
    checkpoint_freq: int = 50_000,
) -> RunConfig:
    """A new run's configuration: the YAML file, then the command line on top; checked whole.
    ``eval_freq`` None: EVALUATIONS evaluations over the run; ``eval_episodes``: episodes per case of the
    selection suite."""
    if algo not in ALGOS:
        raise ConfigError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}")
    where = str(hyperparams_file) if hyperparams_file is not None else str(HYPERPARAMS_DIR / f"{algo}.yml")
    hp = load_hyperparams(algo, hyperparams_file)
    bad_keys = [k for k in hp if not isinstance(k, str)]
    if bad_keys:
        raise ConfigError(f"hyperparameter keys must be names, got {bad_keys!r} in {where}")
    from training.schema import FILES

    section = validated(FILES[algo], hp, where).given(hp)
    env_kwargs = {**(section.pop("env_kwargs", None) or {}), **env_kwargs_cli}
    env_kwargs = check_env_kwargs(env_kwargs, f"{where}: env_kwargs" if not env_kwargs_cli else "env kwargs")
    try:
        total = count("--timesteps", timesteps, 1, MAX_TIMESTEPS) if timesteps is not None else None
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    yaml_total = section.pop("n_timesteps", 1_000_000)
    kind = section.pop("vec_env", "native")
    yaml_n = section.pop("n_envs", 1)
    threads = section.pop("torch_threads", 1)
    normalize = section.pop("normalize", None)
    frame_stack = section.pop("frame_stack", 1)
    rate = section.pop("setpoint_rate", False)
    lowpass = float(section.pop("velocity_lowpass", 0.0))
    hyperparams = section  # the algorithm's keys, policy and policy_kwargs
    total = total if total is not None else yaml_total
    if eval_freq is None:
        eval_freq = max(1, -(-total // EVALUATIONS))
    return RunConfig(
        algo=algo,
        seed=check_seed(seed, "--seed"),
        total_timesteps=total,
        hyperparams=hyperparams,
        env_kwargs=env_kwargs,
        n_envs=n_envs if n_envs is not None else yaml_n,
        vec_env=vec_env if vec_env is not None else kind,
        normalize=normalize,
        eval_freq=eval_freq,
        eval_episodes=eval_episodes,
        checkpoint_freq=checkpoint_freq,
        torch_threads=threads,
        frame_stack=frame_stack,
        setpoint_rate=rate,
        velocity_lowpass=lowpass,
    )


def load_run_config(run_dir: Path) -> RunConfig:
    """The configuration stored in ``run_dir/config.yaml``, checked."""
    p = run_dir / "config.yaml"
    if not run_dir.is_dir():
        raise ConfigError(f"{run_dir} is not a run directory (no such folder)")
    if not p.is_file():
        raise ConfigError(f"{run_dir} is not a run directory (no config.yaml)")
    return RunConfig.from_dict(read_yaml(p, "run configuration"), str(p))


def rollout_size(cfg: RunConfig) -> int:
    """Env steps the algorithm collects between two checks of the step budget.

    ``learn`` stops at the first multiple of this at or beyond the requested total, so a run
    trains a little more than asked unless the total is a multiple.
    """
    hp = cfg.hyperparams
    if cfg.algo in ("ppo", "ppo_lstm"):
        return int(hp.get("n_steps", 2048 if cfg.algo == "ppo" else 128)) * cfg.n_envs
    return int(hp.get("train_freq", 1)) * cfg.n_envs


def steps_to_train(cfg: RunConfig, done: int = 0) -> int:
    """The step count the run will reach: ``done`` plus whole rollouts up to at least the total."""
    size = rollout_size(cfg)
    remaining = max(0, cfg.total_timesteps - done)
    return done + math.ceil(remaining / size) * size


def training_env_kwargs(algo: str = "ppo") -> dict[str, Any]:
    """The training distribution: the env kwargs of the shipped hyperparameter file of ``algo``."""
    return dict(load_hyperparams(algo).get("env_kwargs") or {})
