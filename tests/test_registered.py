"""The registered ids and their tasks: BUVDepth-v0 is the training task, BUVDepthPaper-v0 the paper's test,
and the shipped hyperparameter files train on exactly the task the id registers."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import buv_gym
from buv_gym.envs.config import REWARD_ARGS, TASKS, TaskConfig

ROOT = Path(__file__).resolve().parent.parent


def _rollout(env: gym.Env, seed: int, steps: int = 200) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, *_ = env.step(np.array([0.3], dtype=np.float32))
        out.append(obs)
    return np.asarray(out)


def test_the_default_id_is_the_training_task_and_its_seeds_differ():
    env = gym.make("BUVDepth-v0")
    cfg = env.unwrapped.config
    assert cfg == TaskConfig.from_kwargs(task="train")
    assert cfg.scenario == "mission" and cfg.current_speed is None and cfg.integral_band == 0.3
    a, b = _rollout(env, 0), _rollout(env, 1)
    assert not np.array_equal(a, b)
    np.testing.assert_array_equal(a, _rollout(env, 0))  # and a seed is still a seed


def test_the_paper_id_is_the_papers_test_and_every_seed_gives_the_same_episode():
    env = gym.make("BUVDepthPaper-v0")
    assert env.unwrapped.config == TaskConfig.from_kwargs(scenario="paper", preset="paper")
    np.testing.assert_array_equal(_rollout(env, 0), _rollout(env, 7))


def test_explicit_arguments_override_the_task_one_by_one_and_none_keeps_the_class_defaults():
    cfg = gym.make("BUVDepth-v0", current_speed=0.5, w_smooth=0.0).unwrapped.config
    train = TaskConfig.from_kwargs(task="train")
    assert cfg.current_speed == 0.5 and cfg.w_smooth == 0.0
    assert cfg.mission == train.mission and cfg.integral_band == train.integral_band
    assert gym.make("BUVDepth-v0", task=None).unwrapped.config == TaskConfig()
    # the paper task's preset yields to an explicit one
    assert gym.make("BUVDepthPaper-v0", preset="full").unwrapped.config.fin_dynamics is True


def test_the_vector_entry_point_gets_the_same_task():
    venv = gym.make_vec("BUVDepth-v0", num_envs=2, vectorization_mode="vector_entry_point")
    assert venv.unwrapped.task.cfg == TaskConfig.from_kwargs(task="train")
    venv.close()


@pytest.mark.parametrize("bad", ["training", 3, ""])
def test_an_unknown_task_is_refused_with_the_names(bad):
    with pytest.raises(ValueError, match=r"unknown task .*choose one of train, paper"):
        gym.make("BUVDepth-v0", task=bad)


def test_a_task_is_not_changed_by_what_is_built_from_it():
    import copy

    from buv_gym.evaluation.suites import selection_suite

    before = copy.deepcopy(TASKS)
    env = gym.make("BUVDepth-v0")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    # the selection suite's cases hold the task's kwargs: changing every mutable value a case hands out
    # must not reach the registry
    for case in selection_suite().scenarios:
        for held in (case.env_extra, case.env_kwargs()):
            for value in held.values():
                if isinstance(value, dict):
                    value.clear()
                elif isinstance(value, list):
                    value.append(0.0)
            if isinstance(held, dict):
                held.clear()
    assert before == TASKS


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3", "ppo_lstm"])
def test_the_shipped_hyperparameter_files_train_on_the_registered_task(algo):
    yaml = pytest.importorskip("yaml")
    doc = yaml.safe_load((ROOT / "training" / "hyperparams" / f"{algo}.yml").read_text())
    env_kwargs = doc[buv_gym.ENV_ID]["env_kwargs"]
    # the task's physics, distribution and observation, whatever the recipe's reward weights (REWARD_ARGS)
    recipe = {k: v for k, v in env_kwargs.items() if k in REWARD_ARGS}
    assert TaskConfig.from_kwargs(**env_kwargs) == TaskConfig.from_kwargs(task="train", **recipe)
    assert TaskConfig.from_kwargs(**env_kwargs) != TaskConfig.from_kwargs(task="train", **recipe, depth_noise_std=0.0)
    # and they name every argument the task sets, so that a run does not depend on the registry
    assert set(env_kwargs) == set(TASKS["train"])
