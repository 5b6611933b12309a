"""The mission generator of the ``"mission"`` scenario: a random setpoint trajectory and start per episode.

Each episode draws one mission *kind* (by the weights of :attr:`MissionSpec.kinds`) and builds its
trajectory over ``duration`` s from the vehicle's own generator, so a seed gives the same mission:

* ``steps``: setpoint steps, each held a time drawn in ``hold_range``; each change's size is drawn
  log-uniformly in ``step_range`` (centimetre trims and metre-scale descents alike), up or down.
* ``ramps``: holds joined by linear ramps of a rate drawn in ``ramp_rate_range``.
* ``smooth``: knots every interval drawn in ``knot_range``, each a ramp-rate-bounded move from the
  last, joined by half-cosine blends (no corners), sampled every 0.5 s.
* ``hold``: one depth for the whole episode (station keeping in the current).

The start: with probability ``submerged_start`` the vehicle starts under water, within
``start_offset`` m of the first setpoint, with its fins already beating at a frequency drawn in
[0, 3] Hz, a heave speed drawn in +-``start_heave_speed`` and a trim in +-``start_trim``; otherwise it
floats at rest at the surface. Depths are drawn in ``depth_range`` (None: the env's own
``depth_range``) and stay in it.

>>> import numpy as np
>>> pts, mode, start = draw(np.random.default_rng(0), MissionSpec(), (1.0, 5.0), 60.0, (0.16, 9.0))
>>> mode in ("step", "linear") and pts[0][0] == 0.0
True
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from buv_gym.envs.noise import choice_cdf, choose, uniform
from buv_gym.validation import number, number_pair

KINDS = ("steps", "ramps", "smooth", "hold")
SMOOTH_SAMPLE = 0.5  # s between the points of a smooth trajectory
# the accepted range of each field of MissionSpec (a (low, high) pair, or a number)
PAIRS = {
    "depth_range": (0.0, 1e3),
    "hold_range": (0.5, 1e5),
    "step_range": (0.001, 100.0),
    "ramp_rate_range": (0.001, 10.0),
    "knot_range": (1.0, 1e5),
}
SCALARS = {"submerged_start": (0.0, 1.0), "start_offset": (0.0, 100.0), "start_heave_speed": (0.0, 1.0),
           "start_trim": (0.0, 0.5)}  # fmt: skip


@dataclasses.dataclass(frozen=True)
class MissionStart:
    """A drawn submerged start: CG depth (m), trim (rad), heave speed (m/s), fin frequency (Hz)."""

    depth: float
    trim: float
    heave_speed: float
    fin_frequency: float


@dataclasses.dataclass(frozen=True)
class MissionSpec:
    """The mission generator's ranges (units in the field comments); built from the env's ``mission``
    argument, a mapping of any of these fields (the others keep their defaults)."""

    kinds: tuple[tuple[str, float], ...] = (("steps", 0.4), ("ramps", 0.25), ("smooth", 0.2), ("hold", 0.15))
    depth_range: tuple[float, float] | None = None  # m; None: the env's depth_range
    hold_range: tuple[float, float] = (5.0, 30.0)  # s, how long a step's setpoint or a ramp's end is held
    step_range: tuple[float, float] = (0.05, 4.0)  # m, size of a setpoint change (log-uniform)
    ramp_rate_range: tuple[float, float] = (0.05, 0.4)  # m/s
    knot_range: tuple[float, float] = (6.0, 20.0)  # s between the knots of a smooth trajectory
    submerged_start: float = 0.5  # probability of a start under water
    start_offset: float = 1.0  # m, largest distance of a submerged start from the first setpoint
    start_heave_speed: float = 0.2  # m/s
    start_trim: float = 0.1  # rad

    @classmethod
    def from_value(cls, value: Any) -> MissionSpec:
        """A checked spec from None (the defaults), a MissionSpec, or a mapping of its fields; ``kinds`` may
        be a mapping {kind: weight} or a list of kinds (equal weights). A ValueError names a bad field."""
        if value is None:
            return cls()
        if isinstance(value, MissionSpec):
            return value
        if not isinstance(value, Mapping):
            raise ValueError(f"mission must be a mapping of {', '.join(f.name for f in dataclasses.fields(cls))}, "
                             f"got {value!r}")  # fmt: skip
        names = [f.name for f in dataclasses.fields(cls)]
        bad = sorted(set(value) - set(names), key=repr)
        if bad:
            raise ValueError(f"unknown mission field(s) {', '.join(map(repr, bad))}; valid: {', '.join(names)}")
        kw: dict[str, Any] = {}
        for name in names:
            if name not in value:
                continue
            v = value[name]
            where = f"mission {name}"
            if name == "kinds":
                kw[name] = _kinds(v)
            elif name == "depth_range" and v is None:
                kw[name] = None
            elif name in PAIRS:
                kw[name] = number_pair(where, v, *PAIRS[name])
            else:
                kw[name] = number(where, v, *SCALARS[name])
        return cls(**kw)

    def as_dict(self) -> dict[str, Any]:
        """The spec as the mapping ``from_value`` takes (kinds as {kind: weight})."""
        d = dataclasses.asdict(self)
        d["kinds"] = dict(self.kinds)
        return d

    def max_points(self, duration: float) -> int:
        """An upper bound on the points of one drawn trajectory over ``duration`` s."""
        holds = math.ceil(duration / self.hold_range[0]) + 1
        knots = math.ceil(duration / self.knot_range[0]) + 1
        smooth = math.floor(duration / SMOOTH_SAMPLE) + 2 if dict(self.kinds).get("smooth", 0.0) > 0 else 0
        return max(2 * holds + 2, knots + 2, smooth)


def _kinds(value: Any) -> tuple[tuple[str, float], ...]:
    if isinstance(value, Mapping):
        items = list(value.items())
    elif isinstance(value, (list, tuple)) and all(isinstance(k, str) for k in value):
        items = [(k, 1.0) for k in value]
    elif isinstance(value, (list, tuple)):
        items = [tuple(kv) for kv in value]
    else:
        raise ValueError(f"mission kinds must be a mapping {{kind: weight}} of {', '.join(KINDS)}, got {value!r}")
    out = []
    for item in items:
        if len(item) != 2:
            raise ValueError(f"mission kinds: {item!r} is not a (kind, weight) pair")
        k, w = item
        if not isinstance(k, str) or k not in KINDS:
            raise ValueError(f"unknown mission kind {k!r}; choose from {', '.join(KINDS)}")
        out.append((k, number(f"mission kinds weight of {k}", w, 0.0, 1e6)))
    if len({k for k, _ in out}) != len(out):
        raise ValueError("mission kinds: a kind is given twice")
    if not out or sum(w for _, w in out) <= 0.0:
        raise ValueError("mission kinds: at least one kind needs a positive weight")
    return tuple(out)


@functools.lru_cache(maxsize=64)
def _kind_cdf(kinds: tuple[tuple[str, float], ...]) -> list[float]:
    return choice_cdf(w for _, w in kinds)


def _change(rng: np.random.Generator, d: float, spec: MissionSpec, lo: float, hi: float) -> float:
    """A new setpoint a log-uniform step from ``d``, up or down, kept in [lo, hi] (the other way if one
    side has no room; clipped if neither has)."""
    a, b = spec.step_range
    size = math.exp(uniform(rng, math.log(a), math.log(b)))
    up = rng.random() < 0.5
    if up and d + size > hi:
        up = False
    elif not up and d - size < lo:
        up = True
    return float(min(max(d + size if up else d - size, lo), hi))


def draw(
    rng: np.random.Generator, spec: MissionSpec, depth_range: tuple[float, float], duration: float,
    start_bounds: tuple[float, float],
) -> tuple[np.ndarray, str, MissionStart | None]:  # fmt: skip
    """One mission: its (time s, depth m) points (an (n, 2) array), their interpolation ("step" or "linear") and its
    submerged start (None: floating at the surface). ``depth_range`` is used when the spec has none;
    ``start_bounds`` (m) bounds a submerged start's depth (the valid setpoints of the env)."""
    lo, hi = spec.depth_range if spec.depth_range is not None else depth_range
    kind = spec.kinds[choose(rng, _kind_cdf(spec.kinds))][0]
    d = float(uniform(rng, lo, hi))
    pts: list[tuple[float, float]] = [(0.0, d)]
    grid = None  # a smooth trajectory's points
    mode = "step"
    if kind == "steps":
        t = float(uniform(rng, *spec.hold_range))
        while t < duration:
            d = _change(rng, d, spec, lo, hi)
            pts.append((t, d))
            t += float(uniform(rng, *spec.hold_range))
    elif kind == "ramps":
        mode = "linear"
        t = float(uniform(rng, *spec.hold_range))
        while t < duration:
            pts.append((t, d))
            d_new = _change(rng, d, spec, lo, hi)
            t += max(abs(d_new - d) / float(uniform(rng, *spec.ramp_rate_range)), 0.1)
            d = d_new
            pts.append((t, d))
            t += float(uniform(rng, *spec.hold_range))
    elif kind == "smooth":
        mode = "linear"
        knots_t, knots_d = [0.0], [d]
        t = 0.0
        while t < duration:
            dt_k = float(uniform(rng, *spec.knot_range))
            reach = float(uniform(rng, *spec.ramp_rate_range)) * dt_k
            d = float(min(max(d + uniform(rng, -reach, reach), lo), hi))
            t += dt_k
            knots_t.append(t)
            knots_d.append(d)
        ts = np.arange(0.0, duration + SMOOTH_SAMPLE, SMOOTH_SAMPLE)
        k = np.clip(np.searchsorted(knots_t, ts, side="right") - 1, 0, len(knots_t) - 2)
        t0, t1 = np.asarray(knots_t)[k], np.asarray(knots_t)[k + 1]
        u = 0.5 - 0.5 * np.cos(math.pi * np.clip((ts - t0) / (t1 - t0), 0.0, 1.0))
        d0, d1 = np.asarray(knots_d)[k], np.asarray(knots_d)[k + 1]
        grid = np.column_stack((ts, d0 + u * (d1 - d0)))
    points = np.asarray(pts, dtype=np.float64) if grid is None else grid
    start = None
    if rng.random() < spec.submerged_start:
        s_lo, s_hi = start_bounds
        first = float(points[0, 1])
        depth = float(min(max(first + uniform(rng, -spec.start_offset, spec.start_offset), s_lo), s_hi))
        start = MissionStart(
            depth=depth,
            trim=float(uniform(rng, -spec.start_trim, spec.start_trim)),
            heave_speed=float(uniform(rng, -spec.start_heave_speed, spec.start_heave_speed)),
            fin_frequency=float(uniform(rng, 0.0, 3.0)),
        )
    return points, mode, start
