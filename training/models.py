"""Loading saved stable-baselines3 models and VecNormalize statistics, with one-line errors.

A model file may be truncated, empty, random bytes, a zip without weights, or a model of
another environment; a VecNormalize file may be any pickle. Each case raises
:class:`ModelFileError` naming the file and what is wrong with it, before the model is used.
"""

from __future__ import annotations

import json
import math
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from training.config import ConfigError, read_yaml
from training.names import ALGOS, MAX_FRAME_STACK

# what the SB3 zip format holds: "data" (JSON: class, spaces, hyperparameters) and the weights
REQUIRED_MEMBERS = ("data", "policy.pth")


class ModelFileError(ConfigError):
    """A model, checkpoint or VecNormalize file that cannot be used; the message names it."""


def algo_class(name: str) -> Any:
    """The SB3 class of one of ALGOS; ``ppo_lstm`` is sb3-contrib's RecurrentPPO (an LSTM policy)."""
    if name == "ppo_lstm":
        try:
            from sb3_contrib import RecurrentPPO
        except ImportError:
            raise ConfigError("ppo_lstm needs sb3-contrib (RecurrentPPO): pip install -e '.[train]'") from None
        return RecurrentPPO
    import stable_baselines3 as sb3

    return getattr(sb3, name.upper())


def run_configs(path: Path) -> list[Path]:
    """The run configurations that may describe the model at ``path``, nearest first: ``config.yaml``
    beside it (a shipped policy) or one folder up (a run's ``best/best_model.zip``)."""
    return [cfg for cfg in (path.parent / "config.yaml", path.parent.parent / "config.yaml") if cfg.is_file()]


def trained_interface(path: str | Path) -> tuple[dict[str, Any], Path | None]:
    """The env's policy-interface arguments (:data:`buv_gym.envs.config.POLICY_INTERFACE`) that the
    model at ``path`` was trained with, from its run's config.yaml, and that file (None: no config
    found, the env's defaults apply). A config that cannot be read raises :class:`ModelFileError`."""
    from buv_gym.envs.config import TaskConfig, policy_interface

    found = run_configs(Path(path))
    if not found:
        return {}, None
    cfg = found[0]
    try:
        data = read_yaml(cfg, "run configuration")
    except ConfigError as exc:
        raise ModelFileError(str(exc)) from None
    kw = data.get("env_kwargs") if isinstance(data, dict) else None
    if not isinstance(kw, dict):
        raise ModelFileError(f"{cfg}: a run configuration with an env_kwargs mapping was expected beside the model")
    over = policy_interface(kw)
    try:
        TaskConfig(**over)
    except (TypeError, ValueError) as exc:
        raise ModelFileError(f"{cfg}: env_kwargs: {exc}") from None
    return over, cfg


def model_algo(path: Path) -> str:
    """Which of :data:`ALGOS` saved ``path``: from the run's config.yaml if any, else from the file."""
    data = zip_data(path)
    for cfg in run_configs(path):
        try:
            algo = (read_yaml(cfg, "run configuration") or {}).get("algo")
        except (ConfigError, AttributeError):
            algo = None
        if isinstance(algo, str) and algo in ALGOS and _looks_like(data, algo):
            return algo
    for algo in ALGOS:
        if _looks_like(data, algo):
            return algo
    raise ModelFileError(f"{path}: a stable-baselines3 model of an algorithm this project does not train")


def _looks_like(data: dict[str, Any], algo: str) -> bool:
    keys = {"ppo": "n_epochs", "ppo_lstm": "n_epochs", "sac": "target_entropy", "td3": "policy_delay"}
    if keys[algo] not in data:
        return False
    if algo in ("ppo", "ppo_lstm"):  # RecurrentPPO (sb3-contrib) saves PPO's keys and a recurrent policy class
        recurrent = "Recurrent" in json.dumps(data.get("policy_class", ""))
        return recurrent == (algo == "ppo_lstm")
    return True


def zip_data(path: Path) -> dict[str, Any]:
    """The JSON ``data`` of an SB3 model file, after checking the archive is whole."""
    if not path.exists():
        raise ModelFileError(f"model file not found: {path}")
    if not path.is_file():
        raise ModelFileError(f"{path} is not a file")
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
            missing = [m for m in REQUIRED_MEMBERS if m not in names]
            if missing:
                raise ModelFileError(
                    f"{path} is not a complete stable-baselines3 model file (no {', '.join(missing)} inside)"
                )
            bad = z.testzip()
            if bad is not None:
                raise ModelFileError(f"{path} is corrupt ({bad} fails its checksum)")
            data = json.loads(z.read("data").decode("utf-8"))
    except ModelFileError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError, ValueError, UnicodeDecodeError) as exc:
        raise ModelFileError(f"{path} is not a stable-baselines3 model file ({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict):
        raise ModelFileError(f"{path} is not a stable-baselines3 model file (its data is not a mapping)")
    return data


def load_model(path: str | Path, algo: str | None = None, env: Any = None, **kwargs: Any) -> Any:
    """The SB3 model in ``path`` (on the CPU), checked to be one of BUVDepth-v0's shape."""
    from buv_gym.envs.task import OBS_DIM

    path = Path(path)
    name = algo or model_algo(path)
    if algo is not None:
        zip_data(path)
    cls = algo_class(name)
    try:
        model = cls.load(path, env=env, device="cpu", **kwargs)
    except Exception as exc:  # a file-format boundary: whatever fails inside SB3 or torch, the file is bad
        first = str(exc).splitlines()[0] if str(exc) else ""
        raise ModelFileError(f"{path}: cannot load the {name.upper()} model ({type(exc).__name__}: {first})") from None
    import torch

    params = model.policy.state_dict()
    bad = [name for name, t in params.items() if torch.is_floating_point(t) and not bool(torch.isfinite(t).all())]
    if bad:
        raise ModelFileError(f"{path}: the model's weights hold NaN or inf ({', '.join(bad[:3])})")
    obs_shape = getattr(model.observation_space, "shape", None)
    act_shape = getattr(model.action_space, "shape", None)
    d = input_dim(setpoint_rate(model))
    stacks = {(d * k,) for k in range(1, MAX_FRAME_STACK + 1)}
    if obs_shape not in stacks or act_shape not in ((1,), (2,)):
        rate = " with the setpoint rate" if d > OBS_DIM else ""
        raise ModelFileError(
            f"{path}: a model of another environment (observation {obs_shape}, action {act_shape}; "
            f"BUVDepth-v0 has ({d},){rate}, or ({d} k,) for k <= {MAX_FRAME_STACK} stacked observations, "
            "and (1,) or (2,))"
        )
    return model


POLICY_INPUTS = "buv_gym_policy_inputs"  # the model attribute (saved in its file) naming the inputs it was trained on
# m/s: a ramp's rate passes whole (the training missions' are at most 0.4 m/s); a step shows as one period at it
SETPOINT_RATE_BOUND = 1.0


def setpoint_rate(model: Any) -> bool:
    """Whether the loaded ``model`` was trained with the setpoint-rate input (its run's ``setpoint_rate``)."""
    return bool((getattr(model, POLICY_INPUTS, None) or {}).get("setpoint_rate", False))


def velocity_lowpass(model: Any) -> float:
    """The time constant (s) of the low-pass the loaded ``model``'s velocity inputs went through in its
    training (its run's ``velocity_lowpass``); 0: none (every model saved before the key existed)."""
    return float((getattr(model, POLICY_INPUTS, None) or {}).get("velocity_lowpass", 0.0))


def input_dim(rate: bool) -> int:
    """One observation's length as a policy sees it: the env's, and the setpoint rate if it takes it."""
    from buv_gym.envs.task import OBS_DIM

    return OBS_DIM + int(rate)


def frame_stack(model: Any) -> int:
    """How many of the env's observations the loaded ``model`` sees at once (its training's frame_stack)."""
    return int(model.observation_space.shape[0]) // input_dim(setpoint_rate(model))


class SetpointRate:
    """The setpoint's rate over the last control period, ``(s_k - s_(k-1)) / dt`` in m/s, clipped to
    +-:data:`SETPOINT_RATE_BOUND` and 0 on an episode's first observation, appended to each observation.

    It is the setpoint's part of the error difference ``e_k - e_(k-1)`` that PID's derivative and SMC's
    sliding variable are built from: the classical controllers take it from their memory of the last
    error, a memoryless policy from this input. Keeps the last setpoints between calls: :meth:`reset`
    before a new batch of episodes. The training envs' wrapper (``training.train.setpoint_rate_env``)
    and the evaluation (:class:`PolicyInput`) both compute it here."""

    def __init__(self) -> None:
        self._last: np.ndarray | None = None

    def reset(self) -> None:
        self._last = None

    @staticmethod
    def _setpoints(batch: np.ndarray) -> np.ndarray:
        from buv_gym.envs.layout import OBS_NAMES

        return batch[:, OBS_NAMES.index("setpoint")].astype(np.float64)

    @staticmethod
    def _rate(sp: np.ndarray, last: np.ndarray) -> np.ndarray:
        from buv_gym.dynamics.simulator import CONTROL_DT

        return np.clip((sp - last) / CONTROL_DT, -SETPOINT_RATE_BOUND, SETPOINT_RATE_BOUND)

    def __call__(self, observation: Any, episode_start: Any = None) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32)
        batch = obs.reshape(1, -1) if obs.ndim == 1 else obs
        sp = self._setpoints(batch)
        if self._last is None or self._last.shape != sp.shape:
            rate = np.zeros_like(sp)
        else:
            rate = self._rate(sp, self._last)
            if episode_start is not None:
                rate[np.asarray(episode_start, dtype=bool).reshape(sp.shape)] = 0.0
        self._last = sp
        out = np.concatenate([batch, rate.astype(np.float32)[:, None]], axis=1)
        return out[0] if obs.ndim == 1 else out

    def terminal(self, observation: Any, e: int) -> np.ndarray:
        """The last observation of episode ``e`` (SB3's ``terminal_observation``) with its rate, against
        the setpoint before it; the kept setpoints do not change."""
        obs = np.asarray(observation, dtype=np.float32)
        rate = (
            0.0
            if self._last is None
            else float(self._rate(self._setpoints(obs.reshape(1, -1)), self._last[e : e + 1])[0])
        )
        return np.append(obs, np.float32(rate))


# the observation's entries the fins' thrust ripple (at twice the fin frequency) shakes most
LOWPASS_INPUTS = ("depth_rate", "pitch_rate", "surge_speed")


class VelocityLowpass:
    """A first-order low-pass of the velocity inputs (:data:`LOWPASS_INPUTS`), which replace the raw ones:
    ``y_k = y_(k-1) + a (x_k - y_(k-1))``, ``a = dt / (tau + dt)`` with ``dt`` the control period, and
    ``y`` set to the episode's first observation. The fins' thrust ripple (at twice the fin frequency,
    about 4 Hz at hover, sampled at 18 Hz) shakes these entries, and a policy that answers it dithers its
    fins (docs/diag_hold_dither); at ``tau`` = 0.15 s the filter passes a 0.2 Hz manoeuvre with 0.15 s
    of lag and a 4 Hz ripple at a quarter of its size. Like a PID's derivative filter, it is part of the
    controller: the training envs' wrapper (``training.train.velocity_lowpass_env``) and the evaluation
    (:class:`PolicyInput`) both filter here. Keeps the filter's state between calls: :meth:`reset` before
    a new batch of episodes."""

    def __init__(self, tau: float) -> None:
        from buv_gym.dynamics.simulator import CONTROL_DT
        from buv_gym.envs.layout import OBS_NAMES

        if not (math.isfinite(tau) and tau > 0.0):
            raise ValueError(f"velocity_lowpass must be a time constant above 0 s, got {tau!r}")
        self.tau = float(tau)
        self.alpha = CONTROL_DT / (self.tau + CONTROL_DT)
        self.index = [OBS_NAMES.index(n) for n in LOWPASS_INPUTS]
        self._y: np.ndarray | None = None

    def reset(self) -> None:
        self._y = None

    def _step(self, y: np.ndarray, x: np.ndarray) -> np.ndarray:
        return y + self.alpha * (x - y)

    def __call__(self, observation: Any, episode_start: Any = None) -> np.ndarray:
        obs = np.array(observation, dtype=np.float32)  # a copy: the caller's array stays as it was
        batch = obs.reshape(1, -1) if obs.ndim == 1 else obs
        x = batch[:, self.index].astype(np.float64)
        if self._y is None or self._y.shape != x.shape:
            y = x
        else:
            y = self._step(self._y, x)
            if episode_start is not None:
                start = np.asarray(episode_start, dtype=bool).reshape(x.shape[0])
                y[start] = x[start]
        self._y = y
        batch[:, self.index] = y.astype(np.float32)
        return obs

    def terminal(self, observation: Any, e: int) -> np.ndarray:
        """The last observation of episode ``e`` (SB3's ``terminal_observation``), filtered on from the
        state before it; the kept state does not change."""
        obs = np.array(observation, dtype=np.float32)
        if self._y is not None:
            obs[self.index] = self._step(self._y[e], obs[self.index].astype(np.float64)).astype(np.float32)
        return obs


class PolicyInput:
    """What a policy trained here sees, from the env's observations: each with its velocity entries
    low-passed (``lowpass``, the time constant in s, :class:`VelocityLowpass`; 0: not) and the setpoint
    rate appended (``rate``, :class:`SetpointRate`), normalised with VecNormalize's
    statistics (frozen; none: as they are), then the last ``n_stack`` side by side, oldest first, the
    stack of a new episode (``episode_start``) filled with zeros before its first observation. This is
    the training envs' order, SB3's ``VecFrameStack`` on top of ``VecNormalize`` (rl-zoo3's too).

    It keeps the stack between calls: :meth:`reset` before a new batch of episodes."""

    def __init__(self, vecnorm: Any = None, n_stack: int = 1, rate: bool = False, lowpass: float = 0.0) -> None:
        norm = vecnorm is not None and getattr(vecnorm, "norm_obs", False)
        self.mean = np.array(vecnorm.obs_rms.mean, dtype=np.float64) if norm else None  # a copy: frozen
        self.std = np.sqrt(np.asarray(vecnorm.obs_rms.var, dtype=np.float64) + vecnorm.epsilon) if norm else None
        self.clip_obs = float(vecnorm.clip_obs) if norm else 10.0
        self.width = None if self.mean is None else int(self.mean.shape[0])  # values normalised, if any
        self.n_stack = int(n_stack)
        self.rate = SetpointRate() if rate else None
        self.lowpass = VelocityLowpass(lowpass) if lowpass else None
        self._stack: np.ndarray | None = None

    def reset(self) -> None:
        self._stack = None
        if self.rate is not None:
            self.rate.reset()
        if self.lowpass is not None:
            self.lowpass.reset()

    def __call__(self, observation: Any, episode_start: Any = None) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32)
        if self.lowpass is not None:
            obs = self.lowpass(obs, episode_start)
        if self.rate is not None:
            obs = self.rate(obs, episode_start)
        if self.mean is not None and self.std is not None:
            obs = np.clip((obs - self.mean) / self.std, -self.clip_obs, self.clip_obs).astype(np.float32)
        if self.n_stack == 1:
            return obs
        single = obs.ndim == 1
        batch = obs.reshape(1, -1) if single else obs
        n, d = batch.shape
        stack = self._stack
        if stack is None or stack.shape != (n, d * self.n_stack):
            stack = np.zeros((n, d * self.n_stack), dtype=np.float32)
        else:
            stack = np.roll(stack, -d, axis=1)
            if episode_start is not None:
                stack[np.asarray(episode_start, dtype=bool).reshape(n)] = 0.0
        stack[:, -d:] = batch
        self._stack = stack
        return stack[0].copy() if single else stack.copy()


def read_vecnormalize(path: str | Path) -> Any:
    """The VecNormalize statistics pickled in ``path`` (no env attached), checked."""
    from stable_baselines3.common.vec_env import VecNormalize

    from buv_gym.envs.task import OBS_DIM

    path = Path(path)
    try:
        with open(path, "rb") as fh:
            obj = pickle.load(fh)
    except FileNotFoundError:
        raise ModelFileError(f"VecNormalize file not found: {path}") from None
    except Exception as exc:  # any unpickling failure means the file is bad
        raise ModelFileError(f"{path} is not a VecNormalize file ({type(exc).__name__}: {exc})") from None
    if not isinstance(obj, VecNormalize):
        raise ModelFileError(f"{path} is not a VecNormalize file (it holds a {type(obj).__name__})")
    rms = getattr(obj, "obs_rms", None)
    mean, var = getattr(rms, "mean", None), getattr(rms, "var", None)
    if getattr(obj, "norm_obs", False) and getattr(mean, "shape", None) not in ((OBS_DIM,), (OBS_DIM + 1,)):
        raise ModelFileError(
            f"{path}: VecNormalize statistics of another environment (shape {getattr(mean, 'shape', None)})"
        )
    if getattr(obj, "norm_obs", False):
        import numpy as np

        m, v = np.asarray(mean, dtype=np.float64), np.asarray(var, dtype=np.float64)
        if not (np.all(np.isfinite(m)) and np.all(np.isfinite(v)) and np.all(v >= 0)):
            raise ModelFileError(f"{path}: VecNormalize statistics that hold NaN, inf or a negative variance")
    return obj


def load_vecnormalize(path: str | Path, venv: Any) -> Any:
    """:func:`read_vecnormalize` attached to ``venv`` (to continue training)."""
    obj = read_vecnormalize(path)
    try:
        obj.set_venv(venv)
    except (ValueError, AssertionError) as exc:
        raise ModelFileError(f"{path}: VecNormalize statistics that do not fit this run's env ({exc})") from None
    return obj
