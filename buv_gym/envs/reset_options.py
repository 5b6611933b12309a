"""The reset's options, checked and resolved into a plan before anything changes."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from buv_gym.dynamics.simulator import MAX_FIN_FREQUENCY
from buv_gym.envs.config import (
    CURRENT_SPEED_BOUND,
    INTERPOLATIONS,
    TaskConfig,
    check_depth_bounds,
    validate_setpoints,
)
from buv_gym.envs.setpoints import generate as setpoint_generator
from buv_gym.validation import number

RESET_OPTIONS = (
    "scenario",
    "setpoints",
    "setpoint_interpolation",
    "setpoint_generator",
    "target_depth",
    "initial_state",
    "current_speed",
    "current_direction",
    "current_vertical_fixed",
)
INITIAL_STATE_KEYS = ("depth", "trim", "nu", "fin_frequency")
MAX_START_SPEED = 3.0  # m/s or rad/s: the observation's bounds


@dataclasses.dataclass(frozen=True)
class InitialState:
    """A checked ``initial_state`` reset option: CG depth (m), trim (rad), body velocities
    nu = (u, v, w, p, q, r) (m/s, rad/s) and both fins' frequency (Hz, circulation built up)."""

    depth: float | None = None
    trim: float = 0.0
    nu: tuple[float, float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    fin_frequency: tuple[float, float] = (0.0, 0.0)


@dataclasses.dataclass(frozen=True)
class ResetPlan:
    """A checked ``reset(options=...)``: the setpoint trajectory (None: drawn per episode) and its
    interpolation, the current's mean speed and direction and its deep vertical speed (None: drawn
    per episode), and the initial state (None: floating at rest)."""

    schedule: tuple[tuple[float, float], ...] | None
    current_speed: float | None
    current_direction: float | None
    current_vertical_fixed: float | None = None
    interpolation: str = "step"
    initial_state: InitialState | None = None
    random_kind: str = "random_steps"  # the draw when ``schedule`` is None: "random_steps" or "mission"


def reset_plan(cfg: TaskConfig, bounds: tuple[float, float], default: ResetPlan, options: Any = None) -> ResetPlan:
    """Check ``reset(options=...)`` and resolve it, changing nothing (a rejected reset is a no-op).

    Options: ``scenario``, ``target_depth`` (implies "constant" unless a scenario is given),
    ``setpoints`` (a trajectory of (time s, depth m) pairs; overrides both), ``setpoint_generator``
    (a named trajectory, :mod:`buv_gym.envs.setpoints`), ``setpoint_interpolation`` ("step" or
    "linear"), ``initial_state`` (a mapping of ``depth``, ``trim``, ``nu``, ``fin_frequency``),
    ``current_speed``, ``current_direction``, ``current_vertical_fixed``; each validated against
    this env's own configuration ``cfg`` (its valid setpoint range ``bounds``, ``max_depth``, ``max_trim_deg``, ...).
    """
    if options is None:
        return default
    if not isinstance(options, Mapping):
        raise TypeError(f"reset options must be a dict or None, got {type(options).__name__}: {options!r}")
    opts = dict(options)
    unknown = sorted(set(opts) - set(RESET_OPTIONS), key=repr)
    if unknown:
        raise ValueError(
            f"unknown reset option(s) {', '.join(map(repr, unknown))}; valid options: {', '.join(RESET_OPTIONS)}"
        )
    if "setpoints" in opts and "setpoint_generator" in opts:
        raise ValueError("reset options: give setpoints or setpoint_generator, not both")
    lo, hi = bounds
    interpolation = cfg.setpoint_interpolation  # the env's own, unless a generator or the option says
    schedule: tuple[tuple[float, float], ...] | None
    random_kind = default.random_kind
    if "setpoints" in opts:
        schedule = validate_setpoints(opts["setpoints"], lo, hi)
    elif "setpoint_generator" in opts:
        points, interpolation = setpoint_generator(opts["setpoint_generator"])
        schedule = validate_setpoints(points, lo, hi, name="setpoint_generator's trajectory")
    elif "scenario" in opts or "target_depth" in opts:
        scenario = opts.get("scenario", "constant")
        target = opts.get("target_depth", cfg.target_depth)
        if "target_depth" in opts:
            target = check_depth_bounds("target_depth", number("target_depth", target), lo, hi)
        schedule = dataclasses.replace(cfg, scenario=scenario, target_depth=target, setpoints=None).schedule()
        random_kind = "mission" if scenario == "mission" else "random_steps"
    else:
        schedule = cfg.schedule()
    if "setpoint_interpolation" in opts:
        interpolation = opts["setpoint_interpolation"]
        if not isinstance(interpolation, str) or interpolation not in INTERPOLATIONS:
            raise ValueError(
                f"setpoint_interpolation must be one of {', '.join(INTERPOLATIONS)}, got {interpolation!r}"
            )
    speed = opts.get("current_speed", cfg.current_speed)
    if speed is not None:
        speed = number("current_speed", speed, 0.0, CURRENT_SPEED_BOUND)
    direction = opts.get("current_direction", cfg.current_direction)
    if direction is not None:
        direction = number("current_direction", direction, -1e3, 1e3)
    down = opts.get("current_vertical_fixed", cfg.current_vertical_fixed)
    if down is not None:
        down = number("current_vertical_fixed", down, -CURRENT_SPEED_BOUND, CURRENT_SPEED_BOUND)
    start = initial_state(cfg, opts["initial_state"]) if opts.get("initial_state") is not None else None
    return ResetPlan(schedule, speed, direction, down, interpolation, start, random_kind)


def initial_state(cfg: TaskConfig, value: Any) -> InitialState:
    """A checked ``initial_state`` option (see :class:`InitialState`)."""
    if not isinstance(value, Mapping):
        raise ValueError(f"initial_state must be a mapping of {', '.join(INITIAL_STATE_KEYS)}, got {value!r}")
    bad = sorted(set(value) - set(INITIAL_STATE_KEYS), key=repr)
    if bad:
        raise ValueError(
            f"unknown initial_state key(s) {', '.join(map(repr, bad))}; valid keys: {', '.join(INITIAL_STATE_KEYS)}"
        )
    depth = value.get("depth")
    if depth is not None:
        depth = number("initial_state depth", depth, 0.0, cfg.max_depth, hi_open=True)
    max_trim = math.radians(cfg.max_trim_deg)
    trim = number("initial_state trim", value.get("trim", 0.0), -max_trim, max_trim, lo_open=True, hi_open=True)
    nu = value.get("nu", (0.0,) * 6)
    if isinstance(nu, (str, bytes, Mapping)) or not hasattr(nu, "__len__") or len(nu) != 6:
        raise ValueError(f"initial_state nu must be 6 numbers (u, v, w m/s; p, q, r rad/s), got {nu!r}")
    names = ("u", "v", "w", "p", "q", "r")
    nu_t = tuple(
        number(f"initial_state nu[{i}] ({names[i]})", x, -MAX_START_SPEED, MAX_START_SPEED) for i, x in enumerate(nu)
    )
    f = value.get("fin_frequency", 0.0)
    if isinstance(f, (str, bytes, Mapping)) or not hasattr(f, "__len__"):
        f = (f, f)
    if len(f) != 2:
        raise ValueError(f"initial_state fin_frequency must be a number or a (left, right) pair in Hz, got {f!r}")
    fins = tuple(number("initial_state fin_frequency", x, 0.0, MAX_FIN_FREQUENCY) for x in f)
    return InitialState(depth, trim, nu_t, fins)  # type: ignore[arg-type]
