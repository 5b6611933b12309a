"""Fin thrust tables: cycle-averaged thrust (N) as a function of fin frequency (Hz).

The paper measured its fins on a stand and did not publish the curves. We ship our
own tables as CSV files in ``buv_gym/data`` (comment lines start with ``#`` and state
the basis), and interpolate linearly between their points. A user with measured
data passes their own CSV through ``VehicleParams.side_fin_table``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MAX_THRUST = 5000.0  # N: a fin table beyond this is not a fin of a vehicle of this class
MAX_TABLE_FREQUENCY = 100.0  # Hz


@dataclass(frozen=True)
class ThrustTable:
    """Mean thrust ``thrust`` (N) at increasing frequencies ``frequency`` (Hz)."""

    frequency: np.ndarray
    thrust: np.ndarray
    source: str

    def __post_init__(self) -> None:
        f, t = self.frequency, self.thrust
        if f.ndim != 1 or f.shape != t.shape or f.size < 2:
            raise ValueError(f"{self.source}: need two equal-length columns with at least 2 rows")
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(t))):
            raise ValueError(f"{self.source}: table holds non-finite values")
        if f[0] != 0.0 or t[0] != 0.0:
            raise ValueError(f"{self.source}: the first row must be 0 Hz, 0 N (a fin at rest)")
        if np.any(np.diff(f) <= 0):
            raise ValueError(f"{self.source}: frequencies must be strictly increasing")
        if np.any(t < 0) or np.any(t > MAX_THRUST):
            raise ValueError(f"{self.source}: thrust must be in [0, {MAX_THRUST:g}] N")
        if f[-1] > MAX_TABLE_FREQUENCY:
            raise ValueError(f"{self.source}: frequencies must be <= {MAX_TABLE_FREQUENCY:g} Hz")

    @property
    def max_frequency(self) -> float:
        return float(self.frequency[-1])

    def __call__(self, frequency: np.ndarray | float) -> np.ndarray:
        """Mean thrust (N) at ``frequency`` (Hz), linear between rows, held beyond the last."""
        return np.interp(frequency, self.frequency, self.thrust)


# tables read, by (path as given, the file's bytes): every env (and every check of a vehicle's floating
# depth) reads the same two files, whose parsing cost 0.5 ms of each gym.make; reading the bytes is cheap
_TABLES: dict[tuple[str, bytes], ThrustTable] = {}
MAX_CACHED_TABLES = 64  # the oldest is dropped beyond this (a sweep over many table files)


def load_thrust_table(path: str | Path) -> ThrustTable:
    """Read a ``frequency_hz,thrust_n`` CSV file (``#`` comments allowed). A file read before with the same
    content gives the same table, its arrays read-only."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"thrust table not found: {path}")
    data = path.read_bytes()
    key = (str(path), data)
    table = _TABLES.get(key)
    if table is None:
        table = _parse_thrust_table(path, data)
        table.frequency.setflags(write=False)
        table.thrust.setflags(write=False)
        if len(_TABLES) >= MAX_CACHED_TABLES:
            _TABLES.pop(next(iter(_TABLES)))
        _TABLES[key] = table
    return table


def _parse_thrust_table(path: Path, data: bytes) -> ThrustTable:
    rows = []
    try:
        text = data.decode()
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text CSV file") from None
    for lineno, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#") or line.startswith("frequency"):
            continue
        parts = line.split(",")
        if len(parts) != 2:
            raise ValueError(f"{path}:{lineno}: expected 'frequency_hz,thrust_n', got {line!r}")
        try:
            rows.append((float(parts[0]), float(parts[1])))
        except ValueError as exc:
            raise ValueError(f"{path}:{lineno}: not a number: {line!r}") from exc
    arr = np.array(rows, dtype=np.float64).reshape(-1, 2)
    return ThrustTable(arr[:, 0].copy(), arr[:, 1].copy(), source=str(path))


def quasi_steady_thrust(
    frequency: np.ndarray, rho: float, area: float, amplitude: float, thrust_coefficient: float
) -> np.ndarray:
    """Quasi-steady flapping-fin law T = 1/2 rho C_T S (2 pi f A)^2 (N).

    ``area`` S in m^2, ``amplitude`` A (m) the excursion of the fin's centre of
    pressure, ``thrust_coefficient`` C_T based on the peak fin speed 2 pi f A.
    """
    v = 2 * math.pi * np.asarray(frequency) * amplitude
    return 0.5 * rho * thrust_coefficient * area * v**2
