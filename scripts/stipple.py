#!/usr/bin/env python3
"""Stipple an image with adaptive ART samples (paper §5.2-5.3): dark = dense.

    python scripts/stipple.py                          # synthetic test image
    python scripts/stipple.py photo.jpg --n 30000 --gamma 1.4 --variable-dots
    python scripts/stipple.py scan.exr --no-invert --dot-radius 1.2 --size 2048

Any file OpenImageIO reads; its luminance (inverted unless --no-invert, then raised to
--gamma) is the density.  Writes NAME.svg (one circle per sample, in output pixels) and
NAME.png (the same dots, anti-aliased) to --out (default results/stipple/); with no
image, also NAME_input.png, the synthetic image used.

Dot size: --dot-radius in output pixels, or automatic: --dot-scale times half the
hexagonal spacing where the density is at its 99th percentile (1.0: dots touch there);
--variable-dots shrinks dots with the local density (radius ~ sqrt(f / f99), at least
--min-dot of the full radius).
"""
import argparse
import math
import sys
from pathlib import Path

import checkout  # noqa: F401  (this checkout's art_core and mitsuba_art, not an installed copy)
import numpy as np

from art_core.plots import write_png


def dot_radii(value, n, dens, px_per_unit, args):
    """Radius of each dot in output pixels."""
    if args.dot_radius is not None:
        r = np.full(len(value), float(args.dot_radius))
    else:
        area = (dens.rect[2] - dens.rect[0]) * (dens.rect[3] - dens.rect[1])
        f99 = float(np.quantile(value, 0.99)) if len(value) else 1.0
        rho = n * f99 / dens.integral                      # samples per unit area there
        spacing = math.sqrt(2.0 / (math.sqrt(3.0) * max(rho, n / area)))  # hexagonal spacing
        r = np.full(len(value), args.dot_scale * 0.5 * spacing * px_per_unit)
    if args.variable_dots and len(value):
        f99 = float(np.quantile(value, 0.99))
        r *= np.clip(np.sqrt(value / f99), args.min_dot, 1.0)
    return r


def rasterize(xy, radii, W, H, chunk=20000):
    """Anti-aliased black discs on white: ink = max coverage, coverage = clip(r + 1/2 - d)."""
    from tqdm.auto import tqdm
    ink = np.zeros(H * W, np.float32)
    R = int(math.ceil(radii.max() + 1)) if len(radii) else 0
    oy, ox = np.mgrid[-R:R + 1, -R:R + 1]
    for lo in tqdm(range(0, len(xy), chunk), desc="rasterize", unit="chunk", leave=False):
        p, r = xy[lo:lo + chunk], radii[lo:lo + chunk]
        cx, cy = np.floor(p[:, 0]).astype(int), np.floor(p[:, 1]).astype(int)
        px = cx[:, None, None] + ox            # pixel columns around each dot
        py = cy[:, None, None] + oy
        d = np.hypot(px + 0.5 - p[:, 0, None, None], py + 0.5 - p[:, 1, None, None])
        cov = np.clip(r[:, None, None] + 0.5 - d, 0.0, 1.0).astype(np.float32)
        ok = (px >= 0) & (px < W) & (py >= 0) & (py < H) & (cov > 0)
        np.maximum.at(ink, (py * W + px)[ok], cov[ok])
    return 1.0 - ink.reshape(H, W)


def write_svg(path, xy, radii, W, H):
    with open(path, "w") as f:
        f.write(f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}">\n'
                f'<rect width="{W}" height="{H}" fill="white"/>\n<g fill="black">\n')
        f.writelines(f'<circle cx="{x:.2f}" cy="{y:.2f}" r="{r:.2f}"/>\n' for (x, y), r in zip(xy, radii))
        f.write("</g>\n</svg>\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("image", nargs="?", help="any OpenImageIO-readable image (default: a synthetic test image)")
    ap.add_argument("--n", type=float, default=20000, help="expected number of dots (default 20000)")
    ap.add_argument("--gamma", type=float, default=1.0, help="density = luminance^gamma after inversion")
    ap.add_argument("--no-invert", action="store_true", help="bright = dense (default: dark = dense)")
    ap.add_argument("--size", type=int, default=1024, help="output pixels along the longer side")
    ap.add_argument("--dot-radius", type=float, default=None, help="fixed dot radius in output pixels")
    ap.add_argument("--dot-scale", type=float, default=0.8, help="automatic radius, relative (default 0.8)")
    ap.add_argument("--variable-dots", action="store_true", help="dot radius grows with the local density")
    ap.add_argument("--min-dot", type=float, default=0.35, help="smallest variable dot, relative (default 0.35)")
    ap.add_argument("--table", default=None, help="ART table name or file (default: the shipped default)")
    ap.add_argument("--method", choices=("drjit", "numpy"), default="drjit")
    ap.add_argument("--out", default="results/stipple")
    ap.add_argument("--name", default=None, help="output file stem (default: the image's stem)")
    a = ap.parse_args(argv)
    from argcheck import check, writable_folder
    check(ap, writable_folder(a.out, "--out"),
          a.name is not None and (not a.name or "/" in a.name or a.name in (".", "..")) and
          f"--name must be a file stem (no folder), got {a.name!r}",
          a.image is not None and not Path(a.image).is_file() and f"image {a.image!r} is not a file")

    from tqdm.auto import tqdm

    from art_core import load_table, random_table, tables
    from art_core.adaptive import Density, adaptive_sample, adaptive_sample_np, synthetic_image

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    name = a.name or (Path(a.image).stem if a.image else "synthetic")
    try:
        if a.size < 16 or a.size > 16384:
            raise ValueError(f"--size must be in [16, 16384], got {a.size}")
        if a.dot_radius is not None and not a.dot_radius > 0:
            raise ValueError("--dot-radius must be positive")
        if not (a.dot_scale > 0 and 0 < a.min_dot <= 1):
            raise ValueError("--dot-scale must be positive and --min-dot in (0, 1]")
        if a.table is None and not tables():
            print("note: no shipped table; using a white-noise random table (random_table(21, 2))", file=sys.stderr)
            table = random_table(21, 2)
        else:
            table = load_table(a.table)
        if a.image:
            dens = Density(a.image, gamma=a.gamma, invert=not a.no_invert)
        else:
            img = synthetic_image(512)
            write_png(out / f"{name}_input.png", img)
            dens = Density(img, gamma=a.gamma, invert=not a.no_invert)
        with tqdm(total=1, desc=f"sample {a.n:.0f} dots", leave=False) as bar:
            fn = adaptive_sample if a.method == "drjit" else adaptive_sample_np
            s = fn(dens, a.n, table=table)
            bar.update()
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2

    x0, y0, x1, y1 = dens.rect
    scale = a.size / max(x1 - x0, y1 - y0)           # output pixels per domain unit
    W, H = max(1, round((x1 - x0) * scale)), max(1, round((y1 - y0) * scale))
    xy = np.stack([(s.points[:, 0] - x0) * scale, (y1 - s.points[:, 1]) * scale], -1)  # y down
    radii = dot_radii(s.value, a.n, dens, scale, a)
    write_svg(out / f"{name}.svg", xy, radii, W, H)
    write_png(out / f"{name}.png", rasterize(xy, radii, W, H))
    print(f"{len(s)} dots (target {a.n:.0f}), table {table.name}, radius {radii.mean():.2f} px (mean)")
    for ext in ("svg", "png"):
        print(out / f"{name}.{ext}")
    return 0


if __name__ == "__main__":
    sys.exit(checkout.run(main))
