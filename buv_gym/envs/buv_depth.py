"""``BUVDepth-v0``: depth control of a fish-like vehicle without a swim bladder."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from buv_gym import validation as V
from buv_gym.envs.config import TaskConfig
from buv_gym.envs.task import DepthTask

RENDER_FPS = 18


def check_render_mode(render_mode: Any, modes: list[str]) -> None:
    """ValueError unless ``render_mode`` is None or one of ``modes``."""
    if render_mode is not None and (not isinstance(render_mode, str) or render_mode not in modes):
        raise ValueError(f"render_mode must be None or one of {modes}, got {render_mode!r}")


def validate_seed(seed: Any) -> int:
    """A reset seed: an integer >= 0, Python or NumPy (TypeError for other kinds, ValueError if negative)."""
    return V.seed("seed", seed)


def make_env(render_mode: Any = None, **kwargs: Any) -> gym.Env:
    """``BUVDepth-v0``'s entry point: checks ``render_mode`` itself, then builds :class:`BUVDepthEnv`.

    (Registered as a function, not the class, so that Gymnasium's ``make`` hands any
    ``render_mode`` to the env instead of failing on a non-string one in its own code.)
    ``"rgb_array_list"`` is served by Gymnasium's ``RenderCollection`` around ``"rgb_array"``.
    """
    if isinstance(render_mode, str) and render_mode == "rgb_array_list":
        from gymnasium.wrappers import RenderCollection

        return RenderCollection(BUVDepthEnv(render_mode="rgb_array", **kwargs))
    return BUVDepthEnv(render_mode=render_mode, **kwargs)


class BUVDepthEnv(gym.Env[np.ndarray, np.ndarray]):
    """Hold or change the depth of ABPP2, a biomimetic vehicle that has no swim bladder.

    ## Description

    The vehicle (Szymak & Praczyk, "Depth stabilization of biomimetic underwater
    vehicle without swim bladder") is slightly positively buoyant: left alone it
    floats at the surface. It goes down, and stays down, only by oscillating its two
    side fins, whose thrust points down. The agent picks the side-fin oscillation
    frequency every 1/18 s. The fins' neutral angle follows the vehicle's trim in
    2 deg steps so that their thrust stays vertical (the paper's low-level rule,
    ``trim_compensation=False`` switches it off). Physics: a 6-DOF Fossen model with
    rigid-body and added-mass Coriolis, quadratic and linear damping, hull and
    tail-fin lift at the hull axis, restoring forces of one hull spheroid with a free
    surface (its exact submerged volume, so the waterplane's stiffness, and
    wave-radiation damping where it pierces the surface), side fins driven through a
    slew-limited drive whose thrust follows the build-up of its induced inflow, falls
    with the inflow and ripples at twice the fin frequency, and a sea current (a
    Gauss-Markov horizontal speed, uniform in depth, and an optional vertical part
    that vanishes at the free surface, the water accelerating through its profile;
    docs/design.md), integrated with RK4 (``buv_gym.dynamics``). ``preset="paper"``
    restores the paper's assumptions (the commanded frequency and its steady thrust
    act at once, no lift, the circular section's buoyancy, no surface effects).
    Depth is positive down (NED); the surface is depth 0.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``; with ``independent_fins=True`` ``Box(-1, 1, (2,))``.
    An action ``a`` sets the side-fin frequency ``f = 3 Hz * (a + 1) / 2``. An action is
    an array (or list) of exactly that shape of real numbers, of any float or integer
    dtype; finite values outside [-1, 1] are clipped (also 1e308 or float16's maximum,
    without a warning). A wrong shape (a scalar, a 0-d array, ``(1, 1)``), NaN, inf or a
    Python integer too large for a float raise ``ValueError``; strings, bytes, None,
    mappings, bools, complex and object arrays raise ``TypeError``. Every message starts
    with "action", and a rejected action changes nothing.

    | index | meaning                                      | min | max | unit   |
    |-------|----------------------------------------------|-----|-----|--------|
    | 0     | both side fins' frequency (left fin if independent) | -1 (0 Hz) | 1 (3 Hz) | scaled |
    | 1     | right fin's frequency (``independent_fins`` only)   | -1 (0 Hz) | 1 (3 Hz) | scaled |

    ## Observation Space

    ``Box(low, high, (10,), float32)``, clipped to these finite bounds
    (``D = max_depth``):

    | index | name                 | meaning                                    | min   | max   | unit  |
    |-------|----------------------|--------------------------------------------|-------|-------|-------|
    | 0     | depth                | measured depth of the CG (sensor noise)    | -1    | D + 1 | m     |
    | 1     | depth_error          | setpoint - measured depth (> 0: go deeper) | -D-1  | D + 1 | m     |
    | 2     | setpoint             | desired depth                              | 0     | D     | m     |
    | 3     | depth_rate           | vertical speed in NED (> 0: descending)    | -3    | 3     | m/s   |
    | 4     | trim                 | measured pitch angle theta (> 0: bow up)   | -pi/2 | pi/2  | rad   |
    | 5     | pitch_rate           | q                                          | -3    | 3     | rad/s |
    | 6     | surge_speed          | u                                          | -3    | 3     | m/s   |
    | 7     | fin_frequency_left   | the fin's actual frequency (its drive's state) | 0 | 3     | Hz    |
    | 8     | fin_frequency_right  | the fin's actual frequency (its drive's state) | 0 | 3     | Hz    |
    | 9     | depth_error_integral | integral of depth_error over the episode   | -I    | I     | m s   |

    The fin frequencies are what the fins really do: the drive moves each fin's
    frequency towards the command by at most ``vehicle.fin_slew_rate * dt`` per step
    (0.5 Hz at the defaults), so the observation carries the actuator's state; a
    reset starts the fins at rest (0 Hz, no circulation built up). With
    ``fin_dynamics=False`` they equal the command. ``info`` has the commands
    (``fin_command_left/right``) and the period's mean thrust at rest in the water
    (``fin_thrust_mean``, N).

    The error integral (clipped to ``I = integral_limit``) lets a memoryless policy
    remove steady-state error when the buoyancy margin, the thrust or the current is
    unknown: at equilibrium the fin force must balance an unknown offset, which only
    an integral state (or a history) can supply. It integrates the measured error
    ``depth_error`` at every step, or, with ``integral_band`` set, only at the steps
    where ``|depth_error| <= integral_band`` (conditional integration, the anti-windup
    of PID practice): a descent of metres then leaves it where the last hold left it,
    instead of pinned at its limit. The baseline controllers keep their own integral
    (from ``depth_error``), whatever this setting.

    ## Rewards

    ``reward = reward_tracking + reward_effort + reward_smoothness + reward_termination``
    (each term in ``info``), with ``e`` the true depth error in m and ``f`` in Hz:

    * ``reward_tracking = w_track * (1 - min(|e|, depth_error_scale) / depth_error_scale)
      + w_hold * exp(-|e| / hold_error_scale)``, in [0, w_track + w_hold]: the linear
      term pulls from metres away, the second (off by default) is a sharp peak that
      tells 1 cm (0.82 w_hold at the 5 cm scale) from 5 cm (0.37 w_hold)
    * ``reward_effort = -w_effort * mean_fins((f / 3)^2)``, ``f`` the fins' actual frequency
    * ``reward_smoothness = -w_smooth * mean_fins(|c - c_prev|) / 3``, ``c`` the commanded frequency
    * ``reward_termination = -termination_penalty`` on the step that terminates, else 0

    The tracking term is non-negative so that ending an episode early never pays.

    ## Starting State

    At rest, level, floating at the surface (the CG at the floating equilibrium,
    about 0.12 m deep), fins still. ``init_noise`` adds uniform perturbations of
    that size to heave speed (m/s), trim (rad) and pitch rate (rad/s).

    ## Episode End

    * termination: depth beyond ``max_depth`` (the envelope), ``|trim| > max_trim_deg``,
      or a non-finite or diverging state (a body velocity above 100 m/s or rad/s,
      ``info["nonfinite"] = True``; the last finite observation and info are
      returned). ``info["termination_reason"]`` names the cause and
      ``info["termination_code"]`` numbers it (an int: 0 not terminated, 1
      ``depth_envelope``, 2 ``trim_limit``, 3 ``nonfinite_state``; ``task.TERMINATION_REASONS``
      in that order), for clients that batch infos into numeric arrays. The accepted
      arguments below keep the integration stable, so this is a safety net: no
      observation, reward or info value is ever NaN or infinite.
    * truncation: ``max_episode_steps`` (1080 steps = 60 s), by the TimeLimit wrapper.

    ## Arguments

    ```python
    import gymnasium as gym, buv_gym
    env = gym.make("BUVDepth-v0")  # the training task (task="train")
    env = gym.make("BUVDepthPaper-v0")  # the paper's test (task="paper")
    env = gym.make("BUVDepth-v0", task=None, scenario="random_steps", current_speed=None)
    ```

    ``task`` names a set of defaults for the arguments not given (``buv_gym.envs.config.TASKS``):
    ``"train"``, the registered default of ``BUVDepth-v0``, is the benchmark's training task (missions
    of steps, ramps, smooth trajectories and holds, from the surface or submerged, currents up to
    0.5 m/s with a vertical part, the vehicle randomised, sensor noise, the hold and smoothness
    reward terms, ``integral_band=0.3``); ``"paper"``, that of ``BUVDepthPaper-v0``, is the paper's
    test (``scenario="paper"``, ``preset="paper"``); ``None`` (the class's own default) leaves the
    defaults of the table below. Arguments given explicitly override the task one by one.

    Every argument is a keyword with a default; NumPy scalars are accepted wherever a
    Python number or bool is, numeric strings (``"2.0"``) are not. A value outside its
    accepted range, or of the wrong kind, raises ``ValueError`` naming the argument
    (``vehicle.<field>`` for the vehicle's); an unknown argument raises ``TypeError``.

    | argument | default | accepted | meaning |
    |---|---|---|---|
    | scenario | "paper" | "paper", "random_steps", "constant", "mission" | setpoint schedule: "paper" (2 m, then 1 m at 30 s), "random_steps" (new depth in ``depth_range`` every ``step_interval``), "constant" (``target_depth``), "mission" (a random mission per episode: steps, ramps, a smooth trajectory or a hold, and a submerged start or one from the surface; ``mission``) |
    | target_depth | 2.0 | a valid setpoint where used | m, the "constant" scenario's depth |
    | setpoints | None | 1..100000 (time, depth) pairs (a list or an (n, 2) array), first at 0 s, times strictly increasing, depths valid setpoints | explicit setpoint trajectory [(time s, depth m), ...]; overrides ``scenario`` |
    | setpoint_interpolation | "step" | "step", "linear" | between the trajectory's points: hold each point ("step") or move linearly to the next ("linear"); the last point is held |
    | setpoint_margin | None | None or [0, max_depth) | m: the deepest valid setpoint is ``max_depth - setpoint_margin`` (None: 10 % of max_depth, 1 m at the default); the shallowest is 0.05 m below the floating depth (0.158 m for the nominal vehicle; with a randomised buoyancy margin, 0.05 m below the floating depth of the least buoyant vehicle the range can draw, for every sub-env) |
    | depth_range | (1.0, 5.0) | low <= high in [0, 1000], valid setpoints where a random schedule uses it | m, range of random setpoints |
    | step_interval | 30.0 | (0, 1e6], episode_duration / step_interval <= 100000 | s, time between random setpoints |
    | episode_duration | 60.0 | (0, 1e6] | s, span the random schedule covers |
    | mission | None | None or a mapping of the fields of ``buv_gym.envs.missions.MissionSpec`` | the "mission" scenario's ranges (None: its defaults): ``kinds`` {steps, ramps, smooth, hold: weight}, ``depth_range`` (m, None: ``depth_range``), ``hold_range`` (s), ``step_range`` (m, log-uniform), ``ramp_rate_range`` (m/s), ``knot_range`` (s), ``submerged_start`` (probability), ``start_offset`` (m), ``start_heave_speed`` (m/s), ``start_trim`` (rad) |
    | independent_fins | False | bool | one action per side fin |
    | info_strings | True | bool | ``info["termination_reason"]`` is given (False: left out, ``termination_code`` numbers the cause; for clients that batch every info value into a numeric array, such as TorchRL's ``GymWrapper`` of a vector env) |
    | trim_compensation | True | bool | neutral angle follows the trim (False: the paper's "notC") |
    | neutral_angle_step_deg | 2.0 | [0, 45] | deg, quantisation of the neutral angle (0: none) |
    | fin_ripple | True | bool | instantaneous fin thrust (False: cycle-averaged) |
    | fin_dynamics | True | bool | the fin drive's slew limit and the thrust's build-up (False: the command and its steady thrust act at once, the paper's assumption) |
    | hull_lift | True | bool | hull and tail-fin lift on the cross-flow (False: none) |
    | inflow_thrust | True | bool | thrust falls with the fin's inflow along its thrust axis (False: the table's thrust at rest) |
    | surface_effects | True | bool | the hull spheroid's exact submerged volume at its centroid (so heave, roll and pitch stiffness at the surface from its waterplane) and wave-radiation damping (False: the paper preset's circular section through the CB, no radiation damping) |
    | current_acceleration | True | bool | the water's acceleration w dw/dz where a vertical current varies with depth (Froude-Krylov and added mass; False: none) |
    | preset | None | None, "full", "paper" | sets the four switches above that are not given: "full" all on, "paper" all off (None: no preset) |
    | current_speed | 0.0 | None or [0, 0.5] | m/s, mean horizontal current; None draws it in [0, 0.5] per episode; 0 is still water (no Gauss-Markov fluctuation either) |
    | current_direction | None | None or [-1000, 1000] | rad, direction the current flows to (NED); None draws it per episode |
    | current_vertical | 0.0 | [0, 0.5] | m/s, deep vertical current drawn in [-v, v] per episode (positive down) |
    | current_vertical_fixed | None | None or [-0.5, 0.5] | m/s, a fixed deep vertical current (positive down) instead of the draw |
    | current_vertical_layer | 2.0 | [0, 100] | m, surface layer over which the vertical current rises linearly from 0 at the surface to its deep value (0: uniform) |
    | current_gm_mu | 0.01 | [0, 10], current_gm_mu * dt <= 1 | 1/s, Gauss-Markov time constant of the speed |
    | current_gm_sigma | 0.005 | [0, 1] | m/s/sqrt(s), Gauss-Markov noise intensity |
    | buoyancy_margin_range | None | None or a pair in [0.5, 50] | N, domain randomisation of B - W (nominal 12 N) |
    | thrust_scale_range | None | None or a pair in [0.1, 10] | factor on fin thrust, randomised per episode |
    | added_mass_scale_range | None | None or a pair in [0.1, 10] | factor on the added-mass matrix, per episode |
    | depth_noise_std | 0.0 | [0, 1] | m, depth sensor noise |
    | trim_noise_std | 0.0 | [0, 0.5] | rad, trim sensor noise |
    | init_noise | 0.0 | [0, 0.5] | size of the initial-state perturbation |
    | w_track, w_effort, w_smooth, w_hold | 1.0, 0.02, 0.05, 0.0 | [0, 1e6] | reward weights |
    | hold_error_scale | 0.05 | (0, 1000] | m, width of the ``w_hold`` peak |
    | depth_error_scale | 5.0 | (0, 1000] | m, error at which tracking reward reaches 0 |
    | termination_penalty | 10.0 | [0, 1e6] | reward lost on termination |
    | max_depth | 10.0 | (0, 1000] | m, depth envelope |
    | max_trim_deg | 45.0 | (0, 80] | deg, trim limit |
    | integral_limit | 20.0 | (0, 1e6] | m s, clip of the error integral |
    | integral_band | None | None or (0, 1000] | m: the error integral accumulates only while the measured error's magnitude is within it (None: always) |
    | dt | 1/18 | [0.001, 0.5] | s, control period |
    | n_substeps | 2 | integer in [1, 1000]; dt / n_substeps in [1e-4, 1/18] s and within the vehicle's RK4 stability limit | RK4 substeps per control period |
    | tail_fin_frequency, tail_fin_angle | 0.0, 0.0 | [0, 3], [-pi/2, pi/2] | Hz, rad: the tail fin (off) |
    | vehicle | VehicleParams() | a VehicleParams or a dict of its fields, each in its accepted range (``VehicleParams.range_table()``, docs/design.md "The vehicle's accepted ranges") | vehicle parameters, or a dict of overrides |
    | render_mode | None | None, "rgb_array", "human", "rgb_array_list" | how ``render()`` draws |

    ``reset(seed=..., options=...)``: ``seed`` is None or an integer >= 0 (Python or
    NumPy; ``TypeError`` for other kinds, ``ValueError`` if negative); ``options`` is
    None or a mapping with the keys, for one episode:

    * ``scenario``, ``target_depth`` (implies "constant" unless a scenario is given),
      ``setpoints`` (a trajectory of up to 100,000 (time s, depth m) points; overrides
      both) or ``setpoint_generator`` (a named trajectory: ``{"name": NAME, ...}`` with
      NAME one of ramp, staircase, sinusoid, random_smooth; ``buv_gym.envs.setpoints``), and
      ``setpoint_interpolation`` ("step" or "linear"). Every setpoint must lie in the
      valid range (``setpoint_margin``): a step of the trajectory costs O(1) per env step.
    * ``initial_state``: ``{"depth": m, "trim": rad, "nu": [u, v, w, p, q, r],
      "fin_frequency": Hz or (left, right)}``, each optional (default: floating at rest,
      level, fins still); the depth in [0, max_depth), the trim within +-max_trim_deg, each
      velocity within +-3 m/s or rad/s, fins in [0, 3] Hz with their thrust built up.
      ``init_noise`` is added on top.
    * ``current_speed``, ``current_direction`` and ``current_vertical_fixed``.

    Each is checked against this env's own arguments (its valid setpoints, ``max_depth``,
    ``max_trim_deg``). Seed and options are checked before anything changes: a rejected
    reset leaves the state and the random generator as they were. In the vector env the
    options apply to every sub-env; its autoresets use the env's own arguments.

    ``get_state()`` copies the whole state (vehicle, fin drive, per-vehicle parameters,
    current, setpoint trajectory, noise blocks and random generators, last observation
    and info); ``set_state(snapshot)`` restores it, and stepping on gives bit-identical
    results. The vector env's ``set_state(snapshot, dst, src)`` also copies vehicles
    between sub-envs or from a one-vehicle snapshot into many (a planner's rollouts).

    ## Version History

    * v0: initial release; every argument, action, seed and reset option checked,
      the state's divergence caught (no NaN or inf out of the env). Fidelity update:
      fin drive and thrust build-up (observed fin frequencies are the actual ones),
      inflow-dependent thrust, hull and tail lift, waterplane and radiation damping,
      the side fins aft of the CG; ``preset="paper"`` gives the earlier model.
      Fidelity corrections: lift at the hull axis (its roll moment), one hull spheroid for
      buoyancy and waterplane, radiation damping by one strip formula from the piercing to the
      submerged hull at each vehicle's own floating frequencies, each vehicle starting at its own
      floating depth, the thrust's build-up through the fin's induced inflow (not Wagner's
      function across stroke reversals), the inflow law on the trailing edge's amplitude, the
      water's acceleration through a vertical current's profile; ``preset="paper"`` unchanged.
      Package 0.3.0: ``gym.make("BUVDepth-v0")`` is the training task (``task="train"``), the paper's
      test has its own id, ``BUVDepthPaper-v0``; the model and the class's defaults are unchanged.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": RENDER_FPS}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        check_render_mode(render_mode, self.metadata["render_modes"])
        self.config = TaskConfig.from_kwargs(**kwargs)
        self.render_mode = render_mode
        self.task = DepthTask(self.config, 1, single=True)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.task.act_dim,), dtype=np.float32)
        self.observation_space = spaces.Box(self.task.obs_low, self.task.obs_high, dtype=np.float32)
        self._renderer: Any = None
        self._history: dict[str, list[float]] = {}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        # everything is checked before anything changes: a rejected reset leaves the env as it was
        if seed is not None:
            seed = validate_seed(seed)
        plan = self.task.reset_plan(options)
        super().reset(seed=seed)
        self.task.rngs[0] = self.np_random
        self.task.reset_envs([0], plan)
        if self.render_mode is not None:
            self._history = {k: [] for k in ("time", "depth", "setpoint", "freq", "x", "trim")}
            self._record()
        return self.task.obs[0].astype(np.float32), self._info()

    def get_state(self) -> dict[str, Any]:
        """A copy of the vehicle's and the task's state (``DepthTask.get_state``); :meth:`set_state`
        puts it back (the TimeLimit wrapper's step count is not part of it)."""
        return self.task.get_state()

    def set_state(self, snapshot: dict[str, Any], src: int | None = None) -> None:
        """Restore a :meth:`get_state` snapshot (or vehicle ``src`` of a vector env's); stepping on from it
        gives bit-identical results. The snapshot is checked whole first: a refused one raises ValueError
        naming the key and changes nothing, one of an env with other settings names them."""
        n = snapshot.get("n") if isinstance(snapshot, dict) else None
        if src is None and isinstance(n, int) and n > 1:
            raise ValueError(f"set_state: the snapshot holds {n} vehicles; give src=k to restore vehicle k of it")
        self.task.set_state(snapshot, None, None if src is None else [src])

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        task = self.task
        task.step_single(action)
        if self.render_mode is not None:
            self._record()
            if self.render_mode == "human":
                self.render()
        obs, reward, terminated, info = task.single_result()
        return obs, reward, terminated, False, info

    def _info(self) -> dict[str, Any]:
        return self.task.info_single()

    def _record(self) -> None:
        s = self.task.sim.state[0]
        h = self._history
        h["time"].append(float(self.task.t[0]))
        h["depth"].append(float(s[2]))
        h["setpoint"].append(float(self.task.obs[0, 2]))
        h["freq"].append(float(self.task.freq[0, 0]))
        h["x"].append(float(s[0]))
        h["trim"].append(float(s[4]))

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        from buv_gym.envs.render import DepthRenderer

        if self._renderer is None:
            self._renderer = DepthRenderer(self.render_mode, self.task.sim.model)
        return self._renderer.draw(self._history)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
