#!/usr/bin/env python3
"""Paper Fig. 5: the p pixel-sample subsets of one pixel's shadow samples and their union.

For ldsampler, multijitter, progressive ART, tiled ART and (when a multi-class
table with p classes is shipped) multi-class ART, the k light samples of each of
the p pixel samples are captured from the sampler in the `direct` integrator's
order (mitsuba_art.capture), not recomputed.  Under each panel: the normalized
minimum distance (1.0 = hexagonal packing).

    python scripts/fig5_partition.py [--p 4] [--k 64] [--out results/fig5_partition.png]
"""
import argparse
import json
import sys
from pathlib import Path

import checkout  # noqa: F401  (this checkout's art_core and mitsuba_art, not an installed copy)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--p", type=int, default=4)
    ap.add_argument("--k", type=int, default=64)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--out", default="results/fig5_partition.png")
    a = ap.parse_args(argv)
    import math

    from argcheck import check, in_range, writable_file
    check(ap, in_range(a.p, 1, 64, "--p", "pixel samples"), in_range(a.k, 1, 1024, "--k", "light samples"),
          math.isqrt(a.k) ** 2 != a.k and f"--k must be a square (the tiled window is i x i), got {a.k}",
          writable_file(a.out, "--out"))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import mitsuba as mi

    import mitsuba_art  # noqa: F401
    from art_core.analysis import normalized_min_distance as nmd
    from art_core.table import tables
    from mitsuba_art.capture import light_samples

    mi.set_variant("llvm_ad_rgb")
    samplers = {"ldsampler": {"type": "ldsampler"}, "multijitter": {"type": "multijitter"},
                "ART progressive": {"type": "art"}, "ART tiled": {"type": "art_tiled"}}
    mc = [t for t in tables() if t.startswith(f"art_mc{a.p}_")]
    if mc:
        samplers["ART multi-class"] = {"type": "art_multiclass", "table": mc[0]}
    rows, stats = [], {}
    for name, desc in samplers.items():
        pts = light_samples(desc, a.p, a.k, pixels=1, seed=a.seed)[0]  # (p, k, 2)
        rows.append((name, pts))
        stats[name] = {"subsets": [nmd(pts[j]) for j in range(a.p)], "union": nmd(pts.reshape(-1, 2))}
    colors = plt.get_cmap("tab10")
    fig, axes = plt.subplots(len(rows), a.p + 1, figsize=(2.0 * (a.p + 1), 2.25 * len(rows)), squeeze=False)
    for i, (name, pts) in enumerate(rows):
        for j in range(a.p + 1):
            ax = axes[i, j]
            if j < a.p:
                ax.scatter(pts[j, :, 0], pts[j, :, 1], s=4, color=colors(j))
                ax.set_xlabel(f"d = {stats[name]['subsets'][j]:.2f}", fontsize=8)
            else:
                for jj in range(a.p):
                    ax.scatter(pts[jj, :, 0], pts[jj, :, 1], s=3, color=colors(jj))
                ax.set_xlabel(f"union d = {stats[name]['union']:.2f}", fontsize=8)
            ax.set_xlim(0, 1); ax.set_ylim(0, 1); ax.set_aspect("equal")
            ax.set_xticks([]); ax.set_yticks([])
            if j == 0:
                ax.set_ylabel(name, fontsize=9)
            if i == 0:
                ax.set_title(f"pixel sample {j + 1}" if j < a.p else f"all {a.p}×{a.k}", fontsize=9)
    fig.suptitle(f"Shadow samples of one pixel under `direct`: p = {a.p} pixel samples × k = {a.k} "
                 f"(d: normalized min. distance)", fontsize=9)
    fig.tight_layout()
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    from softshadow.study import _figure_to_array, write_png
    write_png(out, _figure_to_array(fig))
    out.with_suffix(".json").write_text(json.dumps(stats, indent=2))
    for name, s in stats.items():
        print(f"{name:16s} subsets {' '.join(f'{v:.2f}' for v in s['subsets'])}  union {s['union']:.2f}")
    print(f"wrote {out} and {out.with_suffix('.json')}")


if __name__ == "__main__":
    sys.exit(checkout.run(main))
