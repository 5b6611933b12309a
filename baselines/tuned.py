"""The tuned gains shipped with the package: ``training/tuned/<name>_study/best.json``, written by ``buv-gym tune``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

TUNED_DIR = Path(__file__).resolve().parent.parent / "training" / "tuned"


def tuned_params(name: str) -> dict[str, Any]:
    """The best trial's parameters of the shipped study of ``name`` (``pid`` or ``smc``)."""
    path = TUNED_DIR / f"{name}_study" / "best.json"
    if not path.is_file():
        raise FileNotFoundError(f"no tuned {name.upper()} gains shipped: {path} (run buv-gym tune --controller {name})")
    return dict(json.loads(path.read_text())["params"])
