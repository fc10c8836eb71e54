#!/usr/bin/env python
"""Quality report of a multi-class ART table over i x i windows (paper §4.1, §5.1, Fig. 5).

    python scripts/multiclass_quality.py                       # the shipped art_mc4_* table
    python scripts/multiclass_quality.py --table art_mc2_n15 --windows 512
    python scripts/multiclass_quality.py --table /tmp/t.npz --out /tmp/q

The sampler's ``multiclass`` mode (§5.1, Fig. 5e) gives pixel sample ``j`` class ``j``'s level-0
point in each tile of an ``i x i`` window of the periodic environment: ``k = i^2`` light samples
per class, ``c * k`` per pixel.  For random windows (``--windows`` of them, random origins) and
i in ``--window`` (default 2 4 8), each window scaled to the unit square:

* normalized minimum distance (``analysis.normalized_min_distance``, non-toroidal), mean over
  windows, of each class alone and of the union of the ``c`` classes;
* half-plane integration MSE (``analysis.integration_mse``) of each class's ``k`` points and of
  the union's ``c * k`` points;

next to *tiled ART* (the default single-class table ``--tiled``, art64_2x2: the first ``c``
samples of each window tile's progressive sequence, ``art_core.sequence.sample_np``, sample
``j`` = "class" ``j``, as the sampler's ``tiled`` mode delivers them), Owen-scrambled Sobol
(``analysis.sobol_owen``; ``k`` points per class, ``c * k`` for the union) and white noise.
Class columns are means over the ``c`` classes.

Bars: each class blue noise (mean min distance >= 0.40 at every i, well above
white noise), and the union's min distance and MSE at least as good as tiled ART's union.
Writes ``multiclass_quality.{csv,json,md}`` to ``--out`` (default ``results/multiclass_quality/``)
and prints the Markdown.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np
from checkout import ROOT  # this checkout's art_core and mitsuba_art, not an installed copy

from art_core import analysis, load_table, tables
from art_core.lattice import cell_ids_np
from art_core.sequence import sample_np

WINDOWS = (2, 4, 8)
CLASS_MIN_DISTANCE = 0.40


def windows(table, i, count, rng, classes=None, tiled=False):
    """(count, C, i*i, 2): per random window of the periodic environment and class, the points of
    its i*i tiles scaled to [0, 1)^2.  Multi-class: class j's level-0 point; ``tiled``: the j-th
    sample of each tile's progressive sequence (``classes`` of them)."""
    C = table.classes if classes is None else int(classes)
    if not tiled and C > table.classes:
        raise ValueError(f"table {table.name!r} has {table.classes} classes, asked for {C}")
    origin = rng.integers(table.period, size=(count, 2))
    Y, X = np.divmod(np.arange(i * i), i)
    tx, ty = origin[:, 0, None] + X, origin[:, 1, None] + Y                 # (count, i*i)
    tile = cell_ids_np(table, tx, ty, periodic=True)
    out = np.empty((count, C, i * i, 2))
    for j in range(C):
        p = sample_np(table, tile, np.full_like(tile, j)) if tiled else table.points[tile, j]
        out[:, j] = (np.stack([X, Y], -1)[None] + p) / i
    return np.minimum(out, np.nextafter(1.0, 0.0))


def _metrics(sets, n_functions):
    """sets (R, C, k, 2) -> class means and union numbers."""
    R, C, k, _ = sets.shape
    cls_md = [analysis.mean_normalized_min_distance(sets[:, j]) for j in range(C)] if k >= 2 else [np.nan] * C
    cls_mse = [analysis.integration_mse(sets[:, j], "halfplane", n_functions, rng=0) for j in range(C)]
    union = sets.reshape(R, C * k, 2)
    u_mse = analysis.integration_mse(union, "halfplane", n_functions, rng=0)
    return {"class_min_distance": float(np.mean(cls_md)), "class_min_distance_worst": float(np.min(cls_md)),
            "union_min_distance": analysis.mean_normalized_min_distance(union),
            "class_mse": float(np.mean([e.mse for e in cls_mse])),
            "class_mse_stderr": float(np.sqrt(np.mean([e.stderr ** 2 for e in cls_mse]) / C)),
            "union_mse": u_mse.mse, "union_mse_stderr": u_mse.stderr}


def evaluate(table, tiled, Ws=WINDOWS, count=256, n_functions=256, seed=0):
    """One row per (window size, sampler)."""
    rng = np.random.default_rng(seed)
    C = table.classes
    rows = []
    for i in Ws:
        k = i * i
        sets = {"ART multi-class": windows(table, i, count, rng),
                "ART tiled": windows(tiled, i, count, rng, classes=C, tiled=True)}
        sob_k = analysis.sobol_owen(k, rng=rng, n_sets=count * C).reshape(count, C, k, 2)
        sob_u = analysis.sobol_owen(C * k, rng=rng, n_sets=count).reshape(count, C, k, 2)
        wn = analysis.white_noise(C * k, rng=rng, n_sets=count).reshape(count, C, k, 2)
        for name, s in sets.items():
            rows.append(dict(sampler=name, window=i, k=k, classes=C, windows=count, **_metrics(s, n_functions)))
        a, b = _metrics(sob_k, n_functions), _metrics(sob_u, n_functions)
        rows.append(dict(sampler="Owen-Sobol", window=i, k=k, classes=C, windows=count,
                         **{key: v for key, v in a.items() if key.startswith("class")},
                         **{key: v for key, v in b.items() if key.startswith("union")}))
        rows.append(dict(sampler="white noise", window=i, k=k, classes=C, windows=count, **_metrics(wn, n_functions)))
    return rows


def bars(rows):
    out = []
    by = {(r["sampler"], r["window"]): r for r in rows}
    for i in sorted({r["window"] for r in rows}):
        mc, td = by[("ART multi-class", i)], by[("ART tiled", i)]
        if mc["k"] >= 4:
            out.append({"bar": f"i={i}: every class min distance >= {CLASS_MIN_DISTANCE}",
                        "value": mc["class_min_distance_worst"], "limit": CLASS_MIN_DISTANCE,
                        "met": mc["class_min_distance_worst"] >= CLASS_MIN_DISTANCE})
        out.append({"bar": f"i={i}: union min distance >= tiled ART's", "value": mc["union_min_distance"],
                    "limit": td["union_min_distance"], "met": mc["union_min_distance"] >= td["union_min_distance"]})
        out.append({"bar": f"i={i}: union MSE <= tiled ART's", "value": mc["union_mse"],
                    "limit": td["union_mse"], "met": mc["union_mse"] <= td["union_mse"]})
    return out


def markdown(table, tiled, rows, checks):
    r0 = rows[0]
    lines = [f"### {table.name}: {table.classes} classes, {table.m}x{table.m} IDs, environment "
             f"{table.period}x{table.period}; {r0['windows']} random i x i windows per i", "",
             f"Class columns: mean over the {table.classes} classes of k = i² points (worst class in "
             f"brackets); union: c·k points. Min distance: normalized, non-toroidal, mean over windows. "
             f"Tiled ART: {tiled.name}, first {table.classes} samples of each tile's sequence.", "",
             "| i | k | sampler | class min dist | union min dist | class MSE | union MSE |",
             "|---:|---:|---|---:|---:|---:|---:|"]
    for r in rows:
        cm = "-" if np.isnan(r["class_min_distance"]) else \
            f"{r['class_min_distance']:.3f} ({r['class_min_distance_worst']:.3f})"
        lines.append(f"| {r['window']} | {r['k']} | {r['sampler']} | {cm} | {r['union_min_distance']:.3f} | "
                     f"{r['class_mse']:.3e} | {r['union_mse']:.3e} ± {r['union_mse_stderr']:.1e} |")
    missed = [c for c in checks if not c["met"]]
    lines += ["", f"Bars: {len(checks) - len(missed)}/{len(checks)} met"
              + ("" if not missed else "; missed: " + "; ".join(
                  f"{c['bar']} ({c['value']:.4g} vs {c['limit']:.4g})" for c in missed))]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table", help="multi-class table (shipped name or .npz; default: the shipped art_mc4_*)")
    ap.add_argument("--tiled", default="art64_2x2", help="single-class table for tiled ART (default art64_2x2)")
    ap.add_argument("--window", type=int, nargs="+", default=list(WINDOWS), help="window sizes i (k = i^2)")
    ap.add_argument("--windows", type=int, default=512, help="random windows per i (>= 32)")
    ap.add_argument("--functions", type=int, default=256, help="half-planes per evaluation")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "multiclass_quality")
    args = ap.parse_args(argv)
    if args.windows < 32:
        ap.error("--windows must be >= 32")
    if any(not 1 <= i <= 16 for i in args.window):
        ap.error(f"--window sizes must be in [1, 16], got {args.window}")
    from argcheck import at_least, check, writable_folder
    check(ap, at_least(args.functions, 1, "--functions"), writable_folder(args.out, "--out"))
    name = args.table or next((t for t in tables() if t.startswith("art_mc4_")), None)
    if name is None:
        ap.error("no shipped art_mc4_* table; pass --table")
    try:
        table, tiled = load_table(name), load_table(args.tiled)
    except (ValueError, OSError) as e:
        ap.error(str(e))
    if table.classes < 2:
        ap.error(f"table {table.name!r} has one class")
    if tiled.classes != 1:
        ap.error(f"--tiled table {tiled.name!r} must be single-class")
    rows = evaluate(table, tiled, args.window, args.windows, args.functions, args.seed)
    checks = bars(rows)
    text = markdown(table, tiled, rows, checks)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "multiclass_quality.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (args.out / "multiclass_quality.json").write_text(json.dumps(
        {"table": table.name, "tiled": tiled.name, "rows": rows, "bars": checks,
         "provenance_seed": table.provenance.get("seed")}, indent=1))
    (args.out / "multiclass_quality.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    import checkout

    sys.exit(checkout.run(main))
