"""A stable-baselines3 ``VecEnv`` on the native batched ``BUVDepth-v0`` task.

SB3 resets a finished sub-env inside the same ``step`` and hands the last observation
over as ``infos[i]["terminal_observation"]``; Gymnasium's native vector env resets
on the *next* step. This adapter drives the shared :class:`DepthTask` directly with
SB3's convention, so all N vehicles step in one compiled call. Sub-env ``i`` is
seeded with ``seed + i``, as in the Gymnasium vector env.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from buv_gym import MAX_EPISODE_STEPS
from buv_gym import validation as V
from buv_gym.envs.buv_depth_vector import MAX_NUM_ENVS
from buv_gym.envs.config import TaskConfig
from buv_gym.envs.task import T_TOTAL, TERMINATION_REASONS, DepthTask


class NativeVecEnv(VecEnv):
    """``num_envs`` BUVDepth-v0 episodes in one :class:`DepthTask` (SB3 autoreset semantics)."""

    def __init__(self, num_envs: int, seed: int = 0, max_episode_steps: int = MAX_EPISODE_STEPS, **env_kwargs: Any):
        num_envs = V.integer("num_envs", num_envs, 1, MAX_NUM_ENVS)
        seed = V.seed("seed", seed)
        max_episode_steps = V.integer("max_episode_steps", max_episode_steps, 1, 2**62)
        self.config = TaskConfig.from_kwargs(**env_kwargs)
        self.task = DepthTask(self.config, num_envs)
        observation_space = gym.spaces.Box(self.task.obs_low, self.task.obs_high, dtype=np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, shape=(self.task.act_dim,), dtype=np.float32)
        super().__init__(num_envs, observation_space, action_space)
        self.max_episode_steps = max_episode_steps
        self._elapsed = np.zeros(num_envs, dtype=np.int64)
        self._actions = np.zeros((num_envs, self.task.act_dim))
        self._seed = seed
        self.render_mode = None

    def reset(self) -> VecEnvObs:
        seeds = [self._seed + i for i in range(self.num_envs)]
        for i, s in enumerate(seeds):
            self.task.rngs[i], _ = seeding.np_random(s)
        # later resets continue each generator (a new seed only through seed())
        self._seed += self.num_envs
        self.task.reset_envs(np.arange(self.num_envs))
        self._elapsed[:] = 0
        return self.task.obs.astype(np.float32)

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        if seed is not None:
            self._seed = V.seed("seed", seed)
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = self.task.check_action(actions)

    def step_wait(self) -> VecEnvStepReturn:
        task = self.task
        task.step(self._actions)
        self._elapsed += 1
        rewards = task.terms[:, T_TOTAL].astype(np.float32)
        terminated = task.term != 0
        truncated = (self._elapsed >= self.max_episode_steps) & ~terminated
        dones = terminated | truncated
        obs = task.obs.astype(np.float32)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        done_idx = np.flatnonzero(dones)
        if done_idx.size:
            for i in done_idx:
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(truncated[i])
                infos[i]["termination_reason"] = TERMINATION_REASONS[int(task.term[i])]
                infos[i]["termination_code"] = int(task.term[i])
            task.reset_envs(done_idx, new_info=False)
            self._elapsed[done_idx] = 0
            obs[done_idx] = task.obs[done_idx]
        return obs, rewards, dones, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self, attr_name, None) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kw: Any) -> list[Any]:
        raise AttributeError(f"NativeVecEnv has no per-env method {method_name!r}")

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]
