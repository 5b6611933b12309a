from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

import buv_gym  # noqa: F401  (registers BUVDepth-v0)

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = (
    "training/pretrained",
    "training/hyperparams",
    "training/data",
    "baselines/data",
    "buv_gym/evaluation/data",
    "buv_gym/data",
    "docs",
)


def _digest() -> dict[str, str]:
    out = {}
    for folder in SHIPPED:
        for p in sorted((ROOT / folder).rglob("*")):
            if p.is_file():
                out[str(p.relative_to(ROOT))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


@pytest.fixture(scope="session", autouse=True)
def shipped_files_stay_untouched():
    """No test may change what the repository ships (the pretrained policy, tables, docs)."""
    before = _digest()
    yield
    after = _digest()
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    assert not changed, f"the tests changed shipped files: {changed}"
