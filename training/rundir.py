"""A run directory's files: written atomically (a temporary name renamed over the old file, so a killed
run never leaves half a file), the command record, the configuration, and what a restart clears.
:mod:`training.train` describes the directory as a whole."""

from __future__ import annotations

import json
import os
import shlex
import shutil
import time
from pathlib import Path
from typing import Any

from training.config import RunConfig
from training.models import ModelFileError, zip_data

# files and folders a run writes; a restart from step 0 clears them (config.yaml is rewritten)
GENERATED = ("tb", "eval", "best", "checkpoints", "final_model.zip", "final_model_vecnormalize.pkl", "summary.json")


# -- atomic files -------------------------------------------------------------------------
def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``path`` so that readers see the old content or the new, never a part."""
    tmp = path.with_name(f".{path.name}.partial")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def save_atomic(model: Any, vecnorm: Any, directory: Path, stem: str) -> Path:
    """Save ``stem.zip`` (and ``stem_vecnormalize.pkl``) so that readers see old or new, never half.

    Both go to temporary names first; the statistics are renamed into place just before the
    model, so the two are out of step at most for the instant between two renames.
    """
    directory.mkdir(parents=True, exist_ok=True)
    final = directory / f"{stem}.zip"
    tmp = directory / f".{stem}.partial.zip"
    model.save(tmp)
    if vecnorm is not None:
        tmp_norm = directory / f".{stem}_vecnormalize.partial.pkl"
        vecnorm.save(tmp_norm)
        os.replace(tmp_norm, directory / f"{stem}_vecnormalize.pkl")
    os.replace(tmp, final)
    return final


def checkpoint_steps(run_dir: Path) -> int | None:
    """Steps done by the run's last checkpoint, or None if it has none."""
    ckpt = run_dir / "checkpoints" / "latest.zip"
    if not ckpt.is_file():
        return None
    try:
        return int(json.loads((run_dir / "checkpoints" / "latest.json").read_text())["num_timesteps"])
    except (OSError, ValueError, KeyError, TypeError):
        pass
    try:  # the model file records its step count too
        return int(zip_data(ckpt)["num_timesteps"])
    except (ModelFileError, KeyError, TypeError, ValueError):
        return -1  # unknown: loading the checkpoint will say what is wrong with it


def clear_generated(run_dir: Path) -> None:
    """Remove what a run wrote (not its configuration), before it restarts from step 0."""
    for name in GENERATED:
        p = run_dir / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()


def remove_partials(run_dir: Path) -> None:
    """Delete the temporaries of writes that a killed run left unfinished (``.NAME.partial...``)."""
    for p in run_dir.rglob(".*.partial*"):
        if p.is_file():
            p.unlink()


def record_command(run_dir: Path, argv: list[str] | None, cfg: RunConfig, event: str, step: int) -> None:
    """Append this command to args.json and command.txt; ``event`` is start, restart or resume."""
    args_path = run_dir / "args.json"
    try:
        record = json.loads(args_path.read_text()) if args_path.is_file() else {}
        if not isinstance(record, dict):
            record = {}
    except (OSError, ValueError):
        record = {}
    cmd = "buv-gym " + " ".join(shlex.quote(a) for a in (argv or []))
    if event == "start":
        record = {"argv": argv or [], "total_timesteps": cfg.total_timesteps, "resumes": []}
        atomic_write_text(run_dir / "command.txt", cmd + "\n")
    else:
        record.setdefault("argv", [])
        record.setdefault("resumes", []).append(
            {"argv": argv or [], "event": event, "from_step": step, "total_timesteps": cfg.total_timesteps}
        )
        old = (run_dir / "command.txt").read_text() if (run_dir / "command.txt").is_file() else ""
        atomic_write_text(run_dir / "command.txt", old + f"{cmd}   # {event} at step {step}\n")
    atomic_write_text(args_path, json.dumps(record, indent=2) + "\n")


def write_config(run_dir: Path, cfg: RunConfig) -> None:
    import yaml

    atomic_write_text(run_dir / "config.yaml", yaml.safe_dump(cfg.to_dict(), sort_keys=False))


def previous_wall(run_dir: Path) -> float:
    p = run_dir / "summary.json"
    if p.is_file():
        try:
            return float(json.loads(p.read_text()).get("wall_time_s", 0.0))
        except (ValueError, OSError, AttributeError, TypeError):
            return 0.0
    return 0.0


def default_run_dir(algo: str, seed: int) -> Path:
    return Path("runs") / f"{algo}_seed{seed}_{time.strftime('%Y%m%d-%H%M%S')}"
