"""Named setpoint-trajectory generators: ramp, staircase, sinusoid, random smooth.

Each returns ``(points, interpolation)``: (time s, depth m) pairs, the first at t = 0, and
``"step"`` or ``"linear"``, the form ``reset(options={"setpoints": ..., "setpoint_interpolation": ...})``
takes; ``reset(options={"setpoint_generator": {"name": "sinusoid", "mean": 3.0, ...}})`` calls them.
The env checks the depths against its valid setpoint range afterwards.

>>> generate({"name": "ramp", "start": 1.0, "end": 3.0, "start_time": 5.0, "duration": 10.0})
(((0.0, 1.0), (5.0, 1.0), (15.0, 3.0)), 'linear')
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from buv_gym.validation import integer, number, seed

Points = tuple[tuple[float, float], ...]
MAX_TIME = 1e5  # s
MAX_POINTS = 100_000  # points of one trajectory (config.MAX_SETPOINTS): refused before any is built


def _check_count(name: str, count: float, why: str) -> None:
    """Refuse a trajectory of ``count`` points before building it (its arguments give the count)."""
    if count > MAX_POINTS:
        raise ValueError(
            f"setpoint generator {name!r} would make {count:.4g} points ({why}); at most {MAX_POINTS} are allowed"
        )


def ramp(start: float, end: float, start_time: float = 5.0, duration: float = 20.0) -> tuple[Points, str]:
    """Hold ``start`` (m) until ``start_time`` (s), then move linearly to ``end`` over ``duration`` s."""
    start, end = number("ramp start", start), number("ramp end", end)
    t0 = number("ramp start_time", start_time, 0.0, MAX_TIME)
    d = number("ramp duration", duration, 0.0, MAX_TIME, lo_open=True)
    pts = ((0.0, start), (t0, start), (t0 + d, end)) if t0 > 0 else ((0.0, start), (d, end))
    return pts, "linear"


def staircase(depths: Any, hold: float = 10.0) -> tuple[Points, str]:
    """Steps through ``depths`` (m), each held ``hold`` s (an up or down staircase)."""
    if isinstance(depths, (str, bytes, Mapping)) or not hasattr(depths, "__len__") or not 1 <= len(depths) <= 10_000:
        raise ValueError(f"staircase depths must be a list of 1..10000 depths, got {depths!r}")
    h = number("staircase hold", hold, 0.0, MAX_TIME, lo_open=True)
    return tuple((k * h, number(f"staircase depths[{k}]", d)) for k, d in enumerate(depths)), "step"


def sinusoid(
    mean: float, amplitude: float, period: float, duration: float = 60.0, points_per_period: int = 72
) -> tuple[Points, str]:
    """``mean + amplitude sin(2 pi t / period)`` (m), sampled ``points_per_period`` times a period and
    interpolated linearly (72 points: within 0.1 % of the amplitude)."""
    m, a = number("sinusoid mean", mean), number("sinusoid amplitude", amplitude, 0.0, 1e3)
    p = number("sinusoid period", period, 1.0, MAX_TIME)
    d = number("sinusoid duration", duration, 0.0, MAX_TIME, lo_open=True)
    k = integer("sinusoid points_per_period", points_per_period, 4, 10_000)
    _check_count("sinusoid", math.floor((d + 1e-9) / (p / k)) + 1, "duration / period x points_per_period")
    t = np.arange(0.0, d + 1e-9, p / k)
    return tuple((float(ti), float(m + a * math.sin(2 * math.pi * ti / p))) for ti in t), "linear"


def random_smooth(
    low: float, high: float, duration: float = 60.0, knot_interval: float = 10.0, seed_: int = 0
) -> tuple[Points, str]:
    """A smooth random trajectory between ``low`` and ``high`` (m): knots drawn uniformly every
    ``knot_interval`` s from its own generator (``seed``), joined by half-cosine blends (no corners),
    sampled every 0.25 s and interpolated linearly. The same seed gives the same trajectory."""
    lo, hi = number("random_smooth low", low), number("random_smooth high", high)
    if lo > hi:
        raise ValueError(f"random_smooth low must be <= high, got {lo} > {hi}")
    d = number("random_smooth duration", duration, 0.0, MAX_TIME, lo_open=True)
    dk = number("random_smooth knot_interval", knot_interval, 1.0, MAX_TIME)
    _check_count("random_smooth", math.floor((d + 1e-9) / 0.25) + 1, "one point every 0.25 s of duration")
    rng = np.random.default_rng(seed("random_smooth seed", seed_))
    n_knots = math.ceil(d / dk) + 1
    knots = rng.uniform(lo, hi, size=n_knots)
    t = np.arange(0.0, d + 1e-9, 0.25)
    k = np.minimum((t // dk).astype(int), n_knots - 2)
    u = (t - k * dk) / dk
    w = 0.5 - 0.5 * np.cos(math.pi * np.clip(u, 0.0, 1.0))
    y = knots[k] + w * (knots[k + 1] - knots[k])
    return tuple((float(a), float(b)) for a, b in zip(t, y, strict=True)), "linear"


GENERATORS: dict[str, Callable[..., tuple[Points, str]]] = {
    "ramp": ramp,
    "staircase": staircase,
    "sinusoid": sinusoid,
    "random_smooth": random_smooth,
}


def generate(spec: Any) -> tuple[Points, str]:
    """``spec`` = {"name": one of GENERATORS, **its arguments}; a ValueError names a bad one."""
    if not isinstance(spec, Mapping) or "name" not in spec:
        raise ValueError(f"setpoint_generator must be a mapping with a 'name' ({', '.join(GENERATORS)}), got {spec!r}")
    args = dict(spec)
    name = args.pop("name")
    if not isinstance(name, str) or name not in GENERATORS:
        raise ValueError(f"unknown setpoint generator {name!r}; choose one of {', '.join(GENERATORS)}")
    if name == "random_smooth" and "seed" in args:
        args["seed_"] = args.pop("seed")
    try:
        return GENERATORS[name](**args)
    except TypeError as exc:  # a missing or unknown argument
        raise ValueError(f"setpoint generator {name!r}: {exc}") from None
