"""The documentation site builds with warnings as errors (mkdocs.yml: the env card and API from the
docstrings, the design notes, the benchmark reports)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_the_documentation_site_builds_strict(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    res = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
                         cwd=ROOT, capture_output=True, text=True, timeout=300,
                         env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    card = (tmp_path / "site" / "guide" / "env" / "index.html").read_text()
    assert "Observation Space" in card and "integral_band" in card  # the env card, from the docstring
    assert (tmp_path / "site" / "benchmark_test" / "report" / "index.html").is_file()
