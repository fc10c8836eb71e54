#!/usr/bin/env python
"""Quality report of ART tables: progressive sequences against Owen-Sobol, multijitter, jittered.

    python scripts/table_quality.py                          # every shipped table
    python scripts/table_quality.py --table art64_2x2 --tiles 128
    python scripts/table_quality.py --table /tmp/tables/x.npz --out /tmp/q --no-figures

For every table and N in ``--N`` (default 4 16 64 256 1024): the first N samples of ``--tiles``
random top-level tiles with random symmetries, as the table holds them and as the ``art``
sampler delivers them (net projections; ``randomize=owen``, the default, and ``digits``: a
digital shift below the level at which a sample is uniform, with or without the nested
scramble of every digit below; and the default without the table's spaced net
flips, ``closest flips``; and the dimensions after the film's, ``light dimensions``: the table's
light variant; and one pixel's chunk of a block's sequence under ``screen_space``, ``screen_space
chunk``), next to Owen-scrambled Sobol, one pixel of
Mitsuba's ``multijitter`` and jittered sampling (square N):
integration MSE of half-planes (the shadow-edge proxy), Gaussians and linear ramps (the same
functions for every sampler), the fraction of filled 1D strata, and the mean normalized minimum
distance (non-toroidal).  Per table also the normalized minimum distance of the level-0 tiling
of the periodic environment (toroidal) before and after snapping, and a Fig. 10-style figure.

Writes ``quality.csv``, ``quality.json``, ``quality.md`` and ``<table>_fig10.png`` to ``--out``
(default ``results/table_quality/``) and prints the Markdown, with the point-set bars of the
unbiased low-discrepancy sampler (every 1D stratum filled; half-plane <= 1.1x and Gaussian <=
1.25x Owen-Sobol; ramp <= 1.25x multijitter; min distance >= Owen-Sobol + 0.10 and >= 0.30).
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

from art_core import analysis, load_table, tables
from art_core.flips import light_table
from art_core.lattice import environment_points
from art_core.sequence import sample_np

NS = (4, 16, 64, 256, 1024)
DEFAULT_ROW = "ART (sampler: nets, randomize=owen)"           # what the art sampler delivers by default
DIGITS_ROW = "ART (sampler: nets, randomize=digits)"
CLOSEST_ROW = "ART (sampler: nets, closest flips)"              # the default without the spaced flips
LIGHT_ROW = "ART (sampler: light dimensions)"                   # dimensions 1, 2, ...: the light variant's flips
SCREEN_ROW = "ART (sampler: screen_space chunk)"                # one pixel's chunk of its block's sequence
KINDS = ("halfplane", "gaussian", "ramp")
#: The point-set bars of the unbiased low-discrepancy ART issue (for the shipped default).
BARS = {"occupancy": 1.0, "halfplane_vs_sobol": 1.1, "gaussian_vs_sobol": 1.25, "ramp_vs_multijitter": 1.25,
        "min_distance_over_sobol": 0.10, "min_distance": 0.30, "environment": 0.60}


def sequences(table, N, tiles, rng):
    """(tiles, N, 2) the first N samples of random tiles under random symmetries, and the
    (tile, symmetry) of each set."""
    tile = rng.integers(table.size, size=tiles)
    sym = rng.integers(8, size=tiles)
    return sample_np(table, tile[:, None], np.arange(N)[None, :], sym[:, None]), tile, sym


def randomized(table, N, tile, sym, rng, projections="nets", randomize="owen", spaced=True):
    """What the ``art`` sampler delivers (``projections='nets'``) for the same tiles and
    symmetries: each tile's projected N-set (``prefix_np``), the symmetry, and each axis
    digitally shifted below the level at which a sample is uniform (``uniform_bits``); with
    ``randomize='owen'`` every digit from the third shifted one down then
    nested-scrambled (``art_core.scramble.owen_digits_np``), as the sampler does.  ``spaced``:
    with the table's spaced net flips where it has them (``art_core.nets``)."""
    from art_core.sequence import prefix_np, uniform_bits
    bits = uniform_bits(table, N, projections=projections)
    return _shifted(prefix_np(table, N, projections, spaced=spaced)[tile], sym, bits, rng, owen=randomize == "owen")


def _shifted(P, sym, bits, rng, owen=True):
    """The sets ``P`` (``(sets, N, 2)`` 32-bit digits) as the sampler randomizes them: the
    symmetry ``sym`` per set, a digital shift of the digits below ``bits`` and, with ``owen``,
    the nested scramble of every digit from ``bits + 3`` down; the sampler's 24 digits, truncated."""
    from art_core.flips import SHARED_SHIFT_DIGITS
    from art_core.scramble import owen_digits_np
    from art_core.sequence import apply_symmetry_digits_np
    XY = apply_symmetry_digits_np(P[..., 0], P[..., 1], sym[:, None])
    keys = rng.integers(0, 2**32, size=(len(P), 1, 2), dtype=np.uint64) & np.uint64(0xFFFFFFFF >> bits)
    seeds = rng.integers(0, 2**32, size=(len(P), 1, 2), dtype=np.uint64)
    out = []
    for a, V in enumerate(XY):
        W = V.astype(np.uint64) ^ keys[..., a]
        if owen:
            W = owen_digits_np(W, min(bits + SHARED_SHIFT_DIGITS, 32), 32, seeds[..., a])
        out.append((W >> np.uint64(8)).astype(np.float64) * 2.0**-24)
    return np.stack(out, -1)


def screen_chunks(table, N, sets, rng):
    """What one pixel of ``screen_space=morton`` gets (one dimension): chunk ``c`` of a random
    screen tile's block sequence (``art_core.screen.screen_prefix_np``, ``c`` uniform over the
    block's 4^K chunks), under a random symmetry, the digital shift below the level at which
    a sample of the block is uniform and the nested scramble from its third digit down, as the
    sampler does."""
    from art_core.screen import screen_levels, screen_prefix_np, screen_uniform_bits
    K = screen_levels(N)
    F = screen_prefix_np(table, N)
    tile, chunk, sym = (rng.integers(k, size=sets) for k in (F.shape[0], 4 ** K, 8))
    P = F[tile[:, None], chunk[:, None] * N + np.arange(N)]
    return _shifted(P, sym, screen_uniform_bits(table, N), rng)


def multijitter(N, sets, seed=0):
    """(sets, N, 2): one pixel's N points from Mitsuba's ``multijitter`` per seed."""
    import mitsuba as mi
    if mi.variant() is None:
        mi.set_variant("llvm_ad_rgb")
    out = []
    s = mi.load_dict({"type": "multijitter", "sample_count": N})
    s.set_samples_per_wavefront(N)
    for r in range(sets):
        s.seed(seed + r, N)
        p = s.next_2d()
        out.append(np.stack([np.array(p.x), np.array(p.y)], -1))
    return np.minimum(np.array(out, dtype=np.float64), 1 - 2**-24)


def evaluate(table, Ns=NS, tiles=128, n_functions=256, seed=0):
    """One row per (N, sampler): the table's raw points, as the sampler randomizes them,
    Owen-scrambled Sobol, Mitsuba's multijitter and jittered sampling (square N); MSE for
    half-planes, Gaussians and linear ramps (the same functions for every sampler), 1D
    strata occupancy, mean normalized min distance."""
    rng = np.random.default_rng(seed)
    rows = []
    for N in Ns:
        raw, tile, sym = sequences(table, N, tiles, rng)
        keys = int(rng.integers(2**63))  # the same shift keys for both: identical where no digit is scrambled
        sets = {"ART (table points)": raw,
                DEFAULT_ROW: randomized(table, N, tile, sym, np.random.default_rng(keys), randomize="owen"),
                DIGITS_ROW: randomized(table, N, tile, sym, np.random.default_rng(keys), randomize="digits"),
                CLOSEST_ROW: randomized(table, N, tile, sym, np.random.default_rng(keys), spaced=False),
                LIGHT_ROW: randomized(light_table(table), N, tile, sym, np.random.default_rng(keys)),
                SCREEN_ROW: screen_chunks(table, N, tiles, np.random.default_rng(keys)),
                "Owen-Sobol": analysis.sobol_owen(N, rng=rng, n_sets=tiles),
                "multijitter (Mitsuba)": multijitter(N, tiles, seed)}
        if math.isqrt(N) ** 2 == N:
            sets["jittered"] = analysis.jittered(N, rng=rng, n_sets=tiles)
        for name, pts in sets.items():
            row = {"table": table.name, "N": N, "sampler": name, "sets": tiles}
            for kind in KINDS:
                e = analysis.integration_mse(pts, kind, n_functions, rng=0)
                row[f"{kind}_mse"], row[f"{kind}_stderr"] = e.mse, e.stderr
            row["occupancy"] = analysis.strata_occupancy(pts)
            row["min_distance"] = analysis.mean_normalized_min_distance(pts)
            rows.append(row)
        ref = {r["sampler"]: r for r in rows if r["N"] == N}
        for r in rows:
            if r["N"] == N:
                for kind, base in (("halfplane", "Owen-Sobol"), ("gaussian", "Owen-Sobol"),
                                   ("ramp", "multijitter (Mitsuba)")):
                    r[f"{kind}_vs_{'sobol' if base == 'Owen-Sobol' else 'multijitter'}"] = \
                        r[f"{kind}_mse"] / ref[base][f"{kind}_mse"]
    return rows


def environment_before(table):
    """Algorithm 1 alone (no snapping) from the table's recorded seed and parameters."""
    from art_core.optimize import Environment, Optimizer, latinize
    prov = table.provenance
    par = prov.get("parameters", {})
    if "seed" not in prov or "iterations" not in par:
        return None
    env = Environment(table.n, par.get("rho", 6))
    rng = np.random.default_rng(prov["seed"])
    points = rng.random((env.M, 2))
    opt = Optimizer(env, steps=par.get("steps", ("lloyd", "fpo")), k=par.get("k", 16))
    for it in range(par["iterations"]):
        points, _ = opt.sweep(points, rng)
        if par.get("latinize_every") and (it + 1) % par["latinize_every"] == 0:
            points = latinize(points, env.multiplicity, par.get("latinize_strength", 1.0))
    return env.unit_points(points)


def bars(rows, env_after, sampler=DEFAULT_ROW):
    """Each bar of the issue, for the randomized sequences the sampler delivers: met?, value, limit."""
    out = []
    for N in sorted({r["N"] for r in rows}):
        r = next(x for x in rows if x["N"] == N and x["sampler"] == sampler)
        sob = next(x for x in rows if x["N"] == N and x["sampler"] == "Owen-Sobol")
        for bar, value, limit, ok in (
                ("every 1D stratum filled", r["occupancy"], 1.0, r["occupancy"] >= 1.0),
                ("half-plane MSE <= 1.1x Owen-Sobol", r["halfplane_vs_sobol"], 1.1, r["halfplane_vs_sobol"] <= 1.1),
                ("Gaussian MSE <= 1.25x Owen-Sobol", r["gaussian_vs_sobol"], 1.25, r["gaussian_vs_sobol"] <= 1.25),
                ("ramp MSE <= 1.25x multijitter", r["ramp_vs_multijitter"], 1.25, r["ramp_vs_multijitter"] <= 1.25),
                ("min distance >= Owen-Sobol + 0.10 and >= 0.30", r["min_distance"],
                 max(0.30, sob["min_distance"] + 0.10), r["min_distance"] >= max(0.30, sob["min_distance"] + 0.10))):
            out.append({"bar": f"{bar} at N={N}", "value": value, "limit": limit, "met": bool(ok)})
    out.append({"bar": "environment min distance >= 0.60 after snapping", "value": env_after,
                "limit": BARS["environment"], "met": env_after >= BARS["environment"]})
    return out


def _f(x, fmt):
    return "-" if x is None else format(x, fmt)


def markdown(name, table, rows, env, checks):
    lines = [f"### {name}  ({table.m}x{table.m} IDs, {table.ratio}x{table.ratio} subdivision, "
             f"{rows[0]['sets']} random sequences per N)", "",
             "| N | sampler | half-plane MSE (/ Owen-Sobol) | Gaussian MSE (/ Owen-Sobol) | "
             "ramp MSE (/ multijitter) | 1D strata filled | mean min dist |",
             "|---:|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['N']} | {r['sampler']} | {r['halfplane_mse']:.2e} ({r['halfplane_vs_sobol']:.2f}) | "
                     f"{r['gaussian_mse']:.2e} ({r['gaussian_vs_sobol']:.2f}) | "
                     f"{r['ramp_mse']:.2e} ({r['ramp_vs_multijitter']:.2f}) | {100 * r['occupancy']:.0f} % | "
                     f"{r['min_distance']:.3f} |")
    lines += ["", "Level-0 environment tiling, normalized min distance (toroidal): "
              + ", ".join(f"{k} {_f(v, '.3f')}" for k, v in env.items()), ""]
    for label, c in checks.items():
        missed = [x for x in c if not x["met"]]
        lines.append(f"Bars ({label}): {len(c) - len(missed)}/{len(c)} met"
                     + ("" if not missed else "; missed: " + "; ".join(
                         f"{x['bar']} ({x['value']:.3f} vs {x['limit']:.3g})" for x in missed)))
    return "\n".join(lines) + "\n"


#: Longest sequence evaluated (``--tiles`` sets of N points and the integrands' N x functions arrays).
MAX_N = 1 << 14


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table", action="append",
                    help="shipped table name or .npz path (repeatable; default: all shipped)")
    ap.add_argument("--N", type=int, nargs="+", default=list(NS), help="sequence lengths")
    ap.add_argument("--tiles", type=int, default=64, help="random sequences per N (>= 32)")
    ap.add_argument("--functions", type=int, default=128, help="integrands of each kind per evaluation")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "table_quality")
    ap.add_argument("--no-figures", action="store_true")
    args = ap.parse_args(argv)
    from argcheck import at_least, check, writable_folder
    bad_n = [n for n in args.N if n < 4 or n & (n - 1) or n > MAX_N]
    check(ap, at_least(args.tiles, 32, "--tiles"), at_least(args.functions, 1, "--functions"),
          bad_n and f"--N: each length must be a power of two in [4, {MAX_N}], got {bad_n}",
          writable_folder(args.out, "--out"))
    names = args.table or tables()
    for name in names:
        try:
            load_table(name)
        except (ValueError, OSError) as e:
            ap.error(f"--table {name!r}: {e}")
    args.out.mkdir(parents=True, exist_ok=True)
    all_rows, report, md = [], {}, []
    for name in names:
        table = load_table(name)
        rows = evaluate(table, args.N, args.tiles, args.functions, args.seed)
        after = environment_points(table)
        before = environment_before(table)
        env = {"Algorithm 1 without snapping": analysis.normalized_min_distance(before, toroidal=True)
               if before is not None else None}
        side = ROOT / "results" / "build_tables" / f"{table.name}.unsnapped.npy"
        if side.is_file():
            from art_core.optimize import Environment
            u = np.load(side)[:, 0]
            e = Environment(table.n, table.provenance.get("parameters", {}).get("rho", 6))
            env["last build iteration before its snap"] = analysis.normalized_min_distance(
                e.unit_points(u), toroidal=True)
        env["after snapping (table)"] = analysis.normalized_min_distance(after, toroidal=True)
        checks = {"the sampler's default randomized sequences": bars(rows, env["after snapping (table)"]),
                  "randomize=digits": bars(rows, env["after snapping (table)"], DIGITS_ROW),
                  "closest flips": bars(rows, env["after snapping (table)"], CLOSEST_ROW),
                  "light dimensions": bars(rows, env["after snapping (table)"], LIGHT_ROW)}
        md.append(markdown(table.name, table, rows, env, checks))
        report[table.name] = {"rows": rows, "environment_min_distance": env,
                              "bars": checks["the sampler's default randomized sequences"],
                              "bars_digits": checks["randomize=digits"],
                              "bars_closest_flips": checks["closest flips"],
                              "bars_light_dimensions": checks["light dimensions"],
                              "provenance_seed": table.provenance.get("seed")}
        all_rows += rows
        if not args.no_figures:
            from art_core.plots import plot_pointset_comparison
            fig_rows = ([(before, "Algorithm 1, without snapping")] if before is not None else []) \
                + [(after, f"{table.name}, snapped (self-similar)")]
            plot_pointset_comparison(fig_rows, args.out / f"{table.name}_fig10.png", tile_grid=table.period,
                                     title=f"{table.name}: level-0 environment ({table.period}x{table.period} tiles)")
    with open(args.out / "quality.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(all_rows[0]))
        w.writeheader()
        w.writerows(all_rows)
    (args.out / "quality.json").write_text(json.dumps(report, indent=1))
    text = "\n".join(md)
    (args.out / "quality.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    import checkout

    sys.exit(checkout.run(main))
