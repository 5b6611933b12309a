"""A training run's configuration: the hyperparameter YAML files, checked whole, and ``config.yaml``.

The YAML files are rl-baselines3-zoo style: top-level keys are env ids, and under
``BUVDepth-v0`` every key is either a run-level key (:data:`RUN_KEYS`) or an argument of
the stable-baselines3 algorithm that this project supports (:data:`ALGO_KEYS`). Every key,
at every level (``normalize``, ``policy_kwargs``, ``env_kwargs``, ``vehicle``), is checked
against its list and every value against its kind and range before anything is built or
written, so a typo fails in one line instead of being ignored or failing an hour later.

Only the standard library is imported at module level (the CLI lists :data:`ALGOS` on a
plain install); PyYAML is imported where a file is read.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from buv_gym.validation import flag, number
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

ENV_ID = "BUVDepth-v0"
HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
# the algorithms with a shipped hyperparameter file; A2C and DDPG are not offered (no tuned file).
# ppo_lstm is sb3-contrib's RecurrentPPO: PPO with an LSTM in the policy (a memory of the episode)
ALGOS = ("ppo", "sac", "td3", "ppo_lstm")
POLICIES = {"ppo": "MlpPolicy", "sac": "MlpPolicy", "td3": "MlpPolicy", "ppo_lstm": "MlpLstmPolicy"}
VEC_KINDS = ("native", "dummy", "subproc")
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")
MAX_TIMESTEPS = 10**10  # 10 billion env steps: days of training on this project's machines
MAX_N_ENVS = 65_536
MAX_SEED = 2**32 - 1 - MAX_N_ENVS  # NumPy's legacy seeding takes < 2**32; sub-env i gets seed + i
MAX_TORCH_THREADS = 256
EVALUATIONS = 20  # evaluations over a run unless --eval-freq says otherwise
# the packages of the train extra that the commands import (checked by buv_gym.args.missing_modules)
TRAIN_MODULES = ("yaml", "torch", "stable_baselines3", "tqdm", "rich")


Check = Callable[[str, Any], Any]


# -- value checks (name, value) -> the value to use ---------------------------------------
def _num(lo: float, hi: float, lo_open: bool = False) -> Check:
    return lambda name, v: number(name, v, lo, hi, lo_open=lo_open)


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


def _int(lo: int, hi: int) -> Check:
    return lambda name, v: count(name, v, lo, hi)


def _bool(name: str, v: Any) -> bool:
    return flag(name, v)


def _optional(check: Check) -> Check:
    return lambda name, v: None if v is None else check(name, v)


def _schedule(name: str, v: Any) -> float | str:
    """A number > 0, or ``lin_<number>``: decaying linearly from that number to 0 (rl-zoo style)."""
    if isinstance(v, str) and v.startswith("lin_"):
        try:
            start = float(v[4:])
        except ValueError:
            start = math.nan
        if not (math.isfinite(start) and start > 0):
            raise ValueError(f"{name} must be a number > 0 or lin_<number > 0>, got {v!r}")
        return v
    if isinstance(v, str):
        raise ValueError(f"{name} must be a number > 0 or lin_<number > 0>, got {v!r}")
    return number(name, v, 0.0, 1e3, lo_open=True)


def _gradient_steps(name: str, v: Any) -> int:
    n = count(name, v, -1, 10_000)
    if n == 0:
        raise ValueError(f"{name} must be >= 1, or -1 (as many as env steps), got 0")
    return n


def _sac_ent_coef(name: str, v: Any) -> float | str:
    if isinstance(v, str):
        if v == "auto" or (v.startswith("auto_") and _is_positive_number(v[5:])):
            return v
        raise ValueError(f"{name} must be a number > 0, 'auto' or 'auto_<initial value>', got {v!r}")
    return number(name, v, 0.0, 100.0, lo_open=True)


def _target_entropy(name: str, v: Any) -> float | str:
    if v == "auto":
        return v
    return number(name, v, -1e3, 1e3)


def _is_positive_number(text: str) -> bool:
    try:
        x = float(text)
    except ValueError:
        return False
    return math.isfinite(x) and x > 0


def _choice(*options: str) -> Check:
    def check(name: str, v: Any) -> str:
        if not isinstance(v, str) or v not in options:
            raise ValueError(f"{name} must be one of {', '.join(options)}, got {v!r}")
        return v

    return check


def _layers(name: str, v: Any) -> list[int]:
    if not isinstance(v, list) or not v:
        raise ValueError(f"{name} must be a non-empty list of layer sizes, got {v!r}")
    return [count(f"{name}[{i}]", x, 1, 65_536) for i, x in enumerate(v)]


def _net_arch(heads: tuple[str, ...]) -> Check:
    def check(name: str, v: Any) -> Any:
        if isinstance(v, Mapping):
            bad = sorted(set(v) - set(heads), key=str)
            if bad:
                raise ValueError(f"unknown key(s) {', '.join(map(repr, bad))} in {name}; valid: {', '.join(heads)}")
            return {k: _layers(f"{name}.{k}", x) for k, x in v.items()}
        return _layers(name, v)

    return check


GAMMA = _num(0.0, 1.0, lo_open=True)
COMMON = {
    "learning_rate": _schedule,
    "batch_size": _int(1, 2**24),
    "gamma": GAMMA,
    "stats_window_size": _int(1, 10**6),
}
OFF_POLICY = {
    **COMMON,
    "buffer_size": _int(1, 10**8),
    "learning_starts": _int(0, 10**9),
    "tau": _num(0.0, 1.0, lo_open=True),
    "train_freq": _int(1, 10**6),
    "gradient_steps": _gradient_steps,
    "optimize_memory_usage": _bool,
    "action_noise_std": _num(0.0, 10.0),  # Gaussian exploration noise on the scaled action (ours)
}
ALGO_KEYS: dict[str, dict[str, Check]] = {
    "ppo": {
        **COMMON,
        "n_steps": _int(1, 2**20),
        "n_epochs": _int(1, 1000),
        "gae_lambda": _num(0.0, 1.0),
        "clip_range": _schedule,
        "clip_range_vf": _optional(_schedule),
        "normalize_advantage": _bool,
        "ent_coef": _num(0.0, 10.0),
        "vf_coef": _num(0.0, 100.0),
        "max_grad_norm": _num(0.0, 1e6, lo_open=True),
        "use_sde": _bool,
        "sde_sample_freq": _int(-1, 10**6),
        "target_kl": _optional(_num(0.0, 10.0, lo_open=True)),
    },
    "sac": {
        **OFF_POLICY,
        "ent_coef": _sac_ent_coef,
        "target_update_interval": _int(1, 10**6),
        "target_entropy": _target_entropy,
        "use_sde": _bool,
        "sde_sample_freq": _int(-1, 10**6),
        "use_sde_at_warmup": _bool,
    },
    "td3": {
        **OFF_POLICY,
        "policy_delay": _int(1, 1000),
        "target_policy_noise": _num(0.0, 10.0),
        "target_noise_clip": _num(0.0, 10.0),
    },
}
ALGO_KEYS["ppo_lstm"] = dict(ALGO_KEYS["ppo"])
POLICY_KEYS: dict[str, dict[str, Check]] = {
    "ppo": {
        "net_arch": _net_arch(("pi", "vf")),
        "activation_fn": _choice(*ACTIVATIONS),
        "log_std_init": _num(-20.0, 20.0),
        "ortho_init": _bool,
        "use_expln": _bool,
        "squash_output": _bool,
        "full_std": _bool,
        "share_features_extractor": _bool,
    },
    "sac": {
        "net_arch": _net_arch(("pi", "qf")),
        "activation_fn": _choice(*ACTIVATIONS),
        "log_std_init": _num(-20.0, 20.0),
        "use_expln": _bool,
        "n_critics": _int(1, 10),
        "share_features_extractor": _bool,
    },
    "td3": {
        "net_arch": _net_arch(("pi", "qf")),
        "activation_fn": _choice(*ACTIVATIONS),
        "n_critics": _int(1, 10),
        "share_features_extractor": _bool,
    },
}
POLICY_KEYS["ppo_lstm"] = {
    **POLICY_KEYS["ppo"],
    "lstm_hidden_size": _int(1, 4096),
    "n_lstm_layers": _int(1, 8),
    "shared_lstm": _bool,
    "enable_critic_lstm": _bool,
}
# VecNormalize's arguments (``training`` is set by the run: on for training, off for evaluation)
NORMALIZE_KEYS: dict[str, Check] = {
    "norm_obs": _bool,
    "norm_reward": _bool,
    "clip_obs": _num(0.0, 1e6, lo_open=True),
    "clip_reward": _num(0.0, 1e6, lo_open=True),
    "gamma": GAMMA,
    "epsilon": _num(0.0, 1.0, lo_open=True),
}
# run-level keys of a hyperparameter file (the rest go to the algorithm)
RUN_KEYS = ("n_timesteps", "n_envs", "vec_env", "torch_threads", "normalize", "env_kwargs", "policy", "policy_kwargs")


def _mapping(name: str, value: Any, allowed: Mapping[str, Check]) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise ConfigError(f"{name} must be a mapping, got {value!r}")
    bad = sorted((k for k in value if k not in allowed), key=str)
    if bad:
        raise ConfigError(
            f"unknown key(s) {', '.join(map(repr, bad))} in {name}; valid keys: {', '.join(sorted(allowed))}"
        )
    out = {}
    for k, v in value.items():
        try:
            out[k] = allowed[k](f"{name}.{k}", v)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
    return out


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
    """The algorithm part of a hyperparameter set (policy, policy_kwargs and algorithm keys), checked."""
    if not isinstance(hp, Mapping):
        raise ConfigError(f"{where} must be a mapping, got {hp!r}")
    algo_keys = ALGO_KEYS[algo]
    allowed = set(algo_keys) | {"policy", "policy_kwargs"}
    bad = sorted((k for k in hp if k not in allowed), key=str)
    if bad:
        raise ConfigError(
            f"unknown key(s) {', '.join(map(repr, bad))} in {where} for {algo}; valid keys: "
            f"{', '.join(sorted(allowed | set(RUN_KEYS)))}"
        )
    out: dict[str, Any] = {}
    for k, v in hp.items():
        if k == "policy":
            if v != POLICIES[algo]:
                raise ConfigError(
                    f"{where}: policy must be {POLICIES[algo]} for {algo} (the observation is a vector), got {v!r}"
                )
            out[k] = v
        elif k == "policy_kwargs":
            out[k] = _mapping(f"{where}: policy_kwargs", v or {}, POLICY_KEYS[algo])
        else:
            try:
                out[k] = algo_keys[k](f"{where}: {k}", v)
            except ValueError as exc:
                raise ConfigError(str(exc)) from None
    return out


def check_normalize(value: Any, where: str) -> dict[str, Any] | None:
    """``normalize``: true (VecNormalize's defaults), false/absent (none) or a mapping of its arguments."""
    if value is None or value is False:
        return None
    if value is True:
        return {}
    return _mapping(where, value, NORMALIZE_KEYS)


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

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Any, where: str) -> RunConfig:
        """A config read back from ``config.yaml``, checked like a new one."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"{where} is not a run configuration (expected a mapping, got {type(data).__name__})")
        names = [f.name for f in fields(cls)]
        missing = [n for n in names if n not in data]
        extra = sorted((k for k in data if k not in names), key=str)
        if missing or extra:
            parts = ([f"missing {', '.join(missing)}"] if missing else []) + (
                [f"unknown {', '.join(map(str, extra))}"] if extra else []
            )
            raise ConfigError(f"{where} is not a valid run configuration ({'; '.join(parts)})")
        algo = data["algo"]
        if algo not in ALGOS:
            raise ConfigError(f"{where}: algo must be one of {', '.join(ALGOS)}, got {algo!r}")
        try:
            cfg = cls(
                algo=algo,
                seed=check_seed(data["seed"], f"{where}: seed"),
                total_timesteps=count(f"{where}: total_timesteps", data["total_timesteps"], 1, MAX_TIMESTEPS),
                hyperparams=check_hyperparams(algo, data["hyperparams"], f"{where}: hyperparams"),
                env_kwargs=check_env_kwargs(data["env_kwargs"], f"{where}: env_kwargs"),
                n_envs=count(f"{where}: n_envs", data["n_envs"], 1, MAX_N_ENVS),
                vec_env=_choice(*VEC_KINDS)(f"{where}: vec_env", data["vec_env"]),
                normalize=check_normalize(data["normalize"], f"{where}: normalize"),
                eval_freq=count(f"{where}: eval_freq", data["eval_freq"], 1, MAX_TIMESTEPS),
                eval_episodes=count(f"{where}: eval_episodes", data["eval_episodes"], 1, 100_000),
                checkpoint_freq=count(f"{where}: checkpoint_freq", data["checkpoint_freq"], 1, MAX_TIMESTEPS),
                torch_threads=count(f"{where}: torch_threads", data["torch_threads"], 1, MAX_TORCH_THREADS),
            )
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        return cfg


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
    run = _mapping(f"{p}: {RUN_SECTION}", run, dict.fromkeys(RUN_SECTION_KEYS, lambda _name, v: v))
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
    env_kwargs = hp.pop("env_kwargs", None) or {}
    if not isinstance(env_kwargs, Mapping):
        raise ConfigError(f"{where}: env_kwargs must be a mapping of BUVDepth-v0 arguments, got {env_kwargs!r}")
    env_kwargs = {**env_kwargs, **env_kwargs_cli}
    env_kwargs = check_env_kwargs(env_kwargs, f"{where}: env_kwargs" if not env_kwargs_cli else "env kwargs")
    try:
        total = count("--timesteps", timesteps, 1, MAX_TIMESTEPS) if timesteps is not None else None
        yaml_total = count(f"{where}: n_timesteps", hp.pop("n_timesteps", 1_000_000), 1, MAX_TIMESTEPS)
        kind = _choice(*VEC_KINDS)(f"{where}: vec_env", hp.pop("vec_env", "native"))
        yaml_n = count(f"{where}: n_envs", hp.pop("n_envs", 1), 1, MAX_N_ENVS)
        threads = count(f"{where}: torch_threads", hp.pop("torch_threads", 1), 1, MAX_TORCH_THREADS)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    normalize = check_normalize(hp.pop("normalize", None), f"{where}: normalize")
    hyperparams = check_hyperparams(algo, hp, where)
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
