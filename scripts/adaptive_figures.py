#!/usr/bin/env python3
"""Adaptive-sampling figures of the ART paper (§5.2): Figs. 6, 7, 8 and a density check.

    python scripts/adaptive_figures.py [--table NAME] [--n 4000] [--out results/adaptive]

Writes to --out (default results/adaptive/):

* fig6_quadratic_ramp.png -- (a) the density map x^2 over the unit square, then the
  adaptive ART set of each table (2x2 and 4x4 progressive ART, as in Fig. 6 (d), (f) --
  without the supplementary post-optimization);
* fig7_dynamic_range.png -- importance sampling of a density spanning 4 orders of
  magnitude (log-Gaussian bump, 10^-4 at the far corner): density, samples, and measured
  against target density per density decade;
* fig8_localized.png -- localized subdivision: a coarse set, and one region refined to
  16x the density (the coarse points stay; the new ones are the next of each sub-tile);
* ramp_density.png -- measured sample density against the target along the ramp
  (x-histogram, mean and spread over randomized sets), per table.

Tables: --table (repeatable; names or files).  Default: the shipped tables, plus a
white-noise random 4x4 table (random_table(21, 4)) when no 4x4 table is shipped --
labelled as such, since a random table shows the adaptive mechanism but not blue noise.
"""
import argparse
import sys
from pathlib import Path

import checkout  # noqa: F401  (this checkout's art_core and mitsuba_art, not an installed copy)
import numpy as np


def _figure(w, h):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def _points(ax, pts, title, s=1.5, color="k", rect=(0, 0, 1, 1)):
    ax.scatter(pts[:, 0], pts[:, 1], s=s, c=color, linewidths=0)
    ax.set_xlim(rect[0], rect[2])
    ax.set_ylim(rect[1], rect[3])
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=9)


def _label(table):
    random = table.provenance.get("builder", "").endswith("random_table")
    return f"{table.ratio}x{table.ratio} ART ({'random white-noise table' if random else table.name})"


def tables_for(args):
    from art_core import load_table, random_table, tables
    if args.table:
        return [load_table(t) for t in args.table]
    out = [load_table(t) for t in tables()]
    ratios = {t.ratio for t in out}
    for r in (2, 4):
        if r not in ratios:
            out.append(random_table(21, r))
    return sorted(out, key=lambda t: t.ratio)


def fig6(tables, n, out, sample):
    from art_core.adaptive import Density
    d = Density(lambda x, y: x * x)
    fig = _figure(3.2 * (1 + len(tables)), 3.6)
    ax = fig.add_subplot(1, 1 + len(tables), 1)
    g = (np.arange(256) + 0.5) / 256
    ax.imshow(np.tile(g ** 2, (256, 1)), cmap="gray_r", origin="lower", extent=(0, 1, 0, 1))
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title("(a) density x^2", fontsize=9)
    for i, t in enumerate(tables):
        s = sample(d, n, table=t)
        _points(fig.add_subplot(1, 1 + len(tables), i + 2), s.points,
                f"({chr(98 + i)}) {len(s)} samples\n{_label(t)}")
    fig.suptitle(f"Fig. 6: adaptive ART sampling of a quadratic density (target {n})", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    fig.savefig(out)


def fig7(tables, n, out, sample):
    from art_core.adaptive import Density, importance_sample
    c = (0.75, 0.6)
    d2max = max((cx - c[0]) ** 2 + (cy - c[1]) ** 2 for cx in (0, 1) for cy in (0, 1))

    def f(x, y):
        return 10.0 ** (-4.0 * ((x - c[0]) ** 2 + (y - c[1]) ** 2) / d2max)

    d = Density(f)
    t = tables[0]
    s = sample(d, n, table=t)
    fig = _figure(11, 3.8)
    ax = fig.add_subplot(1, 3, 1)
    g = (np.arange(256) + 0.5) / 256
    im = ax.imshow(np.log10(f(g[None, :], g[:, None])), origin="lower", extent=(0, 1, 0, 1), cmap="viridis")
    fig.colorbar(im, ax=ax, fraction=0.046, label="log10 density")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title("density: 4 orders of magnitude", fontsize=9)
    _points(fig.add_subplot(1, 3, 2), s.points, f"{len(s)} samples ({_label(t)})", s=0.8)
    # measured vs target per density decade, over randomized sets (importance_sample)
    ax = fig.add_subplot(1, 3, 3)
    edges = np.linspace(-4, 0, 9)
    area = _decade_areas(f, edges)
    reps = 16
    counts = np.zeros((reps, len(edges) - 1))
    for k in range(reps):
        r = importance_sample(d, n, table=t, seed=k)
        counts[k] = np.histogram(np.log10(f(r.points[:, 0], r.points[:, 1])), edges)[0]
    mid = (edges[:-1] + edges[1:]) / 2
    target = n * _decade_mass(f, edges) / d.integral / area
    meas = counts / (area + 1e-300)
    ok = area > 0
    ax.loglog(10 ** mid[ok], target[ok], "k-", label="target")
    ax.errorbar(10 ** mid[ok], meas.mean(0)[ok], yerr=meas.std(0)[ok], fmt="o", ms=4, label=f"measured ({reps} sets)")
    ax.set_xlabel("density (relative)")
    ax.set_ylabel("samples per unit area")
    ax.legend(fontsize=8)
    ax.set_title("measured vs target density", fontsize=9)
    fig.suptitle(f"Fig. 7: importance sampling over a large density range (target {n})", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    fig.savefig(out)


def _decade_grid(f, m=1024):
    g = (np.arange(m) + 0.5) / m
    return f(g[None, :], g[:, None]), 1.0 / (m * m)


def _decade_areas(f, edges):
    v, a = _decade_grid(f)
    return np.histogram(np.log10(v), edges)[0] * a


def _decade_mass(f, edges):
    v, a = _decade_grid(f)
    return np.histogram(np.log10(v), edges, weights=v)[0] * a


def fig8(tables, n, out, sample):
    from art_core.adaptive import Density
    d = Density(lambda x, y: 0.2 + x * x)
    region = (0.45, 0.25, 0.8, 0.6)
    fig = _figure(3.6 * len(tables), 3.9)
    for i, t in enumerate(tables):
        base = sample(d, n, table=t)
        fine = sample(d, 16 * n, table=t, region=region)
        x, y = base.points.T
        inside = (x >= region[0]) & (x < region[2]) & (y >= region[1]) & (y < region[3])
        ax = fig.add_subplot(1, len(tables), i + 1)
        new = ~np.isin(fine.keys, base.keys[inside])
        _points(ax, fine.points[new], "", s=0.8, color="tab:red")
        _points(ax, base.points, f"{_label(t)}\n{len(base)} + {int(new.sum())} in the region "
                                 f"(visited {fine.stats['visited']} sub-tiles)", s=2.5)
        ax.add_patch(_rect_patch(region))
    fig.suptitle("Fig. 8: localized subdivision (black: coarse set, red: added by refining the box to 16x)",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(out)


def _rect_patch(r):
    from matplotlib.patches import Rectangle
    return Rectangle((r[0], r[1]), r[2] - r[0], r[3] - r[1], fill=False, ec="tab:blue", lw=1)


def ramp_density(tables, n, out, reps=8):
    """Measured x-density of randomized adaptive sets against the ramp's target."""
    from tqdm.auto import tqdm

    from art_core.adaptive import Density, importance_sample
    d = Density(lambda x, y: x * x)
    bins = 32
    e = np.linspace(0, 1, bins + 1)
    mid = (e[:-1] + e[1:]) / 2
    target = n * np.diff(e ** 3) / 3 / d.integral / np.diff(e)
    fig = _figure(10, 4.2)
    ax, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    ax.plot(mid, target, "k-", lw=1.5, label="target  n x^2 / Z")
    for t in tables:
        h = np.array([np.histogram(importance_sample(d, n, table=t, seed=k).points[:, 0], e)[0]
                      for k in tqdm(range(reps), desc=f"ramp {t.ratio}x{t.ratio}", leave=False)]) / np.diff(e)
        ax.errorbar(mid, h.mean(0), yerr=h.std(0), fmt="o", ms=3, label=_label(t))
        with np.errstate(divide="ignore", invalid="ignore"):
            ax2.plot(mid, h.mean(0) / target, "o-", ms=3, label=_label(t))
    ax.set_xlabel("x")
    ax.set_ylabel("samples per unit area")
    ax.set_title(f"sample density along the ramp (n = {n}, {reps} randomized sets)", fontsize=9)
    ax.legend(fontsize=7)
    ax2.axhline(1, color="k", lw=1)
    ax2.set_ylim(0.5, 1.5)
    ax2.set_xlabel("x")
    ax2.set_ylabel("measured / target")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table", action="append", help="table name or file (repeatable)")
    ap.add_argument("--n", type=int, default=4000, help="target samples for Figs. 6 and 8 (default 4000)")
    ap.add_argument("--n7", type=int, default=20000, help="target samples for Fig. 7 (default 20000)")
    ap.add_argument("--method", choices=("drjit", "numpy"), default="numpy")
    ap.add_argument("--out", default="results/adaptive")
    a = ap.parse_args(argv)
    from argcheck import check, in_range, writable_folder
    check(ap, in_range(a.n, 1, 1 << 22, "--n"), in_range(a.n7, 1, 1 << 22, "--n7"), writable_folder(a.out, "--out"))
    from tqdm.auto import tqdm

    from art_core.adaptive import adaptive_sample, adaptive_sample_np
    sample = adaptive_sample if a.method == "drjit" else adaptive_sample_np
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        tabs = tables_for(a)
        jobs = [("fig6_quadratic_ramp.png", lambda p: fig6(tabs, a.n, p, sample)),
                ("fig7_dynamic_range.png", lambda p: fig7(tabs, a.n7, p, sample)),
                ("fig8_localized.png", lambda p: fig8(tabs, max(1, a.n // 4), p, sample)),
                ("ramp_density.png", lambda p: ramp_density(tabs, a.n, p))]
        for name, job in tqdm(jobs, desc="figures", unit="fig"):
            job(out / name)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for name, _ in jobs:
        print(out / name)
    return 0


if __name__ == "__main__":
    sys.exit(checkout.run(main))
