"""The tuned gains shipped with the package: ``baselines/data/tuned/<name>_study/best.json``, written by
``buv-gym tune``.

A tuned file is checked whole when it is read: a JSON object whose ``params`` is a non-empty mapping of
the controller's own gains, each of its kind (a finite number, or the PID's anti-windup name). A file
that is not is refused with a ValueError naming the file and the key (the CLI prints it as one line).
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Mapping
from pathlib import Path
from typing import Any

TUNED_DIR = Path(__file__).resolve().parent / "data" / "tuned"

# each controller's gains in a tuned file: name -> "number" or the allowed strings; and the required ones
GAINS: dict[str, dict[str, Any]] = {
    "pid": {"kp": "number", "ki": "number", "kd": "number", "kb": "number", "derivative_filter": "number",
            "anti_windup": ("none", "conditional", "back_calculation")},
    "smc": {"lam": "number", "phi": "number", "k_s": "number"},
}  # fmt: skip
REQUIRED = {"pid": ("kp", "ki", "kd"), "smc": ("lam", "phi", "k_s")}


def tuned_path(name: str) -> Path:
    return TUNED_DIR / f"{name}_study" / "best.json"


def tuned_params(name: str, path: str | Path | None = None) -> dict[str, Any]:
    """The best trial's parameters of the study of ``name`` (``pid`` or ``smc``): the shipped one, or the
    ``best.json`` at ``path``. Raises FileNotFoundError if there is none, ValueError naming the file and
    the key if it is not a tuned file of that controller."""
    if name not in GAINS:
        raise ValueError(f"no tuned gains for {name!r}; controllers: {', '.join(GAINS)}")
    p = Path(path) if path is not None else tuned_path(name)
    if not p.is_file():
        raise FileNotFoundError(f"no tuned {name.upper()} gains: {p} (run buv-gym tune --controller {name})")
    try:
        data = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{p}: not a JSON file: {exc}") from None
    if not isinstance(data, Mapping):
        raise ValueError(f"{p}: a tuned file is a JSON object with 'params', got a {type(data).__name__}")
    params = data.get("params")
    if not isinstance(params, Mapping) or not params:
        raise ValueError(f"{p}: 'params' must be a non-empty mapping of the {name.upper()} gains, got {params!r}")
    spec = GAINS[name]
    out: dict[str, Any] = {}
    for key, value in params.items():
        kind = spec.get(key)
        if kind is None:
            raise ValueError(f"{p}: params.{key} is not a {name.upper()} gain; valid: {', '.join(spec)}")
        if kind == "number":
            ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
            if not ok:
                raise ValueError(f"{p}: params.{key} must be a finite number, got {value!r}")
            out[key] = float(value)
        else:
            if value not in kind:
                raise ValueError(f"{p}: params.{key} must be one of {', '.join(kind)}, got {value!r}")
            out[key] = value
    missing = [k for k in REQUIRED[name] if k not in out]
    if missing:
        raise ValueError(f"{p}: params lacks {', '.join(missing)}")
    return out


def tuned_controller(cls: Any, name: str, path: str | Path | None = None) -> Any:
    """``cls(**tuned_params(name, path))``; a gain the controller refuses is reported with the file's name."""
    params = tuned_params(name, path)
    try:
        return cls(**params)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{Path(path) if path is not None else tuned_path(name)}: params: {exc}") from None
