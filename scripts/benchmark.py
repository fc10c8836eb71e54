#!/usr/bin/env python3
"""Throughput of ART retrieval and of the `art` sampler next to Mitsuba's samplers.

All figures in one process, variant ``llvm_ad_rgb`` (or ``--variant``), timed with
``dr.eval(...); dr.sync_thread()`` (the LLVM backend is asynchronous),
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
    ap.add_argument("--skip-large", action="store_true", help="skip the 1024² x 64 spp renders")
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
    tname = table.name if args.table is None else args.table
    for name, desc in {"independent": {"type": "independent"}, "multijitter": {"type": "multijitter"},
                       "ldsampler": {"type": "ldsampler"}, "ld_grouped": {"type": "ld_grouped", "light_samples": 16},
                       "art_progressive": {"type": "art", "table": tname},
                       "art_tiled": {"type": "art", "mode": "tiled", "light_samples": 16, "table": tname}}.items():
        fig[f"{name}_next2d_Msps"] = next2d({**desc, "sample_count": spp})
    fig["art_vs_ldsampler_next2d"] = fig["art_progressive_next2d_Msps"] / fig["ldsampler_next2d_Msps"]
    fig["art_tiled_vs_ldsampler_next2d"] = fig["art_tiled_next2d_Msps"] / fig["ldsampler_next2d_Msps"]

    # -- whole renders (soft-shadow scene, equal spp and light samples) -------------------
    # (res, spp, k); art_multiclass takes one pixel sample per class (4), so it is timed at
    # 4 spp next to ldsampler at 4 spp.
    if not args.skip_render:
        configs = [(args.res, 16, 4), (args.res, 16, 16), (args.res, 4, 16)]
        if not args.skip_large:
            configs += [(1024, 64, 4), (1024, 64, 16)]
        first = {}
        for res, p, k in configs:
            samplers = ["ldsampler", "art", "art_tiled", "ld_grouped", "independent"]
            if p == 4:
                samplers = ["ldsampler", "art_multiclass"]
            for name in samplers:
                scene = mitsuba_art.load_file(args.scene, sampler=name, spp=p, light_samples=k, res=res)
                t = time.perf_counter()
                img = mi.render(scene, seed=0)
                dr.eval(img)
                dr.sync_thread()
                first[(res, p, k, name)] = time.perf_counter() - t
                warm = np.inf
                for r in range(args.repeats if res <= 512 else max(2, args.repeats // 2)):
                    t = time.perf_counter()
                    img = mi.render(scene, seed=r + 1)
                    dr.eval(img)
                    dr.sync_thread()
                    warm = min(warm, time.perf_counter() - t)
                fig[f"{name}_render_{res}_{p}x{k}_s"] = warm
                fig[f"{name}_render_{res}_{p}x{k}_first_s"] = first[(res, p, k, name)]
            for name in samplers[1:]:
                fig[f"{name}_vs_ldsampler_render_{res}_{p}x{k}"] = (fig[f"{name}_render_{res}_{p}x{k}_s"]
                                                                    / fig[f"ldsampler_render_{res}_{p}x{k}_s"])
        r0 = f"{args.res}_16x16"
        fig["art_vs_ldsampler_render"] = fig[f"art_vs_ldsampler_render_{r0}"]
        fig["art_tiled_vs_ldsampler_render"] = fig[f"art_tiled_vs_ldsampler_render_{r0}"]
        fig["art_multiclass_vs_ldsampler_render"] = fig[f"art_multiclass_vs_ldsampler_render_{args.res}_4x16"]
        if not args.skip_large:
            fig["art_vs_ldsampler_render_1024"] = fig["art_vs_ldsampler_render_1024_64x16"]
            fig["art_tiled_vs_ldsampler_render_1024"] = fig["art_tiled_vs_ldsampler_render_1024_64x16"]
        # first render (tracing and compilation included), worst ART mode against ldsampler
        fig["first_render_ratio"] = max(first[c] / first[c[:3] + ("ldsampler",)] for c in first
                                        if c[3].startswith("art"))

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
