"""Where a result comes from: the package version, the git revision and a digest of the model.

Every results file and report records :func:`provenance`. The env id's version follows the model: a
change that moves the benchmark's numbers (the vehicle's constants, the thrust tables, the physics
switches and their presets, the task's defaults, the control rate) changes :func:`model_digest`, and
``tests/test_provenance.py`` then fails until the id's version is bumped and the new digest recorded
in :data:`MODEL_DIGESTS` (README, "Versions").
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import subprocess
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

# env id -> the digest of the model it stands for (first 16 hex digits of model_digest())
MODEL_DIGESTS = {"BUVDepth-v0": "5eba3ea8a2fc3421", "BUVDepthPaper-v0": "5eba3ea8a2fc3421"}


def _plain(value: Any) -> Any:
    """JSON-ready: dataclasses and tuples as mappings and lists, floats by repr (exact)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (str, Path)) and len(str(value)) < 4096 and Path(value).is_file():
        # a data file (the vehicle's thrust tables): its name and content, not where it is installed
        path = Path(value)
        return f"{path.name}:{hashlib.sha256(path.read_bytes()).hexdigest()}"
    if hasattr(value, "tolist"):
        return _plain(value.tolist())
    return value


def model_constants() -> dict[str, Any]:
    """What the model is made of, as plain data: the nominal vehicle, the thrust tables, the radiation fits,
    the physics switches and presets, the class's defaults (reward, observation, episode), the named tasks and
    the ids they are registered under, and the control rate."""
    from buv_gym import ENV_ID, MAX_EPISODE_STEPS, REGISTERED_TASKS
    from buv_gym.dynamics import free_surface, params
    from buv_gym.dynamics.simulator import CONTROL_DT, DEFAULT_SUBSTEPS, PAPER_PHYSICS
    from buv_gym.envs.config import PRESETS, TASKS, TaskConfig

    data = Path(__file__).resolve().parent / "data"
    tables = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(data.glob("*.csv"))}
    return {
        "env_id": ENV_ID,
        "vehicle": _plain(params.VehicleParams()),
        "radiation_polys": _plain(free_surface.RADIATION_POLYS),
        "thrust_tables": tables,
        "paper_physics": _plain(PAPER_PHYSICS),
        "presets": _plain(PRESETS),
        "task_defaults": _plain(TaskConfig()),
        "tasks": _plain(TASKS),
        "registered_tasks": _plain(REGISTERED_TASKS),
        "control_dt": repr(CONTROL_DT),
        "substeps": DEFAULT_SUBSTEPS,
        "max_episode_steps": MAX_EPISODE_STEPS,
    }


def model_digest() -> str:
    """SHA-256 of :func:`model_constants` (canonical JSON)."""
    text = json.dumps(model_constants(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def git_revision(root: Path = ROOT) -> str:
    """The checkout's commit, with " (uncommitted changes)" when the tree differs; or why it is unknown."""
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        if rev.returncode != 0:
            return "unknown (not a git checkout)"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, timeout=10)  # fmt: skip
        return rev.stdout.strip() + (" (uncommitted changes)" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown (git not available)"


def provenance() -> dict[str, str]:
    """The record every results file carries: env id, package version, git revision, model digest."""
    from buv_gym import ENV_ID, __version__

    return {"env_id": ENV_ID, "buv_gym_version": __version__, "git_rev": git_revision(),
            "model_digest": model_digest()[:16]}  # fmt: skip


def provenance_line(record: dict[str, str] | None = None) -> str:
    """One sentence of :func:`provenance` for a report."""
    r = record or provenance()
    return (f"Produced with {r['env_id']} of buv-gym {r['buv_gym_version']} (git {r['git_rev']}; model digest "
            f"{r['model_digest']}).")  # fmt: skip
