"""The paper's depth controllers as policies with stable-baselines3's ``predict`` interface.

>>> from baselines import PID, SMC
>>> action, _ = PID().predict(obs)          # obs from BUVDepth-v0, one or a batch
"""

from baselines.oracle import Hover, Oracle
from baselines.pid import PID
from baselines.sliding_mode import SMC

__all__ = ["PID", "SMC", "Hover", "Oracle"]
