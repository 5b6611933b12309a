"""Digests of whole trajectories, single env and vector env, both presets, stored so that a change of
the code that must not change the numbers (the kernel's argument passing, the step's Python path, the
info dict) can be checked to move nothing by a single bit (``tests/test_trajectory_digests.py``).

    python tests/trajectory_reference.py        # rewrites tests/data/trajectory_digests.json

Run it only when the model's numbers are meant to change, and say so in the commit.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import buv_gym  # noqa: F401  (registers the ids)

PATH = Path(__file__).resolve().parent / "data" / "trajectory_digests.json"

# the registered default (the training task: missions, currents, noise, randomisation), the full model
# with independent fins and a current, and the paper preset; the vector env at a size stepped on one
# thread and at one stepped on the worker threads
SINGLE: dict[str, dict[str, Any]] = {
    "default": {},
    "full_independent": dict(
        task=None,
        independent_fins=True,
        current_speed=0.4,
        current_vertical=0.1,
        scenario="random_steps",
        init_noise=0.05,
    ),
    "paper": dict(task=None, preset="paper", current_speed=0.2, depth_noise_std=0.01, scenario="random_steps"),
}
VECTOR: dict[str, tuple[int, int, dict[str, Any]]] = {
    "default_n7": (7, 400, {"max_episode_steps": 150}),
    "paper_n7": (
        7,
        400,
        dict(task=None, preset="paper", scenario="random_steps", current_speed=None, max_episode_steps=150),
    ),
    "default_n600": (600, 40, {}),
}


def _digest(h: Any, value: Any) -> None:
    h.update(np.ascontiguousarray(np.asarray(value, dtype=np.float64)).tobytes())


def _info_digest(h: Any, info: dict[str, Any]) -> None:
    for key in sorted(info):
        v = info[key]
        if isinstance(v, str):
            h.update(v.encode())
        elif isinstance(v, np.ndarray) and v.dtype.kind in "OUS":
            h.update("|".join(map(str, v.tolist())).encode())
        else:
            _digest(h, v)


def single_digest(kwargs: dict[str, Any], episodes: int = 2, steps: int = 500, nudge: int | None = None) -> str:
    """The digest of ``episodes`` episodes of random actions; ``nudge``: the step whose action is moved by
    one float32 ulp (to show that the digest sees it)."""
    env = gym.make("BUVDepth-v0", **kwargs)
    rng = np.random.default_rng(3)
    h = hashlib.sha256()
    for ep in range(episodes):
        obs, info = env.reset(seed=40 + ep)
        _digest(h, obs)
        _info_digest(h, info)
        for k in range(steps):
            a = rng.uniform(-1.2, 1.2, size=env.action_space.shape).astype(np.float32)
            if k == nudge:
                a = np.nextafter(a, np.float32(0.0))
            obs, reward, terminated, truncated, info = env.step(a)
            _digest(h, obs)
            _digest(h, [reward, terminated, truncated])
            _info_digest(h, info)
            if terminated or truncated:
                break
    env.close()
    return h.hexdigest()


def vector_digest(n: int, steps: int, kwargs: dict[str, Any]) -> str:
    venv = gym.make_vec("BUVDepth-v0", num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    rng = np.random.default_rng(5)
    h = hashlib.sha256()
    obs, info = venv.reset(seed=11)
    _digest(h, obs)
    _info_digest(h, info)
    for _ in range(steps):
        a = rng.uniform(-1.0, 1.0, size=venv.action_space.shape).astype(np.float32)
        obs, reward, terminated, truncated, info = venv.step(a)
        for v in (obs, reward, terminated, truncated):
            _digest(h, v)
        _info_digest(h, info)
    venv.close()
    return h.hexdigest()


def digests() -> dict[str, str]:
    out = {f"single_{k}": single_digest(v) for k, v in SINGLE.items()}
    out.update({f"vector_{k}": vector_digest(*v) for k, v in VECTOR.items()})
    return out


if __name__ == "__main__":
    PATH.write_text(json.dumps(digests(), indent=1) + "\n")
    print(f"wrote {PATH}")
