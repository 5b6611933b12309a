"""Training and benchmark tooling: a tiny run end to end, resume, determinism, bad input."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from buv_gym.cli import main
from buv_gym.envs.task import OBS_DIM
from training.benchmark import SB3Policy, run_benchmark

TINY = ["--algo", "ppo", "--n-envs", "4", "--eval-freq", "512", "--eval-episodes", "2",
        "--checkpoint-freq", "512", "--no-progress"]  # fmt: skip


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("runs") / "tiny"
    assert main(["train", *TINY, "--timesteps", "1024", "--seed", "3", "--out", str(run)]) == 0
    return run


def test_tiny_training_run_writes_a_rerunnable_directory(tiny_run):
    for name in ("config.yaml", "args.json", "command.txt", "git_rev.txt", "summary.json", "final_model.zip",
                 "final_model_vecnormalize.pkl", "checkpoints/latest.zip", "best/best_model.zip",
                 "best/best_model_vecnormalize.pkl"):  # fmt: skip
        assert (tiny_run / name).is_file(), name
    cfg = yaml.safe_load((tiny_run / "config.yaml").read_text())
    assert cfg["algo"] == "ppo" and cfg["seed"] == 3 and cfg["total_timesteps"] == 1024
    assert cfg["env_kwargs"]["scenario"] == "mission"
    assert "--seed 3" in (tiny_run / "command.txt").read_text()
    assert json.loads((tiny_run / "summary.json").read_text())["num_timesteps"] >= 1024
    assert not list(tiny_run.rglob("*.partial*"))  # no half-written files left
    policy = SB3Policy(tiny_run / "final_model.zip")
    assert policy.input.mean is not None and policy.input.n_stack == 1
    # an env observation (the mean's first OBS_DIM values: the policy's input appends the setpoint rate)
    action, _ = policy.predict(policy.input.mean[:OBS_DIM].astype("float32"))
    assert action.shape == (1,)


def test_resume_continues_the_run(tiny_run):
    before = json.loads((tiny_run / "checkpoints" / "latest.json").read_text())["num_timesteps"]
    assert main(["train", "--resume", str(tiny_run), "--timesteps", str(before + 1024), "--no-progress"]) == 0
    after = json.loads((tiny_run / "checkpoints" / "latest.json").read_text())["num_timesteps"]
    assert after >= before + 1024


def test_benchmark_files_and_determinism(tiny_run, tmp_path):
    kw = dict(n_seeds=1, schedules=["surface_to_2m", "4m_to_1m"], progress=False)
    rows_a, md = run_benchmark(tmp_path / "a", models={"tiny": tiny_run / "final_model.zip"}, **kw)
    rows_b, _ = run_benchmark(tmp_path / "b", models=None, **kw)
    assert {r["controller"] for r in rows_a} == {"PID", "SMC", "tiny", "Hover (trivial)"}
    assert len(rows_a) == 4 * 2 * 3 * 2  # controllers (with the trivial reference) x schedules x currents x DR
    for name in ("results.csv", "report.md", "metrics_comparison.png", "depth_surface_to_2m.png"):
        assert (tmp_path / "a" / name).is_file(), name
    assert "| IAE | m s |" in md
    # PID and SMC rows are the same in both runs: the suite is seeded
    base_a = [r for r in rows_a if r["controller"] in ("PID", "SMC", "Hover (trivial)")]
    assert base_a == rows_b
    with open(tmp_path / "b" / "results.csv") as fh:
        assert len(list(csv.DictReader(fh))) == len(rows_b)
    # every results file names its model
    from buv_gym.provenance import provenance

    record = json.loads((tmp_path / "a" / "provenance.json").read_text())
    assert record == provenance() and all(r["model_digest"] == record["model_digest"] for r in rows_a)
    assert f"model digest {record['model_digest']}" in md


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "buv_gym.cli", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["benchmark", "--model", "x=/nonexistent/model.zip"], "model file not found: /nonexistent/model.zip"),
        (["train", "--algo", "dqn", "--timesteps", "10"], "argument --algo: invalid choice: 'dqn'"),
        (["train", "--timesteps", "10", "--env-kwargs", "warp=1"], "unexpected keyword argument 'warp'"),
        (["train", "--timesteps", "10", "--env-kwargs", "current_speed=0.9"], "current_speed must be in"),
        (["train", "--resume", "/nonexistent/run"], "is not a run directory"),
        (["bench", "--repeats", "0"], "argument --repeats: must be a whole number in [1, 1000], got 0"),
        (["bench", "--vector-only", "10x"], "--vector-only takes sizes like 1024"),
        (["bench", "--vector-only", "0,64"], "--vector-only sizes must be positive"),
    ],
)
def test_bad_input_gives_one_line_error(args, message):
    out = _cli(*args)
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    assert message in out.stderr


def test_malformed_yaml_gives_one_line_error(tmp_path):
    bad = tmp_path / "bad.yml"
    bad.write_text("BUVDepth-v0:\n  n_steps: [1, 2\n")
    out = _cli("train", "--hyperparams", str(bad), "--timesteps", "10")
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "malformed YAML" in out.stderr and len(out.stderr.strip().splitlines()) == 1
    wrong = tmp_path / "wrong.yml"
    wrong.write_text("BUVDepth-v0:\n  n_envs: 2\n  learning_rate: fast\n")
    out = _cli("train", "--hyperparams", str(wrong), "--timesteps", "10", "--out", str(tmp_path / "run"))
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "learning_rate must be a number > 0 or lin_<number > 0>, got 'fast'" in out.stderr
    assert not (tmp_path / "run" / "config.yaml").exists()  # nothing half-made
    other = tmp_path / "other.yml"
    other.write_text("CartPole-v1: {}\n")
    out = _cli("train", "--hyperparams", str(other), "--timesteps", "10")
    assert out.returncode == 2 and "has no mapping for 'BUVDepth-v0'" in out.stderr


def test_cli_usage_error_exits_nonzero_without_traceback():
    out = _cli("train", "--timesteps", "many")
    assert out.returncode == 2 and "Traceback" not in out.stderr


def test_selection_evaluations_use_the_same_episodes_and_keep_the_lowest_objective(tiny_run):
    import numpy as np

    with np.load(tiny_run / "eval" / "evaluations.npz") as d:
        obj, wall, steps, res = d["objective"], d["wall_time"], d["timesteps"], d["results"]
    assert np.all(np.isfinite(obj)) and np.all(np.diff(wall) > 0) and list(steps[:2]) == [512, 1024]
    assert res.shape[1] == 12 * 2  # 4 mission kinds x 3 currents x --eval-episodes 2
    best = json.loads((tiny_run / "best" / "best.json").read_text())
    assert best["objective"] == pytest.approx(float(obj.min()))
    assert best["num_timesteps"] == int(steps[int(np.argmin(obj))])


def test_a_recurrent_policy_trains_and_plays_in_the_benchmark(tmp_path):
    pytest.importorskip("sb3_contrib")
    import numpy as np

    from buv_gym.evaluation import run_episodes
    from training.models import model_algo

    out = tmp_path / "lstm"
    assert main(["train", "--algo", "ppo_lstm", "--n-envs", "4", "--eval-freq", "512", "--eval-episodes", "1",
                 "--checkpoint-freq", "512", "--no-progress", "--timesteps", "512", "--seed", "1",
                 "--out", str(out)]) == 0  # fmt: skip
    assert model_algo(out / "best" / "best_model.zip") == "ppo_lstm"
    policy = SB3Policy(out / "best" / "best_model.zip")
    # the LSTM's state is carried from step to step and reset at an episode's start
    calls = []
    real = policy.model.predict

    def spy(obs, state=None, episode_start=None, deterministic=True):
        calls.append((state is None, bool(np.all(episode_start)) if episode_start is not None else None))
        return real(obs, state=state, episode_start=episode_start, deterministic=deterministic)

    policy.model.predict = spy
    trajs = run_episodes(policy, 2, env_kwargs={"scenario": "constant", "target_depth": 2.0, "max_episode_steps": 20},
                         seed=0)  # fmt: skip
    assert len(trajs) == 2 and calls[0] == (True, True) and all(not first for first, _ in calls[1:])


def test_same_command_trains_the_same_model(tmp_path):
    """Exact reproducibility from the saved config: two runs, identical parameters."""
    import torch

    params = []
    for name in ("a", "b"):
        out = tmp_path / name
        assert main(["train", *TINY, "--timesteps", "2048", "--seed", "5", "--out", str(out)]) == 0
        policy = SB3Policy(out / "final_model.zip")
        params.append([t.detach().clone() for t in policy.model.policy.parameters()])
    assert all(torch.equal(x, y) for x, y in zip(*params, strict=True))


def test_a_learned_policy_is_benchmarked_with_the_observation_it_was_trained_on(tiny_run, tmp_path):
    """The policy interface of the training config (here the integral band) is laid over every case's env
    kwargs; the case's physics and setpoints stay the case's."""
    import shutil

    import numpy as np

    from buv_gym.evaluation import run_episodes

    cfg = yaml.safe_load((tiny_run / "config.yaml").read_text())
    assert cfg["env_kwargs"]["integral_band"] == 0.3  # the shipped training files' band
    for where in ("best/best_model.zip", "final_model.zip"):  # config.yaml one folder up, or beside the model
        assert SB3Policy(tiny_run / where).env_overrides == {"integral_band": 0.3}
    # a 4 m step: far from the setpoint for seconds; with the band the integral stays 0 meanwhile
    case = {"scenario": "constant", "target_depth": 4.0, "max_episode_steps": 36}

    class Spy:
        env_overrides = {"integral_band": 0.3}
        seen: list = []

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            self.seen.append(np.asarray(obs)[:, -1].copy())
            return np.zeros((len(obs), 1), dtype=np.float32), None

    spy = Spy()
    run_episodes(spy, 1, env_kwargs=case, seed=0)
    assert np.all(np.concatenate(spy.seen) == 0.0)
    spy.env_overrides, spy.seen = {}, []
    run_episodes(spy, 1, env_kwargs=case, seed=0)
    assert np.concatenate(spy.seen)[-1] > 1.0  # m s: without the band it winds up
    # a model without a config beside it runs with the env's defaults; a broken config is named
    lone = tmp_path / "lone"
    lone.mkdir()
    shutil.copy(tiny_run / "final_model.zip", lone / "model.zip")
    assert SB3Policy(lone / "model.zip").env_overrides == {}
    (lone / "config.yaml").write_text("env_kwargs: {integral_band: -1}\n")
    with pytest.raises(ValueError, match=r"config\.yaml.*integral_band"):
        SB3Policy(lone / "model.zip")


def test_a_policy_may_not_change_the_case_through_its_overrides():
    from buv_gym.evaluation import policy_env_kwargs

    class P:
        env_overrides = {"integral_band": 0.5, "current_speed": 0.0}

    with pytest.raises(ValueError, match="current_speed"):
        policy_env_kwargs(P(), {"scenario": "constant"})
    P.env_overrides = {"integral_band": 0.5}
    assert policy_env_kwargs(P(), {"scenario": "constant", "integral_band": 2.0}) == {
        "scenario": "constant", "integral_band": 0.5}  # fmt: skip


def test_hyperparameter_files_in_rl_zoo3s_format_read_as_buv_gyms(tmp_path):
    """policy_kwargs as rl-zoo3's string, TD3's noise_type/noise_std and the buv-gym section resolve to the same
    configuration as buv-gym's own spelling; mistakes in them are named."""
    from training.config import ConfigError, parse_policy_kwargs, policy_kwargs_text, resolve_config

    kw = {"net_arch": {"pi": [64, 64], "qf": [400, 300]}, "activation_fn": "relu", "n_critics": 2}
    assert parse_policy_kwargs(policy_kwargs_text(kw), "x") == kw
    assert parse_policy_kwargs("{'net_arch': [8], 'activation_fn': nn.Tanh}", "x") == {
        "net_arch": [8], "activation_fn": "tanh"}  # fmt: skip
    zoo = tmp_path / "zoo.yml"
    zoo.write_text("BUVDepth-v0:\n  n_timesteps: 1000\n  n_envs: 2\n  policy: MlpPolicy\n"
                   "  policy_kwargs: dict(net_arch=[32, 32], activation_fn=nn.ReLU)\n"
                   "  noise_type: normal\n  noise_std: 0.2\n"
                   "buv-gym:\n  vec_env: dummy\n  torch_threads: 1\n")  # fmt: skip
    ours = tmp_path / "ours.yml"
    ours.write_text("BUVDepth-v0:\n  n_timesteps: 1000\n  n_envs: 2\n  vec_env: dummy\n  torch_threads: 1\n"
                    "  policy: MlpPolicy\n  policy_kwargs: {net_arch: [32, 32], activation_fn: relu}\n"
                    "  action_noise_std: 0.2\n")  # fmt: skip
    assert resolve_config("td3", 0, None, zoo, {}) == resolve_config("td3", 0, None, ours, {})
    for text, fragment in [
        ("  policy_kwargs: dict(net_arch=[32], activation_fn=os.system)\n", "is not a literal"),
        ("  policy_kwargs: dict(net_arch=[32]\n", "cannot read"),
        ("  noise_type: ornstein-uhlenbeck\n  noise_std: 0.1\n", "noise_type must be 'normal'"),
        ("  noise_type: normal\n  noise_std: 0.1\n  action_noise_std: 0.1\n", "not both"),
        ("  vec_env: native\nbuv-gym:\n  vec_env: dummy\n", "given both under BUVDepth-v0 and under buv-gym"),
        ("buv-gym:\n  warp: 1\n", "unknown key(s) 'warp'"),
    ]:
        bad = tmp_path / "bad.yml"
        bad.write_text("BUVDepth-v0:\n  n_timesteps: 1000\n" + text)
        with pytest.raises(ConfigError, match=None) as info:
            resolve_config("td3", 0, None, bad, {})
        assert fragment in str(info.value), (text, str(info.value))


@pytest.mark.parametrize(
    ("algo", "hp", "message"),
    [
        ("sac", {"policy_kwargs": {"net_arch": {"pi": [64, 0]}}},
         "f.yml: policy_kwargs.net_arch.pi[1] must be a whole number in [1, 65536], got 0"),
        ("ppo", {"policy_kwargs": {"net_arch": {"pi": [8], "qf": [8]}}},
         "unknown key(s) 'qf' in f.yml: policy_kwargs.net_arch; valid keys: pi, vf"),
        ("td3", {"tau": 0.0}, "f.yml: tau must be in (0, 1], got 0.0"),
        ("td3", {"gradient_steps": 0}, "f.yml: gradient_steps must be >= 1, or -1 (as many as env steps), got 0"),
        ("sac", {"ent_coef": "auto_x"}, "f.yml: ent_coef must be a number > 0, 'auto' or 'auto_<initial value>'"),
        ("ppo", {"clip_range": "lin_-1"}, "f.yml: clip_range must be a number > 0 or lin_<number > 0>"),
        ("ppo_lstm", {"policy": "MlpPolicy"}, "f.yml: policy must be MlpLstmPolicy, got 'MlpPolicy'"),
        ("ppo_lstm", {"policy_kwargs": {"n_lstm_layers": 9}}, "n_lstm_layers must be a whole number in [1, 8]"),
        ("ppo", {"n_steps": 2.5}, "f.yml: n_steps must be a whole number, got 2.5"),
        ("ppo", {"use_sde": "yes"}, "f.yml: use_sde must be true or false, got 'yes'"),
        ("ppo", {"gamma": "0.99"}, "f.yml: gamma must be a number, got '0.99'"),
    ],
)  # fmt: skip
def test_hyperparameter_schema_names_the_key_by_its_location(algo, hp, message):
    from training.config import ConfigError, check_hyperparams

    with pytest.raises(ConfigError) as info:
        check_hyperparams(algo, hp, "f.yml")
    assert message in str(info.value) and "\n" not in str(info.value), str(info.value)


def test_hyperparameter_schema_keeps_the_files_values_and_order():
    """Whole floats become ints, lists and head mappings of layers pass, None policy_kwargs is {}, and the
    keys come back in the file's order with nothing added (the library's defaults stay its own)."""
    from training.config import check_hyperparams

    hp = {"train_freq": 4.0, "policy_kwargs": {"net_arch": {"qf": [400, 300], "pi": [64]}}, "gamma": 1, "tau": 0.5}
    out = check_hyperparams("td3", hp, "f.yml")
    assert out == {"train_freq": 4, "policy_kwargs": {"net_arch": {"qf": [400, 300], "pi": [64]}}, "gamma": 1.0,
                   "tau": 0.5}  # fmt: skip
    assert list(out) == list(hp) and list(out["policy_kwargs"]["net_arch"]) == ["qf", "pi"]
    assert type(out["train_freq"]) is int and type(out["gamma"]) is float
    assert check_hyperparams("sac", {"policy_kwargs": None}, "f.yml") == {"policy_kwargs": {}}


def test_stored_run_configuration_names_the_missing_key(tmp_path):
    import yaml

    from training.config import ConfigError, load_run_config, resolve_config

    cfg = resolve_config("sac", 3, 1000, None, {}).to_dict()
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg))
    assert load_run_config(tmp_path).to_dict() == cfg
    for change, message in [
        ({"eval_freq": None}, "config.yaml: eval_freq must be a whole number, got None"),
        ({"hyperparams": {**cfg["hyperparams"], "gamma": 2.0}}, "config.yaml: hyperparams: gamma must be in (0, 1]"),
        ({"normalize": {"clip_obs": -1.0}}, "config.yaml: normalize.clip_obs must be in (0, 1e+06], got -1.0"),
        ({"colour": "red"}, "unknown key(s) 'colour' in"),
    ]:
        (tmp_path / "config.yaml").write_text(yaml.safe_dump({**cfg, **change}))
        with pytest.raises(ConfigError, match=None) as info:
            load_run_config(tmp_path)
        assert message in str(info.value), str(info.value)
    del cfg["torch_threads"]
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(ConfigError, match="torch_threads is missing"):
        load_run_config(tmp_path)


def test_run_keys_are_the_schemas():
    """config.RUN_KEYS (listed without pydantic for the plain install) is the schema's run-level keys and the
    policy's, and every algorithm's file model takes exactly the run keys and its own."""
    from training.config import RUN_KEYS
    from training.names import ALGOS
    from training.schema import FILES, HYPERPARAMS, RunKeys

    assert (*RunKeys.model_fields, "policy", "policy_kwargs") == RUN_KEYS
    for algo in ALGOS:
        assert set(FILES[algo].model_fields) == set(RunKeys.model_fields) | set(HYPERPARAMS[algo].model_fields)
