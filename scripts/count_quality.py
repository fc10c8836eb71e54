#!/usr/bin/env python
"""One pixel's point set at sample counts with and without a power of two: ART against Mitsuba.

    python scripts/count_quality.py                               # N = 3 4 8 9 16 25 49 64 100
    python scripts/count_quality.py --N 8 9 16 25 --sets 512 --out /tmp/cq

For every N in ``--N`` and sampler in ``--samplers`` (default ``art``, ``multijitter``,
``orthogonal``, ``stratified``, ``independent``; each only where it renders N itself:
``sample_count()`` after loading), the N points a pixel's light dimension receives under
``direct`` with one light sample per pixel sample (``mitsuba_art.capture.light_samples``),
over ``--sets`` pixels (independent randomizations):

* ``occupancy``: the mean fraction of the N one-dimensional strata of each axis that hold
  a point (1.0: N-rooks);
* ``jitter``: the mean fraction of the ``s x t`` cells (``s t = N``, ``s`` the largest
  divisor <= sqrt(N)) that hold a point (1.0: jittered);
* integration MSE of half-planes (the shadow-edge proxy), disks and Gaussians, the same
  functions for every sampler (:func:`art_core.analysis.integration_mse`), and the ratio
  to the best Mitsuba sampler at that N;
* the mean normalized minimum distance (non-toroidal).

Writes ``count_quality.csv``, ``count_quality.json`` and ``count_quality.md`` to ``--out``
(default ``results/count_quality/``) and prints the Markdown.

With ``--render SCENE ...`` it renders instead: each scene under ``direct`` with one light
sample per pixel sample at ``--res``, ``--seeds`` seeds per (sampler, N), MSE against the
mean of ``--ref-renders`` renders of Mitsuba's ``multijitter`` at ``--ref-spp`` (cached in
``--out``), and the ratio to the best Mitsuba sampler that renders N (``renders.csv``,
``renders.json``, ``renders.md``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
from checkout import ROOT  # this checkout's art_core and mitsuba_art, not an installed copy

from art_core import analysis

NS = (3, 4, 8, 9, 16, 25, 49, 64, 100)
SAMPLERS = ("art", "multijitter", "orthogonal", "stratified", "independent")
MITSUBA = ("multijitter", "orthogonal", "stratified", "independent")
KINDS = ("halfplane", "disk", "gaussian")


def _plugin():
    """``mitsuba_art`` from this checkout (as tests/conftest.py loads it), the variant set."""
    import importlib.util

    import mitsuba as mi
    if "mitsuba_art" not in sys.modules:
        spec = importlib.util.spec_from_file_location("mitsuba_art", ROOT / "plugin" / "__init__.py",
                                                      submodule_search_locations=[str(ROOT / "plugin")])
        sys.modules["mitsuba_art"] = module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    if mi.variant() is None:
        mi.set_variant("llvm_ad_rgb")
    return sys.modules["mitsuba_art"]


def grid(N):
    """``(s, t)``, ``s t = N``, ``s`` the largest divisor of N at most sqrt(N)."""
    s = next(d for d in range(math.isqrt(N), 0, -1) if N % d == 0)
    return s, N // s


def renders(sampler, N):
    """Whether Mitsuba's (or ART's) ``sampler`` renders ``sample_count`` N as given."""
    import mitsuba as mi
    _plugin()
    return mi.load_dict({"type": sampler, "sample_count": N}).sample_count() == N


def pixel_sets(sampler, N, sets, seed=0, desc=None):
    """(sets, N, 2): the light dimension (dimension 1, after the film position) of
    ``sets`` pixels.  ART through ``light_samples``; Mitsuba's samplers numbered one
    pixel per N lanes (``set_samples_per_wavefront``)."""
    import mitsuba as mi
    mia = _plugin()
    desc = dict(desc or {"type": sampler})
    if desc["type"].startswith("art"):
        from mitsuba_art.capture import light_samples
        del mia
        return light_samples(desc, N, 1, pixels=sets, seed=seed)[:, :, 0].astype(np.float64)
    s = mi.load_dict({**desc, "sample_count": N})
    s.set_samples_per_wavefront(N)
    s.seed(seed, N * sets)
    s.next_2d()
    p = s.next_2d()
    v = np.stack([np.array(p.x), np.array(p.y)], -1).reshape(sets, N, 2)
    return np.minimum(v.astype(np.float64), 1 - 2**-24)


def jitter_occupancy(pts):
    """Mean fraction of the ``s x t`` cells of :func:`grid` that hold a point."""
    R, N, _ = pts.shape
    s, t = grid(N)
    c = np.minimum((pts[..., 0] * s).astype(int), s - 1) * t + np.minimum((pts[..., 1] * t).astype(int), t - 1)
    return float(np.mean([len(np.unique(c[r])) for r in range(R)]) / N)


def evaluate(Ns=NS, samplers=SAMPLERS, sets=1024, n_functions=256, seed=0, art_descs=None):
    """One row per (N, sampler) that renders N.  ``art_descs``: extra ART variants as
    ``{row name: sampler dict}``."""
    rows = []
    variants = {s: {"type": s} for s in samplers}
    variants.update(art_descs or {})
    for N in Ns:
        for name, desc in variants.items():
            if not renders(desc["type"], N):
                continue
            pts = pixel_sets(name, N, sets, seed, desc)
            row = {"N": N, "sampler": name, "sets": sets, "occupancy": analysis.strata_occupancy(pts),
                   "jitter": jitter_occupancy(pts), "min_distance": analysis.mean_normalized_min_distance(pts)}
            for kind in KINDS:
                e = analysis.integration_mse(pts, kind, n_functions, rng=0)
                row[f"{kind}_mse"], row[f"{kind}_stderr"] = e.mse, e.stderr
            rows.append(row)
        here = [r for r in rows if r["N"] == N]
        for kind in KINDS:
            best = min((r[f"{kind}_mse"] for r in here if r["sampler"] in MITSUBA and r["sampler"] != "independent"),
                       default=float("nan"))
            for r in here:
                r[f"{kind}_vs_best"] = r[f"{kind}_mse"] / best
    return rows


def markdown(rows):
    lines = ["| N | sampler | 1D strata filled | s x t cells filled | half-plane MSE (/ best built-in) | "
             "disk MSE (/ best) | Gaussian MSE (/ best) | mean min dist |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        s, t = grid(r["N"])
        lines.append(f"| {r['N']} | {r['sampler']} | {100 * r['occupancy']:.1f} % | {100 * r['jitter']:.1f} % "
                     f"({s}x{t}) | " + " | ".join(f"{r[f'{k}_mse']:.2e} ({r[f'{k}_vs_best']:.2f})" for k in KINDS)
                     + f" | {r['min_distance']:.3f} |")
    return "\n".join(lines) + "\n"


def render_mse(scenes, Ns=NS, samplers=SAMPLERS, res=64, seeds=6, ref_spp=1024, ref_renders=4, out=None):
    """One row per (scene, N, sampler that renders N): MSE of one render against the
    reference, averaged over ``seeds``, with its standard error, and the ratio to the best
    Mitsuba sampler at N."""
    import drjit as dr
    import mitsuba as mi
    mia = _plugin()
    rows = []
    for scene in scenes:
        name = Path(scene).stem
        cache = Path(out or ".") / f"reference_{name}_{res}_{ref_spp}x{ref_renders}.npy"
        if cache.exists():
            ref = np.load(cache)
        else:
            sc = mia.load_file(scene, sampler="multijitter", spp=ref_spp, light_samples=1, res=res)
            ref = np.mean([np.array(mi.render(sc, seed=1000 + r)) for r in range(ref_renders)], axis=0)
            if out:
                np.save(cache, ref)
        for N in Ns:
            here = []
            for sampler in samplers:
                if not renders(sampler, N):
                    continue
                sc = mia.load_file(scene, sampler=sampler, spp=N, light_samples=1, res=res)
                errs = []
                for seed in range(seeds):
                    img = mi.render(sc, seed=seed)
                    dr.eval(img)
                    errs.append(float(np.mean((np.array(img) - ref) ** 2)))
                here.append({"scene": name, "N": N, "sampler": sampler, "mse": float(np.mean(errs)),
                             "mse_stderr": float(np.std(errs, ddof=1) / math.sqrt(seeds)), "seeds": seeds,
                             "res": res})
            best = min((r["mse"] for r in here if r["sampler"] in MITSUBA and r["sampler"] != "independent"),
                       default=float("nan"))
            for r in here:
                r["vs_best"] = r["mse"] / best
            rows += here
    return rows


def render_markdown(rows):
    lines = ["| scene | N | sampler | MSE ± s.e. (/ best built-in) |", "|---|---|---|---|"]
    lines += [f"| {r['scene']} | {r['N']} | {r['sampler']} | {r['mse']:.3e} ± {r['mse_stderr']:.1e} "
              f"({r['vs_best']:.2f}) |" for r in rows]
    return "\n".join(lines) + "\n"


def _write(out, stem, rows, md):
    out.mkdir(parents=True, exist_ok=True)
    with open(out / f"{stem}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (out / f"{stem}.json").write_text(json.dumps(rows, indent=1))
    (out / f"{stem}.md").write_text(md)
    print(md)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--N", type=int, nargs="+", default=list(NS))
    ap.add_argument("--samplers", default=",".join(SAMPLERS))
    ap.add_argument("--sets", type=int, default=1024, help="pixels (independent randomizations) per cell")
    ap.add_argument("--functions", type=int, default=256)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="results/count_quality")
    ap.add_argument("--render", nargs="+", metavar="SCENE", help="render these scene files instead")
    ap.add_argument("--res", type=int, default=64)
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--ref-spp", type=int, default=1024)
    ap.add_argument("--ref-renders", type=int, default=4)
    a = ap.parse_args(argv)
    samplers = tuple(s.strip() for s in a.samplers.split(",") if s.strip())
    out = Path(a.out)
    from argcheck import at_least, check, writable_folder
    unknown = [s for s in samplers if s not in SAMPLERS]
    check(ap, not samplers and f"--samplers: none given; accepted: {', '.join(SAMPLERS)}",
          unknown and f"--samplers: unknown {unknown}; accepted: {', '.join(SAMPLERS)}",
          [n for n in a.N if not 1 <= n <= 4096] and f"--N: each count must be in [1, 4096], got {a.N}",
          at_least(a.sets, 1, "--sets"), at_least(a.functions, 1, "--functions"), at_least(a.res, 8, "--res"),
          at_least(a.seeds, 2, "--seeds"), at_least(a.ref_spp, 1, "--ref-spp"),
          at_least(a.ref_renders, 2, "--ref-renders"),
          next((f"--render: scene {f!r} is not a file" for f in a.render or () if not Path(f).is_file()), None),
          writable_folder(out, "--out"))
    if a.render:
        out.mkdir(parents=True, exist_ok=True)
        rows = render_mse(a.render, a.N, samplers, a.res, a.seeds, a.ref_spp, a.ref_renders, out)
        _write(out, "renders", rows, render_markdown(rows))
        return 0
    rows = evaluate(a.N, samplers, a.sets, a.functions, a.seed)
    _write(out, "count_quality", rows, markdown(rows))
    return 0


if __name__ == "__main__":
    import checkout

    sys.exit(checkout.run(main))
