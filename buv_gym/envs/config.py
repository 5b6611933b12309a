"""Validated settings of the depth-control task, shared by the single and the vector env."""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from buv_gym.dynamics.params import VehicleModel, VehicleParams
from buv_gym.dynamics.simulator import CONTROL_DT, DEFAULT_SUBSTEPS, MAX_FIN_FREQUENCY, PAPER_PHYSICS
from buv_gym.envs.missions import MissionSpec
from buv_gym.envs.setpoints import MAX_POINTS
from buv_gym.validation import flag, integer, is_real, number, number_pair

SCENARIOS = ("paper", "random_steps", "constant", "mission")
CURRENT_SPEED_BOUND = 0.5  # m/s, the paper's maximal sea current
PAPER_SETPOINTS = ((0.0, 2.0), (30.0, 1.0))  # (time s, depth m): 0 -> 2 m, then 2 -> 1 m at 30 s
MAX_SETPOINTS = MAX_POINTS  # points of one setpoint trajectory (an hour at 36 points per second)
INTERPOLATIONS = ("step", "linear")
SURFACE_SETPOINT_MARGIN = 0.05  # m: the shallowest setpoint lies this far below the floating depth

# The model's switches beyond the paper, and the named presets of them. "full" is the default of
# BUVDepth-v0; "paper" is the paper's own assumptions: the fin frequency acts at once with the
# cycle-averaged law of a fin that has beaten for many cycles, thrust independent of the inflow,
# no hull or tail lift, no radiation damping, buoyancy of the circular section through the CB (the
# submerged fraction, so that the vehicle floats) instead of the spheroid's exact submerged volume, and
# no acceleration of the water through a depth-varying vertical current.
PHYSICS_SWITCHES = tuple(PAPER_PHYSICS)  # the simulator's switches of the terms beyond the paper
PRESETS: dict[str, dict[str, bool]] = {
    "full": dict.fromkeys(PHYSICS_SWITCHES, True),
    "paper": dict(PAPER_PHYSICS),
}

# Named sets of defaults, the env's ``task`` argument: each fills the arguments a caller does not give.
# "train" is the benchmark's training task, the registered default of BUVDepth-v0 and the env kwargs of
# the shipped hyperparameter files (tests/test_env.py checks that they agree): missions of steps, ramps,
# smooth trajectories and holds from the surface or submerged, Gauss-Markov currents up to 0.5 m/s with a
# vertical part, the vehicle's buoyancy, thrust and added mass randomised, sensor noise, the hold and
# smoothness reward terms and a banded error integral. "paper" is the paper's test (BUVDepthPaper-v0):
# its schedule (0 -> 2 m, then 1 m at 30 s) in still water with its physics assumptions. None is the
# class's own defaults: the paper's schedule in still water on the full model.
TASKS: dict[str, dict[str, Any]] = {
    "train": {
        "scenario": "mission",
        "depth_range": (0.3, 8.5),
        "mission": {
            "kinds": {"steps": 0.4, "ramps": 0.25, "smooth": 0.2, "hold": 0.15},
            "hold_range": (5.0, 30.0),
            "step_range": (0.05, 4.0),
            "ramp_rate_range": (0.05, 0.4),
            "knot_range": (6.0, 20.0),
            "submerged_start": 0.5,
            "start_offset": 1.0,
            "start_heave_speed": 0.2,
            "start_trim": 0.1,
        },
        "current_speed": None,
        "current_direction": None,
        "current_vertical": 0.1,
        "buoyancy_margin_range": (9.0, 15.0),
        "thrust_scale_range": (0.85, 1.15),
        "added_mass_scale_range": (0.9, 1.1),
        "depth_noise_std": 0.005,
        "trim_noise_std": 0.002,
        "init_noise": 0.02,
        "integral_band": 0.3,
        "w_hold": 1.0,
        "hold_error_scale": 0.05,
        "depth_error_scale": 10.0,
        "w_smooth": 0.1,
    },
    "paper": {"scenario": "paper", "preset": "paper"},
}


def class_defaults(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """``kwargs`` read against the env class's own defaults rather than a registered id's task: ``task``
    None unless they name one. The library's own evaluation, suites and training build their envs from
    such complete descriptions, so that what they run does not depend on the id's registered task."""
    return {"task": None, **kwargs}


# The controller's side of the env: the arguments that define what a policy observes and how its
# action is applied (the error integral's anti-windup and limit, one or two fin actions, the control
# period). A learned policy is evaluated with the values it was trained with, whatever case it meets;
# every other argument (physics, currents, noise, setpoints, reward) belongs to the case. PID and SMC
# read only ``depth_error`` and keep their own integrators, so these do not change them.
POLICY_INTERFACE = ("integral_band", "integral_limit", "independent_fins", "dt")


# The reward's arguments: a training recipe's choice (one algorithm may weigh the fins' smoothness more
# than another), not the task's. The benchmark scores episodes by their metrics, never by their return,
# so two recipes that differ only in these train for the same task.
REWARD_ARGS = ("w_track", "w_hold", "hold_error_scale", "depth_error_scale", "w_effort", "w_smooth",
               "termination_penalty")  # fmt: skip


def policy_interface(env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The :data:`POLICY_INTERFACE` arguments of a (training) configuration's env kwargs."""
    return {k: env_kwargs[k] for k in POLICY_INTERFACE if k in env_kwargs}


# Bounds that keep the physics and the reward meaningful (and every output finite):
MIN_DT, MAX_DT = 1e-3, 0.5  # s, control period
MAX_SUBSTEPS = 1000
MAX_SUBSTEP = CONTROL_DT  # s: the coarsest RK4 substep checked (1 substep at the paper's 18 Hz)
MAX_WEIGHT = 1e6  # reward weights and the termination penalty: a step's reward stays far inside float32
MAX_INTEGRAL_LIMIT = 1e6  # m s: the observation bound stays finite in float32
MAX_DURATION = 1e6  # s, episode_duration and step_interval


def floating_depth(vehicle: VehicleParams, spheroid: bool = True, buoyancy_margin: float | None = None) -> float:
    """Depth (m) of the CG of the level vehicle floating at rest (0 if it does not float): the spheroid's
    hydrostatics (``spheroid``, the default model's ``surface_effects``) or the circular section's (the
    paper preset's), with the vehicle's own buoyancy margin or ``buoyancy_margin`` (N)."""
    from buv_gym.dynamics.free_surface import floating_axis_depth

    model = VehicleModel.from_params(vehicle)
    B = model.buoyancy if buoyancy_margin is None else model.weight + buoyancy_margin
    if model.weight >= B:
        return 0.0
    return floating_axis_depth(model.weight, B, model.hull_radius, spheroid) - float(model.r_b[2])


def setpoint_bounds(
    max_depth: float, margin: float, vehicle: VehicleParams, spheroid: bool = True,
    buoyancy_margin_range: tuple[float, float] | None = None,
) -> tuple[float, float]:  # fmt: skip
    """The depths (m) a setpoint may take: from SURFACE_SETPOINT_MARGIN below the floating depth (the
    vehicle cannot hold a shallower depth: it floats there with its fins off) to ``margin`` above the
    envelope's bottom ``max_depth`` (an overshoot there would end the episode).

    With a randomised buoyancy margin the floating depth is that of the least buoyant vehicle the range
    can draw (the deepest floating depth), so that one range holds for every vehicle of the env, and for
    every sub-env of a vector env whatever it draws."""
    least = None if buoyancy_margin_range is None else buoyancy_margin_range[0]
    return round(floating_depth(vehicle, spheroid, least) + SURFACE_SETPOINT_MARGIN, 3), max_depth - margin


def validate_setpoints(value: Any, lo: float, hi: float, name: str = "setpoints") -> tuple[tuple[float, float], ...]:
    """A setpoint trajectory: 1..MAX_SETPOINTS (time s, depth m) pairs, the first at t = 0, times
    strictly increasing, depths in [lo, hi]. Lists, tuples and (n, 2) arrays are accepted."""
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__"):
        raise ValueError(f"{name} must be a list of (time_s, depth_m) pairs, got {value!r}")
    items = list(value)
    if not items or len(items) > MAX_SETPOINTS:
        raise ValueError(f"{name} must hold 1..{MAX_SETPOINTS} pairs, got {len(items)}")
    if isinstance(value, np.ndarray) and value.dtype.kind in "fiu" and value.shape == (len(items), 2):
        arr = value.astype(np.float64)
    else:
        for i, item in enumerate(items):
            if (
                isinstance(item, (str, bytes))
                or not hasattr(item, "__len__")
                or len(item) != 2
                or not (is_real(item[0]) and is_real(item[1]))
            ):
                if isinstance(item, (str, bytes)) or not hasattr(item, "__len__") or len(item) != 2:
                    raise ValueError(f"{name}[{i}] must be a (time_s, depth_m) pair, got {item!r}")
                number(f"{name}[{i}] time", item[0])
                number(f"{name}[{i}] depth", item[1])
        try:
            arr = np.array([(float(a), float(b)) for a, b in items], dtype=np.float64)
        except OverflowError:
            raise ValueError(f"{name} must be finite numbers") from None
    bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}] must be finite, got {tuple(arr[bad[0]].tolist())}")
    t, d = arr[:, 0], arr[:, 1]
    bad = np.flatnonzero((t < 0.0) | (t > MAX_DURATION))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}] time must be in [0, {MAX_DURATION:g}] s, got {t[bad[0]]}")
    bad = np.flatnonzero((d < lo) | (d > hi))
    if bad.size:
        raise ValueError(
            f"{name}[{bad[0]}] depth must be in [{lo}, {hi}] m (from just below the floating depth to "
            f"setpoint_margin above max_depth), got {d[bad[0]]}"
        )
    if t[0] != 0.0:
        raise ValueError(f"{name}: the first setpoint must be at time 0, got {t[0]}")
    bad = np.flatnonzero(np.diff(t) <= 0.0)
    if bad.size:
        raise ValueError(f"{name}: times must be strictly increasing ({name}[{bad[0] + 1}])")
    return tuple((float(t), float(d)) for t, d in arr)


def check_depth_bounds(name: str, value: float, lo: float, hi: float) -> float:
    if not lo <= value <= hi:
        raise ValueError(
            f"{name} must be in [{lo}, {hi}] m (from just below the floating depth to setpoint_margin above "
            f"max_depth), got {value}"
        )
    return value


@dataclass(frozen=True)
class TaskConfig:
    """Every tunable of ``BUVDepth-v0`` (see the env docstring for the meaning and units)."""

    scenario: str = "paper"
    target_depth: float = 2.0
    setpoints: tuple[tuple[float, float], ...] | None = None
    setpoint_interpolation: str = "step"
    setpoint_margin: float | None = None
    depth_range: tuple[float, float] = (1.0, 5.0)
    step_interval: float = 30.0
    episode_duration: float = 60.0
    mission: MissionSpec | None = None
    independent_fins: bool = False
    info_strings: bool = True
    trim_compensation: bool = True
    neutral_angle_step_deg: float = 2.0
    fin_ripple: bool = True
    fin_dynamics: bool = True
    hull_lift: bool = True
    inflow_thrust: bool = True
    surface_effects: bool = True
    current_acceleration: bool = True
    current_speed: float | None = 0.0
    current_direction: float | None = None
    current_vertical: float = 0.0
    current_vertical_fixed: float | None = None
    current_vertical_layer: float = 2.0
    current_gm_mu: float = 0.01
    current_gm_sigma: float = 0.005
    buoyancy_margin_range: tuple[float, float] | None = None
    thrust_scale_range: tuple[float, float] | None = None
    added_mass_scale_range: tuple[float, float] | None = None
    depth_noise_std: float = 0.0
    trim_noise_std: float = 0.0
    init_noise: float = 0.0
    w_track: float = 1.0
    w_effort: float = 0.02
    w_smooth: float = 0.05
    w_hold: float = 0.0
    hold_error_scale: float = 0.05
    depth_error_scale: float = 5.0
    termination_penalty: float = 10.0
    max_depth: float = 10.0
    max_trim_deg: float = 45.0
    integral_limit: float = 20.0
    integral_band: float | None = None
    dt: float = CONTROL_DT
    n_substeps: int = DEFAULT_SUBSTEPS
    tail_fin_frequency: float = 0.0
    tail_fin_angle: float = 0.0
    vehicle: VehicleParams = dataclasses.field(default_factory=VehicleParams)

    def __post_init__(self) -> None:
        # Every value is checked and stored as a plain Python value (NumPy scalars are accepted).
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        if not isinstance(self.scenario, str) or self.scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {self.scenario!r}; choose one of {', '.join(SCENARIOS)}")
        put("scenario", str(self.scenario))
        put("max_depth", number("max_depth", self.max_depth, 0.0, 1000.0, lo_open=True))
        put("target_depth", number("target_depth", self.target_depth, 0.0, 1000.0))
        if self.setpoint_margin is None:
            put("setpoint_margin", round(0.1 * self.max_depth, 6))  # 1 m at the default envelope
        else:
            put("setpoint_margin", number("setpoint_margin", self.setpoint_margin, 0.0, self.max_depth, hi_open=True))
        if not isinstance(self.setpoint_interpolation, str) or self.setpoint_interpolation not in INTERPOLATIONS:
            raise ValueError(
                f"setpoint_interpolation must be one of {', '.join(INTERPOLATIONS)}, "
                f"got {self.setpoint_interpolation!r}"
            )
        if self.depth_range is None:
            raise ValueError("depth_range must be a (low, high) pair of depths in m, got None")
        put("depth_range", number_pair("depth_range", self.depth_range, 0.0, 1e3))
        put("step_interval", number("step_interval", self.step_interval, 0.0, MAX_DURATION, lo_open=True))
        put("episode_duration", number("episode_duration", self.episode_duration, 0.0, MAX_DURATION, lo_open=True))
        if self.episode_duration / self.step_interval > MAX_SETPOINTS:
            raise ValueError(
                f"episode_duration / step_interval must be <= {MAX_SETPOINTS} (the random schedule's setpoints), "
                f"got {self.episode_duration} / {self.step_interval}"
            )
        for name in ("independent_fins", "info_strings", "trim_compensation", "fin_ripple", *PHYSICS_SWITCHES):
            put(name, flag(name, getattr(self, name)))
        put("neutral_angle_step_deg", number("neutral_angle_step_deg", self.neutral_angle_step_deg, 0.0, 45.0))
        if self.current_speed is not None:
            put("current_speed", number("current_speed", self.current_speed, 0.0, CURRENT_SPEED_BOUND))
        if self.current_direction is not None:
            put("current_direction", number("current_direction", self.current_direction, -1e3, 1e3))
        put("current_vertical", number("current_vertical", self.current_vertical, 0.0, CURRENT_SPEED_BOUND))
        if self.current_vertical_fixed is not None:
            value = number(
                "current_vertical_fixed", self.current_vertical_fixed, -CURRENT_SPEED_BOUND, CURRENT_SPEED_BOUND
            )
            put("current_vertical_fixed", value)
        put("current_vertical_layer", number("current_vertical_layer", self.current_vertical_layer, 0.0, 100.0))
        put("current_gm_mu", number("current_gm_mu", self.current_gm_mu, 0.0, 10.0))
        put("current_gm_sigma", number("current_gm_sigma", self.current_gm_sigma, 0.0, 1.0))
        for name, lo, hi in (
            ("buoyancy_margin_range", 0.5, 50.0),
            ("thrust_scale_range", 0.1, 10.0),
            ("added_mass_scale_range", 0.1, 10.0),
        ):
            value = getattr(self, name)
            if value is not None:
                put(name, number_pair(name, value, lo, hi))
        put("depth_noise_std", number("depth_noise_std", self.depth_noise_std, 0.0, 1.0))
        put("trim_noise_std", number("trim_noise_std", self.trim_noise_std, 0.0, 0.5))
        put("init_noise", number("init_noise", self.init_noise, 0.0, 0.5))
        for name in ("w_track", "w_effort", "w_smooth", "w_hold", "termination_penalty"):
            put(name, number(name, getattr(self, name), 0.0, MAX_WEIGHT))
        put("hold_error_scale", number("hold_error_scale", self.hold_error_scale, 0.0, 1000.0, lo_open=True))
        put("depth_error_scale", number("depth_error_scale", self.depth_error_scale, 0.0, 1000.0, lo_open=True))
        put("max_trim_deg", number("max_trim_deg", self.max_trim_deg, 0.0, 80.0, lo_open=True))
        put("integral_limit", number("integral_limit", self.integral_limit, 0.0, MAX_INTEGRAL_LIMIT, lo_open=True))
        if self.integral_band is not None:
            put("integral_band", number("integral_band", self.integral_band, 0.0, 1000.0, lo_open=True))
        if self.mission is not None or self.scenario == "mission":
            put("mission", MissionSpec.from_value(self.mission))
        put("dt", number("dt", self.dt, MIN_DT, MAX_DT))
        put("n_substeps", integer("n_substeps", self.n_substeps, 1, MAX_SUBSTEPS))
        h = self.dt / self.n_substeps
        if h > MAX_SUBSTEP * (1 + 1e-12):
            need = math.ceil(self.dt / MAX_SUBSTEP - 1e-12)
            raise ValueError(
                f"dt / n_substeps = {h:.4g} s is a coarser RK4 substep than {MAX_SUBSTEP:.4g} s (1/18 s), the coarsest "
                f"checked for accuracy and stability: with dt = {self.dt:g} s use n_substeps >= {need}"
            )
        if h < 1e-4:
            raise ValueError(f"dt / n_substeps = {h:.3g} s is finer than 1e-4 s: use fewer n_substeps")
        if self.current_gm_mu * self.dt > 1.0:
            raise ValueError(
                f"current_gm_mu * dt must be <= 1 (the Gauss-Markov update), got {self.current_gm_mu} * {self.dt}"
            )
        put("tail_fin_frequency", number("tail_fin_frequency", self.tail_fin_frequency, 0.0, 3.0))
        put("tail_fin_angle", number("tail_fin_angle", self.tail_fin_angle, -math.pi / 2, math.pi / 2))
        if not isinstance(self.vehicle, VehicleParams):
            raise ValueError(f"vehicle must be a VehicleParams or a dict of its fields, got {self.vehicle!r}")
        # the setpoints a vehicle can hold: below its floating depth, a margin above the envelope's bottom
        lo, hi = self.setpoint_bounds()
        if lo > hi:
            raise ValueError(
                f"no setpoint is valid: max_depth - setpoint_margin = {hi} m is above the shallowest holdable "
                f"depth {lo} m"
            )
        if self.setpoints is not None:
            put("setpoints", validate_setpoints(self.setpoints, lo, hi))
        elif self.scenario == "constant":
            check_depth_bounds("target_depth", self.target_depth, lo, hi)
        elif self.scenario in ("random_steps", "mission"):
            # a random schedule draws its depths from depth_range (or the mission's): they must be valid setpoints
            rng = self.depth_range
            name = "depth_range"
            if self.scenario == "mission" and self.mission is not None and self.mission.depth_range is not None:
                rng, name = self.mission.depth_range, "mission depth_range"
            if rng[0] < lo or rng[1] > hi:
                raise ValueError(
                    f"{name} {rng} m must lie within [{lo}, {hi}] m (from just below the floating "
                    f"depth to setpoint_margin = {self.setpoint_margin} m above max_depth = {self.max_depth} m; the "
                    "random schedule draws its setpoints from it)"
                )
        else:
            for _, d in self.schedule() or ():
                if not lo <= d <= hi:
                    raise ValueError(
                        f"the {self.scenario!r} schedule goes to {d} m, outside the valid setpoints [{lo}, {hi}] m "
                        f"(max_depth = {self.max_depth} m, setpoint_margin = {self.setpoint_margin} m)"
                    )

    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Finite (low, high) float32 bounds of the observation, in the units of ``layout.OBS_NAMES``."""
        d, lim, fmax = self.max_depth, self.integral_limit, MAX_FIN_FREQUENCY
        low = [-1.0, -(d + 1.0), 0.0, -3.0, -math.pi / 2, -3.0, -3.0, 0.0, 0.0, -lim]
        high = [d + 1.0, d + 1.0, d, 3.0, math.pi / 2, 3.0, 3.0, fmax, fmax, lim]
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

    def setpoint_bounds(self) -> tuple[float, float]:
        """The valid setpoint depths (m) of this config (see :func:`setpoint_bounds`)."""
        margin = self.setpoint_margin if self.setpoint_margin is not None else 0.1 * self.max_depth
        return setpoint_bounds(self.max_depth, margin, self.vehicle, self.surface_effects, self.buoyancy_margin_range)

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> TaskConfig:
        """Build from env kwargs; unknown names raise, ``vehicle`` may be a dict of overrides.

        ``task`` (a name of TASKS, or None for the class's defaults) fills the arguments that are not
        given, then ``preset`` (a name of PRESETS, or None for none) sets the physics switches that are
        still not given.
        """
        kwargs = dict(kwargs)
        task = kwargs.pop("task", None)
        if task is not None:
            if not isinstance(task, str) or task not in TASKS:
                raise ValueError(f"unknown task {task!r}; choose one of {', '.join(TASKS)} (or None)")
            for name, value in TASKS[task].items():
                if name not in kwargs:
                    kwargs[name] = copy.deepcopy(value)
        preset = kwargs.pop("preset", None)
        if preset is not None:
            if not isinstance(preset, str) or preset not in PRESETS:
                raise ValueError(f"unknown preset {preset!r}; choose one of {', '.join(PRESETS)}")
            for name, value in PRESETS[preset].items():
                kwargs.setdefault(name, value)
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            # Python's own wording for the first (clients such as TorchRL's GymEnv match it to drop an
            # argument the env does not take), then the rest and the valid names
            more = f"; further unknown arguments: {', '.join(map(repr, unknown[1:]))}" if len(unknown) > 1 else ""
            raise TypeError(
                f"BUVDepth-v0 __init__() got an unexpected keyword argument {unknown[0]!r}{more}; "
                f"valid arguments: {', '.join(sorted(known | {'preset', 'task'}))}"
            )
        vehicle = kwargs.get("vehicle")
        if isinstance(vehicle, Mapping):
            bad = sorted(set(vehicle) - set(VehicleParams.field_names()))
            if bad:
                raise TypeError(f"unknown vehicle parameter(s) {', '.join(map(repr, bad))}")
            kwargs["vehicle"] = VehicleParams(**vehicle)
        elif vehicle is None:
            kwargs.pop("vehicle", None)
        return cls(**kwargs)

    def mission_points(self) -> int:
        """Most points a drawn mission of this config can have (0 when the scenario is not "mission")."""
        if self.scenario != "mission" or self.mission is None:
            return 0
        return self.mission.max_points(self.episode_duration)

    def schedule(self) -> tuple[tuple[float, float], ...] | None:
        """The fixed setpoint schedule of this config, or None when drawn per episode."""
        if self.setpoints is not None:
            return self.setpoints
        if self.scenario == "paper":
            return PAPER_SETPOINTS
        if self.scenario == "constant":
            return ((0.0, self.target_depth),)
        return None
