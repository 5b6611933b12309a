"""The RL ecosystem's clients on BUVDepth-v0: rl-baselines3-zoo on the shipped hyperparameter files, TorchRL's
GymEnv and GymWrapper (with its spec checks), a CleanRL-style PPO loop over Gymnasium's vector wrappers on both
vector envs, and subprocess workers that find the env through ``"buv_gym:BUVDepth-v0"``.

rl-zoo3 and TorchRL are in the dev extra; each test skips with the reason where its client is not installed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from buv_gym import ENV_ID

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize(("algo", "steps"), [("ppo", 256), ("sac", 300), ("td3", 300), ("ppo_lstm", 256)])
def test_rl_zoo3_trains_on_the_shipped_hyperparameter_file(tmp_path, algo, steps):
    pytest.importorskip("rl_zoo3")
    conf = ROOT / "training" / "hyperparams" / f"{algo}.yml"
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", algo, "--env", ENV_ID, "--gym-packages", "buv_gym",
           "--conf-file", str(conf), "-n", str(steps), "--eval-freq", "-1", "--log-folder", str(tmp_path),
           "--seed", "0", "--device", "cpu", "--verbose", "0"]  # fmt: skip
    # the file read whole; only the run's size made small (a few gradient steps inside the short run)
    cmd += [
        "-params",
        *(["learning_starts:100"] if algo in ("sac", "td3") else ["n_envs:2", "n_steps:64", "batch_size:64"]),
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    saved = list(tmp_path.glob(f"{algo}/{ENV_ID}_*/{ENV_ID}.zip"))
    assert len(saved) == 1
    # rl-zoo3 kept the file's env kwargs (the training distribution) and its policy network
    args = (saved[0].parent / ENV_ID / "config.yml").read_text()
    assert "mission" in args and "integral_band" in args


def test_torchrl_gymenv_rollout_passes_its_spec_checks():
    pytest.importorskip("torchrl")
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(ENV_ID)  # TorchRL passes frameskip=1 first and drops it on Python's TypeError wording
    check_env_specs(env)
    td = env.rollout(40)
    assert td["next", "observation"].shape == (40, 10)
    assert td.batch_size == (40,)


@pytest.mark.parametrize("mode", ["same_step", "disabled"])
def test_torchrl_wraps_the_native_vector_env(mode):
    pytest.importorskip("torchrl")
    from torchrl.envs import GymWrapper
    from torchrl.envs.utils import check_env_specs

    venv = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", autoreset_mode=mode,
                        max_episode_steps=15, info_strings=False)  # fmt: skip
    env = GymWrapper(venv)
    check_env_specs(env)
    td = env.rollout(40, break_when_any_done=False)
    assert td.batch_size == (3, 40)
    assert int(td["next", "done"].sum()) == 3 * (40 // 15)  # each sub-env truncated twice, and went on


def _cleanrl_ppo(envs, iterations=3, n_steps=32, seed=0):
    """A CleanRL-style PPO loop (SAME_STEP vector env, RecordEpisodeStatistics): returns the episode returns it
    logged, the returns summed from its own rewards, and the rollout batch's dones."""
    import torch
    from torch import nn

    torch.manual_seed(seed)
    envs = gym.wrappers.vector.RecordEpisodeStatistics(envs)
    n = envs.num_envs
    obs_dim, act_dim = envs.single_observation_space.shape[0], envs.single_action_space.shape[0]
    actor = nn.Sequential(nn.Linear(obs_dim, 32), nn.Tanh(), nn.Linear(32, act_dim))
    critic = nn.Sequential(nn.Linear(obs_dim, 32), nn.Tanh(), nn.Linear(32, 1))
    log_std = nn.Parameter(torch.zeros(act_dim))
    opt = torch.optim.Adam([*actor.parameters(), *critic.parameters(), log_std], lr=3e-4)
    obs, _ = envs.reset(seed=seed)
    logged, summed, running = [], [], np.zeros(n)
    for _ in range(iterations):
        batch_obs, batch_act, batch_logp, batch_rew, batch_done, batch_val = [], [], [], [], [], []
        for _ in range(n_steps):
            o = torch.as_tensor(obs, dtype=torch.float32)
            with torch.no_grad():
                dist = torch.distributions.Normal(actor(o), log_std.exp())
                act = dist.sample()
                batch_logp.append(dist.log_prob(act).sum(-1))
                batch_val.append(critic(o).squeeze(-1))
            obs, reward, term, trunc, infos = envs.step(act.clamp(-1, 1).numpy())
            running += reward
            done = term | trunc
            if "episode" in infos:  # CleanRL's logging
                for i in np.flatnonzero(infos["_episode"]):
                    logged.append(float(infos["episode"]["r"][i]))
            for i in np.flatnonzero(done):
                summed.append(running[i])
                running[i] = 0.0
            batch_obs.append(o)
            batch_act.append(act)
            batch_rew.append(torch.as_tensor(reward, dtype=torch.float32))
            batch_done.append(torch.as_tensor(done, dtype=torch.float32))
        # GAE over the batch (no reset steps inside: SAME_STEP hands the new episode's first observation)
        with torch.no_grad():
            next_val = critic(torch.as_tensor(obs, dtype=torch.float32)).squeeze(-1)
            adv, last = torch.zeros(n_steps, n), torch.zeros(n)
            for t in reversed(range(n_steps)):
                nv = next_val if t == n_steps - 1 else batch_val[t + 1]
                delta = batch_rew[t] + 0.99 * nv * (1 - batch_done[t]) - batch_val[t]
                last = delta + 0.99 * 0.95 * (1 - batch_done[t]) * last
                adv[t] = last
            ret = adv + torch.stack(batch_val)
        o, a, lp = torch.stack(batch_obs), torch.stack(batch_act), torch.stack(batch_logp)
        dist = torch.distributions.Normal(actor(o), log_std.exp())
        ratio = (dist.log_prob(a).sum(-1) - lp).exp()
        loss = -torch.min(ratio * adv, ratio.clamp(0.8, 1.2) * adv).mean() + ((critic(o).squeeze(-1) - ret) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    envs.close()
    return logged, summed


def test_a_cleanrl_style_ppo_loop_logs_every_episode_on_both_vector_envs():
    pytest.importorskip("torch")
    from gymnasium.vector import AutoresetMode, SyncVectorEnv

    kwargs = {"max_episode_steps": 20}
    native = gym.make_vec(ENV_ID, num_envs=4, vectorization_mode="vector_entry_point",
                          autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)  # fmt: skip
    sync = SyncVectorEnv([lambda: gym.make(ENV_ID, **kwargs) for _ in range(4)], autoreset_mode=AutoresetMode.SAME_STEP)
    logs = [_cleanrl_ppo(env) for env in (native, sync)]
    for logged, summed in logs:
        assert len(logged) == len(summed) == 4 * (3 * 32 // 20)  # every ended episode logged
        np.testing.assert_allclose(logged, summed, rtol=1e-5)
    assert logs[0][0] == logs[1][0]  # the native and the sync env: the same loop, the same episodes


@pytest.mark.parametrize("start_method", ["spawn", "forkserver"])
def test_subprocess_workers_find_the_env_through_its_module(start_method):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("buv_gym:BUVDepth-v0", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv,
                        vec_env_kwargs={"start_method": start_method})  # fmt: skip
    try:
        obs = venv.reset()
        assert obs.shape == (2, 10)
        obs, _, _, _ = venv.step(np.zeros((2, 1), dtype=np.float32))
        assert np.all(np.isfinite(obs))
    finally:
        venv.close()


def test_async_vector_env_with_spawn_finds_the_env_through_its_module():
    venv = gym.make_vec(
        "buv_gym:BUVDepth-v0", num_envs=2, vectorization_mode="async", vector_kwargs={"context": "spawn"}
    )
    try:
        obs, _ = venv.reset(seed=0)
        single = gym.make(ENV_ID)
        np.testing.assert_array_equal(obs[1], single.reset(seed=1)[0])
    finally:
        venv.close()
