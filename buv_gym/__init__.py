"""buv-gym: a Gymnasium benchmark for depth control of a biomimetic underwater vehicle.

``import buv_gym`` registers ``BUVDepth-v0`` (single env, 60 s episodes) with its
native vector version::

    import gymnasium as gym
    import buv_gym  # noqa: F401

    env = gym.make("BUVDepth-v0")
    venv = gym.make_vec("BUVDepth-v0", num_envs=64, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

ENV_ID = "BUVDepth-v0"
MAX_EPISODE_STEPS = 1080  # 60 s at the paper's 18 Hz control rate

if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point="buv_gym.envs.buv_depth:make_env",
        vector_entry_point="buv_gym.envs.buv_depth_vector:BUVDepthVectorEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )

__all__ = ["ENV_ID", "MAX_EPISODE_STEPS", "__version__"]
