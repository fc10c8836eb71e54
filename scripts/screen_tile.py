#!/usr/bin/env python3
"""The 4 x 4 tile of the screen-space order's two lowest Morton digits, by a search.

The ``screen_space`` sampler numbers a block's pixels by their Morton code with every
base-4 digit permuted; outside the film its two lowest digits follow one fixed tile,
XORed with a constant per block (an Owen scramble absorbs the XOR, so each digit stays
uniform).  This script ranks the 36 tiles of that form (pairs of digit permutations up
to the XOR) in a model of soft-shadow pixels: pixel ``p`` integrates the half-plane
``(x - 1/2) cos a_p + (y - 1/2) sin a_p < t_p`` over the unit square, with ``a`` and ``t``
drifting smoothly across the screen, from ``spp`` points of one fully Owen-scrambled
Sobol (0,2)-sequence per block (the ``zsobol`` map above the tile).  The score is
``pmse1``, the mean square of the error image after a normalized Gaussian of sigma = 1
pixel, relative to Ahmed & Wonka's map (every digit hashed); lower is better.  With
``--film`` the model is the film's instead: one sample per pixel jitters its position,
and the image is a sum of straight edges across the block (the pixel's value is its
coverage).

    python scripts/screen_tile.py --spp 1,4 --trials 100
    python scripts/screen_tile.py --film --trials 60

write ``results/screen_tile/tiles.csv`` (``film_tiles.csv``): one row per tile and model.
"""
import argparse
import csv
import itertools
import sys
from pathlib import Path

import numpy as np
from checkout import ROOT  # noqa: F401  (this checkout's art_core and mitsuba_art)
from scipy.ndimage import gaussian_filter

from art_core.scramble import owen_np
from art_core.sequence import sobol_np
from mitsuba_art.zsobol import morton_np

PERMS = np.array(list(itertools.permutations(range(4))))


def morton(x, y):
    return morton_np(x, y).astype(np.int64)


def tile_of(p0, p1):
    """The 16 chunk residues of the pixels (x, y) mod 4 (entry 4 y + x) of digit permutations p0, p1."""
    y, x = np.divmod(np.arange(16), 4)
    return p0[(y & 1) * 2 + (x & 1)] | p1[(y >> 1) * 2 + (x >> 1)] << 2


class Model:
    """One block of soft-shadow pixels at ``spp`` samples (``K`` Morton levels)."""

    def __init__(self, spp, scale, phase):
        self.spp, self.m = spp, spp.bit_length() - 1
        self.K = {1: 6, 4: 5, 16: 4}[spp]
        y, x = np.divmod(np.arange(4 ** self.K), 1 << self.K)
        self.x, self.y, self.code = x, y, morton(x, y)
        self.a = np.pi * (np.sin(x / scale * 1.3 + 0.7) + np.cos(y / scale * 0.8 + x / scale * 0.3)) + phase
        self.t = 0.3 * np.sin(y / scale * 0.9 + x / scale * 0.4 + phase)
        g = (np.arange(100) + 0.5) / 100
        gx, gy = (v.ravel() - 0.5 for v in np.meshgrid(g, g))
        self.area = np.array([np.mean(gx * np.cos(a) + gy * np.sin(a) < t) for a, t in zip(self.a, self.t)])

    def chunks(self, rng, tile):
        """Every pixel's chunk: the Morton digits hashed per parent (Ahmed & Wonka), the
        lowest two from ``tile`` XORed with a random constant when given."""
        low = 2 if tile is not None else 0
        out = np.zeros_like(self.code)
        for level in range(low, self.K):
            d, parent = (self.code >> 2 * level) & 3, self.code >> (2 * level + 2)
            _, inv = np.unique(parent, return_inverse=True)
            out |= PERMS[rng.integers(24, size=inv.max() + 1)][inv, d] << 2 * level
        if tile is not None:
            out |= tile[(self.y % 4) * 4 + self.x % 4] ^ rng.integers(16)
        return out

    def pmse1(self, tile, trials, seed):
        rng = np.random.default_rng(seed)
        out = []
        for _ in range(trials):
            j = rng.permuted(np.tile(np.arange(self.spp), (self.code.size, 1)), axis=1)
            X, Y = (V - 0.5 for V in sobol_points((self.chunks(rng, tile)[:, None] << self.m) | j, rng))
            f = (X * np.cos(self.a)[:, None] + Y * np.sin(self.a)[:, None] < self.t[:, None]).mean(1)
            e = (f - self.area).reshape(1 << self.K, 1 << self.K)
            out.append(np.mean(gaussian_filter(e, 1.0, mode="wrap") ** 2))
        return float(np.mean(out))


class FilmModel(Model):
    """One block of pixels at 1 spp whose integrand is the image over the pixel's square:
    six straight edges at random angles and offsets (``seed``), of weights 0.3 ... 0.8."""

    def __init__(self, seed):
        self.spp, self.m, self.K = 1, 0, 6
        y, x = np.divmod(np.arange(4 ** self.K), 1 << self.K)
        self.x, self.y, self.code = x, y, morton(x, y)
        rng = np.random.default_rng(seed)
        self.edges = [(rng.uniform(0, 2 * np.pi), rng.uniform(-20, 20)) for _ in range(6)]
        g = (np.arange(32) + 0.5) / 32
        gx, gy = (v.ravel() for v in np.meshgrid(g, g))
        self.area = np.array([self.image(px + gx, py + gy).mean() for px, py in zip(x, y)])

    def image(self, X, Y):
        c = 1 << (self.K - 1)
        return sum((0.3 + 0.1 * k) * ((X - c) * np.cos(a) + (Y - c) * np.sin(a) < t)
                   for k, (a, t) in enumerate(self.edges))

    def pmse1(self, tile, trials, seed):
        rng = np.random.default_rng(seed)
        out = []
        for _ in range(trials):
            X, Y = sobol_points(self.chunks(rng, tile), rng)
            e = (self.image(self.x + X, self.y + Y) - self.area).reshape(1 << self.K, 1 << self.K)
            out.append(np.mean(gaussian_filter(e, 1.0, mode="wrap") ** 2))
        return float(np.mean(out))


def sobol_points(n, rng):
    """Points ``n`` of one Owen-scrambled Sobol (0,2)-sequence in
    [0, 1)^2, a fresh scramble per call (:func:`art_core.scramble.owen_np`)."""
    n = np.asarray(n, dtype=np.uint64)
    seeds = rng.integers(0, 1 << 32, size=2, dtype=np.uint64)
    return (owen_np(sobol_np(n, d, 32), s).astype(np.float64) * 2.0 ** -32 for d, s in zip((0, 1), seeds))


MODELS = ((30.0, 0.0), (10.0, 1.0))  # (scale in pixels, phase) of the drifting half-planes


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spp", default="1,4", help="comma-separated sample counts (1, 4, 16)")
    ap.add_argument("--trials", type=int, default=100, help="renders of the model per tile")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--film", action="store_true", help="the film's model (1 spp; three images of edges)")
    ap.add_argument("--out", default="results/screen_tile")
    args = ap.parse_args(argv)
    from argcheck import at_least, check, writable_folder
    try:
        spps = [int(s) for s in args.spp.split(",") if s.strip()]
    except ValueError:
        spps = []
    check(ap, (not spps or any(s not in (1, 4, 16) for s in spps)) and
          f"--spp: comma-separated counts, each 1, 4 or 16, got {args.spp!r}",
          at_least(args.trials, 1, "--trials"), writable_folder(args.out, "--out"))
    from tqdm import tqdm
    tiles = [(tuple(map(int, p0)), tuple(map(int, p1))) for p0 in PERMS if p0[0] == 0 for p1 in PERMS if p1[0] == 0]
    models = ([({"spp": 1, "image": s}, lambda s=s: FilmModel(s)) for s in range(3)] if args.film else
              [({"spp": spp, "scale": sc, "phase": ph}, lambda a=(spp, sc, ph): Model(*a))
               for spp, (sc, ph) in itertools.product(spps, MODELS)])
    rows = []
    for info, make in tqdm(models, desc="models"):
        model = make()
        hashed = model.pmse1(None, args.trials, args.seed)
        for p0, p1 in tqdm(tiles, desc=" ".join(f"{k} {v:g}" for k, v in info.items()), leave=False):
            v = model.pmse1(tile_of(np.array(p0), np.array(p1)), args.trials, args.seed)
            rows.append({**info, "p0": "".join(map(str, p0)), "p1": "".join(map(str, p1)), "pmse1": v,
                         "pmse1_vs_hashed": v / hashed})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = "film_tiles.csv" if args.film else "tiles.csv"
    with open(out / name, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    score = {}
    for r in rows:
        score.setdefault((r["p0"], r["p1"]), []).append(r["pmse1_vs_hashed"])
    best = sorted(score.items(), key=lambda kv: np.exp(np.mean(np.log(kv[1]))))
    print("tile (p0, p1): pmse1 / hashed per model, best first")
    for (p0, p1), v in best[:5]:
        print(f"  {p0} {p1}: " + " ".join(f"{x:.3f}" for x in v))
    print(f"  ... worst {best[-1][0]}: " + " ".join(f"{x:.3f}" for x in best[-1][1]))
    print(f"tiles          {out / name}")
    return 0


if __name__ == "__main__":
    import checkout

    sys.exit(checkout.run(main))
