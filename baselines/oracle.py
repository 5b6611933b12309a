"""Two reference controllers that bracket the benchmark's scores: a trivial one and an oracle.

* :class:`Hover` holds both fins at the nominal vehicle's hover frequency, the frequency whose
  steady thrust balances the nominal buoyancy margin (1.95 Hz): score 0 of the normalised score.
* :class:`Oracle` is a model-predictive controller (MPPI, Williams et al. 2017) that plans fin-frequency
  sequences with the env's own batched simulator, knowing the true state, parameters and current:
  each control step it copies every evaluated vehicle into ``samples`` planning vehicles
  (``BUVDepthVectorEnv.set_state``), rolls them out over ``horizon`` steps with perturbed copies of
  its nominal sequence, and moves the sequence towards the low-cost rollouts. Score 1.

Both have the ``predict`` interface of the other baselines; the oracle also needs the evaluated
vector env (``attach(env)``, which ``buv_gym.evaluation.run_episodes`` calls after each reset), since
it plans from the true state, not from the observation. Because it copies the env's random
generators too, its rollouts see the true future of the Gauss-Markov current and of the sensor
noise: it is an upper reference, not a deployable controller.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from buv_gym.dynamics.params import VehicleModel, VehicleParams
from buv_gym.dynamics.simulator import MAX_FIN_FREQUENCY
from buv_gym.envs.config import TaskConfig
from buv_gym.envs.task import DepthTask


def hover_frequency(vehicle: VehicleParams | None = None) -> float:
    """The fin frequency (Hz) whose steady thrust, both fins, balances the buoyancy margin (N)."""
    model = VehicleModel.from_params(vehicle or VehicleParams())
    margin = model.buoyancy - model.weight
    table = model.side_thrust
    per_fin = 0.5 * margin
    if per_fin >= table.thrust[-1]:
        return float(table.frequency[-1])
    return float(np.interp(per_fin, table.thrust, table.frequency))


class Hover:
    """Both fins at the nominal hover frequency, whatever the observation: the trivial controller."""

    def __init__(self, vehicle: VehicleParams | None = None) -> None:
        self.frequency = hover_frequency(vehicle)
        self._action = np.float32(2.0 * self.frequency / MAX_FIN_FREQUENCY - 1.0)

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        obs = np.asarray(observation)
        shape = (1,) if obs.ndim == 1 else (obs.shape[0], 1)
        return np.full(shape, self._action, dtype=np.float32), None

    def __repr__(self) -> str:
        return f"Hover(frequency={self.frequency:.3f} Hz)"


class Oracle:
    """MPPI depth controller planning with the true simulator (see the module docstring).

    ``horizon`` control steps (default 54, 3 s), ``samples`` rollouts per vehicle and step (64),
    ``noise`` the standard deviation of the action perturbations (in action units, [-1, 1] = 0..3 Hz),
    ``temperature`` MPPI's lambda on the cost (m^2 s), ``seed`` of its own perturbations. Three of the
    samples are fixed: the nominal sequence, full thrust and fins off throughout. The cost of
    a rollout is the sum over the horizon of the squared true depth error (m^2) times dt, plus
    ``w_change`` times the squared change of the command (action units) and ``w_terminal`` for each
    step a planning vehicle has left the envelope or passed the trim limit.

    ``stats()`` gives the compute: wall time per control step and the planning env-steps it took.
    """

    def __init__(
        self,
        horizon: int = 54,
        samples: int = 64,
        noise: float = 0.5,
        temperature: float = 0.01,
        w_change: float = 0.002,
        w_terminal: float = 10.0,
        seed: int = 0,
    ) -> None:
        for name, v, lo in (("horizon", horizon, 1), ("samples", samples, 4)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise ValueError(f"{name} must be a whole number >= {lo}, got {v!r}")
        for fname, fv in (("noise", noise), ("temperature", temperature), ("w_change", w_change),
                          ("w_terminal", w_terminal)):  # fmt: skip
            if isinstance(fv, bool) or not isinstance(fv, (int, float)) or not math.isfinite(fv) or fv < 0:
                raise ValueError(f"{fname} must be a finite number >= 0, got {fv!r}")
        if temperature <= 0:
            raise ValueError(f"temperature must be > 0, got {temperature!r}")
        self.horizon, self.samples = int(horizon), int(samples)
        self.noise, self.temperature = float(noise), float(temperature)
        self.w_change, self.w_terminal = float(w_change), float(w_terminal)
        self.seed = seed
        self._env: Any = None
        self._plan_task: DepthTask | None = None
        self._plan_key: Any = None
        self._u: np.ndarray | None = None
        self._rng = np.random.default_rng(seed)
        self._steps = 0
        self._seconds = 0.0

    # -- the evaluated env ----------------------------------------------------------------
    def attach(self, env: Any) -> None:
        """Plan for the vehicles of ``env`` (a ``BUVDepthVectorEnv``, just reset)."""
        self._env = env
        n = env.num_envs
        cfg: TaskConfig = env.task.cfg
        key = (cfg, n)
        if self._plan_key != key:
            self._plan_task = DepthTask(cfg, n * self.samples)
            self._plan_key = key
        self._u = np.zeros((n, self.horizon))
        self._rng = np.random.default_rng(self.seed)

    def reset(self) -> None:
        self._u = None

    def stats(self) -> dict[str, float]:
        """Compute so far: control steps planned, wall time per step (ms), planning env-steps per step."""
        per = self._seconds / self._steps if self._steps else math.nan
        return {
            "control_steps": float(self._steps),
            "ms_per_control_step": 1000.0 * per,
            "planning_env_steps_per_control_step": float(self.horizon * self.samples),
        }

    # -- planning -----------------------------------------------------------------------
    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        if self._env is None or self._plan_task is None or self._u is None:
            raise RuntimeError("Oracle plans from the true state: attach(env) to the evaluated vector env first")
        t0 = time.perf_counter()
        env, plan = self._env, self._plan_task
        n, k, h = env.num_envs, self.samples, self.horizon
        snap = env.task.get_state()
        src = np.repeat(np.arange(n), k)
        u = self._u
        eps = self._rng.normal(0.0, self.noise, size=(n, k, h))
        eps[:, 0, :] = 0.0  # one rollout of the nominal sequence itself
        cand = np.clip(u[:, None, :] + eps, -1.0, 1.0)
        # and the two saturated sequences, full thrust and fins off: a weighted mean of clipped samples
        # cannot reach the bound that a long transient wants
        cand[:, 1, :] = 1.0
        cand[:, 2, :] = -1.0
        plan.set_state(snap, src=src)
        cost = np.zeros(n * k)
        prev = np.repeat(snap["f_cmd"][:, 0], k) * (2.0 / MAX_FIN_FREQUENCY) - 1.0
        a = cand.reshape(n * k, h)
        dt = plan.cfg.dt
        for j in range(h):
            plan.step(a[:, j : j + 1])
            err = plan.obs[:, 2] - plan.sim.state[:, 2]  # true error: setpoint - true depth
            cost += dt * err * err + self.w_change * (a[:, j] - prev) ** 2 + self.w_terminal * (plan.term != 0)
            prev = a[:, j]
        c = cost.reshape(n, k)
        w = np.exp(-(c - c.min(axis=1, keepdims=True)) / self.temperature)
        w /= w.sum(axis=1, keepdims=True)
        new_u = np.einsum("nk,nkh->nh", w, cand)
        action = new_u[:, 0].copy()
        self._u = np.concatenate([new_u[:, 1:], new_u[:, -1:]], axis=1)  # shift, repeat the last
        self._steps += 1
        self._seconds += time.perf_counter() - t0
        out = action.astype(np.float32)[:, None]
        obs = np.asarray(observation)
        return (out[0] if obs.ndim == 1 else out), None

    def __repr__(self) -> str:
        return (
            f"Oracle(horizon={self.horizon}, samples={self.samples}, noise={self.noise}, "
            f"temperature={self.temperature})"
        )
