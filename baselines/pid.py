"""The paper's PID depth controller, eq. (17)."""

from __future__ import annotations

import numpy as np

from baselines.base import DepthController, check_gain
from buv_gym.dynamics.simulator import MAX_FIN_FREQUENCY


class PID(DepthController):
    """u(k) = Kp e(k) + Ki sum_{i<=k} e(i) + Kd (e(k) - e(k-1)), u in Hz, limited to 0..3 Hz.

    Discrete exactly as the paper writes it: the sum and difference are per step,
    with no dt, so the gains belong to the 1/18 s control period. e = setpoint -
    depth in m (positive: go deeper). Paper gains: Kp = 286, Ki = 0.11, Kd = 24.

    ``anti_windup=False`` (the paper) integrates always; ``True`` stops integrating
    while the output is saturated and the error would drive it further (conditional
    integration).
    """

    def __init__(
        self,
        kp: float = 286.0,
        ki: float = 0.11,
        kd: float = 24.0,
        anti_windup: bool = False,
        action_dim: int = 1,
    ) -> None:
        super().__init__(action_dim)
        self.kp = check_gain("kp", kp)
        self.ki = check_gain("ki", ki)
        self.kd = check_gain("kd", kd)
        if not isinstance(anti_windup, bool):
            raise ValueError(f"anti_windup must be True or False, got {anti_windup!r}")
        self.anti_windup = anti_windup

    def _frequency(self, e: np.ndarray, de: np.ndarray) -> np.ndarray:
        new_sum = self._error_sum + e
        u = self.kp * e + self.ki * new_sum + self.kd * de
        if self.anti_windup:
            saturated = ((u > MAX_FIN_FREQUENCY) & (e > 0)) | ((u < 0.0) & (e < 0))
            new_sum = np.where(saturated, self._error_sum, new_sum)
            u = self.kp * e + self.ki * new_sum + self.kd * de
        self._error_sum = new_sum
        return u

    def __repr__(self) -> str:
        return f"PID(kp={self.kp}, ki={self.ki}, kd={self.kd}, anti_windup={self.anti_windup})"
