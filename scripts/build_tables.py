#!/usr/bin/env python
"""Build the shipped ART tables from their recorded seeds (paper §4.1-4.3).

    python scripts/build_tables.py                      # every table in art_core.build.SHIPPED
    python scripts/build_tables.py --name art64_2x2     # one table
    python scripts/build_tables.py --check              # rebuild, compare with the shipped checksums
    python scripts/build_tables.py --name art64_4x4 --seed 7 --out /tmp/tables   # an experiment
    python scripts/build_tables.py --nets               # the spaced net flips (art_core.nets), ~20 min a table
                                                        # (and its light variant, ~1 min)
    python scripts/build_tables.py --nets --reuse       # only the prefix sizes the shipped files lack
    python scripts/build_tables.py --nets --check       # rebuild them, compare with the shipped checksums
    python scripts/build_tables.py --keys               # the screen-space key pools (art_core.screen_keys),
                                                        # ~4 min a count (art), 2 (sobol); --keys --check verifies

Tables go to ``art_core/tables/<name>.npz`` (``--out`` to change); a JSON report (timing,
per-iteration jitter, spacing, checksum) and the unsnapped points of the last iteration
(``<name>.unsnapped.npy``, for the before/after figures of ``table_quality.py``) go to
``--report`` (default ``results/build_tables/``).  With ``--nets`` the script builds the
spaced flips of the net projections instead (``art_core/tables/nets/<name>.npz``, for the
tables of ``art_core.nets.SHIPPED_NETS``, from their recorded seeds) from the shipped tables.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from checkout import ROOT  # this checkout's art_core and mitsuba_art, not an installed copy

from art_core import __version__, load_table
from art_core.build import SHIPPED, build
from art_core.table import TABLE_DIR, TableError


def build_nets(names, check: bool, out: Path, report: Path, progress: bool, reuse: bool = False) -> int:
    """Spaced net flips of the shipped tables ``names`` (default: all of ``SHIPPED_NETS``),
    their own and their variants' (``<table>.light``); ``reuse``: keep the prefixes the
    shipped file holds with this configuration (search the others: those it lacks, or
    built with another radius, keys or moment weight)."""
    from art_core import nets
    failures = 0
    for base in names or []:
        if base not in {k.partition(".")[0] for k in nets.SHIPPED_NETS}:
            print(f"{base}: no spaced net flips are recorded (art_core.nets.SHIPPED_NETS: "
                  f"{sorted(nets.SHIPPED_NETS)})")
            failures += 1
    for name in sorted(k for k in nets.SHIPPED_NETS if not names or k.partition(".")[0] in names):
        t0 = time.perf_counter()
        shipped_file = nets.NETS_DIR / f"{name}.npz"
        table = nets.shipped_table(name)
        kept = (nets.reusable(nets.load_flips(shipped_file), table, **nets.SHIPPED_NETS[name])
                if reuse and shipped_file.is_file() else None)                 # none yet: all
        built = nets.build_flips(table, progress=progress, reuse=kept, **nets.SHIPPED_NETS[name])
        wall = time.perf_counter() - t0
        rep = {"name": name, "spec": nets.SHIPPED_NETS[name], "checksum": built.checksum(),
               "wall_seconds": round(wall, 2)}
        if check:
            try:
                shipped = nets.load_flips(nets.NETS_DIR / f"{name}.npz").checksum()
            except TableError as e:
                shipped = None
                print(f"{name}: cannot load the shipped net flips: {e}")
            ok = shipped == built.checksum()
            failures += not ok
            rep["check"] = {"ok": ok, "shipped": shipped}
            print(f"{name} net flips: {'OK' if ok else 'MISMATCH'} checksum {built.checksum()[:16]} in {wall:.0f} s")
        else:
            path = built.save(Path(out) / "nets" / f"{name}.npz")
            rep["file"] = {"path": str(path), "bytes": path.stat().st_size}
            print(f"{name} net flips -> {path} ({path.stat().st_size / 1024:.0f} KiB) in {wall:.0f} s")
        (report / f"{name}.nets.json").write_text(json.dumps(rep, indent=1, sort_keys=True))
    return 1 if failures else 0


def build_key_textures(check: bool, out: Path, report: Path, progress: bool, bases=None, counts=None) -> int:
    """The screen-space key pools of every base and count (``art_core.screen_keys``; or of
    ``bases`` and ``counts``), from their recorded seeds; ``check``: rebuild and compare with
    the shipped checksums."""
    from art_core import screen_keys
    failures, rows = 0, []
    for base in bases or screen_keys.SHIPPED_KEYS:
        for count in counts or screen_keys.KEY_COUNTS:
            t0 = time.perf_counter()
            kt = screen_keys.build_keys(base, count, progress=progress)
            wall = time.perf_counter() - t0
            # per shape, the energy on integrands the build did not see, and a random permutation's
            held, rand = [], []
            for shape, texture in zip(kt.shapes, kt.texture):  # (each texture with its first shape)
                held_out = screen_keys.conditional_errors(base, count, shape, 2, 16, np.random.default_rng([7, count]))
                random = np.random.default_rng(count).permutation(held_out.shape[0]).reshape(texture.shape)
                held.append(screen_keys.energy(texture, held_out))
                rand.append(screen_keys.energy(random, held_out))
            row = {"base": base, "count": count, "shapes": [list(sh) for sh in kt.shapes], "checksum": kt.checksum(),
                   "wall_seconds": round(wall, 2), "energy_held_out": held, "energy_random_permutation": rand}
            if check:
                try:
                    ok = screen_keys.load_keys(base, count).checksum() == kt.checksum()
                except (TableError, ValueError) as e:
                    ok = False
                    print(f"{base} n={count}: cannot load the shipped texture: {e}")
                failures += not ok
                row["check"] = ok
                print(f"{base} n={count} keys: {'OK' if ok else 'MISMATCH'} checksum {kt.checksum()[:16]} "
                      f"in {wall:.0f} s")
            else:
                path = kt.save(Path(out) / "keys" / f"{base}_n{count}.npz")
                row["file"] = str(path)
                print(f"{base} n={count} keys -> {path} in {wall:.0f} s")
            rows.append(row)
    path = report / "keys.json"  # (a partial build replaces its own rows)
    done = {(r["base"], r["count"]) for r in rows}
    old = json.loads(path.read_text()) if path.exists() else []
    keep = [r for r in old if isinstance(r, dict) and (r.get("base"), r.get("count")) not in done]
    path.write_text(json.dumps(keep + rows, indent=1))
    return 1 if failures else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--name", action="append", choices=sorted(SHIPPED),
                    help="table to build (repeatable; default: all shipped tables)")
    ap.add_argument("--seed", type=int, help="override the recorded seed (experiments)")
    ap.add_argument("--iterations", type=int, help="override the number of optimize<->snap iterations")
    ap.add_argument("--out", type=Path, default=TABLE_DIR, help=f"table folder (default {TABLE_DIR})")
    ap.add_argument("--report", type=Path, default=ROOT / "results" / "build_tables",
                    help="folder for the JSON report and the unsnapped points")
    ap.add_argument("--check", action="store_true",
                    help="rebuild and verify that the checksum equals the shipped file's (writes no table)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars")
    ap.add_argument("--nets", action="store_true",
                    help="build the spaced flips of the net projections of the shipped tables instead")
    ap.add_argument("--keys", action="store_true",
                    help="build the screen-space key textures (art_core.screen_keys) instead")
    ap.add_argument("--key-counts", help="with --keys: only these counts (comma-separated, of "
                                         "art_core.screen_keys.KEY_COUNTS)")
    ap.add_argument("--key-base", action="append", choices=("art", "sobol"),
                    help="with --keys: only this base (repeatable; default both)")
    ap.add_argument("--reuse", action="store_true",
                    help="with --nets: keep the prefix sizes the shipped file already holds with the recorded "
                         "configuration and search only the others (the same file as a full build)")
    args = ap.parse_args(argv)
    from argcheck import check, writable_folder
    check(ap, writable_folder(args.report, "--report"), None if args.check else writable_folder(args.out, "--out"),
          args.iterations is not None and args.iterations < 1 and f"--iterations must be >= 1, got {args.iterations}",
          args.seed is not None and not 0 <= args.seed < 2**32 and f"--seed must be in [0, 2^32), got {args.seed}")
    if args.reuse and (not args.nets or args.check):
        ap.error("--reuse goes with --nets and without --check (a check rebuilds every prefix)")
    if args.keys:
        if args.nets or args.name or args.seed is not None or args.iterations is not None:
            ap.error("--keys builds the recorded textures; it does not combine with --nets/--name/--seed/--iterations")
        from art_core.screen_keys import KEY_COUNTS
        counts = None
        if args.key_counts:
            try:
                counts = [int(v) for v in args.key_counts.split(",")]
            except ValueError:
                counts = [-1]
            if any(c not in KEY_COUNTS for c in counts):
                ap.error(f"--key-counts takes counts of {', '.join(map(str, KEY_COUNTS))}, got {args.key_counts!r}")
        args.report.mkdir(parents=True, exist_ok=True)
        return build_key_textures(args.check, args.out, args.report, not args.no_progress, args.key_base, counts)
    if args.key_counts or args.key_base:
        ap.error("--key-counts and --key-base go with --keys")
    if args.nets:
        if args.seed is not None or args.iterations is not None:
            ap.error("--nets builds the recorded configuration; it does not combine with --seed/--iterations")
        args.report.mkdir(parents=True, exist_ok=True)
        return build_nets(args.name, args.check, args.out, args.report, not args.no_progress, args.reuse)
    if args.check and (args.seed is not None or args.iterations is not None):
        ap.error("--check rebuilds the recorded configuration; it does not combine with --seed/--iterations")

    names = args.name or sorted(SHIPPED)
    args.report.mkdir(parents=True, exist_ok=True)
    failures = 0
    for name in names:
        spec = dict(SHIPPED[name])
        if args.seed is not None:
            spec["seed"] = args.seed
        t0 = time.perf_counter()
        res = build(name, iterations=args.iterations, progress=not args.no_progress, **spec)
        wall = time.perf_counter() - t0
        table = res.table
        report = {
            "name": name, "art_core_version": __version__, "spec": spec,
            "checksum": table.checksum(), "seconds": {k: round(v, 2) for k, v in res.seconds.items()},
            "wall_seconds": round(wall, 2), "history": res.history,
        }
        if args.check:
            try:
                shipped = load_table(name)
                ok = shipped.checksum() == table.checksum()
            except TableError as e:
                ok, shipped = False, None
                print(f"{name}: cannot load the shipped table: {e}")
            report["check"] = {"ok": ok, "shipped": shipped.checksum() if shipped else None}
            failures += not ok
            print(f"{name}: {'OK' if ok else 'MISMATCH'} checksum {table.checksum()[:16]} "
                  f"(shipped {shipped.checksum()[:16] if shipped else '-'}) in {wall:.0f} s")
        else:
            path = table.save(Path(args.out) / f"{name}.npz")
            np.save(args.report / f"{name}.unsnapped.npy", res.unsnapped)
            report["file"] = {"path": str(path), "bytes": path.stat().st_size}
            it = res.history["iterations"]
            print(f"{name}: {table!r} -> {path} ({path.stat().st_size / 1024:.0f} KiB) in {wall:.0f} s "
                  f"(optimize {res.seconds['optimize']:.0f} s, refine {res.seconds['refine']:.0f} s, "
                  f"rank {res.seconds['rank']:.0f} s)")
            print("  jitter per iteration (mean/max): "
                  + ", ".join(f"{r['jitter_mean']:.3f}/{r['jitter_max']:.3f}" for r in it))
            f = res.history["final"]
            print(f"  environment min distance: unsnapped {f['min_distance_unsnapped']:.3f}, "
                  f"table {f['min_distance']:.3f}; mean offset {f['mean_offset']}")
        (args.report / f"{name}.json").write_text(json.dumps(report, indent=1, sort_keys=True))
    return 1 if failures else 0


if __name__ == "__main__":
    import checkout

    sys.exit(checkout.run(main))
