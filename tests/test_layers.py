"""The house: every import runs down the layers of pyproject.toml's import-linter contract (docs/design.md,
"Layers"), and no module takes part in a circle of imports, function-level imports included."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("buv_gym", "baselines", "training")


def test_every_import_runs_down_the_layers():
    pytest.importorskip("importlinter")
    exe = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")
    out = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "1 kept, 0 broken" in out.stdout


def test_no_module_imports_itself_through_others():
    grimp = pytest.importorskip("grimp")
    graph = grimp.build_graph(*PACKAGES, include_external_packages=False, cache_dir=None)
    circles = []
    for a in sorted(graph.modules):
        for b in sorted(graph.find_modules_directly_imported_by(a)):
            back = graph.find_shortest_chain(importer=b, imported=a)
            if back is not None:
                circles.append(" -> ".join((a, *back)))
    assert not circles, "import circles:\n" + "\n".join(circles)


def test_the_env_and_the_cli_listing_need_no_extra():
    """The env (make, reset, step) and the CLI's module imports stay on the core install: the file
    schemas' pydantic, SB3, torch and Optuna are imported only by the commands that read files or train
    (in a fresh interpreter, so that no other test's imports count; PyYAML is left out: numba's own
    configuration imports it where it is installed)."""
    code = (
        "import sys, gymnasium as gym, buv_gym, buv_gym.cli, training.config\n"
        "e = gym.make('BUVDepth-v0'); e.reset(seed=0); e.step(e.action_space.sample())\n"
        "print(sorted(m for m in ('pydantic', 'stable_baselines3', 'torch', 'optuna') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "[]", out.stdout
