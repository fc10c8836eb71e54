#!/usr/bin/env python3
"""One ART point set with its spectrum, radial power and anisotropy (paper Fig. 10 layout).

    python scripts/plot_pointset.py                          # level-0 tiling of the default table's environment
    python scripts/plot_pointset.py --progressive 4096       # the first 4096 samples of random sequences
    python scripts/plot_pointset.py --table art64_4x4 --out results/pointset.png

Also writes the point set as CSV and its statistics as JSON next to the PNG.
"""
import argparse
import json
import sys
from pathlib import Path

import checkout  # noqa: F401  (this checkout's art_core and mitsuba_art, not an installed copy)
import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table", default=None, help="shipped table name or file (default: the default table)")
    ap.add_argument("--progressive", type=int, default=0, metavar="N",
                    help="plot N samples of one randomized sequence instead of the environment tiling")
    ap.add_argument("--sets", type=int, default=16, help="sequences averaged in the spectrum (with --progressive)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="results/pointset.png")
    a = ap.parse_args(argv)
    from argcheck import at_least, check, in_range, writable_file
    check(ap, in_range(a.progressive, 0, 1 << 16, "--progressive"), at_least(a.sets, 1, "--sets"),
          writable_file(a.out, "--out"))

    import art_core
    from art_core.analysis import normalized_min_distance
    from art_core.lattice import environment_points
    from art_core.plots import plot_pointset_analysis

    table = art_core.load_table(a.table)
    if a.progressive:
        sets = np.stack([art_core.ART(table, seed=a.seed + s).random(a.progressive) for s in range(a.sets)])
        points, grid, what = sets, None, f"{a.progressive} progressive samples ({a.sets} sequences)"
    else:
        sets = environment_points(table)[None]
        points, grid, what = sets[0], table.period, f"level-0 tiling of the {table.period}² environment"
    out = Path(a.out)
    plot_pointset_analysis(points, out, title=f"{table.name}: {what}", tile_grid=grid)
    stats = {"table": table.name, "points": int(sets.shape[1]), "sets": int(sets.shape[0]),
             "normalized_min_distance": float(np.mean([normalized_min_distance(s, toroidal=not a.progressive)
                                                       for s in sets]))}
    np.savetxt(out.with_suffix(".csv"), sets[0], delimiter=",", header="x,y", comments="")
    out.with_suffix(".json").write_text(json.dumps(stats, indent=2))
    print(json.dumps(stats))
    print(f"wrote {out}, {out.with_suffix('.csv')}, {out.with_suffix('.json')}")


if __name__ == "__main__":
    sys.exit(checkout.run(main))
