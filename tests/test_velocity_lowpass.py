"""The velocity low-pass (``velocity_lowpass``): a first-order filter on the policy's velocity inputs, part of
the learned controller; what a saved policy is fed equals what it was trained on."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from policy_runs import assert_run_key_stored, selection_objective, tiny_ppo_file, train_tiny
from stable_baselines3.common.vec_env import VecEnvWrapper, VecNormalize

from buv_gym.cli import main
from buv_gym.dynamics.simulator import CONTROL_DT
from buv_gym.envs.layout import OBS_NAMES
from buv_gym.envs.task import OBS_DIM
from training.benchmark import SB3Policy
from training.config import ConfigError, resolve_config
from training.models import LOWPASS_INPUTS, PolicyInput, VelocityLowpass, velocity_lowpass
from training.train import setpoint_rate_env, velocity_lowpass_env
from training.vec_env import NativeVecEnv

IDX = [OBS_NAMES.index(n) for n in LOWPASS_INPUTS]
OTHER = [i for i in range(OBS_DIM) if i not in IDX]


def test_the_filter_is_first_order_on_the_velocities_only_and_restarts_with_an_episode():
    tau = 0.15
    a = CONTROL_DT / (tau + CONTROL_DT)
    lp = VelocityLowpass(tau)
    zero = np.zeros((2, OBS_DIM), dtype=np.float32)
    assert np.array_equal(lp(zero), zero)  # starts at the first observation
    step = np.ones((2, OBS_DIM), dtype=np.float32)
    given = step.copy()
    out = lp(step)
    assert np.array_equal(step, given)  # the caller's array is left as it was
    np.testing.assert_allclose(out[:, IDX], a, rtol=1e-6)  # one step of the filter towards 1
    assert np.array_equal(out[:, OTHER], step[:, OTHER])  # depth, error, setpoint, trim, fins, integral: raw
    for _ in range(200):
        out = lp(step)
    np.testing.assert_allclose(out[:, IDX], 1.0, rtol=1e-5)  # unit gain at rest
    y = lp(zero)[:, IDX].copy()
    last = lp.terminal(step[1], 1)
    np.testing.assert_allclose(last[IDX], y[1] + a * (1.0 - y[1]), rtol=1e-6)  # filtered on from the state
    assert np.array_equal(lp(zero)[:, IDX], (y * (1 - a)).astype(np.float32))  # terminal() changed nothing
    out = lp(step, np.array([True, False]))
    assert np.array_equal(out[0, IDX], step[0, IDX])  # a new episode starts at its first observation
    assert out[1, IDX[0]] < 1.0
    lp.reset()
    assert np.array_equal(lp(step[0]), step[0])
    # a 4 Hz ripple (the fins' at hover: twice their frequency) comes out at about a quarter of its size
    t = np.arange(400) * CONTROL_DT
    lp.reset()
    x = np.zeros((t.size, OBS_DIM), dtype=np.float32)
    x[:, IDX[0]] = np.sin(2 * np.pi * 4.0 * t)
    y = np.array([lp(row)[IDX[0]] for row in x])
    assert 0.15 < np.abs(y[200:]).max() < 0.35
    with pytest.raises(ValueError, match="velocity_lowpass"):
        VelocityLowpass(0.0)


def test_policy_input_feeds_what_the_training_envs_gave_through_resets():
    """Missions with ramps, short episodes: PolicyInput, given the env's raw observations and the episode
    starts, rebuilds low-pass -> setpoint rate -> VecNormalize exactly; terminal observations are filtered
    on from the state before them."""

    class Raw(VecEnvWrapper):  # keeps the env's own observations, before any filter
        def reset(self):
            self.obs = self.venv.reset()
            return self.obs

        def step_wait(self):
            self.obs, rewards, dones, infos = self.venv.step_wait()
            self.terminal = {int(i): infos[i]["terminal_observation"] for i in np.flatnonzero(dones)}
            return self.obs, rewards, dones, infos

    base = Raw(NativeVecEnv(3, seed=2, max_episode_steps=40, scenario="mission",
                            mission={"kinds": {"ramps": 0.5, "steps": 0.5}}))  # fmt: skip
    lowpassed = velocity_lowpass_env(base, 0.3)
    norm = VecNormalize(setpoint_rate_env(lowpassed), clip_obs=1e6)  # unclipped: terminal values invert
    rng = np.random.default_rng(0)
    norm.reset()
    for _ in range(5):
        norm.step(rng.uniform(-1, 1, (3, 1)).astype(np.float32))
    norm.training = False
    feed = PolicyInput(norm, 1, rate=True, lowpass=0.3)
    seen = norm.reset()
    starts = np.ones(3, dtype=bool)
    ends, differ = 0, 0
    for _ in range(100):
        np.testing.assert_array_equal(feed(base.obs, starts), seen)
        differ += int(np.count_nonzero(np.abs(norm.get_original_obs()[:, IDX] - base.obs[:, IDX]) > 1e-4))
        state = lowpassed.transform._y.copy()
        seen, _, dones, infos = norm.step(rng.uniform(-1, 1, (3, 1)).astype(np.float32))
        for i, raw_last in base.terminal.items():
            filtered = state[i] + lowpassed.transform.alpha * (raw_last[IDX].astype(np.float64) - state[i])
            last = norm.unnormalize_obs(infos[i]["terminal_observation"])  # VecNormalize normalised it
            np.testing.assert_allclose(last[IDX], filtered, rtol=1e-4, atol=1e-5)
        starts = dones
        ends += int(dones.sum())
    assert ends >= 6 and differ > 50  # episodes ended, and the filter changed what the policy saw
    norm.close()


def test_velocity_lowpass_is_read_checked_and_stored(tmp_path):
    text = "BUVDepth-v0:\n  n_timesteps: 1000\n  n_envs: 2\nbuv-gym:\n  velocity_lowpass: 0.15\n"
    hp = assert_run_key_stored(tmp_path, text, "velocity_lowpass", 0.15, 0.0)
    for value, fragment in [("-0.1", "in [0, 5]"), ("6", "in [0, 5]"), ("fast", "a number"), ("true", "a number")]:
        hp.write_text(f"BUVDepth-v0:\n  n_timesteps: 1000\nbuv-gym:\n  velocity_lowpass: {value}\n")
        with pytest.raises(ConfigError, match=re.escape(f"velocity_lowpass must be {fragment}")):
            resolve_config("ppo", 0, None, hp, {})


def test_a_run_with_the_low_pass_trains_resumes_and_evaluates(tmp_path):
    """The model file records the filter; loaded for the benchmark it is fed through it and scores on the
    selection suite what the run recorded for its best model; resume keeps it; older models get none."""
    hp = tiny_ppo_file(tmp_path, {"velocity_lowpass": 0.2})
    run = train_tiny(hp, tmp_path / "run")
    assert yaml.safe_load((run / "config.yaml").read_text())["velocity_lowpass"] == 0.2
    policy = SB3Policy(run / "best" / "best_model.zip")
    assert velocity_lowpass(policy.model) == 0.2 and policy.input.lowpass is not None

    assert selection_objective(run, policy) == json.loads((run / "best" / "best.json").read_text())["objective"]
    assert main(["train", "--resume", str(run), "--timesteps", "2048", "--no-progress"]) == 0
    assert SB3Policy(run / "final_model.zip").input.lowpass is not None
    # a model saved before the key existed is fed no filter; the shipped PPO, trained with it, is
    assert SB3Policy(Path("training/ablations/setpoint_rate/with_rate/seed0/best_model.zip")).input.lowpass is None
    assert SB3Policy(Path("training/pretrained/ppo/seed0/best_model.zip")).input.lowpass is not None
