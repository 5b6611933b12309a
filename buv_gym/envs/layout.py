"""The task's array layout: the observation's columns, the reward terms, the info rows, the termination
codes and the sensor-noise blocks. Shared by the task, its compiled kernel and its snapshots."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

NOISE_BLOCK = 256
N_NOISE = 3  # per step: current speed, depth sensor, trim sensor (a source with zero std is not drawn)

# observation layout
OBS_NAMES = (
    "depth",
    "depth_error",
    "setpoint",
    "depth_rate",
    "trim",
    "pitch_rate",
    "surge_speed",
    "fin_frequency_left",
    "fin_frequency_right",
    "depth_error_integral",
)
OBS_DIM = len(OBS_NAMES)
REWARD_TERMS = ("reward_tracking", "reward_effort", "reward_smoothness", "reward_termination")
T_TOTAL = len(REWARD_TERMS)  # column of ``terms`` holding the reward, the terms' sum
# info["termination_code"] indexes this tuple (0: not terminated); info["termination_reason"] is its name
TERMINATION_REASONS = ("", "depth_envelope", "trim_limit", "nonfinite_state")

INFO_KEYS = (
    "time",
    "depth",
    "setpoint",
    "depth_error",
    "trim",
    "fin_frequency_left",
    "fin_frequency_right",
    "fin_command_left",
    "fin_command_right",
    "neutral_angle",
    "fin_force_z",
    "fin_thrust_mean",
    "current_north",
    "current_east",
    "current_down",
    "x",
    "y",
    *REWARD_TERMS,
)
N_INFO = len(INFO_KEYS)
I_TERMS = INFO_KEYS.index(REWARD_TERMS[0])  # the reward terms' first row


def dict_builder(keys: tuple[str, ...]) -> Callable[[list[Any]], dict[str, Any]]:
    """A function that makes the dict of ``keys`` and a list of as many values, in that order.

    The function is written for these keys (one dict display with constant keys: Python builds it
    at its final size in one step), about twice as fast as ``dict(zip(keys, values))`` for the
    single env's 24 info keys; a list of another length raises ValueError.
    """
    names = [f"v{i}" for i in range(len(keys))]
    source = (
        f"def build(values):\n    {', '.join(names)}, = values\n"
        f"    return {{{', '.join(f'{k!r}: {n}' for k, n in zip(keys, names, strict=True))}}}\n"
    )
    namespace: dict[str, Any] = {}
    exec(compile(source, f"<dict_builder of {len(keys)} keys>", "exec"), namespace)
    return namespace["build"]
