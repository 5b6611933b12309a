"""The files a training run reads: YAML (read whole, one-line errors) and rl-baselines3-zoo's format of the
hyperparameter files, and :class:`ConfigError`, the error every check of a run's configuration raises.

Only the standard library is imported at module level; PyYAML is imported where a file is read.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from buv_gym import ENV_ID
from buv_gym.yaml_io import yaml_loader


class ConfigError(ValueError):
    """A hyperparameter file, ``config.yaml`` or run option that is not valid; the message names it."""


# The shipped files are in rl-baselines3-zoo's format, so that ``python -m rl_zoo3.train --conf-file`` reads
# them as they are: the env id's section holds only what rl-zoo3 knows (policy_kwargs as its string,
# "dict(net_arch=[64, 64], activation_fn=nn.Tanh)"; TD3's exploration as noise_type/noise_std), and
# buv-gym's own run settings sit in a top-level section of their own, which rl-zoo3 does not read.
RUN_SECTION = "buv-gym"
RUN_SECTION_KEYS = ("vec_env", "torch_threads", "setpoint_rate", "velocity_lowpass")
ZOO_ACTIVATIONS = {"nn.Tanh": "tanh", "nn.ReLU": "relu", "nn.ELU": "elu", "nn.LeakyReLU": "leaky_relu"}
ZOO_NOISE = "normal"  # rl-zoo3's noise_type for NormalActionNoise, the one buv-gym trains with


def parse_policy_kwargs(text: str, where: str) -> dict[str, Any]:
    """rl-zoo3's ``policy_kwargs`` string (``dict(net_arch=[64, 64], activation_fn=nn.Tanh)`` or a dict
    literal), read without ``eval``: literal values and the activations of :data:`ZOO_ACTIVATIONS` only."""
    import ast

    try:
        tree = ast.parse(text.strip(), mode="eval").body
    except SyntaxError:
        raise ConfigError(f"{where}: cannot read {text!r} (rl-zoo3 writes dict(net_arch=[64, 64], ...))") from None
    pairs: list[tuple[Any, ast.expr]] = []
    if isinstance(tree, ast.Call) and isinstance(tree.func, ast.Name) and tree.func.id == "dict" and not tree.args:
        pairs = [(kw.arg, kw.value) for kw in tree.keywords]
    elif isinstance(tree, ast.Dict):
        keys = [k.value if isinstance(k, ast.Constant) else None for k in tree.keys]
        pairs = list(zip(keys, tree.values, strict=True))
    else:
        raise ConfigError(f"{where} must be a mapping or rl-zoo3's dict(...) string, got {text!r}")
    out: dict[str, Any] = {}
    for key, node in pairs:
        if not isinstance(key, str):
            raise ConfigError(f"{where}: every entry needs a name, got {text!r}")
        shown = ast.unparse(node)
        if key == "activation_fn" and shown in ZOO_ACTIVATIONS:
            out[key] = ZOO_ACTIVATIONS[shown]
            continue
        try:
            out[key] = ast.literal_eval(node)
        except ValueError:
            raise ConfigError(
                f"{where}.{key}: {shown} is not a literal (activation_fn takes {', '.join(ZOO_ACTIVATIONS)})"
            ) from None
    return out


def policy_kwargs_text(kwargs: Mapping[str, Any]) -> str:
    """``policy_kwargs`` as rl-zoo3's string (the inverse of :func:`parse_policy_kwargs`)."""
    names = {v: k for k, v in ZOO_ACTIVATIONS.items()}
    parts = [f"{k}={names[v]}" if k == "activation_fn" else f"{k}={v!r}" for k, v in kwargs.items()]
    return "dict(" + ", ".join(parts) + ")"


def from_zoo(section: Mapping[str, Any], where: str) -> dict[str, Any]:
    """A hyperparameter section with rl-zoo3's spellings turned into buv-gym's: the ``policy_kwargs``
    string into a mapping, ``noise_type: normal`` + ``noise_std`` into ``action_noise_std``."""
    hp = dict(section)
    if isinstance(hp.get("policy_kwargs"), str):
        hp["policy_kwargs"] = parse_policy_kwargs(hp["policy_kwargs"], f"{where}: policy_kwargs")
    if "noise_type" in hp or "noise_std" in hp:
        if "action_noise_std" in hp:
            raise ConfigError(f"{where}: give noise_type/noise_std (rl-zoo3) or action_noise_std, not both")
        kind = hp.pop("noise_type", None)
        if kind != ZOO_NOISE:
            raise ConfigError(f"{where}: noise_type must be {ZOO_NOISE!r} (NormalActionNoise), got {kind!r}")
        if "noise_std" not in hp:
            raise ConfigError(f"{where}: noise_type {ZOO_NOISE!r} needs noise_std")
        hp["action_noise_std"] = hp.pop("noise_std")
    return hp


def zoo_document(hp: Mapping[str, Any]) -> dict[str, Any]:
    """A hyperparameter set as the shipped files hold it: rl-zoo3's section for the env id, then
    buv-gym's run settings (:data:`RUN_SECTION`)."""
    section = {k: v for k, v in hp.items() if k not in RUN_SECTION_KEYS}
    if isinstance(section.get("policy_kwargs"), Mapping):
        section["policy_kwargs"] = policy_kwargs_text(section["policy_kwargs"])
    if "action_noise_std" in section:
        std = section.pop("action_noise_std")
        section["noise_type"], section["noise_std"] = ZOO_NOISE, std
    run = {k: hp[k] for k in RUN_SECTION_KEYS if k in hp}
    return {ENV_ID: section, **({RUN_SECTION: run} if run else {})}


# -- YAML ---------------------------------------------------------------------------------
def read_yaml(path: Path, what: str) -> Any:
    """Parse a YAML file; any problem (missing, binary, malformed) is a one-line ConfigError."""
    import yaml

    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{what} not found: {path}") from None
    except IsADirectoryError:
        raise ConfigError(f"{what} {path} is a folder, not a file") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{what} {path} is not a text (UTF-8) YAML file") from None
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if "\x00" in text:
        raise ConfigError(f"{what} {path} is not a text YAML file (it holds NUL bytes)")
    try:
        return yaml.load(text, Loader=yaml_loader())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"malformed YAML in {what} {path}{where}: {problem}") from None


def parse_value(text: str) -> Any:
    """A ``--env-kwargs`` value: a YAML scalar or list (numbers, true/false, null, [a, b])."""
    import yaml

    try:
        return yaml.load(text, Loader=yaml_loader())
    except yaml.YAMLError:
        raise ConfigError(f"cannot parse the value {text!r}") from None


def parse_env_kwargs(items: list[str] | None) -> dict[str, Any]:
    """``k=v`` pairs from the command line."""
    out: dict[str, Any] = {}
    for item in items or []:
        k, sep, v = item.partition("=")
        if not sep or not k.strip():
            raise ConfigError(f"--env-kwargs takes key=value, got {item!r}")
        try:
            out[k.strip()] = parse_value(v)
        except ConfigError:
            raise ConfigError(f"cannot parse the value of --env-kwargs {item!r}") from None
    return out
