"""Validated settings of the depth-control task, shared by the single and the vector env."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from buv_gym.dynamics.params import VehicleParams
from buv_gym.dynamics.simulator import CONTROL_DT, DEFAULT_SUBSTEPS

SCENARIOS = ("paper", "random_steps", "constant")
CURRENT_SPEED_BOUND = 0.5  # m/s, the paper's maximal sea current
PAPER_SETPOINTS = ((0.0, 2.0), (30.0, 1.0))  # (time s, depth m): 0 -> 2 m, then 2 -> 1 m at 30 s
MAX_SETPOINTS = 16


def _finite(name: str, value: Any, lo: float = -math.inf, hi: float = math.inf, strict_lo: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if (strict_lo and v <= lo) or (not strict_lo and v < lo) or v > hi:
        bounds = f"{'(' if strict_lo else '['}{lo}, {hi}]"
        raise ValueError(f"{name} must be in {bounds}, got {value!r}")
    return v


def _range(name: str, value: Any, lo: float, hi: float) -> tuple[float, float] | None:
    if value is None:
        return None
    try:
        a, b = value
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be None or a (low, high) pair, got {value!r}") from None
    a = _finite(f"{name}[0]", a, lo, hi)
    b = _finite(f"{name}[1]", b, lo, hi)
    if a > b:
        raise ValueError(f"{name} must have low <= high, got {value!r}")
    return (a, b)


def validate_setpoints(value: Any, max_depth: float) -> tuple[tuple[float, float], ...]:
    """A setpoint schedule: (time s, depth m) pairs, first at t = 0, times increasing."""
    try:
        pairs = tuple((float(t), float(d)) for t, d in value)
    except (TypeError, ValueError):
        raise ValueError(f"setpoints must be a list of (time_s, depth_m) pairs, got {value!r}") from None
    if not pairs or len(pairs) > MAX_SETPOINTS:
        raise ValueError(f"setpoints must hold 1..{MAX_SETPOINTS} pairs, got {len(pairs)}")
    if pairs[0][0] != 0.0:
        raise ValueError(f"the first setpoint must be at time 0, got {pairs[0][0]}")
    for i, (t, d) in enumerate(pairs):
        _finite(f"setpoints[{i}] time", t, 0.0)
        _finite(f"setpoints[{i}] depth", d, 0.0, max_depth)
        if i and t <= pairs[i - 1][0]:
            raise ValueError("setpoint times must be strictly increasing")
    return pairs


@dataclass(frozen=True)
class TaskConfig:
    """Every tunable of ``BUVDepth-v0`` (see the env docstring for the meaning and units)."""

    scenario: str = "paper"
    target_depth: float = 2.0
    setpoints: tuple[tuple[float, float], ...] | None = None
    depth_range: tuple[float, float] = (1.0, 5.0)
    step_interval: float = 30.0
    episode_duration: float = 60.0
    independent_fins: bool = False
    trim_compensation: bool = True
    neutral_angle_step_deg: float = 2.0
    fin_ripple: bool = True
    current_speed: float | None = 0.0
    current_direction: float | None = None
    current_vertical: float = 0.0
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
    depth_error_scale: float = 5.0
    termination_penalty: float = 10.0
    max_depth: float = 10.0
    max_trim_deg: float = 45.0
    integral_limit: float = 20.0
    dt: float = CONTROL_DT
    n_substeps: int = DEFAULT_SUBSTEPS
    tail_fin_frequency: float = 0.0
    tail_fin_angle: float = 0.0
    vehicle: VehicleParams = dataclasses.field(default_factory=VehicleParams)

    def __post_init__(self) -> None:
        if self.scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {self.scenario!r}; choose one of {', '.join(SCENARIOS)}")
        _finite("max_depth", self.max_depth, 0.0, 1000.0, strict_lo=True)
        _finite("target_depth", self.target_depth, 0.0)
        if self.setpoints is not None:
            object.__setattr__(self, "setpoints", validate_setpoints(self.setpoints, self.max_depth))
        random_schedule = self.scenario == "random_steps" and self.setpoints is None
        rng = _range("depth_range", self.depth_range, 0.0, self.max_depth if random_schedule else math.inf)
        object.__setattr__(self, "depth_range", rng)
        fixed = self.schedule()
        if fixed is not None and max(d for _, d in fixed) > self.max_depth:
            raise ValueError(
                f"the {self.scenario!r} schedule goes to {max(d for _, d in fixed)} m, "
                f"beyond max_depth = {self.max_depth} m"
            )
        _finite("step_interval", self.step_interval, 0.0, strict_lo=True)
        _finite("episode_duration", self.episode_duration, 0.0, strict_lo=True)
        if self.scenario == "random_steps" and self.episode_duration / self.step_interval > MAX_SETPOINTS:
            raise ValueError(f"episode_duration / step_interval must be <= {MAX_SETPOINTS}")
        for name in ("independent_fins", "trim_compensation", "fin_ripple"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        _finite("neutral_angle_step_deg", self.neutral_angle_step_deg, 0.0, 45.0)
        if self.current_speed is not None:
            _finite("current_speed", self.current_speed, 0.0, CURRENT_SPEED_BOUND)
        if self.current_direction is not None:
            _finite("current_direction", self.current_direction)
        _finite("current_vertical", self.current_vertical, 0.0, CURRENT_SPEED_BOUND)
        _finite("current_gm_mu", self.current_gm_mu, 0.0)
        _finite("current_gm_sigma", self.current_gm_sigma, 0.0, 1.0)
        _range("buoyancy_margin_range", self.buoyancy_margin_range, 0.5, 50.0)
        _range("thrust_scale_range", self.thrust_scale_range, 0.1, 10.0)
        _range("added_mass_scale_range", self.added_mass_scale_range, 0.1, 10.0)
        _finite("depth_noise_std", self.depth_noise_std, 0.0, 1.0)
        _finite("trim_noise_std", self.trim_noise_std, 0.0, 0.5)
        _finite("init_noise", self.init_noise, 0.0, 0.5)
        for name in ("w_track", "w_effort", "w_smooth", "termination_penalty"):
            _finite(name, getattr(self, name), 0.0)
        _finite("depth_error_scale", self.depth_error_scale, 0.0, strict_lo=True)
        _finite("max_trim_deg", self.max_trim_deg, 0.0, 80.0, strict_lo=True)
        _finite("integral_limit", self.integral_limit, 0.0, strict_lo=True)
        _finite("dt", self.dt, 0.0, 1.0, strict_lo=True)
        if isinstance(self.n_substeps, bool) or not isinstance(self.n_substeps, int) or self.n_substeps < 1:
            raise ValueError(f"n_substeps must be an integer >= 1, got {self.n_substeps!r}")
        _finite("tail_fin_frequency", self.tail_fin_frequency, 0.0, 3.0)
        _finite("tail_fin_angle", self.tail_fin_angle, -math.pi / 2, math.pi / 2)
        if not isinstance(self.vehicle, VehicleParams):
            raise ValueError(f"vehicle must be a VehicleParams or a dict of its fields, got {self.vehicle!r}")

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> TaskConfig:
        """Build from env kwargs; unknown names raise, ``vehicle`` may be a dict of overrides."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise TypeError(
                f"BUVDepth-v0 got unknown argument(s) {', '.join(map(repr, unknown))}; "
                f"valid arguments: {', '.join(sorted(known))}"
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

    def schedule(self) -> tuple[tuple[float, float], ...] | None:
        """The fixed setpoint schedule of this config, or None when drawn per episode."""
        if self.setpoints is not None:
            return self.setpoints
        if self.scenario == "paper":
            return PAPER_SETPOINTS
        if self.scenario == "constant":
            return ((0.0, self.target_depth),)
        return None
