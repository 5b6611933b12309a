"""Matplotlib rendering of ``BUVDepth-v0``: a side view, the depth trace and fin frequency.

Imported lazily by ``BUVDepthEnv.render``; nothing here runs until a frame is asked for.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from buv_gym.dynamics.params import VehicleModel


class DepthRenderer:
    """Draws frames from the env's history (lists of time, depth, setpoint, freq, x, trim)."""

    def __init__(self, mode: str, model: VehicleModel) -> None:
        import matplotlib

        if mode == "rgb_array":
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self.fig = Figure(figsize=(6.4, 4.8), dpi=100)
            FigureCanvasAgg(self.fig)
            self._plt: Any = None
            self._interactive = False
        else:
            import matplotlib.pyplot as plt

            # on a headless machine (Agg backend) frames are drawn but not shown
            self._interactive = matplotlib.get_backend().lower() not in (
                "agg",
                "pdf",
                "svg",
                "ps",
                "template",
            )
            if self._interactive:
                plt.ion()
            self.fig = plt.figure(figsize=(6.4, 4.8))
            self._plt = plt
        self.mode = mode
        self.half_length = model.params.length / 2
        self.radius = model.hull_radius
        self.fin_x = float(model.r_fin_left[0])
        gs = self.fig.add_gridspec(2, 1, height_ratios=[1.2, 1.0], hspace=0.45)
        self.ax_side = self.fig.add_subplot(gs[0])
        self.ax_trace = self.fig.add_subplot(gs[1])
        self.ax_freq = self.ax_trace.twinx()

    def draw(self, h: dict[str, list[float]]) -> np.ndarray | None:
        t = np.asarray(h["time"])
        depth = np.asarray(h["depth"])
        x0, z0, th = h["x"][-1], h["depth"][-1], h["trim"][-1]
        ax = self.ax_side
        ax.clear()
        # hull outline: an ellipse pitched by the trim (bow up = theta > 0, depth down)
        s = np.linspace(0, 2 * math.pi, 60)
        hx = self.half_length * np.cos(s)
        hz = self.radius * np.sin(s)
        c, sn = math.cos(th), math.sin(th)
        ax.fill(x0 + c * hx + sn * hz, z0 - sn * hx + c * hz, color="0.35")
        fx = x0 + c * self.fin_x
        fz = z0 - sn * self.fin_x
        ax.plot([fx, fx + 0.2 * math.sin(th)], [fz, fz + 0.2 * math.cos(th)], color="tab:orange", lw=3)
        ax.axhline(0.0, color="tab:blue", lw=1)
        ax.axhline(h["setpoint"][-1], color="tab:green", ls="--", lw=1, label="setpoint")
        lo = min(-0.5, min(depth) - 0.5)
        hi = max(max(depth), max(h["setpoint"])) + 0.5
        ax.set_ylim(hi, lo)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x, north [m]")
        ax.set_ylabel("depth [m] (down)")
        ax.set_title(f"t = {t[-1]:.1f} s   trim = {math.degrees(th):+.1f} deg")
        tr = self.ax_trace
        tr.clear()
        self.ax_freq.clear()
        tr.plot(t, depth, color="k", lw=1.2, label="depth")
        tr.step(t, h["setpoint"], where="post", color="tab:green", ls="--", lw=1, label="setpoint")
        tr.invert_yaxis()
        tr.set_xlabel("time [s]")
        tr.set_ylabel("depth [m]")
        self.ax_freq.step(t, h["freq"], where="post", color="tab:orange", lw=0.7, alpha=0.7)
        self.ax_freq.set_ylim(-0.1, 3.1)
        self.ax_freq.yaxis.tick_right()
        self.ax_freq.yaxis.set_label_position("right")
        self.ax_freq.set_ylabel("fin frequency [Hz]", color="tab:orange")
        self.fig.canvas.draw()
        if self.mode == "rgb_array":
            buf = np.asarray(self.fig.canvas.buffer_rgba())  # type: ignore[attr-defined]
            return buf[:, :, :3].copy()
        if self._plt is not None and self._interactive:
            self._plt.pause(1.0 / 18.0)
        return None

    def close(self) -> None:
        if self._plt is not None:
            self._plt.close(self.fig)
