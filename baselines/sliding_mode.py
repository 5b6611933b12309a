"""The paper's sliding-mode depth controller, eqs. (18)-(20)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from baselines.base import DepthController, check_gain


class SMC(DepthController):
    """s(k) = (lambda e(k) + (e(k) - e(k-1))) / phi, saturated to [-1, 1]; u(k) = k_s s(k).

    u in Hz, limited to 0..3 Hz; discrete per 1/18 s step as in the paper. The
    sliding surface lambda e + delta_e = 0 makes e decay by (1 - lambda) per step
    (time constant 1 / (18 lambda) = 2.65 s for lambda = 0.021); phi is the width of
    the boundary layer around it. Paper values: lambda = 0.021, phi = 0.001, k_s = 3.
    """

    def __init__(self, lam: float = 0.021, phi: float = 0.001, k_s: float = 3.0, action_dim: int = 1) -> None:
        super().__init__(action_dim)
        self.lam = check_gain("lam", lam, positive=True)
        self.phi = check_gain("phi", phi, positive=True)
        self.k_s = check_gain("k_s", k_s, positive=True)

    @classmethod
    def paper(cls) -> SMC:
        """The paper's values."""
        return cls()

    @classmethod
    def tuned(cls, path: str | Path | None = None) -> SMC:
        """The values of the shipped tuning study (``baselines/data/tuned/smc_study/best.json``, ``buv-gym tune``),
        or the ``best.json`` at ``path``. A corrupt file raises ValueError naming the file and the key
        (``baselines.tuned``)."""
        from baselines.tuned import tuned_controller

        return tuned_controller(cls, "smc", path)

    def sliding_variable(self, e: np.ndarray, de: np.ndarray) -> np.ndarray:
        """The normalised, saturated s(k) of eqs. (18)-(19)."""
        return np.clip((self.lam * e + de) / self.phi, -1.0, 1.0)

    def _frequency(self, e: np.ndarray, de: np.ndarray) -> np.ndarray:
        return self.k_s * self.sliding_variable(e, de)

    def __repr__(self) -> str:
        return f"SMC(lam={self.lam:.4g}, phi={self.phi:.4g}, k_s={self.k_s:.4g})"
