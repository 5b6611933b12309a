"""Every result names its model: the package version, git revision and model digest, and the id's version
follows the model (README, "Versions")."""

from __future__ import annotations

from pathlib import Path

import pytest

import buv_gym
from buv_gym import ENV_ID
from buv_gym.provenance import MODEL_DIGESTS, model_constants, model_digest, provenance

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("env_id", sorted(buv_gym.REGISTERED_TASKS))
def test_the_model_digest_is_the_one_recorded_for_the_env_id(env_id):
    assert set(MODEL_DIGESTS) == set(buv_gym.REGISTERED_TASKS)
    assert model_digest()[:16] == MODEL_DIGESTS[env_id], (
        "the model's constants changed (buv_gym.provenance.model_constants): if the change moves the benchmark's "
        "numbers, bump the env id's version (README, 'Versions'); either way record the new digest in MODEL_DIGESTS"
    )


def test_the_digest_moves_with_a_constant(monkeypatch):
    from buv_gym.dynamics import params

    before = model_digest()
    assert model_digest() == before  # deterministic
    fields = model_constants()["vehicle"]
    name = next(iter(fields))
    original = params.VehicleParams
    monkeypatch.setattr(params, "VehicleParams", lambda: original(**{name: float(fields[name]) * 1.01}))
    assert model_digest() != before


def test_the_package_version_is_one_number():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert meta["project"]["version"] == buv_gym.__version__ == provenance()["buv_gym_version"]
    assert provenance()["env_id"] == ENV_ID and len(provenance()["model_digest"]) == 16


def test_the_digest_does_not_depend_on_where_the_package_lies(tmp_path):
    """The vehicle's data files enter by name and content, not by their install path."""
    import shutil
    import subprocess
    import sys

    shutil.copytree(ROOT / "buv_gym", tmp_path / "buv_gym", ignore=shutil.ignore_patterns("__pycache__"))
    code = "import buv_gym, buv_gym.provenance as p; assert buv_gym.__file__.startswith(%r); print(p.model_digest())"
    out = subprocess.run([sys.executable, "-c", code % str(tmp_path)], cwd=tmp_path, capture_output=True, text=True,
                         timeout=120, check=True)  # fmt: skip
    assert out.stdout.strip() == model_digest()
