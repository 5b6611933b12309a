from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import buv_gym  # noqa: F401  (registers BUVDepth-v0)
