"""Your own controller in the benchmark: ``buv-gym benchmark --controller NAME=module:factory``.

``module`` is imported (from the current folder too), ``factory`` is looked up in it (dotted names
reach into classes or objects) and called with no arguments; the result, or the attribute itself when
it already has one, must have SB3's ``predict(observation, state=None, episode_start=None,
deterministic=True) -> (action, state)``. The benchmark hands it the batch of one case's episodes, shape
(N, 10), with ``episode_start`` on each episode's first step, and expects actions of shape (N, 1) in
[-1, 1] (``BUVDepth-v0``'s action space). It may have ``reset()`` (called before each case) and
``env_overrides`` (the env's policy-interface arguments it observes with; buv_gym.evaluation).

Before any work the controller is made and asked for one action on a real observation, so that a
wrong spec, a failing factory or a wrong action shape ends the command with one line naming it.
"""

from __future__ import annotations

import importlib
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np


class ControllerError(ValueError):
    """A ``--controller`` spec that cannot be used; the message names it and why."""


@contextmanager
def _cwd_on_path():
    cwd = str(Path.cwd())
    added = cwd not in sys.path
    if added:
        sys.path.insert(0, cwd)
    try:
        yield
    finally:
        if added and cwd in sys.path:
            sys.path.remove(cwd)


def parse_spec(item: str) -> tuple[str, str, str]:
    """``NAME=module:factory`` -> (name, module, factory)."""
    name, sep, target = item.partition("=")
    module, colon, attr = target.partition(":")
    if not sep or not name.strip() or not colon or not module.strip() or not attr.strip():
        raise ControllerError(f"--controller takes NAME=module:factory, got {item!r}")
    return name.strip(), module.strip(), attr.strip()


def load_controller(item: str) -> tuple[str, Any]:
    """The (name, controller) of a ``--controller`` spec, made and checked on one observation."""
    name, module_name, attr = parse_spec(item)
    where = f"--controller {name}"
    with _cwd_on_path():
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            raise ControllerError(f"{where}: cannot import {module_name!r} ({exc})") from None
        except Exception as exc:  # the user's module failed while importing
            raise ControllerError(f"{where}: importing {module_name!r} raised {type(exc).__name__}: {exc}") from None
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ControllerError(f"{where}: {module_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    controller = obj
    if not hasattr(obj, "predict") or isinstance(obj, type):
        if not callable(obj):
            raise ControllerError(f"{where}: {module_name}:{attr} is neither a factory nor an object with predict")
        try:
            controller = obj()
        except Exception as exc:
            raise ControllerError(f"{where}: {module_name}:{attr}() raised {type(exc).__name__}: {exc}") from None
    if not callable(getattr(controller, "predict", None)):
        raise ControllerError(
            f"{where}: {module_name}:{attr} gave a {type(controller).__name__} without a predict method "
            "(SB3's predict(observation, state, episode_start, deterministic) -> (action, state))"
        )
    check_controller(where, controller)
    return name, controller


def check_controller(where: str, controller: Any, n: int = 2) -> None:
    """One batch of ``n`` real observations through ``predict``: the action must have shape (n, 1), finite."""
    import gymnasium as gym

    from buv_gym import ENV_ID
    from buv_gym.envs.config import class_defaults
    from buv_gym.evaluation import policy_env_kwargs

    try:
        kwargs = policy_env_kwargs(controller, {"scenario": "constant", "target_depth": 2.0})
    except ValueError as exc:
        raise ControllerError(f"{where}: {exc}") from None
    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **class_defaults(kwargs))
    try:
        obs, _ = venv.reset(seed=0)
        try:
            out = controller.predict(obs, state=None, episode_start=np.ones(n, dtype=bool), deterministic=True)
            action = np.asarray(out[0], dtype=np.float64)
        except Exception as exc:
            raise ControllerError(f"{where}: predict raised {type(exc).__name__}: {exc}") from None
        if action.size != n * (venv.single_action_space.shape or (0,))[0]:
            raise ControllerError(
                f"{where}: predict gave an action of shape {action.shape} for {n} observations; expected ({n}, 1)"
            )
        if not np.all(np.isfinite(action)):
            raise ControllerError(f"{where}: predict gave a non-finite action")
    finally:
        venv.close()
    if hasattr(controller, "reset"):
        controller.reset()
