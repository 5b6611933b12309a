"""buv-gym: a Gymnasium benchmark for depth control of a biomimetic underwater vehicle.

``import buv_gym`` registers ``BUVDepth-v0``, the benchmark's training task (random missions,
currents up to 0.5 m/s, randomised vehicles, sensor noise), and ``BUVDepthPaper-v0``, the paper's test
(its depth schedule in still water with its physics assumptions), each a single env of 60 s episodes
with its native vector version::

    import gymnasium as gym
    import buv_gym  # noqa: F401

    env = gym.make("BUVDepth-v0")
    venv = gym.make_vec("BUVDepth-v0", num_envs=64, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from gymnasium.envs.registration import register, registry

# numba's on-disk cache (``cache=True``) is keyed on each compiled function's own source file, not on
# the files of the functions it calls: ``envs/step.py``'s compiled step would keep a stale copy of
# ``dynamics/kernel.py``'s physics after the kernel changed. So before any compiled module is imported,
# the caches of the package's compiled sources are dropped whenever any of those sources changed.
_COMPILED = ("dynamics", "envs")


def _drop_stale_numba_caches(root: Path) -> None:
    """Delete the numba cache files under ``root``'s compiled folders if their sources changed since the
    last call (a digest in ``root/__pycache__``)."""
    try:
        sources = sorted(p for d in _COMPILED for p in (root / d).glob("*.py"))
        digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()
        stamp = root / "__pycache__" / "numba_sources.sha256"
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return
        for d in _COMPILED:
            for f in (root / d / "__pycache__").glob("*.nb[ic]"):
                f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(digest + "\n")
        os.replace(tmp, stamp)
    except OSError:  # a read-only install: numba then compiles in memory or uses its own locations
        pass


_drop_stale_numba_caches(Path(__file__).resolve().parent)

__version__ = "0.3.0"

ENV_ID = "BUVDepth-v0"  # the benchmark's training task (the env's ``task="train"``)
PAPER_ENV_ID = "BUVDepthPaper-v0"  # the paper's test: its schedule, still water, its physics (``task="paper"``)
MAX_EPISODE_STEPS = 1080  # 60 s at the paper's 18 Hz control rate
REGISTERED_TASKS = {ENV_ID: "train", PAPER_ENV_ID: "paper"}

for _id, _task in REGISTERED_TASKS.items():
    if _id not in registry:
        register(
            id=_id,
            entry_point="buv_gym.envs.buv_depth:make_env",
            vector_entry_point="buv_gym.envs.buv_depth_vector:BUVDepthVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs={"task": _task},
        )

__all__ = ["ENV_ID", "MAX_EPISODE_STEPS", "PAPER_ENV_ID", "REGISTERED_TASKS", "__version__"]
