"""The setpoint-rate input (``setpoint_rate``): the setpoint's part of the error difference PID and SMC are
built from, given to a learned policy; what a saved policy is fed equals what it was trained on."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from policy_runs import assert_run_key_stored, selection_objective, tiny_ppo_file, train_tiny
from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

from buv_gym.cli import main
from buv_gym.dynamics.simulator import CONTROL_DT
from buv_gym.envs.layout import OBS_NAMES
from buv_gym.envs.task import OBS_DIM
from training.benchmark import SB3Policy
from training.config import ConfigError, resolve_config
from training.models import SETPOINT_RATE_BOUND, PolicyInput, SetpointRate, setpoint_rate
from training.train import setpoint_rate_env
from training.vec_env import NativeVecEnv

SP = OBS_NAMES.index("setpoint")


def test_the_rate_is_the_setpoint_difference_over_a_period_clipped_and_zero_at_a_start():
    rate = SetpointRate()
    obs = np.zeros((3, OBS_DIM), dtype=np.float32)
    obs[:, SP] = [1.0, 2.0, 3.0]
    assert rate(obs)[:, -1].tolist() == [0.0, 0.0, 0.0]  # no setpoint before the first
    later = obs.copy()
    later[:, SP] = [1.01, 1.0, 3.5]  # a ramp's step, a step down, a step up
    out = rate(later, np.array([False, False, True]))
    assert out.shape == (3, OBS_DIM + 1) and np.array_equal(out[:, :OBS_DIM], later)
    assert out[0, -1] == pytest.approx(np.float32(0.01 / CONTROL_DT), rel=1e-4)  # 0.18 m/s
    assert out[1, -1] == -SETPOINT_RATE_BOUND and out[2, -1] == 0.0  # clipped; a new episode starts at 0
    again = later.copy()
    again[2, SP] = 3.6
    assert rate.terminal(again[2], 2)[-1] == pytest.approx(min(0.1 / CONTROL_DT, SETPOINT_RATE_BOUND))
    rate.reset()
    assert rate(obs[0])[-1] == 0.0 and rate(obs[0]).shape == (OBS_DIM + 1,)


@pytest.mark.parametrize("n_stack", [1, 3])
def test_policy_input_feeds_what_the_training_envs_gave_through_resets(n_stack):
    """Missions with ramps and smooth trajectories, short episodes: PolicyInput, given the raw observations
    and episode starts, rebuilds the wrapper -> VecNormalize (-> VecFrameStack) observations exactly; the
    terminal observations carry their rate against the setpoint before them."""
    base = NativeVecEnv(3, seed=2, max_episode_steps=40, scenario="mission",
                        mission={"kinds": {"ramps": 0.5, "smooth": 0.5}})  # fmt: skip
    wrapped = setpoint_rate_env(base)
    norm = VecNormalize(wrapped)
    venv = VecFrameStack(norm, n_stack) if n_stack > 1 else norm
    rng = np.random.default_rng(0)
    venv.reset()
    for _ in range(5):
        venv.step(rng.uniform(-1, 1, (3, 1)).astype(np.float32))
    norm.training = False
    feed = PolicyInput(norm, n_stack, rate=True)
    seen = venv.reset()
    starts = np.ones(3, dtype=bool)
    moving, ends = 0, 0
    for _ in range(100):
        raw = norm.get_original_obs()
        moving += int(np.count_nonzero(np.abs(raw[:, -1]) > 1e-3))
        np.testing.assert_array_equal(feed(raw[:, :OBS_DIM], starts), seen)
        seen, _, dones, infos = venv.step(rng.uniform(-1, 1, (3, 1)).astype(np.float32))
        for i in np.flatnonzero(dones):
            assert infos[i]["terminal_observation"].shape == seen.shape[1:]
        starts = dones
        ends += int(dones.sum())
    assert ends >= 6 and moving > 50  # the setpoints moved: the rate is not all zeros
    venv.close()


def test_a_ramp_shows_its_rate():
    # 1 m to 3 m over 20 s: 0.1 m/s from t = 2 s to 22 s
    ramp = [(0.0, 1.0), (2.0, 1.0), (22.0, 3.0)]
    base = NativeVecEnv(1, seed=0, scenario="constant", setpoints=ramp, setpoint_interpolation="linear")
    venv = setpoint_rate_env(base)
    obs = venv.reset()
    rates = []
    for _ in range(int(25.0 / CONTROL_DT)):
        obs, *_ = venv.step(np.zeros((1, 1), dtype=np.float32))
        rates.append(float(obs[0, -1]))
    moving = [r for r in rates if abs(r) > 1e-4]
    assert len(moving) == pytest.approx(20.0 / CONTROL_DT, abs=2)
    assert np.allclose(moving, 0.1, atol=1e-4)  # the ramp's rate while it runs, 0 before


def test_setpoint_rate_is_read_checked_and_stored(tmp_path):
    text = "BUVDepth-v0:\n  n_timesteps: 1000\n  n_envs: 2\nbuv-gym:\n  setpoint_rate: true\n"
    hp = assert_run_key_stored(tmp_path, text, "setpoint_rate", True, False)
    hp.write_text("BUVDepth-v0:\n  n_timesteps: 1000\n  setpoint_rate: 2\n")
    with pytest.raises(ConfigError, match="setpoint_rate"):
        resolve_config("ppo", 0, None, hp, {})


def test_a_run_with_the_rate_trains_resumes_and_evaluates(tmp_path):
    """The model sees 11 values and says so in its file; loaded for the benchmark it scores on the
    selection suite what the run recorded for its best model; resume keeps the input."""
    hp = tiny_ppo_file(tmp_path, {"setpoint_rate": True})
    run = train_tiny(hp, tmp_path / "run")
    assert yaml.safe_load((run / "config.yaml").read_text())["setpoint_rate"] is True
    policy = SB3Policy(run / "best" / "best_model.zip")
    assert policy.model.observation_space.shape == (OBS_DIM + 1,) and setpoint_rate(policy.model)
    assert policy.input.rate is not None

    assert selection_objective(run, policy) == json.loads((run / "best" / "best.json").read_text())["objective"]
    assert main(["train", "--resume", str(run), "--timesteps", "2048", "--no-progress"]) == 0
    assert SB3Policy(run / "final_model.zip").input.rate is not None
    # a model without the input is fed none (a model saved before the input existed: the PPO shipped
    # before it, kept as the ablation's other arm); the shipped PPO, trained with it, is fed it
    assert SB3Policy(Path("training/ablations/setpoint_rate/without_rate/seed0/best_model.zip")).input.rate is None
    assert SB3Policy(Path("training/pretrained/ppo/seed0/best_model.zip")).input.rate is not None
