"""The memory a batch of vehicles needs, checked before it is allocated."""

from __future__ import annotations

import os

from buv_gym.envs.layout import N_INFO, N_NOISE, NOISE_BLOCK, OBS_DIM

# Memory a vehicle needs (bytes): the task's and the simulator's per-vehicle arrays (the noise
# blocks dominate), the vector env's copies of observation and info, and a margin for the
# autoreset and wrapper copies. Checked before allocating, so that an impossible ``num_envs`` fails
# with a message instead of the machine swapping or the process being killed.
SETPOINT_CAPACITY = 16  # trajectory points per vehicle allocated at first; grown on demand
BYTES_PER_VEHICLE = 2 * 8 * (NOISE_BLOCK * N_NOISE + 2 * SETPOINT_CAPACITY + 3 * N_INFO + 3 * OBS_DIM + 36 + 64)


def check_memory(n: int, points: int = SETPOINT_CAPACITY) -> None:
    """Raise ValueError naming ``num_envs`` if ``n`` vehicles with setpoint trajectories of ``points``
    points cannot fit in the memory available now."""
    need = n * (BYTES_PER_VEHICLE + 2 * 8 * max(0, points - SETPOINT_CAPACITY))
    avail = _available_memory()
    if need > avail:
        what = f"num_envs = {n}" if points <= SETPOINT_CAPACITY else f"num_envs = {n} with {points} setpoints each"
        raise ValueError(
            f"{what} needs about {need / 2**30:.1f} GiB, more than the {avail / 2**30:.1f} GiB of memory "
            "available; use fewer environments"
        )


def _available_memory() -> int:
    """Bytes of memory available to a new allocation (MemAvailable; physical memory elsewhere)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 2**62
