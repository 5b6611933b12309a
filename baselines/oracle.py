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

import copy
import math
import time
from collections.abc import Sequence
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


def hold_windows(task: DepthTask, dt: float, steps: int, hold_fraction: float = 0.5) -> np.ndarray:
    """(vehicle, trace index 0..steps): True where the benchmark scores a hold, the last ``hold_fraction``
    of each constant setpoint held :data:`buv_gym.evaluation.MIN_SEGMENT` s or more, from each vehicle's
    setpoint trajectory as the task holds it after a reset (``buv_gym.evaluation.segment_metrics``'s
    windows on the setpoint the episode will show)."""
    from buv_gym.evaluation import MIN_SEGMENT, setpoint_segments

    n = task.n
    t = np.arange(steps + 1) * dt
    out = np.zeros((n, steps + 1), dtype=bool)
    for e in range(n):
        c = int(task.sp_count[e])
        times, depths = task.sp_times[e, :c], task.sp_depths[e, :c]
        if task.sp_mode[e] == 1:
            sp = np.interp(t, times, depths)
        else:
            sp = depths[np.searchsorted(times, t + 1e-9, side="right") - 1]
        for a, b in setpoint_segments({"setpoint": sp}):
            if (b - a) * dt >= MIN_SEGMENT:
                out[e, a + int((1.0 - hold_fraction) * (b - a)) : b] = True
    return out


class Oracle:
    """MPPI depth controller planning with the true simulator, guided by the tuned controllers (see the
    module docstring).

    Each control step it rolls out ``samples`` candidate fin sequences of ``horizon`` control steps
    (default 54, 3 s) per vehicle and moves its plan towards the low-cost ones. The candidates: the
    previous plan shifted by a step (the warm start), full thrust and fins off throughout, one sequence
    per ``guides`` controller (default: the tuned PID and the tuned SMC, each run in closed loop over
    the horizon from its own state on the true vehicle), and perturbations of standard deviation
    ``noise`` (action units, [-1, 1] = 0..3 Hz), half around the plan and half around the first guide's
    sequence, in three scales (``noise``, a quarter and a sixteenth of it). The plan it then follows is
    the better, by the same cost, of MPPI's weighted mean and each guide's own sequence: each plan is at
    least as good as the guides' closed-loop futures, so the oracle is an upper reference to them by
    construction (up to the receding horizon), and where a guide is best (a hold the tuned PID keeps to
    a millimetre) it does what that guide does.

    The cost of a rollout sums over the horizon the true depth error's absolute value (m, the IAE the
    benchmark scores) plus ``w_square`` times its square (m^2) plus, inside the hold windows the
    benchmark scores (the last half of each constant setpoint held 10 s or more, known from the
    episode's setpoint trajectory), ``w_hold`` times its square again, each times dt; ``w_change`` times the
    squared change of the command (action units); and ``w_terminal`` for each step a planning vehicle
    has left the envelope or passed the trim limit. ``temperature`` is MPPI's lambda on that cost (m s),
    ``seed`` that of its own perturbations.

    ``stats()`` gives the compute: wall time per control step and the planning env-steps it took.
    """

    def __init__(
        self,
        horizon: int = 54,
        samples: int = 64,
        noise: float = 0.3,
        temperature: float = 0.0005,
        w_square: float = 1.0,
        w_hold: float = 3000.0,
        w_change: float = 0.02,
        w_terminal: float = 10.0,
        guides: Sequence[Any] | None = None,
        seed: int = 0,
    ) -> None:
        for name, v, lo in (("horizon", horizon, 1), ("samples", samples, 8)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise ValueError(f"{name} must be a whole number >= {lo}, got {v!r}")
        for fname, fv in (("noise", noise), ("temperature", temperature), ("w_square", w_square),
                          ("w_hold", w_hold), ("w_change", w_change), ("w_terminal", w_terminal)):  # fmt: skip
            if isinstance(fv, bool) or not isinstance(fv, (int, float)) or not math.isfinite(fv) or fv < 0:
                raise ValueError(f"{fname} must be a finite number >= 0, got {fv!r}")
        if temperature <= 0:
            raise ValueError(f"temperature must be > 0, got {temperature!r}")
        if guides is None:
            from baselines.pid import PID
            from baselines.sliding_mode import SMC

            guides = (PID.tuned(), SMC.tuned())
        guides = tuple(guides)
        for g in guides:
            if not callable(getattr(g, "predict", None)):
                raise ValueError(f"a guide must have SB3's predict(observation, state, episode_start), got {g!r}")
        if 3 + len(guides) + 2 > samples:
            raise ValueError(f"samples must leave room for perturbations: >= {len(guides) + 5}, got {samples}")
        self.horizon, self.samples = int(horizon), int(samples)
        self.noise, self.temperature = float(noise), float(temperature)
        self.w_square, self.w_hold = float(w_square), float(w_hold)
        self.w_change, self.w_terminal = float(w_change), float(w_terminal)
        self.guides = guides
        self.seed = seed
        self._env: Any = None
        self._plan_task: DepthTask | None = None
        self._guide_task: DepthTask | None = None
        self._plan_key: Any = None
        self._live: list[Any] = []  # the guides following the evaluated vehicles
        self._u: np.ndarray | None = None
        self._hold = np.zeros((0, 0), dtype=bool)  # (vehicle, trace index): inside a scored hold window
        self._k = 0  # the trace index of the observation being answered
        self._rng = np.random.default_rng(seed)
        self._steps = 0
        self._seconds = 0.0
        self._vehicle_steps = 0  # planning env-steps taken, summed over vehicles
        self._vehicle_plans = 0  # control steps planned, summed over vehicles

    # -- the evaluated env ----------------------------------------------------------------
    def attach(self, env: Any) -> None:
        """Plan for the vehicles of ``env`` (a ``BUVDepthVectorEnv``, just reset)."""
        self._env = env
        n = env.num_envs
        cfg: TaskConfig = env.task.cfg
        key = (cfg, n)
        if self._plan_key != key:
            self._plan_task = DepthTask(cfg, n * self.samples)
            self._guide_task = DepthTask(cfg, n)
            self._plan_key = key
        self._u = np.zeros((n, self.horizon))
        steps = env.max_episode_steps if env.max_episode_steps is not None else round(cfg.episode_duration / cfg.dt)
        self._hold = hold_windows(env.task, cfg.dt, int(steps))
        self._k = 0
        self._rng = np.random.default_rng(self.seed)
        self._live = [copy.deepcopy(g) for g in self.guides]
        for g in self._live:
            if hasattr(g, "reset"):
                g.reset()

    def reset(self) -> None:
        self._u = None

    def stats(self) -> dict[str, float]:
        """Compute so far: control steps planned, wall time per step (ms), planning env-steps per step."""
        per = self._seconds / self._steps if self._steps else math.nan
        return {
            "control_steps": float(self._steps),
            "ms_per_control_step": 1000.0 * per,
            # counted as they are taken: the samples' rollouts, the guides' closed-loop rollouts and the
            # rollout of MPPI's weighted mean, horizon steps each, per evaluated vehicle
            "planning_env_steps_per_control_step": self._vehicle_steps / self._vehicle_plans
            if self._vehicle_plans
            else math.nan,
        }

    # -- planning -----------------------------------------------------------------------
    def _guide_sequences(self, snap: dict[str, Any], observation: np.ndarray, episode_start: Any) -> np.ndarray:
        """(guides, n, horizon): each guide's closed-loop actions over the horizon from the true state, a copy
        of its live self planning while the live one then takes this step's real observation."""
        task = self._guide_task
        assert task is not None
        n, h = self._env.num_envs, self.horizon
        out = np.zeros((len(self._live), n, h))
        obs = np.asarray(observation, dtype=np.float32).reshape(n, -1)
        for gi, live in enumerate(self._live):
            planner = copy.deepcopy(live)
            task.set_state(snap)
            o, start = obs, episode_start
            for j in range(h):
                a, _ = planner.predict(o, state=None, episode_start=start, deterministic=True)
                a = np.clip(np.asarray(a, dtype=np.float64).reshape(n, -1)[:, :1], -1.0, 1.0)
                out[gi, :, j] = a[:, 0]
                task.step(a)
                self._vehicle_steps += n
                o, start = task.obs.astype(np.float32), np.zeros(n, dtype=bool)
            live.predict(obs, state=None, episode_start=episode_start, deterministic=True)
        return out

    def _costs(self, task: Any, snap: dict[str, Any], seqs: np.ndarray, copies: int) -> np.ndarray:
        """The cost (see the class docstring) of each row of ``seqs`` (rows, horizon), rolled out on
        ``task`` from ``snap``, each vehicle of which is copied into ``copies`` consecutive rows."""
        rows, h = seqs.shape
        n = rows // copies
        task.set_state(snap, src=np.repeat(np.arange(n), copies))
        cost = np.zeros(rows)
        prev = np.repeat(snap["f_cmd"][:, 0], copies) * (2.0 / MAX_FIN_FREQUENCY) - 1.0
        dt, hold = task.cfg.dt, self._hold
        for j in range(h):
            task.step(seqs[:, j : j + 1])
            self._vehicle_steps += rows
            err = task.obs[:, 2] - task.sim.state[:, 2]  # true error: setpoint - true depth
            idx = self._k + j + 1
            sq = self.w_square + (self.w_hold * np.repeat(hold[:, idx], copies) if idx < hold.shape[1] else 0.0)
            cost += dt * (np.abs(err) + sq * err * err) + self.w_change * (seqs[:, j] - prev) ** 2
            cost += self.w_terminal * (task.term != 0)
            prev = seqs[:, j]
        return cost

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        if self._env is None or self._plan_task is None or self._u is None:
            raise RuntimeError("Oracle plans from the true state: attach(env) to the evaluated vector env first")
        t0 = time.perf_counter()
        env, plan = self._env, self._plan_task
        n, k, h = env.num_envs, self.samples, self.horizon
        snap = env.task.get_state()
        start = np.ones(n, dtype=bool) if episode_start is None else np.asarray(episode_start, dtype=bool).reshape(n)
        guided = self._guide_sequences(snap, observation, start)
        u = self._u
        g = len(self._live)
        fixed = 3 + g
        cand = np.empty((n, k, h))
        cand[:, 0, :] = u  # the warm start
        cand[:, 1, :] = 1.0  # full thrust and fins off: a weighted mean of clipped samples cannot reach
        cand[:, 2, :] = -1.0  # the bound that a long transient wants
        for gi in range(g):
            cand[:, 3 + gi, :] = guided[gi]
        rest = k - fixed
        centre = np.empty((n, rest, h))
        half = rest // 2
        centre[:, :half, :] = u[:, None, :]
        centre[:, half:, :] = (guided[0] if g else u)[:, None, :]
        # three scales of perturbation, the full one for transients and two finer ones for holds (a fine
        # adjustment is otherwise drowned in the coarse samples' noise)
        scale = self.noise / np.array([1.0, 4.0, 16.0])[np.arange(rest) % 3]
        eps = self._rng.normal(0.0, 1.0, size=(n, rest, h)) * scale[None, :, None]
        cand[:, fixed:, :] = np.clip(centre + eps, -1.0, 1.0)
        c = self._costs(plan, snap, cand.reshape(n * k, h), k).reshape(n, k)
        w = np.exp(-(c - c.min(axis=1, keepdims=True)) / self.temperature)
        w /= w.sum(axis=1, keepdims=True)
        mean = np.einsum("nk,nkh->nh", w, cand)
        # the plan is the better of MPPI's weighted mean and the guides' own sequences, by the same cost:
        # where a guide is best (a hold that the tuned PID keeps to a millimetre), the oracle does as it does
        options = np.concatenate([mean[:, None, :], cand[:, 3 : 3 + g, :]], axis=1)
        c_opt = np.concatenate([self._costs(self._guide_task, snap, mean, 1)[:, None], c[:, 3 : 3 + g]], axis=1)
        best = options[np.arange(n), np.argmin(c_opt, axis=1)]
        action = best[:, 0].copy()
        self._u = np.concatenate([best[:, 1:], best[:, -1:]], axis=1)  # shift, repeat the last
        self._k += 1
        self._steps += 1
        self._vehicle_plans += n
        self._seconds += time.perf_counter() - t0
        out = action.astype(np.float32)[:, None]
        obs = np.asarray(observation)
        return (out[0] if obs.ndim == 1 else out), None

    def __repr__(self) -> str:
        names = ", ".join(type(g).__name__ for g in self.guides) or "none"
        return (
            f"Oracle(horizon={self.horizon}, samples={self.samples}, noise={self.noise}, "
            f"temperature={self.temperature}, guides=[{names}])"
        )
