"""What ``gym.make`` gives under each registered id: the paper's PID over ten seeds, the return's mean and
spread, as an evaluation loop over seeds (rl-zoo3's, SB3's ``evaluate_policy``) reports them.

    python scripts/default_env.py [--episodes 10]

Prints one line per id; the README quotes them ("The registered ids").
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import buv_gym
from baselines import PID


def returns(env_id: str, episodes: int) -> np.ndarray:
    env = gym.make(env_id)
    out = []
    for seed in range(episodes):
        controller = PID()
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            action, _ = controller.predict(obs)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            done = terminated or truncated
        out.append(total)
    env.close()
    return np.asarray(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10, help="seeds 0..N-1 (default: 10)")
    args = parser.parse_args()
    for env_id in buv_gym.REGISTERED_TASKS:
        r = returns(env_id, args.episodes)
        print(f"{env_id}: paper PID, {args.episodes} seeds: return {r.mean():.2f} +/- {r.std():.2f} "
              f"(min {r.min():.2f}, max {r.max():.2f})")  # fmt: skip


if __name__ == "__main__":
    main()
