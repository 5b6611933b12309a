"""The paper's PID depth controller, eq. (17)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from baselines.base import DepthController, check_gain
from buv_gym.dynamics.simulator import MAX_FIN_FREQUENCY

ANTI_WINDUP = ("none", "conditional", "back_calculation")
CONTROL_DT = 1.0 / 18.0  # s, the step the discrete gains belong to


class PID(DepthController):
    """u(k) = Kp e(k) + Ki sum_{i<=k} e(i) + Kd D(k), u in Hz, limited to 0..3 Hz.

    Discrete exactly as the paper writes it: the sum and difference are per step,
    with no dt, so the gains belong to the 1/18 s control period. e = setpoint -
    depth in m (positive: go deeper). Paper gains: Kp = 286, Ki = 0.11, Kd = 24.

    ``anti_windup``: ``"none"`` (or False, the paper) integrates always; ``"conditional"`` (or
    True) stops integrating while the output is saturated and the error would drive it further;
    ``"back_calculation"`` feeds the saturation back into the sum, ``sum += e + kb (u_sat - u) / Ki``.
    ``derivative_filter`` (s, 0: none, the paper) low-passes the difference of errors:
    ``D(k) = a D(k-1) + (1 - a) (e(k) - e(k-1))``, ``a = T / (T + dt)``.
    """

    def __init__(
        self,
        kp: float = 286.0,
        ki: float = 0.11,
        kd: float = 24.0,
        anti_windup: bool | str = False,
        kb: float = 1.0,
        derivative_filter: float = 0.0,
        action_dim: int = 1,
    ) -> None:
        super().__init__(action_dim)
        self.kp = check_gain("kp", kp)
        self.ki = check_gain("ki", ki)
        self.kd = check_gain("kd", kd)
        self.kb = check_gain("kb", kb)
        self.derivative_filter = check_gain("derivative_filter", derivative_filter)
        if anti_windup is True:
            anti_windup = "conditional"
        elif anti_windup is False:
            anti_windup = "none"
        if not isinstance(anti_windup, str) or anti_windup not in ANTI_WINDUP:
            raise ValueError(f"anti_windup must be True, False or one of {', '.join(ANTI_WINDUP)}, got {anti_windup!r}")
        self.anti_windup = anti_windup
        self._d = np.zeros(0)

    @classmethod
    def paper(cls) -> PID:
        """The paper's gains, no anti-windup, no derivative filter."""
        return cls()

    @classmethod
    def tuned(cls, path: str | Path | None = None) -> PID:
        """The gains of the shipped tuning study (``baselines/data/tuned/pid_study/best.json``, ``buv-gym tune``),
        or the ``best.json`` at ``path``. A corrupt file raises ValueError naming the file and the key
        (``baselines.tuned``)."""
        from baselines.tuned import tuned_controller

        return tuned_controller(cls, "pid", path)

    def _frequency(self, e: np.ndarray, de: np.ndarray) -> np.ndarray:
        if self._d.shape != e.shape:
            self._d = np.zeros_like(e)
        if self.derivative_filter > 0.0:
            a = self.derivative_filter / (self.derivative_filter + CONTROL_DT)
            d = np.where(self._started, a * self._d + (1.0 - a) * de, 0.0)
        else:
            d = de
        self._d = d
        new_sum = self._error_sum + e
        u = self.kp * e + self.ki * new_sum + self.kd * d
        if self.anti_windup == "conditional":
            saturated = ((u > MAX_FIN_FREQUENCY) & (e > 0)) | ((u < 0.0) & (e < 0))
            new_sum = np.where(saturated, self._error_sum, new_sum)
            u = self.kp * e + self.ki * new_sum + self.kd * d
        elif self.anti_windup == "back_calculation" and self.ki > 0.0:
            u_sat = np.clip(u, 0.0, MAX_FIN_FREQUENCY)
            new_sum = new_sum + self.kb * (u_sat - u) / self.ki
        self._error_sum = new_sum
        return u

    def __repr__(self) -> str:
        return (
            f"PID(kp={self.kp:.4g}, ki={self.ki:.4g}, kd={self.kd:.4g}, anti_windup={self.anti_windup!r}, "
            f"kb={self.kb:.3g}, derivative_filter={self.derivative_filter:.3g})"
        )
