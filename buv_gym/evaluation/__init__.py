"""Evaluation: run controllers through episodes and score them, with no learning library.

- :mod:`~buv_gym.evaluation.rollout`: one code path that runs any policy (anything with SB3's
  ``predict``) through the vector env and records its trajectory, and the per-episode and
  per-segment metrics of a trajectory (re-exported here);
- :mod:`~buv_gym.evaluation.metrics`: the control metrics of one step response (IAE, overshoot,
  settling time, steady-state error, ...);
- :mod:`~buv_gym.evaluation.suites`: the benchmark's fixed, seeded suites (train, selection, test) and
  the suite file format; their data (the test suite, the stored references) in ``data/``;
- :mod:`~buv_gym.evaluation.report`: statistics over seeds (rliable's IQM and bootstrap intervals,
  probability of improvement) and the report's tables and plots.

The controllers are arguments: nothing here names a class of ``baselines`` or imports SB3.
"""

from buv_gym.evaluation.rollout import (
    MIN_SEGMENT,
    TRACE_KEYS,
    Policy,
    episode_metrics,
    policy_env_kwargs,
    run_episode,
    run_episodes,
    segment_metrics,
    setpoint_segments,
)

__all__ = [
    "MIN_SEGMENT",
    "TRACE_KEYS",
    "Policy",
    "episode_metrics",
    "policy_env_kwargs",
    "run_episode",
    "run_episodes",
    "segment_metrics",
    "setpoint_segments",
]
