#!/usr/bin/env python
"""Quality report of ART tables: progressive sequences vs jittered and Owen-scrambled Sobol.

    python scripts/table_quality.py                          # every shipped table
    python scripts/table_quality.py --table art64_2x2 --tiles 128
    python scripts/table_quality.py --table /tmp/tables/x.npz --out /tmp/q --no-figures

For every table and N in ``--N`` (default 4 16 64 100 256 500 1024): the first N samples of
``--tiles`` random top-level tiles with random symmetries (``art_core.sequence.sample_np``);
their half-plane integration MSE (``analysis.integration_mse``, the shadow-edge proxy) next to
jittered sampling (square N only) and Owen-scrambled Sobol at the same N, with ratios; their
mean normalized minimum distance (non-toroidal).  Per table also the normalized minimum distance
of the level-0 tiling of the whole periodic environment (toroidal), before snapping (Algorithm 1
alone, rerun from the table's recorded seed; and, when ``build_tables.py`` left it, the last
iteration of the build before its snap) and after (the table), and a Fig. 10-style figure
(point set, spectrum, radial power, anisotropy) before and after snapping.

Writes ``quality.csv``, ``quality.json``, ``quality.md`` and ``<table>_fig10.png`` to ``--out``
(default ``results/table_quality/``) and prints the Markdown.  The bars checked are those of the
project's issue 3: MSE <= jittered at every square N; <= 1.25x Owen-Sobol at every N >= 16
(<= 1.5x at N = 4); mean normalized min distance >= 0.40 at every N; level-0 environment
>= 0.60 after snapping.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from art_core import analysis, load_table, tables  # noqa: E402
from art_core.lattice import environment_points  # noqa: E402
from art_core.sequence import sample_np  # noqa: E402

NS = (4, 16, 64, 100, 256, 500, 1024)
BARS = {"jittered": 1.0, "sobol": 1.25, "sobol_n4": 1.5, "min_distance": 0.40, "environment": 0.60}


def sequences(table, N, tiles, rng):
    """(tiles, N, 2): the first N samples of random tiles under random symmetries."""
    tile = rng.integers(table.size, size=tiles)
    sym = rng.integers(8, size=tiles)
    return sample_np(table, tile[:, None], np.arange(N)[None, :], sym[:, None])


def evaluate(table, Ns=NS, tiles=128, n_functions=256, seed=0):
    """One row per N: MSE of the table, jittered, Sobol (mean and standard error), ratios,
    mean normalized min distance."""
    rng = np.random.default_rng(seed)
    rows = []
    for N in Ns:
        pts = sequences(table, N, tiles, rng)
        art = analysis.integration_mse(pts, "halfplane", n_functions, rng=0)
        sob = analysis.integration_mse(analysis.sobol_owen(N, rng=rng, n_sets=tiles), "halfplane", n_functions, rng=0)
        square = math.isqrt(N) ** 2 == N
        jit = (analysis.integration_mse(analysis.jittered(N, rng=rng, n_sets=tiles), "halfplane", n_functions, rng=0)
               if square else None)
        rows.append({
            "table": table.name, "N": N, "tiles": tiles,
            "mse": art.mse, "mse_stderr": art.stderr,
            "jittered_mse": jit.mse if jit else None, "jittered_stderr": jit.stderr if jit else None,
            "sobol_mse": sob.mse, "sobol_stderr": sob.stderr,
            "ratio_jittered": art.mse / jit.mse if jit else None,
            "ratio_sobol": art.mse / sob.mse,
            "min_distance": analysis.mean_normalized_min_distance(pts),
        })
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


def bars(rows, env_after):
    """Each bar: met?, worst value, limit."""
    out = []
    for r in rows:
        N = r["N"]
        if r["ratio_jittered"] is not None:
            out.append({"bar": f"MSE <= jittered at N={N}", "value": r["ratio_jittered"], "limit": BARS["jittered"],
                        "met": r["ratio_jittered"] <= BARS["jittered"]})
        lim = BARS["sobol_n4"] if N < 16 else BARS["sobol"]
        out.append({"bar": f"MSE <= {lim}x Sobol at N={N}", "value": r["ratio_sobol"], "limit": lim,
                    "met": r["ratio_sobol"] <= lim})
        out.append({"bar": f"mean min distance >= 0.40 at N={N}", "value": r["min_distance"],
                    "limit": BARS["min_distance"], "met": r["min_distance"] >= BARS["min_distance"]})
    out.append({"bar": "environment min distance >= 0.60 after snapping", "value": env_after,
                "limit": BARS["environment"], "met": env_after >= BARS["environment"]})
    return out


def _f(x, fmt):
    return "-" if x is None else format(x, fmt)


def markdown(name, table, rows, env, checks):
    lines = [f"### {name}  ({table.m}x{table.m} IDs, {table.ratio}x{table.ratio} subdivision, "
             f"{rows[0]['tiles']} random tiles per N)", "",
             "| N | ART MSE | jittered MSE | Owen-Sobol MSE | ART / jittered | ART / Sobol | mean min dist |",
             "|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['N']} | {r['mse']:.3e} ± {r['mse_stderr']:.1e} | {_f(r['jittered_mse'], '.3e')} | "
                     f"{r['sobol_mse']:.3e} | {_f(r['ratio_jittered'], '.2f')} | {r['ratio_sobol']:.2f} | "
                     f"{r['min_distance']:.3f} |")
    lines += ["", "Level-0 environment tiling, normalized min distance (toroidal): "
              + ", ".join(f"{k} {_f(v, '.3f')}" for k, v in env.items()), ""]
    missed = [c for c in checks if not c["met"]]
    lines.append(f"Bars: {len(checks) - len(missed)}/{len(checks)} met"
                 + ("" if not missed else "; missed: " + "; ".join(
                     f"{c['bar']} ({c['value']:.3f} vs {c['limit']})" for c in missed)))
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table", action="append",
                    help="shipped table name or .npz path (repeatable; default: all shipped)")
    ap.add_argument("--N", type=int, nargs="+", default=list(NS), help="sequence lengths")
    ap.add_argument("--tiles", type=int, default=128, help="random tiles per N (>= 64)")
    ap.add_argument("--functions", type=int, default=256, help="half-planes per evaluation")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "table_quality")
    ap.add_argument("--no-figures", action="store_true")
    args = ap.parse_args(argv)
    if args.tiles < 64:
        ap.error("--tiles must be >= 64")
    names = args.table or tables()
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
        checks = bars(rows, env["after snapping (table)"])
        md.append(markdown(table.name, table, rows, env, checks))
        report[table.name] = {"rows": rows, "environment_min_distance": env, "bars": checks,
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
    sys.exit(main())
