"""numba's cache of a compiled function does not follow the files of the functions it calls; the package
drops its compiled folders' caches whenever any of their sources changed (buv_gym/__init__.py)."""

from __future__ import annotations

from pathlib import Path

from buv_gym import _drop_stale_numba_caches


def _tree(root: Path) -> tuple[Path, Path]:
    for d in ("dynamics", "envs"):
        (root / d / "__pycache__").mkdir(parents=True)
        (root / d / "mod.py").write_text(f"# {d}\n")
    return root / "dynamics" / "mod.py", root / "envs" / "__pycache__" / "task.step-1.py311.1.nbc"


def test_a_change_to_a_callee_drops_the_callers_cache(tmp_path):
    kernel, cached = _tree(tmp_path)
    _drop_stale_numba_caches(tmp_path)  # first call: stamp written
    cached.write_bytes(b"compiled")
    index = cached.with_suffix(".nbi")
    index.write_bytes(b"index")
    _drop_stale_numba_caches(tmp_path)  # nothing changed: the caches stay
    assert cached.exists() and index.exists()
    kernel.write_text("# the physics changed\n")  # a file the cached caller did not live in
    _drop_stale_numba_caches(tmp_path)
    assert not cached.exists() and not index.exists()
    assert (tmp_path / "__pycache__" / "numba_sources.sha256").is_file()


def test_a_read_only_tree_is_left_alone(tmp_path):
    _drop_stale_numba_caches(tmp_path / "missing")  # no error without the folders
