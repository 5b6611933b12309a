"""Native vector version of ``BUVDepth-v0``: N vehicles in one compiled step.

``gym.make_vec("BUVDepth-v0", num_envs=N, vectorization_mode="vector_entry_point")``.
It runs the same :class:`~buv_gym.envs.task.DepthTask` as the single env, so sub-env
``i`` seeded with ``seed + i`` gives exactly the trajectory of a single env seeded
with ``seed + i``. Gymnasium's three autoreset modes (``autoreset_mode``), each as
Gymnasium's ``SyncVectorEnv`` of single envs gives it, bit for bit:

* ``NEXT_STEP`` (the default): the step after an episode ends resets that sub-env
  (its action is ignored, reward 0, not terminated nor truncated);
* ``SAME_STEP``: the ending step resets it at once and returns the new episode's first
  observation; the last observation and info of the ended episode are in
  ``infos["final_obs"]`` (an object array, None for the others) and ``infos["final_info"]``
  (a dict of arrays with their ``_name`` masks), each with its mask ``_final_obs`` /
  ``_final_info``;
* ``DISABLED``: nothing resets by itself; ``reset(options={"reset_mask": mask})`` resets
  the sub-envs of a boolean mask (any mode accepts it), and stepping a sub-env that has
  ended before it is reset raises ValueError.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from buv_gym import MAX_EPISODE_STEPS as DEFAULT_MAX_EPISODE_STEPS
from buv_gym import validation as V
from buv_gym.envs.buv_depth import BUVDepthEnv, validate_seed
from buv_gym.envs.config import TaskConfig
from buv_gym.envs.snapshot import check as snapshot_check
from buv_gym.envs.snapshot import restore as snapshot_restore
from buv_gym.envs.task import INFO_KEYS, T_TOTAL, TERMINATION_REASONS, DepthTask

_REASONS = np.array(TERMINATION_REASONS, dtype=object)
_NONE = np.zeros(0, dtype=np.int64)  # no sub-env (never written)
MAX_NUM_ENVS = 2**24  # a hard bound; task.check_memory refuses far fewer on a machine without the memory


class BUVDepthVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """N independent ``BUVDepth-v0`` episodes stepped together (see :class:`BUVDepthEnv`).

    Arguments are those of :class:`BUVDepthEnv`, plus ``num_envs`` and
    ``max_episode_steps`` (truncation, default 1080 = 60 s). ``infos`` holds the
    same physical quantities as the single env's ``info``, as arrays of length N
    (with Gymnasium's ``_name`` masks), and ``termination_reason`` as an object array;
    they are new arrays every step (later steps do not write to them).

    From N = 512 (``task.PARALLEL_MIN_ENVS``) a step runs on ``NUMBA_NUM_THREADS`` threads
    (default: all cores), with results identical to one thread.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = DEFAULT_MAX_EPISODE_STEPS,
        render_mode: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ) -> None:
        self.autoreset_mode = autoreset_mode_of(autoreset_mode)
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        num_envs = V.integer("num_envs", num_envs, 1, MAX_NUM_ENVS)
        if max_episode_steps is not None:
            max_episode_steps = V.integer("max_episode_steps", max_episode_steps, 1, 2**62)
        if render_mode is not None:
            raise ValueError(
                f"render_mode must be None: the native vector env does not render (got {render_mode!r}); "
                "render a single BUVDepth-v0 env instead"
            )
        self.config = TaskConfig.from_kwargs(**kwargs)
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.render_mode = None
        self.task = DepthTask(self.config, self.num_envs)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(self.task.act_dim,), dtype=np.float32)
        self.single_observation_space = spaces.Box(self.task.obs_low, self.task.obs_high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._mask = np.ones(self.num_envs, dtype=bool)
        self._no_reasons = np.full(self.num_envs, "", dtype=object)
        self._no_reasons.setflags(write=False)  # shared by every step without a termination
        keys = (
            *INFO_KEYS,
            "nonfinite",
            "termination_code",
            *(("termination_reason",) if self.config.info_strings else ()),
        )
        self._masks = {f"_{k}": self._mask for k in keys}
        self._np_random_seed: int | None = None
        self._np_random: np.random.Generator | None = None

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all sub-envs; ``seed`` int seeds sub-env i with ``seed + i``, a list one seed each.

        ``options["reset_mask"]`` (a boolean array of ``num_envs``, at least one True; any
        autoreset mode) resets only those sub-envs, as Gymnasium's ``SyncVectorEnv`` does: the
        seeds apply to them, the other sub-envs keep their episodes, and ``infos`` holds the reset
        sub-envs' values (the others zero, None or False, their masks False).

        Seeds and options are checked before anything changes: a rejected reset (TypeError or
        ValueError) leaves every sub-env and generator as it was.
        """
        mask = None
        if isinstance(options, Mapping) and "reset_mask" in options:  # other options: checked by the plan
            options = dict(options)
            mask = check_reset_mask(options.pop("reset_mask"), self.num_envs)
        seeds: list[int | None] | None = None
        if seed is not None:
            if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
                first = validate_seed(seed)
                seeds = [first + i for i in range(self.num_envs)]
            elif isinstance(seed, (list, tuple, np.ndarray)):
                if len(seed) != self.num_envs:
                    raise ValueError(f"reset got {len(seed)} seeds for {self.num_envs} sub-envs")
                seeds = [None if s is None else validate_seed(s) for s in seed]
            else:
                raise TypeError(
                    f"seed must be an integer >= 0, a list of {self.num_envs} such seeds (or None), or None; "
                    f"got {seed!r} ({type(seed).__name__})"
                )
        plan = self.task.reset_plan(options)
        idx = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        if seeds is not None:
            for i in idx:
                if seeds[i] is not None:
                    self.task.rngs[i], _ = seeding.np_random(seeds[i])
            if mask is None:
                self._np_random_seed = seeds[0]
        self.task.reset_envs(idx, plan)
        self._elapsed[idx] = 0
        self._autoreset[idx] = False
        infos = self._infos()
        if mask is not None:
            infos = _masked(infos, mask)
        return self.task.obs.astype(np.float32), infos

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        task = self.task
        a = task.check_action(actions)
        # (np.count_nonzero: a fifth of the time of flatnonzero or any() on a batch with nothing to find)
        done_before = np.flatnonzero(self._autoreset) if np.count_nonzero(self._autoreset) else _NONE
        if done_before.size and self.autoreset_mode == AutoresetMode.DISABLED:
            shown = ", ".join(map(str, done_before[:8])) + (", ..." if done_before.size > 8 else "")
            raise ValueError(
                f"sub-env(s) {shown} ended at an earlier step and autoreset_mode is DISABLED: reset them first, "
                "reset(options={'reset_mask': mask})"
            )
        task.step(a, None if done_before.size == 0 else ~self._autoreset)
        self._elapsed += 1
        rewards = task.terms[:, T_TOTAL].copy()
        terminations = task.term.astype(bool)
        n_terminated = np.count_nonzero(terminations)
        if self.max_episode_steps is not None:
            truncations = self._elapsed >= self.max_episode_steps
            if n_terminated and np.count_nonzero(truncations):
                truncations &= ~terminations
        else:
            truncations = np.zeros(self.num_envs, dtype=bool)
        if done_before.size:
            # NEXT_STEP autoreset: these sub-envs ended last step; start them afresh
            task.reset_envs(done_before, new_info=False)
            self._elapsed[done_before] = 0
            rewards[done_before] = 0.0
            terminations[done_before] = False
            truncations[done_before] = False
        ended = terminations | truncations
        if self.autoreset_mode != AutoresetMode.SAME_STEP or not np.count_nonzero(ended):
            self._autoreset = ended
            return task.obs.astype(np.float32), rewards, terminations, truncations, self._infos()
        # SAME_STEP: the ended episodes' last observation and info, then their new episodes at once
        idx = np.flatnonzero(ended)
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i, row in zip(idx, task.obs[idx].astype(np.float32), strict=True):
            final_obs[i] = row
        final_info = _masked(self._infos(), ended)
        task.reset_envs(idx, new_info=False)
        self._elapsed[idx] = 0
        infos = self._infos()
        infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
        infos["final_info"], infos["_final_info"] = final_info, ended.copy()
        return task.obs.astype(np.float32), rewards, terminations, truncations, infos

    def get_state(self) -> dict[str, Any]:
        """A copy of every sub-env's state (``DepthTask.get_state``) with its step count and pending
        autoreset; :meth:`set_state` puts it back, and stepping on gives bit-identical results."""
        out = self.task.get_state()
        out["elapsed"] = self._elapsed.copy()
        out["autoreset"] = self._autoreset.copy()
        return out

    def set_state(self, snapshot: dict[str, Any], dst: Any = None, src: Any = None) -> None:
        """Put sub-envs ``src`` of ``snapshot`` into sub-envs ``dst`` (see ``DepthTask.set_state``), with
        their step counts and pending autoresets. A single env's snapshot (``BUVDepthEnv.get_state``,
        which has neither) may be copied into one or many sub-envs: their step count is then the
        episode's time in steps and no autoreset is pending. The whole snapshot is checked before
        anything is written: a refused one raises ValueError naming the key and changes nothing."""
        from buv_gym.envs.snapshot import refusal

        d, s = snapshot_check(self.task, snapshot, dst, src)
        n_src = int(snapshot["n"])
        if "elapsed" in snapshot or "autoreset" in snapshot:
            for key, kinds in (("elapsed", "iu"), ("autoreset", "b")):
                arr = snapshot.get(key)
                if not isinstance(arr, np.ndarray) or arr.shape != (n_src,) or arr.dtype.kind not in kinds:
                    raise refusal(
                        f"{key!r} must be an array of {n_src} {'integers' if key == 'elapsed' else 'bools'}, "
                        f"got {type(arr).__name__} {getattr(arr, 'shape', None)}"
                    )
            if (snapshot["elapsed"] < 0).any():
                raise refusal("'elapsed' must be >= 0 steps")
            elapsed = snapshot["elapsed"][s].astype(np.int64)
            autoreset = snapshot["autoreset"][s]
        else:
            elapsed = np.rint(snapshot["t"][s] / self.task.cfg.dt).astype(np.int64)
            autoreset = np.zeros(d.size, dtype=np.bool_)
        snapshot_restore(self.task, snapshot, d, s)
        self._elapsed[d] = elapsed
        self._autoreset[d] = autoreset

    def _infos(self) -> dict[str, Any]:
        infos = self.task.info_arrays()
        term = self.task.term
        if self.config.info_strings:
            infos["termination_reason"] = _REASONS[term] if np.count_nonzero(term) else self._no_reasons
        infos.update(self._masks)  # Gymnasium's "_name" masks: every sub-env has every key
        return infos


def autoreset_mode_of(value: Any) -> AutoresetMode:
    """An :class:`AutoresetMode`, from the enum or its value ("next_step", "same_step", "disabled")."""
    if isinstance(value, AutoresetMode):
        return value
    if isinstance(value, str):
        for mode in AutoresetMode:
            if value.lower() in (mode.value, mode.name.lower()):
                return mode
    raise ValueError(
        f"autoreset_mode must be a gymnasium.vector.AutoresetMode or one of "
        f"{', '.join(repr(m.value) for m in AutoresetMode)}, got {value!r}"
    )


def check_reset_mask(mask: Any, n: int) -> np.ndarray:
    """``options["reset_mask"]`` checked as Gymnasium checks it: a bool array of ``n``, one True or more."""
    if not isinstance(mask, np.ndarray):
        raise TypeError(f"options['reset_mask'] must be a numpy array, got {type(mask).__name__}")
    if mask.shape != (n,):
        raise ValueError(f"options['reset_mask'] must have shape ({n},), got {mask.shape}")
    if mask.dtype != np.bool_:
        raise TypeError(f"options['reset_mask'] must have dtype bool, got {mask.dtype}")
    if not mask.any():
        raise ValueError("options['reset_mask'] must hold at least one True (a sub-env to reset)")
    return mask.copy()


def _masked(infos: dict[str, Any], mask: np.ndarray) -> dict[str, Any]:
    """``infos`` of the sub-envs of ``mask`` only, as Gymnasium batches the infos of some sub-envs: the
    others' values zero (None in object arrays, False in bool arrays) and every ``_name`` mask = ``mask``."""
    out: dict[str, Any] = {}
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        arr = np.full(mask.shape, None, dtype=object) if value.dtype == object else np.zeros_like(value)
        arr[mask] = value[mask]
        out[key], out[f"_{key}"] = arr, mask.copy()
    return out

    def close_extras(self, **kwargs: Any) -> None:
        pass


__all__ = ["BUVDepthEnv", "BUVDepthVectorEnv"]
