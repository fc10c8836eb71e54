#!/usr/bin/env python3
"""Throughput of ART retrieval and of the `art` sampler next to Mitsuba's samplers.

Variant ``llvm_ad_rgb`` (or ``--variant``), timed with ``dr.eval(...); dr.sync_thread()``
(the LLVM backend is asynchronous).  This machine is noisy: the samplers of one figure are
timed round-robin, ``--rounds`` times, each time the best of ``--repeats`` after a warm-up,
and each figure is its best round.  First renders (tracing and compilation) run in a fresh
process each, with an empty Dr.Jit kernel cache (``HOME`` set to a new folder), so every
sampler compiles its kernels from scratch.  The last line printed is one JSON object
mapping figure names to numbers; the same object is written to ``--out``.

    python scripts/benchmark.py [--lanes 22] [--rounds 3] [--repeats 5] [--out results/benchmark.json]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import checkout  # noqa: F401  (this checkout's art_core and mitsuba_art, not an installed copy)
import numpy as np


def best_time(fn, repeats, warm_up=True, setup=None):
    """Best of ``repeats`` timed calls of ``fn`` (each after an untimed ``setup()``)."""
    import drjit as dr
    if warm_up:  # traces and compiles
        setup and setup()
        dr.eval(fn())
        dr.sync_thread()
    best = np.inf
    for _ in range(repeats):
        if setup:
            setup()
            dr.sync_thread()
        t = time.perf_counter()
        out = fn()
        dr.eval(out)
        dr.sync_thread()
        best = min(best, time.perf_counter() - t)
    return best


def round_robin(fns, args, repeats=None, setups=None):
    """Best time of each function over ``args.rounds`` round-robin rounds (each the best of
    ``repeats`` after a warm-up): a burst of load on the machine hits one round, not one sampler."""
    best = {name: np.inf for name in fns}
    for r in range(args.rounds):
        for name, fn in fns.items():
            best[name] = min(best[name], best_time(fn, args.repeats if repeats is None else repeats, r == 0,
                                                   (setups or {}).get(name)))
    return best


def first_render_subprocess(args, name, res, p, k):
    """Seconds of the first render of one sampler in a fresh process and kernel cache."""
    with tempfile.TemporaryDirectory() as home:
        cmd = [sys.executable, __file__, "--variant", args.variant, "--scene", args.scene,
               "--first-render", name, str(res), str(p), str(k)]
        out = subprocess.run(cmd, env={**os.environ, "HOME": home}, check=True, capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def first_render(args):
    """(--first-render) load the scene, time one render including tracing and compilation."""
    import drjit as dr
    import mitsuba as mi

    import mitsuba_art
    mi.set_variant(args.variant)
    name, res, p, k = args.first_render
    scene = mitsuba_art.load_file(args.scene, sampler=name, spp=int(p), light_samples=int(k), res=int(res))
    t = time.perf_counter()
    dr.eval(mi.render(scene, seed=0))
    dr.sync_thread()
    print(time.perf_counter() - t)


def retrieval(fig, table, args):
    """art_core retrieval: Algorithm 2 and the level-0 lattices, in M samples/s."""
    import mitsuba as mi

    from art_core.lattice import lattice
    from art_core.sequence import sample
    N, U, rng = 1 << args.lanes, mi.UInt32, np.random.default_rng(0)
    tile = U(rng.integers(0, table.size, N).astype(np.uint32))
    sym = U(rng.integers(0, 8, N).astype(np.uint32))
    for bound in (256, 65536):
        idx = U(rng.integers(0, bound, N).astype(np.uint32))
        t = best_time(lambda: sample(table, tile, idx, sym), args.repeats)
        fig[f"art_progressive_lt{bound}_Msps"] = N / t / 1e6
    X = U(rng.integers(0, 2**30, N).astype(np.uint32))
    Y = U(rng.integers(0, 2**30, N).astype(np.uint32))
    for periodic in (False, True):
        key = "lattice_periodic_Msps" if periodic else "lattice_aperiodic_Msps"
        fig[key] = N / best_time(lambda: lattice(table, X, Y, periodic), args.repeats) / 1e6


def next_2d(fig, table, args):
    """``next_2d`` of whole samplers at 16 spp, in M samples/s, and ratios to ldsampler."""
    import mitsuba as mi
    N, spp = 1 << args.lanes, 16
    tname = table.name if args.table is None else args.table
    descs = {"independent": {"type": "independent"}, "multijitter": {"type": "multijitter"},
             "ldsampler": {"type": "ldsampler"}, "ld_grouped": {"type": "ld_grouped", "light_samples": 16},
             "art_progressive": {"type": "art", "table": tname},
             "art_tiled": {"type": "art", "mode": "tiled", "light_samples": 16, "table": tname}}
    # (each timed call right after a seed: a sampler's state does not grow over the calls)
    samplers = {name: mi.load_dict({**desc, "sample_count": spp}) for name, desc in descs.items()}
    best = round_robin({name: (lambda s=s: s.next_2d()) for name, s in samplers.items()}, args,
                       setups={name: (lambda s=s: s.seed(0, N)) for name, s in samplers.items()})
    for name, t in best.items():
        fig[f"{name}_next2d_Msps"] = N / t / 1e6
    for name in ("art_progressive", "art_tiled", "ld_grouped"):
        key = {"art_progressive": "art"}.get(name, name)
        fig[f"{key}_vs_ldsampler_next2d"] = fig[f"{name}_next2d_Msps"] / fig["ldsampler_next2d_Msps"]


def render_draws(fig, args):
    """The sampler's share of a warm render (``--res``² at 16 spp x 16 light samples), in
    ms: ``*_draws_*`` times the 1 + 16 ``next_2d`` calls of every pixel sample (the film's,
    then the light group's) alone, seeded as the render seeds them; ``*_draws_in_render_*``
    the render with this sampler's draws computed but ldsampler's points used (so the rays
    are ldsampler's), minus ldsampler's render, in a fresh process per sampler
    (:func:`draws_in_render` wraps the sampler class)."""
    import mitsuba as mi

    import mitsuba_art
    res, p, k = args.res, 16, 16
    names = ["ldsampler", "art", "art_tiled"]
    samplers = {n: mitsuba_art.load_file(args.scene, sampler=n, spp=p, light_samples=k, res=res).sensors()[0].sampler()
                for n in names}

    def draws(s):
        acc = mi.Float(0)
        for d in range(1 + k):
            q = s.next_2d()
            acc += q.x * (d + 1) + q.y
        return acc
    best = round_robin({n: (lambda s=s: draws(s)) for n, s in samplers.items()}, args,
                       setups={n: (lambda s=s: s.seed(0, res * res * p)) for n, s in samplers.items()})
    for n in names:
        fig[f"{n}_draws_{res}_{p}x{k}_ms"] = best[n] * 1e3
    for n in names[1:]:
        with tempfile.TemporaryDirectory() as home:
            cmd = [sys.executable, __file__, "--variant", args.variant, "--scene", args.scene,
                   "--rounds", str(args.rounds), "--repeats", str(args.repeats), "--draws-in-render", n, str(res)]
            out = subprocess.run(cmd, env={**os.environ, "HOME": home}, check=True, capture_output=True, text=True)
        fig[f"{n}_draws_in_render_{res}_{p}x{k}_ms"] = float(out.stdout.strip().splitlines()[-1])


def draws_in_render(args):
    """(--draws-in-render) the render with ``name``'s draws computed and ldsampler's points
    used, minus ldsampler's render, in ms: the cost of ``name``'s draws inside a render."""
    import mitsuba as mi

    import mitsuba_art
    mi.set_variant(args.variant)
    name, res = args.draws_in_render[0], int(args.draws_in_render[1])
    p, k = 16, 16
    scenes = {n: mitsuba_art.load_file(args.scene, sampler=n, spp=p, light_samples=k, res=res)
              for n in ("ldsampler", name)}
    wrapped = scenes[name].sensors()[0].sampler()
    cls, ld = type(wrapped), mi.load_dict({"type": "ldsampler", "sample_count": p})
    seed, draw = cls.seed, cls.next_2d

    def seed_both(self, value, wavefront_size=2**32 - 1):
        seed(self, value, wavefront_size)
        ld.seed(value, wavefront_size)

    def draw_both(self, active=True):  # ldsampler's point; this sampler's kept alive below it
        a, b = draw(self, active), ld.next_2d(active)
        return mi.Point2f(b.x + a.x * 1e-30, b.y + a.y * 1e-30)
    cls.seed, cls.next_2d = seed_both, draw_both
    seeds = iter(range(1, 10**6))
    best = round_robin({n: (lambda sc=sc: mi.render(sc, seed=next(seeds))) for n, sc in scenes.items()}, args)
    print((best[name] - best["ldsampler"]) * 1e3)


def renders(fig, args):
    """Whole renders of the soft-shadow scene at equal spp and light samples, in seconds,
    and ratios to ldsampler.  ``art_multiclass`` takes one pixel sample per class (4), so
    it is timed at 4 spp next to ldsampler at 4 spp."""
    import mitsuba as mi

    import mitsuba_art
    configs = [(args.res, 16, 4), (args.res, 16, 16), (args.res, 4, 16)]  # (res, spp, k)
    if not args.skip_large:
        configs += [(1024, 64, 4), (1024, 64, 16)]
    for res, p, k in configs:
        names = ["ldsampler", "art_multiclass"] if p == 4 else ["ldsampler", "art", "art_tiled", "ld_grouped",
                                                               "independent"]
        scenes = {name: mitsuba_art.load_file(args.scene, sampler=name, spp=p, light_samples=k, res=res)
                  for name in names}
        seeds = iter(range(1, 10**6))
        render = {name: (lambda sc=sc: mi.render(sc, seed=next(seeds))) for name, sc in scenes.items()}
        best = round_robin(render, args, repeats=args.repeats if res <= 512 else 1)
        for name in names:
            fig[f"{name}_render_{res}_{p}x{k}_s"] = best[name]
        for name in names[1:]:
            fig[f"{name}_vs_ldsampler_render_{res}_{p}x{k}"] = best[name] / best["ldsampler"]
        del scenes, render
    r0 = f"{args.res}_16x16"
    for name in ("art", "art_tiled", "ld_grouped"):
        fig[f"{name}_vs_ldsampler_render"] = fig[f"{name}_vs_ldsampler_render_{r0}"]
    fig["art_multiclass_vs_ldsampler_render"] = fig[f"art_multiclass_vs_ldsampler_render_{args.res}_4x16"]
    if not args.skip_large:
        for name in ("art", "art_tiled"):
            fig[f"{name}_vs_ldsampler_render_1024"] = fig[f"{name}_vs_ldsampler_render_1024_64x16"]


def first_renders(fig, args):
    """First render, tracing and compilation from an empty kernel cache, one process per
    sampler: the worst ART mode against ldsampler (best of --rounds fresh processes each)."""
    for res, p, k in [(args.res, 16, 16), (args.res, 4, 16)]:
        names = (["ldsampler", "art_multiclass", "art_tiled"] if p == 4
                 else ["ldsampler", "art", "art_tiled", "ld_grouped"])
        for name in names:
            fig[f"{name}_render_{res}_{p}x{k}_first_s"] = min(
                first_render_subprocess(args, name, res, p, k) for _ in range(args.rounds))
    fig["first_render_ratio"] = max(
        fig[f"{name}_render_{args.res}_{p}x16_first_s"] / fig[f"ldsampler_render_{args.res}_{p}x16_first_s"]
        for name, p in (("art", 16), ("art_tiled", 16), ("art_multiclass", 4), ("art_tiled", 4)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--lanes", type=int, default=22, help="log2 of the lanes per kernel (default 22)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=3, help="round-robin rounds over the samplers of a figure")
    ap.add_argument("--table", default=None, help="table name or file (default: the shipped default)")
    ap.add_argument("--scene", default=str(Path(__file__).resolve().parents[1] / "scenes" / "bars.xml"))
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--out", default="results/benchmark.json")
    ap.add_argument("--skip-render", action="store_true")
    ap.add_argument("--skip-large", action="store_true", help="skip the 1024² x 64 spp renders")
    ap.add_argument("--skip-adaptive", action="store_true")
    ap.add_argument("--first-render", nargs=4, metavar=("SAMPLER", "RES", "SPP", "K"), help=argparse.SUPPRESS)
    ap.add_argument("--draws-in-render", nargs=2, metavar=("SAMPLER", "RES"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.first_render:
        return first_render(args)
    if args.draws_in_render:
        return draws_in_render(args)
    from argcheck import at_least, check, in_range, writable_file
    check(ap, in_range(args.lanes, 10, 26, "--lanes", "log2 of the lanes: 2^26 lanes hold about 2 GiB per array"),
          at_least(args.repeats, 1, "--repeats"), at_least(args.rounds, 1, "--rounds"), at_least(args.res, 8, "--res"),
          not args.variant.startswith(("llvm_", "cuda_")) and
          f"--variant must be an llvm_* or cuda_* variant (the samplers are vectorized), got {args.variant!r}",
          not Path(args.scene).is_file() and f"--scene {args.scene!r} is not a file",
          writable_file(args.out, "--out"))
    import art_core as _art_core
    try:
        _art_core.load_table(args.table)
    except (ValueError, OSError) as e:
        ap.error(f"--table: {e}")

    import drjit as dr
    import mitsuba as mi

    import art_core

    mi.set_variant(args.variant)
    table = art_core.load_table(args.table)
    N = 1 << args.lanes
    fig = {"lanes": N, "variant": args.variant, "table": table.name,
           "llvm": ".".join(map(str, dr.detail.llvm_version())), "threads": dr.thread_count()}
    retrieval(fig, table, args)
    next_2d(fig, table, args)
    if not args.skip_render:
        renders(fig, args)
        render_draws(fig, args)
        first_renders(fig, args)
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
    sys.exit(checkout.run(main))
