"""Rendering of ``BUVDepth-v0``: a side view of the vehicle, the depth trace and the fin frequency.

Frames are drawn with Pillow (a dependency of matplotlib, so of the plain install) into a 640x480
RGB array: lines, polygons and the default bitmap font, no figure machinery, so that a frame costs
about a millisecond and a video of an episode takes seconds (``buv-gym bench`` measures it).
``human`` mode shows the same frames in a matplotlib window. Imported lazily by
``BUVDepthEnv.render``; nothing here runs until a frame is asked for.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from buv_gym.dynamics.params import VehicleModel

WIDTH, HEIGHT = 640, 480
BACKGROUND = (255, 255, 255)
WATER = (228, 240, 250)
INK = (30, 30, 30)
GRID = (215, 215, 215)
HULL = (90, 90, 90)
DEPTH = (20, 20, 20)
SETPOINT = (44, 160, 44)
FIN = (255, 127, 14)
SURFACE = (31, 119, 180)
MAX_FIN_HZ = 3.0


class Panel:
    """A plot area: data (x, y) to pixels, y pointing down when ``flip`` (depth)."""

    def __init__(self, box: tuple[int, int, int, int], x_range: tuple[float, float], y_range: tuple[float, float]):
        self.box = box
        self.x0, self.x1 = x_range
        self.y0, self.y1 = y_range

    def px(self, x: np.ndarray | list[float], y: np.ndarray | list[float]) -> np.ndarray:
        left, top, right, bottom = self.box
        dx, dy = self.x1 - self.x0, self.y1 - self.y0
        sx = (right - left) / (dx if abs(dx) > 1e-9 else 1e-9)
        sy = (bottom - top) / (dy if abs(dy) > 1e-9 else 1e-9)
        u = left + (np.asarray(x, dtype=np.float64) - self.x0) * sx
        v = top + (np.asarray(y, dtype=np.float64) - self.y0) * sy  # y0 at the top: larger depth lower down
        return np.column_stack([u, v])


def _points(xy: np.ndarray) -> list[float]:
    """Pixel coordinates as the flat list Pillow takes (x0, y0, x1, y1, ...)."""
    return xy.ravel().tolist()


def _step_xy(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A step ("post") line through (t, y): each value held until the next time."""
    if t.size < 2:
        return t, y
    tt = np.repeat(t, 2)[1:]
    yy = np.repeat(y, 2)[:-1]
    return tt, yy


def _downsample(n: int, most: int = 1200) -> slice:
    return slice(None, None, max(1, math.ceil(n / most)))


class DepthRenderer:
    """Draws frames from the env's history (lists of time, depth, setpoint, freq, x, trim)."""

    def __init__(self, mode: str, model: VehicleModel) -> None:
        from PIL import ImageFont

        self.mode = mode
        self.half_length = model.params.length / 2
        self.radius = model.hull_radius
        self.fin_x = float(model.r_fin_left[0])
        # Pillow's bitmap font: a tenth of the cost of its default FreeType font per string
        loader = getattr(ImageFont, "load_default_imagefont", None)
        self.font = loader() if loader is not None else ImageFont.load_default()
        self._window: Any = None
        self._base: Any = None

    # -- the frame ------------------------------------------------------------------------
    def frame(self, h: dict[str, list[float]]) -> np.ndarray:
        """The current frame, an (480, 640, 3) uint8 array."""
        from PIL import Image, ImageDraw

        if self._base is None:
            self._base = Image.new("RGB", (WIDTH, HEIGHT), BACKGROUND)
        img = self._base.copy()
        d = ImageDraw.Draw(img)
        t = np.asarray(h["time"], dtype=np.float64)
        depth = np.asarray(h["depth"], dtype=np.float64)
        sp = np.asarray(h["setpoint"], dtype=np.float64)
        freq = np.asarray(h["freq"], dtype=np.float64)
        self._side_view(d, h, depth, sp)
        self._traces(d, t, depth, sp, freq)
        return np.asarray(img, dtype=np.uint8)

    def _side_view(self, d: Any, h: dict[str, list[float]], depth: np.ndarray, sp: np.ndarray) -> None:
        x0, z0, th = float(h["x"][-1]), float(depth[-1]), float(h["trim"][-1])
        box = (60, 30, 600, 220)
        lo = min(-0.5, float(depth.min()) - 0.5)
        hi = max(float(depth.max()), float(sp.max())) + 0.5
        # equal scales: the x span follows the panel's aspect ratio around the vehicle
        span_z = hi - lo
        span_x = span_z * (box[2] - box[0]) / (box[3] - box[1])
        panel = Panel(box, (x0 - span_x / 2, x0 + span_x / 2), (lo, hi))
        d.rectangle(panel.px([panel.x0, panel.x1], [max(0.0, lo), hi]).ravel().tolist(), fill=WATER)
        d.rectangle(box, outline=INK)
        d.line(_points(panel.px([panel.x0, panel.x1], [0.0, 0.0])), fill=SURFACE, width=2)
        self._dashed(d, panel, sp[-1])
        # hull: an ellipse pitched by the trim (bow up = theta > 0, depth down)
        s = np.linspace(0.0, 2.0 * math.pi, 48)
        hx, hz = self.half_length * np.cos(s), self.radius * np.sin(s)
        c, sn = math.cos(th), math.sin(th)
        d.polygon(_points(panel.px(x0 + c * hx + sn * hz, z0 - sn * hx + c * hz)), fill=HULL)
        fx, fz = x0 + c * self.fin_x, z0 - sn * self.fin_x
        d.line(_points(panel.px([fx, fx + 0.2 * sn], [fz, fz + 0.2 * c])), fill=FIN, width=4)
        d.text((box[0], 8), f"t = {h['time'][-1]:.1f} s   depth = {z0:.3f} m   setpoint = {sp[-1]:.3f} m   "
               f"trim = {math.degrees(th):+.1f} deg", fill=INK, font=self.font)  # fmt: skip
        d.text((4, box[1]), f"{lo:.1f} m", fill=INK, font=self.font)
        d.text((4, box[3] - 10), f"{hi:.1f} m", fill=INK, font=self.font)

    def _dashed(self, d: Any, panel: Panel, depth: float) -> None:
        left, _, right, _ = panel.box
        v = float(panel.px([panel.x0], [depth])[0, 1])
        for u in range(left, right, 12):
            d.line([(u, v), (min(u + 6, right), v)], fill=SETPOINT, width=1)

    def _traces(self, d: Any, t: np.ndarray, depth: np.ndarray, sp: np.ndarray, freq: np.ndarray) -> None:
        box = (60, 270, 580, 440)
        t_end = max(float(t[-1]), 1.0)
        lo = min(float(depth.min()), float(sp.min())) - 0.1
        hi = max(float(depth.max()), float(sp.max())) + 0.1
        panel = Panel(box, (0.0, t_end), (lo, hi))
        fins = Panel(box, (0.0, t_end), (MAX_FIN_HZ, 0.0))  # 3 Hz at the top, 0 at the bottom
        for k in range(1, 4):  # grid lines: quarters of the depth range
            v = box[1] + k * (box[3] - box[1]) / 4
            d.line([(box[0], v), (box[2], v)], fill=GRID)
        keep = _downsample(t.size)
        ts, fs = _step_xy(t[keep], freq[keep])
        d.line(_points(fins.px(ts, fs)), fill=FIN, width=1)
        ts, ss = _step_xy(t[keep], sp[keep])
        d.line(_points(panel.px(ts, ss)), fill=SETPOINT, width=1)
        if t.size > 1:
            d.line(_points(panel.px(t[keep], depth[keep])), fill=DEPTH, width=2)
        d.rectangle(box, outline=INK)
        f = self.font
        d.text((4, box[1]), f"{lo:.2f} m", fill=INK, font=f)
        d.text((4, box[3] - 10), f"{hi:.2f} m", fill=INK, font=f)
        d.text((box[2] + 4, box[1]), "3 Hz", fill=FIN, font=f)
        d.text((box[2] + 4, box[3] - 10), "0 Hz", fill=FIN, font=f)
        d.text((box[0], box[3] + 4), "0 s", fill=INK, font=f)
        d.text((box[2] - 40, box[3] + 4), f"{t_end:.1f} s", fill=INK, font=f)
        d.text((box[0] + 200, box[3] + 4), "time; depth down", fill=INK, font=f)
        # legend
        x, y = box[0] + 6, box[1] - 18
        for label, color in (("depth", DEPTH), ("setpoint", SETPOINT), ("fin frequency (right axis)", FIN)):
            d.line([(x, y + 5), (x + 18, y + 5)], fill=color, width=3)
            d.text((x + 22, y), label, fill=INK, font=f)
            x += 28 + int(d.textlength(label, font=f)) + 14

    # -- the env's interface ---------------------------------------------------------------
    def draw(self, h: dict[str, list[float]]) -> np.ndarray | None:
        frame = self.frame(h)
        if self.mode == "rgb_array":
            return frame
        self._show(frame)
        return None

    def _show(self, frame: np.ndarray) -> None:
        import matplotlib
        import matplotlib.pyplot as plt

        interactive = matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "template")
        if self._window is None:
            if interactive:
                plt.ion()
            fig = plt.figure(figsize=(WIDTH / 100, HEIGHT / 100))
            ax = fig.add_axes((0, 0, 1, 1))
            ax.set_axis_off()
            self._window = (fig, ax.imshow(frame))
        else:
            self._window[1].set_data(frame)
        if interactive:
            plt.pause(1.0 / 18.0)
        else:  # a headless machine (Agg): the frame is drawn, not shown
            self._window[0].canvas.draw()

    def close(self) -> None:
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None
