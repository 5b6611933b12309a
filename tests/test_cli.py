"""The command line: help, one-line errors for every user mistake, nothing left behind, the plain install."""

from __future__ import annotations

import argparse
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

from buv_gym.cli import COMMANDS, build_parser, main


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """``buv-gym ARGV`` in this process: (exit status, stdout, stderr)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        code = int(exc.code or 0)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def assert_one_line_error(code: int, err: str, *fragments: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    for f in fragments:
        assert f in lines[0], (f, lines[0])


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


# -- help -----------------------------------------------------------------------------------
def test_top_level_help_lists_every_command_with_a_plain_sentence(capsys):
    code, out, _ = run(["--help"], capsys)
    assert code == 0
    flat = " ".join(out.split())
    for name, sentence in COMMANDS:
        assert name in out
        assert " ".join(sentence.split()) in flat
        assert sentence.endswith(".") and sentence[0].isupper()
    for markup in ("``", ":func:", ":class:", "`"):
        assert markup not in out


def test_every_option_has_help_with_its_default():
    for name, sub in _subparsers(build_parser()).items():
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            opt = action.option_strings[0]
            assert action.help, f"{name} {opt} has no help"
            assert "default" in action.help, f"{name} {opt}: help does not give the default: {action.help!r}"


def test_schedules_help_lists_the_valid_names():
    from training.benchmark import SCHEDULES

    sub = _subparsers(build_parser())["benchmark"]
    text = next(a.help for a in sub._actions if "--schedules" in a.option_strings)
    for name in SCHEDULES:
        assert name in text


def test_train_offers_only_algorithms_with_a_hyperparameter_file():
    from training.config import HYPERPARAMS_DIR
    from training.names import ALGOS

    sub = _subparsers(build_parser())["train"]
    algo = next(a for a in sub._actions if "--algo" in a.option_strings)
    assert tuple(algo.choices) == ALGOS
    for name in ALGOS:
        assert (HYPERPARAMS_DIR / f"{name}.yml").is_file()


# -- numbers out of range: argparse, one line, the option named --------------------------------
@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["train", "--n-envs", "0"], "argument --n-envs: must be a whole number in [1, 65536], got 0"),
        (["train", "--eval-episodes", "0"], "argument --eval-episodes"),
        (["train", "--eval-freq", "-1"], "argument --eval-freq"),
        (["train", "--checkpoint-freq", "0"], "argument --checkpoint-freq"),
        (["train", "--timesteps", "1e30"], "argument --timesteps"),
        (["train", "--timesteps", "many"], "argument --timesteps: must be a whole number, got 'many'"),
        (["train", "--seed", "-1"], "argument --seed: must be a whole number in [0,"),
        (["train", "--seed", "1.5"], "argument --seed"),
        (["reproduce", "--seed", "-1"], "argument --seed: must be a whole number in [0, 4294967295], got -1"),
        (["benchmark", "--seeds", "0"], "argument --seeds"),
        (["benchmark", "--torch-threads", "0"], "argument --torch-threads: must be a whole number in [1, 256], got 0"),
        (["bench", "--repeats", "0"], "argument --repeats"),
        (["train", "--algo", "a2c"], "argument --algo: invalid choice: 'a2c'"),
        (["train", "--vec-env", "threads"], "argument --vec-env: invalid choice"),
        (["nonsense"], "invalid choice: 'nonsense'"),
        (["train", "--checkpoint-freq=--"], "argument --checkpoint-freq: expected one value"),
        (["reproduce", "--out=--"], "argument --out: expected one value"),
        ([], "the following arguments are required: COMMAND"),
    ],
)
def test_out_of_range_numbers_give_one_line_naming_the_option(argv, fragment, capsys):
    code, _, err = run(argv, capsys)
    assert_one_line_error(code, err, fragment)


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--schedules"], "--schedules needs at least one name"),
        (["--schedules", "surface_to_9m"], "unknown schedule(s) surface_to_9m; choose from surface_to_1m"),
        (["--no-baselines", "--no-pretrained"], "nothing to evaluate"),
        (["--model", "=x.zip"], "--model takes NAME=PATH"),
        (["--model", "a=x.zip", "a=x.zip"], "--model a: x.zip given twice"),
        (["--model", "a=nothing*here.zip"], "no file matches"),
        (["--suite", "test", "--schedules", "surface_to_1m"], "--schedules selects schedules of the train suite"),
    ],
)
def test_benchmark_selection_mistakes(argv, fragment, tmp_path, capsys):
    out = tmp_path / "b"
    code, _, err = run(["benchmark", "--out", str(out), "--no-pretrained", *argv], capsys)
    assert_one_line_error(code, err, fragment)
    assert not out.exists()


def test_bench_vector_only_size_that_cannot_be_allocated(capsys):
    code, _, err = run(["bench", "--vector-only", "100000000"], capsys)
    assert_one_line_error(code, err, "--vector-only 100000000", "num_envs = 100000000 needs about")


# -- output folders ---------------------------------------------------------------------------
@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    f = tmp_path / "a_file"
    f.write_text("not a folder\n")
    return f


@pytest.mark.parametrize("command", ["train", "benchmark", "reproduce"])
def test_out_that_is_a_file_below_a_file_or_unwritable(command, a_file, capsys):
    extra = ["--timesteps", "10"] if command == "train" else []
    for out, fragment in (
        (a_file, "is a file, not a folder"),
        (a_file / "below", "is a file"),
        (Path("/proc/buv-gym-test/out"), "cannot be written"),
    ):
        code, _, err = run([command, "--out", str(out), *extra], capsys)
        assert_one_line_error(code, err, f"--out {out}", fragment)
    assert a_file.read_text() == "not a folder\n"
    assert not Path("/proc/buv-gym-test").exists()


def test_bench_json_into_a_missing_folder(tmp_path, capsys):
    code, _, err = run(["bench", "--json", str(tmp_path / "no" / "such" / "bench.json")], capsys)
    assert_one_line_error(code, err, "--json", "does not exist")


# -- hyperparameter files -----------------------------------------------------------------------
HYPERPARAMS = {
    "binary": (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe", "is not a text (UTF-8) YAML file"),
    "malformed": (b"BUVDepth-v0:\n  n_steps: [1, 2\n", "malformed YAML"),
    "empty": (b"", "has no mapping for 'BUVDepth-v0'"),
    "other env": (b"CartPole-v1: {}\n", "has no mapping for 'BUVDepth-v0'"),
    "unknown top key": (b"BUVDepth-v0:\n  n_step: 64\n", "unknown key(s) 'n_step'"),
    "unknown normalize key": (b"BUVDepth-v0:\n  normalize: {foo: 1}\n", "unknown key(s) 'foo'"),
    "unknown policy key": (b"BUVDepth-v0:\n  policy_kwargs: {netarch: [64]}\n", "unknown key(s) 'netarch'"),
    "unknown env kwarg": (b"BUVDepth-v0:\n  env_kwargs: {warp: 1}\n", "unexpected keyword argument 'warp'"),
    "unknown vehicle field": (b"BUVDepth-v0:\n  env_kwargs: {vehicle: {wings: 2}}\n", "'wings'"),
    "bad vehicle value": (b"BUVDepth-v0:\n  env_kwargs: {vehicle: {mass: fat}}\n", "vehicle.mass must be a number"),
    "torch_threads 0": (b"BUVDepth-v0:\n  torch_threads: 0\n", "torch_threads must be a whole number in [1, 256]"),
    "learning_rate fast": (b"BUVDepth-v0:\n  learning_rate: fast\n", "learning_rate must be a number > 0"),
    "gamma above 1": (b"BUVDepth-v0:\n  gamma: 1.5\n", "gamma must be in (0, 1]"),
    "n_steps not whole": (b"BUVDepth-v0:\n  n_steps: 64.5\n", "n_steps must be a whole number"),
    "net_arch not a list": (b"BUVDepth-v0:\n  policy_kwargs: {net_arch: big}\n", "net_arch must be a non-empty list"),
    "activation": (b"BUVDepth-v0:\n  policy_kwargs: {activation_fn: sigmoid}\n", "activation_fn must be one of"),
    "policy": (b"BUVDepth-v0:\n  policy: CnnPolicy\n", "policy must be MlpPolicy"),
    "normalize kind": (b"BUVDepth-v0:\n  normalize: yes please\n", "normalize must be a mapping"),
    "sb3's own check": (b"BUVDepth-v0:\n  n_envs: 1\n  n_steps: 1\n", "bad hyperparameter for ppo"),
    "key given twice": (
        b"BUVDepth-v0:\n  env_kwargs:\n    w_smooth: 0.1\n    w_smooth: 0.3\n",
        "(line 4): the key 'w_smooth' is given twice (first on line 3)",
    ),
    "frame_stack 0": (b"BUVDepth-v0:\n  frame_stack: 0\n", "frame_stack must be a whole number in [1, 16]"),
}


@pytest.mark.parametrize("case", list(HYPERPARAMS))
def test_bad_hyperparameter_file_gives_one_line_and_makes_nothing(case, tmp_path, capsys):
    content, fragment = HYPERPARAMS[case]
    f = tmp_path / "hp.yml"
    f.write_bytes(content)
    out = tmp_path / "run"
    code, _, err = run(["train", "--hyperparams", str(f), "--timesteps", "10", "--out", str(out)], capsys)
    assert_one_line_error(code, err, fragment)
    assert not out.exists()


def test_a_merged_key_may_be_overridden_but_not_given_twice(tmp_path):
    from training.config import ConfigError, read_yaml

    f = tmp_path / "a.yml"
    f.write_text("base: &b {x: 1, y: 2}\nrun:\n  <<: *b\n  x: 3\n")
    assert read_yaml(f, "file") == {"base": {"x": 1, "y": 2}, "run": {"x": 3, "y": 2}}
    f.write_text("a: 1\nb: {c: 1, c: 2}\n")
    with pytest.raises(ConfigError, match=r"\(line 2\): the key 'c' is given twice \(first on line 2\)"):
        read_yaml(f, "file")


def test_yaml_exponents_without_a_dot_are_numbers():
    from training.config import parse_env_kwargs

    assert parse_env_kwargs(["depth_noise_std=1e-3", "w_smooth=2E-1"]) == {"depth_noise_std": 1e-3, "w_smooth": 0.2}


@pytest.mark.parametrize(
    ("kwarg", "fragment"),
    [
        ("current_speed=0.9", "current_speed must be in [0, 0.5]"),
        ("warp=1", "unexpected keyword argument 'warp'"),
        ("dt=fast", "dt must be a number"),
        ("n_substeps=1000000000", "n_substeps must be an integer in [1, 1000]"),
        ("nokey", "--env-kwargs takes key=value"),
    ],
)
def test_bad_env_kwargs_give_one_line(kwarg, fragment, tmp_path, capsys):
    out = tmp_path / "run"
    code, _, err = run(["train", "--timesteps", "10", "--out", str(out), "--env-kwargs", kwarg], capsys)
    assert_one_line_error(code, err, fragment)
    assert not out.exists()


# -- the plain install ---------------------------------------------------------------------------
BLOCKER = textwrap.dedent(
    """
    import importlib.abc, sys
    BLOCKED = {"yaml", "torch", "stable_baselines3", "tqdm", "rich", "tensorboard", "optuna"}

    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None

    sys.meta_path.insert(0, Block())
    from buv_gym.cli import main
    sys.exit(main(sys.argv[1:]))
    """
)


def plain(*argv: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """``buv-gym ARGV`` in a process where the train extra's packages cannot be imported."""
    return subprocess.run([sys.executable, "-c", BLOCKER, *argv], capture_output=True, text=True, timeout=300, cwd=cwd)


def test_plain_install_help_reproduce_and_bench_work(tmp_path):
    assert plain("--help").returncode == 0
    out = plain("reproduce", "--out", str(tmp_path / "paper"))
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "paper" / "metrics.md").is_file()
    out = plain("bench", "--vector-only", "8", "--repeats", "1")
    assert out.returncode == 0, out.stderr
    assert "| 8 |" in out.stdout


@pytest.mark.parametrize("command", ["train", "benchmark"])
def test_plain_install_train_and_benchmark_name_the_extra(command, tmp_path):
    out = plain(command, "--out", str(tmp_path / "x"))
    assert_one_line_error(out.returncode, out.stderr, "needs the train extra", 'pip install -e ".[train]"')
    assert not (tmp_path / "x").exists()


# -- corrupt model files for benchmark --model -------------------------------------------------
@pytest.fixture(scope="module")
def model_zip(tmp_path_factory) -> Path:
    """A valid (untrained) PPO model of BUVDepth-v0 and its VecNormalize statistics."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from training.vec_env import NativeVecEnv

    d = tmp_path_factory.mktemp("model")
    venv = VecNormalize(NativeVecEnv(2, seed=0))
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=16, device="cpu", seed=0)
    model.save(d / "good.zip")
    venv.save(d / "good_vecnormalize.pkl")
    return d / "good.zip"


def _corrupt_models(good: Path, d: Path) -> dict[str, tuple[Path, str]]:
    raw = good.read_bytes()
    cases = {}
    (d / "truncated.zip").write_bytes(raw[: len(raw) // 2])
    cases["truncated"] = (d / "truncated.zip", "stable-baselines3 model file")
    (d / "empty.zip").write_bytes(b"")
    cases["empty"] = (d / "empty.zip", "is not a stable-baselines3 model file")
    (d / "random.zip").write_bytes(bytes(range(256)) * 20)
    cases["random"] = (d / "random.zip", "is not a stable-baselines3 model file")
    with zipfile.ZipFile(good) as z, zipfile.ZipFile(d / "noweights.zip", "w") as w:
        w.writestr("data", z.read("data"))
    cases["data but no weights"] = (d / "noweights.zip", "no policy.pth inside")
    with zipfile.ZipFile(good) as z, zipfile.ZipFile(d / "badweights.zip", "w") as w:
        w.writestr("data", z.read("data"))
        w.writestr("policy.pth", b"not torch weights")
    cases["garbage weights"] = (d / "badweights.zip", "cannot load the PPO model")
    cases["missing"] = (d / "missing.zip", "model file not found")
    d.joinpath("folder.zip").mkdir()
    cases["a folder"] = (d / "folder.zip", "is not a file")
    return cases


def test_benchmark_refuses_corrupt_models_before_any_work(model_zip, tmp_path, capsys):
    for case, (path, fragment) in _corrupt_models(model_zip, tmp_path).items():
        out = tmp_path / f"out_{case.replace(' ', '_')}"
        code, _, err = run(["benchmark", "--model", f"m={path}", "--out", str(out), "--no-progress"], capsys)
        assert_one_line_error(code, err, fragment)
        assert not out.exists(), case


def test_benchmark_refuses_a_corrupt_vecnormalize_file(model_zip, tmp_path, capsys):
    import shutil

    shutil.copy(model_zip, tmp_path / "m.zip")
    for content in (b"", b"\x80\x04garbage", (model_zip.parent / "good_vecnormalize.pkl").read_bytes()[:40]):
        (tmp_path / "m_vecnormalize.pkl").write_bytes(content)
        out = tmp_path / "out"
        code, _, err = run(["benchmark", "--model", str(tmp_path / "m.zip"), "--out", str(out)], capsys)
        assert_one_line_error(code, err, "m_vecnormalize.pkl is not a VecNormalize file")
        assert not out.exists()


def test_benchmark_refuses_nan_weights_and_nan_statistics(model_zip, tmp_path, capsys):
    import torch

    from training.models import load_model

    model = load_model(model_zip)
    with torch.no_grad():
        next(iter(model.policy.parameters())).fill_(float("nan"))
    model.save(tmp_path / "nan.zip")
    code, _, err = run(["benchmark", "--model", str(tmp_path / "nan.zip"), "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(code, err, "weights hold NaN or inf")
    from stable_baselines3.common.vec_env import VecNormalize

    from training.vec_env import NativeVecEnv

    vn = VecNormalize(NativeVecEnv(2, seed=0))
    vn.obs_rms.var[3] = -1.0
    model_copy = tmp_path / "m.zip"
    model_copy.write_bytes(model_zip.read_bytes())
    vn.save(tmp_path / "m_vecnormalize.pkl")
    code, _, err = run(["benchmark", "--model", str(model_copy), "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(code, err, "negative variance")
    assert not (tmp_path / "o").exists()


def test_benchmark_refuses_a_model_of_another_env(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    from stable_baselines3 import PPO

    PPO("MlpPolicy", gym.make("Pendulum-v1"), n_steps=16, batch_size=16, device="cpu").save(tmp_path / "pend.zip")
    code, _, err = run(["benchmark", "--model", str(tmp_path / "pend.zip"), "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(code, err, "a model of another environment")
    assert not (tmp_path / "o").exists()


def test_benchmark_model_flag_may_be_repeated():
    """``--model A=x --model B=y`` evaluates both (a repeated flag used to keep only the last)."""
    from buv_gym.cli import build_parser

    args = build_parser().parse_args(["benchmark", "--model", "A=a.zip", "--model", "B=b.zip", "C=c.zip"])
    assert args.model == ["A=a.zip", "B=b.zip", "C=c.zip"]
