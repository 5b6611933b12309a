"""The documentation says what the code does: the env spec's defaults, and no reference to a missing file."""

from __future__ import annotations

import dataclasses
import re
import subprocess
from pathlib import Path

import pytest

from buv_gym.dynamics.params import VehicleParams
from buv_gym.envs.buv_depth import BUVDepthEnv
from buv_gym.envs.config import TaskConfig

ROOT = Path(__file__).resolve().parent.parent


def _arguments_table() -> dict[str, str]:
    """``argument -> default`` from the Arguments table of the env docstring."""
    doc = BUVDepthEnv.__doc__ or ""
    section = doc.split("## Arguments", 1)[1].split("## Version History", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and cells[0] not in ("argument", "---"):
            names = [n.strip() for n in cells[0].split(",")]
            defaults = [d.strip() for d in cells[1].split(",")] if len(names) > 1 else [cells[1]]
            rows.update(zip(names, defaults, strict=True))
    return rows


def test_env_docstring_lists_every_argument_with_its_default():
    rows = _arguments_table()
    fields = {f.name: f for f in dataclasses.fields(TaskConfig)}
    assert set(rows) == set(fields) | {"render_mode", "preset"}
    for name, field in fields.items():
        if name in ("vehicle", "dt"):
            continue
        default = field.default
        assert repr(default).replace("'", '"') == rows[name], (name, rows[name], default)
    assert rows["dt"] == "1/18" and TaskConfig().dt == pytest.approx(1 / 18)


def test_env_docstring_quotes_the_nominal_buoyancy_margin():
    margin = VehicleParams().buoyancy_margin
    doc = BUVDepthEnv.__doc__ or ""
    quoted = re.findall(r"nominal (\d+(?:\.\d+)?) N", doc)
    assert quoted and all(float(q) == margin for q in quoted)


def _tracked_text_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip("not a git checkout")
    exts = {".py", ".md", ".yml", ".toml", ".txt", ".csv", ".json"}
    return [ROOT / p for p in out.stdout.split() if Path(p).suffix in exts and (ROOT / p).is_file()]


PATH_REF = re.compile(
    r"(?<![\w/.-])((?:docs|scripts|buv_gym|training|baselines|tests)/[\w./-]*\.(?:py|md|csv|yml|json|png|txt|zip|pkl))"
)


def test_no_text_refers_to_a_file_that_is_not_in_the_repository():
    missing = []
    outside = "DESIGN" + ".md"  # the design note of the team's workspace, not shipped (docs/design.md is)
    for f in _tracked_text_files():
        text = f.read_text(errors="replace")
        if outside in text:
            missing.append(f"{f.relative_to(ROOT)}: {outside}")
        for ref in PATH_REF.findall(text):
            if "*" in ref or "ALGO" in ref or ref.endswith("/"):
                continue
            if not ((ROOT / ref).exists() or (f.parent / ref).exists()):
                missing.append(f"{f.relative_to(ROOT)}: {ref}")
    assert missing == []
