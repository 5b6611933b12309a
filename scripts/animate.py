"""An animation of the shipped controllers side by side on one case of the test suite (a GIF).

    python scripts/animate.py --case staircase_up --out docs/animation.gif

Runs the paper and tuned PID/SMC and each shipped algorithm's best seed on the case (its first seed,
through ``buv_gym.evaluation.run_episodes``, each learned policy with its own interface) and draws
their depth over time growing frame by frame, with the setpoint, one lane per controller showing the
vehicle at its depth, and the fin frequency of each. Frames are drawn with Pillow, as the env's own
``rgb_array`` frames are, and written as an optimised GIF.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

COLOURS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
           (227, 119, 194), (127, 127, 127)]  # fmt: skip
W, H = 720, 420
PLOT = (60, 40, 560, 380)  # the depth panel: left, top, right, bottom
LANES = (590, 40, 710, 380)  # the vehicles at their depths


def controllers() -> dict[str, object]:
    from baselines import PID, SMC
    from training.benchmark import SB3Policy
    from training.shipped import best_models

    out: dict[str, object] = {"PID (tuned)": PID.tuned(), "SMC (tuned)": SMC.tuned()}
    for name, paths in best_models().items():
        out[name.replace(" (pretrained)", "")] = SB3Policy(paths[0])
    return out


def traces(case: str) -> tuple[dict[str, dict[str, np.ndarray]], float]:
    from buv_gym.evaluation import run_episodes
    from buv_gym.evaluation.suites import suite_by_name

    suite = suite_by_name("test", "full", None, None)
    cases = [sc for sc in suite.scenarios if sc.name == case]
    if not cases:
        raise SystemExit(f"animate: no case {case!r} in the test suite; cases: {', '.join(suite.groups)}")
    sc = cases[0]
    out = {}
    for name, policy in controllers().items():
        out[name] = run_episodes(policy, 1, env_kwargs=sc.env_kwargs(), seed=sc.seed, options=sc.reset_options())[0]
    return out, sc.duration


def frames(runs: dict[str, dict[str, np.ndarray]], duration: float, every: float) -> list:
    from PIL import Image, ImageDraw, ImageFont

    loader = getattr(ImageFont, "load_default_imagefont", None)
    font = loader() if loader is not None else ImageFont.load_default()
    first = next(iter(runs.values()))
    depths = np.concatenate([r["depth"] for r in runs.values()] + [first["setpoint"]])
    lo, hi = float(depths.min()) - 0.2, float(depths.max()) + 0.2

    def u(t: np.ndarray) -> np.ndarray:
        return PLOT[0] + np.asarray(t) / duration * (PLOT[2] - PLOT[0])

    def v(z: np.ndarray) -> np.ndarray:
        return PLOT[1] + (np.asarray(z) - lo) / (hi - lo) * (PLOT[3] - PLOT[1])

    base = Image.new("RGB", (W, H), (255, 255, 255))
    d = ImageDraw.Draw(base)
    d.rectangle(PLOT, outline=(30, 30, 30))
    d.rectangle(LANES, fill=(228, 240, 250), outline=(30, 30, 30))
    for k in range(5):
        z = lo + k * (hi - lo) / 4
        d.line([(PLOT[0], float(v(z))), (PLOT[2], float(v(z)))], fill=(225, 225, 225))
        d.text((6, float(v(z)) - 5), f"{z:.1f} m", fill=(30, 30, 30), font=font)
    d.text((PLOT[0], PLOT[3] + 6), "0 s", fill=(30, 30, 30), font=font)
    d.text((PLOT[2] - 30, PLOT[3] + 6), f"{duration:.0f} s", fill=(30, 30, 30), font=font)
    d.text((PLOT[0] + 180, PLOT[3] + 6), "time (depth positive down)", fill=(30, 30, 30), font=font)
    x = PLOT[0]
    for (name, _), colour in zip(runs.items(), COLOURS, strict=False):
        d.line([(x, 14), (x + 16, 14)], fill=colour, width=3)
        d.text((x + 20, 9), name, fill=(30, 30, 30), font=font)
        x += 30 + int(d.textlength(name, font=font))
    lane_w = (LANES[2] - LANES[0]) / len(runs)
    out = []
    t = first["time"]
    for now in np.arange(every, duration + 1e-9, every):
        k = int(np.searchsorted(t, now, side="right"))
        img = base.copy()
        d = ImageDraw.Draw(img)
        sp_t = np.repeat(t[:k], 2)[1:]
        sp_z = np.repeat(first["setpoint"][:k], 2)[:-1]
        if sp_t.size > 1:
            d.line(np.column_stack([u(sp_t), v(sp_z)]).ravel().tolist(), fill=(90, 90, 90), width=1)
        for i, ((_, r), colour) in enumerate(zip(runs.items(), COLOURS, strict=False)):
            kk = min(k, r["time"].size)
            if kk > 1:
                d.line(np.column_stack([u(r["time"][:kk]), v(r["depth"][:kk])]).ravel().tolist(), fill=colour,
                       width=2)  # fmt: skip
            z = float(r["depth"][kk - 1])
            cx = LANES[0] + (i + 0.5) * lane_w
            f = float(r["fin_frequency_left"][kk - 1])
            d.ellipse([cx - 10, float(v(z)) - 3, cx + 10, float(v(z)) + 3], fill=colour)
            d.rectangle([cx - 3, LANES[3] - 4 - f / 3.0 * 40, cx + 3, LANES[3] - 4], fill=colour)
        d.text((LANES[0] + 4, LANES[1] + 4), f"t = {now:4.1f} s", fill=(30, 30, 30), font=font)
        d.text((LANES[0] + 4, LANES[3] - 58), "fin Hz", fill=(30, 30, 30), font=font)
        out.append(img.convert("P", palette=Image.Palette.ADAPTIVE, colors=32))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="staircase_up", help="a case of the test suite (default: staircase_up)")
    ap.add_argument("--every", type=float, default=0.5, help="simulated seconds per frame (default: 0.5)")
    ap.add_argument("--fps", type=float, default=10.0, help="frames per second of the GIF (default: 10)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "animation.gif")
    args = ap.parse_args(argv)
    runs, duration = traces(args.case)
    imgs = frames(runs, duration, args.every)
    tmp = args.out.with_name(args.out.name + ".tmp")
    imgs[0].save(tmp, format="GIF", save_all=True, append_images=imgs[1:], duration=int(1000 / args.fps), loop=0,
                 optimize=True)  # fmt: skip
    tmp.replace(args.out)
    print(f"wrote {args.out}: {len(imgs)} frames, {args.out.stat().st_size / 1e3:.0f} kB, case {args.case}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
