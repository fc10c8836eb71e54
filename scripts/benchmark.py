#!/usr/bin/env python3
"""Throughput of ART retrieval and of the `art` sampler next to Mitsuba's samplers.

All figures in one process, variant ``llvm_ad_rgb`` (or ``--variant``), timed with
``dr.eval(...); dr.sync_thread()`` (the LLVM backend is asynchronous, notes §3),
best of ``--repeats`` after a warm-up.  The last line printed is one JSON object
mapping figure names to numbers; the same object is written to ``--out``.

    python scripts/benchmark.py [--lanes 22] [--repeats 5] [--out results/benchmark.json]
"""
import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def best_time(fn, repeats):
    import drjit as dr
    out = fn()  # warm-up: traces and compiles
    dr.eval(out)
    dr.sync_thread()
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        dr.eval(out)
        dr.sync_thread()
        best = min(best, time.perf_counter() - t)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--lanes", type=int, default=22, help="log2 of the lanes per kernel (default 22)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--table", default=None, help="table name or file (default: the shipped default)")
    ap.add_argument("--scene", default=str(Path(__file__).resolve().parents[1] / "scenes" / "bars.xml"))
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--out", default="results/benchmark.json")
    ap.add_argument("--skip-render", action="store_true")
    ap.add_argument("--skip-adaptive", action="store_true")
    args = ap.parse_args(argv)

    import drjit as dr
    import mitsuba as mi

    import art_core
    import mitsuba_art
    from art_core.lattice import lattice
    from art_core.sequence import sample

    mi.set_variant(args.variant)
    table = art_core.load_table(args.table)
    N = 1 << args.lanes
    rng = np.random.default_rng(0)
    U = mi.UInt32
    fig = {"lanes": N, "variant": args.variant, "table": table.name,
           "llvm": ".".join(map(str, dr.detail.llvm_version())), "threads": dr.thread_count()}
    Msps = lambda t: N / t / 1e6  # noqa: E731

    # -- art_core retrieval (Algorithm 2 and level-0 lattices) ----------------------
    tile = U(rng.integers(0, table.size, N).astype(np.uint32))
    sym = U(rng.integers(0, 8, N).astype(np.uint32))
    for bound in (256, 65536):
        idx = U(rng.integers(0, bound, N).astype(np.uint32))
        fig[f"art_progressive_lt{bound}_Msps"] = Msps(best_time(lambda: sample(table, tile, idx, sym), args.repeats))
    X = U(rng.integers(0, 2**30, N).astype(np.uint32))
    Y = U(rng.integers(0, 2**30, N).astype(np.uint32))
    for periodic in (False, True):
        key = "lattice_periodic_Msps" if periodic else "lattice_aperiodic_Msps"
        fig[key] = Msps(best_time(lambda: lattice(table, X, Y, periodic), args.repeats))

    # -- next_2d of whole samplers -----------------------------------------------------
    def next2d(desc):
        s = mi.load_dict(desc)
        s.seed(0, N)
        return Msps(best_time(lambda: s.next_2d(), args.repeats))

    spp = 16
    for name, desc in {"independent": {"type": "independent"}, "multijitter": {"type": "multijitter"},
                       "ldsampler": {"type": "ldsampler"},
                       "art_progressive": {"type": "art", "table": table.name if args.table is None else args.table},
                       "art_tiled": {"type": "art", "mode": "tiled", "light_samples": 16,
                                     "table": table.name if args.table is None else args.table}}.items():
        fig[f"{name}_next2d_Msps"] = next2d({**desc, "sample_count": spp})
    fig["art_vs_ldsampler_next2d"] = fig["art_progressive_next2d_Msps"] / fig["ldsampler_next2d_Msps"]
    fig["art_tiled_vs_ldsampler_next2d"] = fig["art_tiled_next2d_Msps"] / fig["ldsampler_next2d_Msps"]

    # -- whole renders (soft-shadow scene, equal spp and light samples) -------------------
    if not args.skip_render:
        for name, smp in (("ldsampler", "ldsampler"), ("art", "art"), ("art_tiled", "art_tiled"),
                          ("independent", "independent")):
            scene = mitsuba_art.load_file(args.scene, sampler=smp, spp=4, light_samples=16, res=args.res)
            t = time.perf_counter()
            img = mi.render(scene, seed=0)
            dr.eval(img)
            dr.sync_thread()
            fig[f"{name}_render_first_s"] = time.perf_counter() - t
            warm = np.inf
            for r in range(args.repeats):
                t = time.perf_counter()
                img = mi.render(scene, seed=r + 1)
                dr.eval(img)
                dr.sync_thread()
                warm = min(warm, time.perf_counter() - t)
            fig[f"{name}_render_warm_s"] = warm
        fig["art_vs_ldsampler_render"] = fig["art_render_warm_s"] / fig["ldsampler_render_warm_s"]
        fig["art_tiled_vs_ldsampler_render"] = fig["art_tiled_render_warm_s"] / fig["ldsampler_render_warm_s"]

    # -- adaptive sampling (paper §5.2; the paper: 13 M/s on one Core i7 core) ----------
    if not args.skip_adaptive:
        from art_core.adaptive import benchmark_adaptive
        fig.update(benchmark_adaptive(table, repeats=args.repeats))

    fig = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in fig.items()}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(fig, indent=2))
    for k, v in fig.items():
        print(f"{k:36s} {v}")
    print(json.dumps(fig))


if __name__ == "__main__":
    main()
