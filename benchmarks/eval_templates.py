"""Helipad templates from images: found-rate of other pad designs and false accepts of look-alikes.

    python benchmarks/eval_templates.py [--frames 60] [--seed 0]

Pads of the paper's kind (black or coloured square, white ring, white H) whose ring and H
proportions differ from the built-in pad by up to 30 %, each drawn as an 800 px image and
given to :class:`HelipadDetector` through :meth:`HelipadTemplate.from_image`. Frames at
4.5-15 m: the pad pasted with yaw, deck tilt (up to 12 deg), blur and noise onto frames of
the project's sea renderer and onto a real grass photograph (``skimage.data.grass()``, if
scikit-image is installed; it is not a project dependency). Goals: found (centre within
half the radius) >= 95 %; false accepts <= 2 % on rings without a symbol, white discs and
empty surface, <= 5 % on a "+" in a ring.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass

import cv2
import numpy as np

from saliency_landing.camera import downward_camera
from saliency_landing.perception.helipad import HelipadDetector, HelipadTemplate
from saliency_landing.sim.render import DownCameraRenderer
from saliency_landing.sim.scenario import scenario_from_dict
from saliency_landing.sim.world import World

PAD_PX = 800


@dataclass(frozen=True)
class Design:
    """A pad in units of its side: ring outer radius and width, the H's bars, colours (BGR)."""

    name: str
    ring_outer: float = 0.45
    ring_width: float = 0.05
    bar_width: float = 0.10
    bar_height: float = 0.50
    bar_offset: float = 0.17
    cross_height: float = 0.10
    square: tuple[int, int, int] = (20, 20, 20)
    mark: tuple[int, int, int] = (245, 245, 245)


DESIGNS = [
    Design("built-in proportions"),
    Design("issue: ring 0.40, bars 0.08", ring_outer=0.40, bar_width=0.08),
    Design("small ring, small H (-25 %)", 0.34, 0.04, 0.075, 0.375, 0.13, 0.075),
    Design("thick ring 0.08", ring_width=0.08, bar_height=0.46, bar_offset=0.16),
    Design("thin ring 0.03", ring_width=0.03),
    Design("wide bars +30 %", bar_width=0.13, cross_height=0.13),
    Design("tall narrow H", bar_width=0.07, bar_height=0.58, bar_offset=0.14),
    Design("big ring 0.48, H +15 %", 0.48, 0.05, 0.115, 0.575, 0.195, 0.115),
    Design("blue square", square=(150, 70, 20)),
    Design("red square, ring 0.42", ring_outer=0.42, bar_width=0.09, square=(40, 40, 190)),
    Design("green square, thick ring", ring_width=0.07, square=(60, 140, 30)),
]


def draw_pad(d: Design, n: int = PAD_PX, symbol: str = "H") -> np.ndarray:
    """The pad ``d`` as an ``n x n`` BGR image (4x supersampled); ``symbol``: H, plus, none."""
    m = 4 * n
    img = np.empty((m, m, 3), np.uint8)
    img[:] = d.square
    c = (m - 1) / 2
    mid = (d.ring_outer - d.ring_width / 2) * m
    cv2.circle(img, (round(c), round(c)), round(mid), d.mark, max(1, round(d.ring_width * m)))

    def rect(x0, y0, x1, y1):
        p0 = (round(c + x0 * m), round(c + y0 * m))
        cv2.rectangle(img, p0, (round(c + x1 * m), round(c + y1 * m)), d.mark, -1)

    w, h = d.bar_width / 2, d.bar_height / 2
    if symbol == "H":
        for sx in (-1, 1):
            rect(sx * d.bar_offset - w, -h, sx * d.bar_offset + w, h)
        rect(-d.bar_offset, -d.cross_height / 2, d.bar_offset, d.cross_height / 2)
    elif symbol == "plus":
        rect(-w, -h, w, h)
        rect(-h, -w, h, w)
    return cv2.resize(img, (n, n), interpolation=cv2.INTER_AREA)


def paste(frame, pad, centre, side_px, yaw, tilt, tilt_dir, rng, deck: bool):
    """Paste ``pad`` (BGR, square) of side ``side_px`` at ``centre``, rotated by ``yaw`` and
    foreshortened by ``tilt`` along ``tilt_dir`` (radians), on a white deck if ``deck``."""
    n = pad.shape[0]
    R = lambda a: np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])  # noqa: E731
    A = R(tilt_dir) @ np.diag([1.0, math.cos(tilt)]) @ R(-tilt_dir) @ R(yaw) * (side_px / n)
    M = np.c_[A, np.asarray(centre) - A @ np.array([(n - 1) / 2, (n - 1) / 2])]
    size = frame.shape[1::-1]
    out = frame.astype(np.float32)
    if deck:
        hull = cv2.boxPoints((centre, (3 * side_px, 2 * side_px), math.degrees(yaw) + 10))
        cv2.fillPoly(out, [np.round(hull * 16).astype(np.int32)], (235, 240, 240), 16, 4)
    warped = cv2.warpAffine(pad.astype(np.float32), M, size, flags=cv2.INTER_LINEAR)
    cover = cv2.warpAffine(np.ones(pad.shape[:2], np.float32), M, size)[:, :, None]
    gain = rng.uniform(0.8, 1.05)
    out = out * (1 - cover) + gain * warped * cover
    return out


def degrade(img: np.ndarray, rng) -> np.ndarray:
    """Optical blur (sigma 0.3-1.4 px), sometimes motion blur, Gaussian noise (2-8 DN)."""
    img = cv2.GaussianBlur(img, (0, 0), rng.uniform(0.3, 1.4))
    if rng.uniform() < 0.3:
        k = np.zeros((5, 5), np.float32)
        k[2, :] = 1 / 5
        M = cv2.getRotationMatrix2D((2, 2), rng.uniform(0, 180), 1.0)
        img = cv2.filter2D(img, -1, cv2.warpAffine(k, M, (5, 5)))
    img = img + rng.normal(0, rng.uniform(2, 8), img.shape).astype(np.float32)
    return np.clip(img + 0.5, 0, 255).astype(np.uint8)


def sea_backgrounds(altitudes, rng) -> dict[float, list[np.ndarray]]:
    """Frames of the project's sea renderer (sea states 0-2) away from any object."""
    out: dict[float, list[np.ndarray]] = {a: [] for a in altitudes}
    for state in (0, 1, 2):
        scenario = scenario_from_dict({"name": f"sea-{state}", "surface": {"sea_state": state}})
        renderer = DownCameraRenderer(World(scenario, np.random.default_rng(state)))
        for a in altitudes:
            pos = [60.0 + 7 * state + a, 45.0 - a, a]
            frame = renderer.render(5.0 + a, pos, rng.uniform(0, 6), [0.0, 0.0, 0.0], rng)
            out[a].append(frame[0] if isinstance(frame, tuple) else frame)
    return out


def grass_backgrounds(rng, count: int) -> list[np.ndarray] | None:
    """Crops of the grass photograph at 640x480, tinted green; None without scikit-image."""
    try:
        from skimage import data
    except ImportError:
        return None
    g = data.grass().astype(np.float32)
    g = cv2.resize(g, (1024, 1024), interpolation=cv2.INTER_LINEAR)
    out = []
    for _ in range(count):
        x, y = int(rng.integers(0, 1024 - 640)), int(rng.integers(0, 1024 - 480))
        crop = g[y : y + 480, x : x + 640]
        out.append(np.dstack([0.55 * crop + 10, 0.9 * crop + 25, 0.65 * crop + 15]))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60, help="per design and surface")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    rng = np.random.default_rng(args.seed)
    cam = downward_camera()
    alts = (4.5, 6.0, 8.0, 10.0, 12.5, 15.0)
    t0 = time.process_time()
    sea = sea_backgrounds(alts, rng)
    grass = grass_backgrounds(rng, 6)
    surfaces = {"sea": lambda a: sea[a][int(rng.integers(len(sea[a])))]}
    if grass is not None:
        surfaces["grass"] = lambda a: grass[int(rng.integers(len(grass)))]
    else:
        print("scikit-image is not installed: no grass photograph (sea only)")
    fake = {"ring, no symbol": 0, "white disc": 0, "empty surface": 0, "+ in a ring": 0}
    trials = dict.fromkeys(fake, 0)
    print(f"{'design':<30}" + "".join(f"{s + ' found':>12}" for s in surfaces))
    totals = dict.fromkeys(surfaces, (0, 0))
    for d in DESIGNS:
        pad = draw_pad(d)
        detector = HelipadDetector(cam, template=HelipadTemplate.from_image(pad, 1.0))
        looks = {
            "ring, no symbol": draw_pad(d, symbol="none"),
            "+ in a ring": draw_pad(d, symbol="plus"),
        }
        row = f"{d.name:<30}"
        for name, background in surfaces.items():
            hits = 0
            for k in range(args.frames):
                a = alts[k % len(alts)]
                side = cam.size_px(1.0, a)
                centre = (rng.uniform(0.3, 0.7) * cam.width, rng.uniform(0.3, 0.7) * cam.height)
                geom = (side, rng.uniform(0, 2 * math.pi), math.radians(rng.uniform(0, 12)))
                deck = name == "sea" and rng.uniform() < 0.5
                img = paste(background(a), pad, centre, *geom, rng.uniform(0, 6), rng, deck)
                found = detector.detect(degrade(img, rng), a)
                r = d.ring_outer * side
                hits += found is not None and math.dist(found.center_px, centre) <= 0.5 * r
                # A look-alike in the same place, of each kind.
                kind = list(fake)[k % len(fake)]
                if kind == "empty surface":
                    look = background(a).astype(np.float32)
                elif kind == "white disc":
                    look = background(a).astype(np.float32)
                    disc_px = round(16 * d.ring_outer * side * rng.uniform(0.9, 1.1))
                    cc = (round(16 * centre[0]), round(16 * centre[1]))
                    cv2.circle(look, cc, disc_px, (240, 240, 240), -1, cv2.LINE_AA, 4)
                else:
                    look = paste(background(a), looks[kind], centre, *geom, 1.0, rng, deck)
                trials[kind] += 1
                fake[kind] += detector.detect(degrade(look, rng), a) is not None
            f, n = totals[name]
            totals[name] = (f + hits, n + args.frames)
            row += f"{100 * hits / args.frames:>11.0f}%"
        print(row)
    print(f"{'all designs':<30}" + "".join(f"{100 * f / n:>11.1f}%" for f, n in totals.values()))
    print("false accepts (goal <= 2 %, '+ in a ring' <= 5 %):")
    for kind, n in fake.items():
        print(f"  {kind:<18} {n:>3} / {trials[kind]:<4} {100 * n / max(trials[kind], 1):5.1f} %")
    print(f"CPU time {time.process_time() - t0:.1f} s")


if __name__ == "__main__":
    main()
