"""Loading saved stable-baselines3 models and VecNormalize statistics, with one-line errors.

A model file may be truncated, empty, random bytes, a zip without weights, or a model of
another environment; a VecNormalize file may be any pickle. Each case raises
:class:`ModelFileError` naming the file and what is wrong with it, before the model is used.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

from training.config import ConfigError, read_yaml
from training.names import ALGOS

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
    if obs_shape != (OBS_DIM,) or act_shape not in ((1,), (2,)):
        raise ModelFileError(
            f"{path}: a model of another environment (observation {obs_shape}, action {act_shape}; "
            f"BUVDepth-v0 has ({OBS_DIM},) and (1,) or (2,))"
        )
    return model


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
    if getattr(obj, "norm_obs", False) and getattr(mean, "shape", None) != (OBS_DIM,):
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
