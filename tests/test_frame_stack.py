"""Stacked observations (``frame_stack``): what a saved policy is fed equals what it was trained on."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from policy_runs import assert_run_key_stored, selection_objective, tiny_ppo_file, train_tiny
from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

from buv_gym.cli import main
from buv_gym.envs.task import OBS_DIM
from training.benchmark import SB3Policy
from training.config import ConfigError, resolve_config
from training.models import PolicyInput, input_dim
from training.vec_env import NativeVecEnv


@pytest.mark.parametrize("n_stack", [1, 2, 4])
def test_policy_input_feeds_what_vecframestack_on_vecnormalize_gave_in_training(n_stack):
    """Short episodes end at different steps (terminations and the time limit): PolicyInput, given the raw
    observations and the episode starts SB3 hands ``predict``, rebuilds the training envs' stacked and
    normalised observations exactly, through every reset."""
    norm = VecNormalize(NativeVecEnv(3, seed=5, max_episode_steps=7, scenario="random_steps", init_noise=0.05))
    venv = VecFrameStack(norm, n_stack) if n_stack > 1 else norm
    rng = np.random.default_rng(0)
    seen = venv.reset()
    for _ in range(5):  # let the statistics move first
        seen, *_ = venv.step(rng.uniform(-1, 1, (3, 1)).astype(np.float32))
    norm.training = False  # frozen from here, as for a saved policy
    feed = PolicyInput(norm, n_stack)
    # the first call of an evaluation starts every episode: rebuild from a fresh reset
    seen = venv.reset()
    starts = np.ones(3, dtype=bool)
    ends = 0
    for _ in range(30):
        got = feed(norm.get_original_obs(), starts)
        np.testing.assert_array_equal(got, seen)
        seen, _, dones, _ = venv.step(rng.uniform(-1, 1, (3, 1)).astype(np.float32))
        starts = dones
        ends += int(dones.sum())
    assert ends >= 6
    venv.close()


def test_policy_input_single_observation_and_reset():
    feed = PolicyInput(None, 3)
    a, b = np.arange(OBS_DIM, dtype=np.float32), np.ones(OBS_DIM, dtype=np.float32)
    np.testing.assert_array_equal(feed(a), np.concatenate([np.zeros(2 * OBS_DIM), a]))
    np.testing.assert_array_equal(feed(b), np.concatenate([np.zeros(OBS_DIM), a, b]))
    feed.reset()
    np.testing.assert_array_equal(feed(b), np.concatenate([np.zeros(2 * OBS_DIM), b]))


def test_frame_stack_is_read_checked_and_stored(tmp_path):
    text = "BUVDepth-v0:\n  n_timesteps: 1000\n  n_envs: 2\n  frame_stack: 3\n"
    hp = assert_run_key_stored(tmp_path, text, "frame_stack", 3, 1)
    for value, fragment in [("0", "frame_stack must be a whole number in [1, 16]"), ("2.5", "frame_stack"),
                            ("17", "frame_stack must be a whole number in [1, 16]")]:  # fmt: skip
        hp.write_text(f"BUVDepth-v0:\n  n_timesteps: 1000\n  frame_stack: {value}\n")
        with pytest.raises(ConfigError) as info:
            resolve_config("ppo", 0, None, hp, {})
        assert fragment in str(info.value)


def test_a_stacked_run_trains_resumes_and_evaluates(tmp_path):
    """A run with frame_stack 2 on the shipped PPO file: the model sees 2 x its observation (the env's 10
    values and the setpoint rate the file asks for); its best model, loaded for the benchmark, scores on
    the selection suite what the run recorded for it; resume keeps the stack."""
    hp = tiny_ppo_file(tmp_path, frame_stack=2)
    data = yaml.safe_load(hp.read_text())
    run = train_tiny(hp, tmp_path / "run")
    assert yaml.safe_load((run / "config.yaml").read_text())["frame_stack"] == 2
    policy = SB3Policy(run / "best" / "best_model.zip")
    rate = bool(data["buv-gym"].get("setpoint_rate", False))
    assert policy.model.observation_space.shape == (2 * input_dim(rate),) and policy.input.n_stack == 2

    assert selection_objective(run, policy) == json.loads((run / "best" / "best.json").read_text())["objective"]
    assert main(["train", "--resume", str(run), "--timesteps", "2048", "--no-progress"]) == 0
    assert SB3Policy(run / "final_model.zip").input.n_stack == 2
