"""The schemas of a run's files on pydantic: a hyperparameter file's ``BUVDepth-v0`` section per
algorithm, its ``buv-gym`` section, and a run directory's ``config.yaml``.

Each key an algorithm takes is a field with its kind and range; every level (``normalize``,
``policy_kwargs``, its ``net_arch``) is a model that refuses unknown keys. The checks in
:mod:`training.config` validate against these models and turn the first problem into one
:class:`~training.files.ConfigError` line that names the key by its location.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import AfterValidator, BeforeValidator, Field, create_model

from buv_gym.schema import Flag, Model, choice, either, fail, real, whole
from training.names import (
    ACTIVATIONS,
    ALGOS,
    MAX_FRAME_STACK,
    MAX_N_ENVS,
    MAX_SEED,
    MAX_TIMESTEPS,
    MAX_TORCH_THREADS,
    MAX_VELOCITY_LOWPASS,
    POLICIES,
    VEC_KINDS,
)

UNSET: Any = None  # a key the file leaves out keeps the library's default (defaults are not validated)


def _positive(text: str) -> bool:
    try:
        x = float(text)
    except ValueError:
        return False
    return math.isfinite(x) and x > 0


def _lin(v: str) -> str:
    if not (v.startswith("lin_") and _positive(v[4:])):
        raise fail(f"must be a number > 0 or lin_<number > 0>, got {v!r}")
    return v


def _auto(v: str) -> str:
    if not (v == "auto" or (v.startswith("auto_") and _positive(v[5:]))):
        raise fail(f"must be a number > 0, 'auto' or 'auto_<initial value>', got {v!r}")
    return v


def _kind(v: Any) -> str:
    return "text" if isinstance(v, str) else "number"


def _not_zero(v: int) -> int:
    if v == 0:
        raise fail("must be >= 1, or -1 (as many as env steps), got 0")
    return v


# a number > 0 or ``lin_<number>``: decaying linearly from that number to 0 (rl-zoo style)
Schedule = either({"number": real(0.0, 1e3, lo_open=True), "text": Annotated[str, AfterValidator(_lin)]}, _kind)
SacEntCoef = either({"number": real(0.0, 100.0, lo_open=True), "text": Annotated[str, AfterValidator(_auto)]}, _kind)
TargetEntropy = either({"number": real(-1e3, 1e3), "text": choice("auto")}, _kind)
GradientSteps = Annotated[whole(-1, 10_000), AfterValidator(_not_zero)]
Gamma = real(0.0, 1.0, lo_open=True)
Layers = Annotated[list[whole(1, 65_536)], Field(min_length=1, description="layer sizes")]  # type: ignore[misc]


# -- the algorithms' keys ----------------------------------------------------------------------
class Common(Model):
    learning_rate: Schedule = UNSET
    batch_size: whole(1, 2**24) = UNSET
    gamma: Gamma = UNSET
    stats_window_size: whole(1, 10**6) = UNSET


class OnPolicy(Common):
    n_steps: whole(1, 2**20) = UNSET
    n_epochs: whole(1, 1000) = UNSET
    gae_lambda: real(0.0, 1.0) = UNSET
    clip_range: Schedule = UNSET
    clip_range_vf: Schedule | None = UNSET
    normalize_advantage: Flag = UNSET
    ent_coef: real(0.0, 10.0) = UNSET
    vf_coef: real(0.0, 100.0) = UNSET
    max_grad_norm: real(0.0, 1e6, lo_open=True) = UNSET
    use_sde: Flag = UNSET
    sde_sample_freq: whole(-1, 10**6) = UNSET
    target_kl: real(0.0, 10.0, lo_open=True) | None = UNSET


class OffPolicy(Common):
    buffer_size: whole(1, 10**8) = UNSET
    learning_starts: whole(0, 10**9) = UNSET
    tau: real(0.0, 1.0, lo_open=True) = UNSET
    train_freq: whole(1, 10**6) = UNSET
    gradient_steps: GradientSteps = UNSET
    optimize_memory_usage: Flag = UNSET
    action_noise_std: real(0.0, 10.0) = UNSET  # Gaussian noise on the scaled action (ours)


class SacKeys(OffPolicy):
    ent_coef: SacEntCoef = UNSET
    target_update_interval: whole(1, 10**6) = UNSET
    target_entropy: TargetEntropy = UNSET
    use_sde: Flag = UNSET
    sde_sample_freq: whole(-1, 10**6) = UNSET
    use_sde_at_warmup: Flag = UNSET


class Td3Keys(OffPolicy):
    policy_delay: whole(1, 1000) = UNSET
    target_policy_noise: real(0.0, 10.0) = UNSET
    target_noise_clip: real(0.0, 10.0) = UNSET


# -- the policies' keys ------------------------------------------------------------------------
class ActorCriticHeads(Model):
    pi: Layers = UNSET
    vf: Layers = UNSET


class ActorQHeads(Model):
    pi: Layers = UNSET
    qf: Layers = UNSET


def _arch(heads: type[Model]) -> Any:
    return either({"layers": Layers, "heads": heads}, lambda v: "heads" if isinstance(v, (dict, Model)) else "layers")


class PpoPolicy(Model):
    net_arch: _arch(ActorCriticHeads) = UNSET
    activation_fn: choice(*ACTIVATIONS) = UNSET
    log_std_init: real(-20.0, 20.0) = UNSET
    ortho_init: Flag = UNSET
    use_expln: Flag = UNSET
    squash_output: Flag = UNSET
    full_std: Flag = UNSET
    share_features_extractor: Flag = UNSET


class LstmPolicy(PpoPolicy):
    lstm_hidden_size: whole(1, 4096) = UNSET
    n_lstm_layers: whole(1, 8) = UNSET
    shared_lstm: Flag = UNSET
    enable_critic_lstm: Flag = UNSET


class SacPolicy(Model):
    net_arch: _arch(ActorQHeads) = UNSET
    activation_fn: choice(*ACTIVATIONS) = UNSET
    log_std_init: real(-20.0, 20.0) = UNSET
    use_expln: Flag = UNSET
    n_critics: whole(1, 10) = UNSET
    share_features_extractor: Flag = UNSET


class Td3Policy(Model):
    net_arch: _arch(ActorQHeads) = UNSET
    activation_fn: choice(*ACTIVATIONS) = UNSET
    n_critics: whole(1, 10) = UNSET
    share_features_extractor: Flag = UNSET


def _empty(v: Any) -> Any:
    return {} if v is None else v


def _policy(name: str) -> Any:
    return Annotated[choice(name), Field(description="the observation is a vector")]


def _hyper(algo: str, keys: type[Model], policy_kwargs: type[Model]) -> type[Model]:
    """An algorithm's hyperparameters: its keys, the policy and the policy's keys (None: none given)."""
    name = {"ppo": "Ppo", "ppo_lstm": "Lstm", "sac": "Sac", "td3": "Td3"}[algo] + "Hyper"
    return create_model(
        name,
        __base__=keys,
        __module__=__name__,
        policy=(_policy(POLICIES[algo]), UNSET),
        policy_kwargs=(Annotated[policy_kwargs, BeforeValidator(_empty)], UNSET),  # type: ignore[arg-type]
    )


HYPERPARAMS: dict[str, type[Model]] = {
    "ppo": _hyper("ppo", OnPolicy, PpoPolicy),
    "ppo_lstm": _hyper("ppo_lstm", OnPolicy, LstmPolicy),
    "sac": _hyper("sac", SacKeys, SacPolicy),
    "td3": _hyper("td3", Td3Keys, Td3Policy),
}


# -- VecNormalize and the run-level keys ------------------------------------------------------
class Normalize(Model):
    """VecNormalize's arguments (``training`` is set by the run: on for training, off for evaluation)."""

    norm_obs: Flag = UNSET
    norm_reward: Flag = UNSET
    clip_obs: real(0.0, 1e6, lo_open=True) = UNSET
    clip_reward: real(0.0, 1e6, lo_open=True) = UNSET
    gamma: Gamma = UNSET
    epsilon: real(0.0, 1.0, lo_open=True) = UNSET


def _normalize(v: Any) -> Any:
    """true: VecNormalize's defaults; false or absent: none; else a mapping of its arguments."""
    if v is None or v is False:
        return None
    return {} if v is True else v


NormalizeField = Annotated[Normalize | None, BeforeValidator(_normalize)]
Timesteps = whole(1, MAX_TIMESTEPS)
NEnvs = whole(1, MAX_N_ENVS)
Threads = whole(1, MAX_TORCH_THREADS)
FrameStack = whole(1, MAX_FRAME_STACK)
Lowpass = real(0.0, MAX_VELOCITY_LOWPASS)  # s; 0: none


class RunKeys(Model):
    """The keys of a hyperparameter file that set up the run rather than the algorithm."""

    n_timesteps: Timesteps = UNSET
    n_envs: NEnvs = UNSET
    vec_env: choice(*VEC_KINDS) = UNSET
    torch_threads: Threads = UNSET
    normalize: NormalizeField = UNSET
    frame_stack: FrameStack = UNSET
    setpoint_rate: Flag = UNSET
    velocity_lowpass: Lowpass = UNSET
    env_kwargs: Annotated[dict[str, Any] | None, Field(description="BUVDepth-v0's arguments")] = UNSET


class RunSection(Model):
    """The ``buv-gym`` section of an rl-zoo3 style file: this project's run settings (values checked
    with the rest of the run)."""

    vec_env: Any = UNSET
    torch_threads: Any = UNSET
    setpoint_rate: Any = UNSET
    velocity_lowpass: Any = UNSET


# a file's BUVDepth-v0 section: the run-level keys and one algorithm's
FILES: dict[str, type[Model]] = {
    algo: type(f"{model.__name__}File", (model, RunKeys), {"__module__": __name__})
    for algo, model in HYPERPARAMS.items()
}


class StoredRun(Model):
    """A run directory's ``config.yaml`` (:class:`training.config.RunConfig`); ``hyperparams`` and
    ``env_kwargs`` are checked against the algorithm's model and the env after this one."""

    algo: choice(*ALGOS)
    seed: whole(0, MAX_SEED)
    total_timesteps: Timesteps
    hyperparams: dict[str, Any]
    env_kwargs: dict[str, Any]
    n_envs: NEnvs
    vec_env: choice(*VEC_KINDS)
    normalize: Normalize | None
    eval_freq: Timesteps
    eval_episodes: whole(1, 100_000)
    checkpoint_freq: Timesteps
    torch_threads: Threads
    frame_stack: FrameStack = 1  # absent from the runs made before it existed
    setpoint_rate: Flag = False  # the same
    velocity_lowpass: Lowpass = 0.0  # the same
