"""Trajectories of the ``paper`` preset, stored so that a change of the default model can be checked
not to move the paper preset by a single bit (``tests/test_fidelity.py``).

    python tests/paper_reference.py        # rewrites tests/data/paper_preset_reference.npz

Run it only when the paper preset is meant to change, and say so in the commit.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import buv_gym  # noqa: F401  (registers BUVDepth-v0)

PATH = Path(__file__).resolve().parent / "data" / "paper_preset_reference.npz"
INFO_KEYS = ("depth", "trim", "fin_force_z", "fin_thrust_mean", "current_down", "x", "y")

# single env: current with a vertical part, sensor noise, domain randomisation, random actions (no randomised
# buoyancy margin: a vehicle with its own margin now starts at its own floating depth, a fix of the reset)
CASES: dict[str, dict] = {
    "randomised": dict(
        preset="paper",
        current_speed=0.3,
        current_vertical=0.1,
        depth_noise_std=0.01,
        trim_noise_std=0.002,
        thrust_scale_range=(0.85, 1.15),
        added_mass_scale_range=(0.9, 1.1),
        scenario="random_steps",
    ),
    "paper_scenario": dict(preset="paper", scenario="paper"),
}


def trajectories(episodes: int = 3, steps: int = 600) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name, kwargs in CASES.items():
        env = gym.make("BUVDepth-v0", task=None, **kwargs)
        act_rng = np.random.default_rng(7)
        obs_rows, rew_rows, info_rows = [], [], []
        for ep in range(episodes):
            obs, info = env.reset(seed=100 + ep)
            obs_rows.append(obs.astype(np.float64))
            for _ in range(steps):
                a = act_rng.uniform(-1.0, 1.0, size=env.action_space.shape).astype(np.float32)
                obs, reward, terminated, truncated, info = env.step(a)
                obs_rows.append(obs.astype(np.float64))
                rew_rows.append(float(reward))
                info_rows.append([float(info.get(k, np.nan)) for k in INFO_KEYS])
                if terminated or truncated:
                    break
        out[f"{name}_obs"] = np.array(obs_rows)
        out[f"{name}_reward"] = np.array(rew_rows)
        out[f"{name}_info"] = np.array(info_rows)
        env.close()
    return out


if __name__ == "__main__":
    np.savez_compressed(PATH, **trajectories())
    print(f"wrote {PATH}")
