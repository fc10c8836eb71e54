#!/usr/bin/env python3
"""The generalization study: ``art`` against every Mitsuba built-in on the scene corpus.

    python scripts/generalize.py                          # both halves, direct / path / spectral
    python scripts/generalize.py --halves validation --ablations
    python scripts/generalize.py --scenes thin_rods,cornell_glass --counts 4,16 --seeds 8
    python scripts/generalize.py --full                   # with the ablations, 24 seeds

The corpus and its two halves are fixed in ``scenes/corpus.json`` (``docs/corpus.md``).  Each
entry (a scene in one setting: ``direct`` with one emitter sample per pixel sample, ``path``,
or ``spectral`` in ``llvm_ad_spectral``) is rendered at every count p x 1 of --counts, --seeds
times per sampler, at --res².  Writes to --out: ``cells.csv`` (MSE less the reference's noise,
its standard error over the seeds, bias² and seconds, per cell), ``ratios.csv`` (``art`` ÷ the
best built-in rendering the same count), ``summary.json`` and ``summary.md`` (per half: the
ratio table, geometric means per setting and count, the cells that lose beyond two standard
errors; with --ablations the ablation table).  References are cached in --cache.
"""
import argparse
import sys

import checkout  # noqa: F401  (this checkout's art_core and mitsuba_art, not an installed copy)


def _list(text, kind=str):
    return tuple(kind(v) for v in text.split(",") if v.strip()) if text else ()


def main(argv=None):
    from softshadow import corpus
    d = corpus.CorpusConfig.__dataclass_fields__
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--halves", default=",".join(corpus.HALVES), help="tuning, validation (comma-separated)")
    ap.add_argument("--settings", default=",".join(corpus.SETTINGS), help="direct, path, spectral")
    ap.add_argument("--counts", default=",".join(map(str, corpus.COUNTS)), help="pixel samples p (p x 1)")
    ap.add_argument("--samplers", default=",".join(d["samplers"].default),
                    help=f"from art, {', '.join(corpus.BUILTINS)}, the screen-space samplers "
                         f"{', '.join(corpus.SCREEN)} and the ablations {', '.join(corpus.ABLATIONS)}")
    ap.add_argument("--ablations", action="store_true", help="also every ablation of art (docs/corpus.md)")
    ap.add_argument("--scenes", default="", help="scene stems to keep (default: every scene of the halves)")
    ap.add_argument("--res", type=int, default=d["res"].default)
    ap.add_argument("--seeds", type=int, default=d["seeds"].default)
    ap.add_argument("--max-depth", type=int, default=d["max_depth"].default,
                    help="path's max_depth on a scene whose file has the direct integrator")
    ap.add_argument("--ref-spp", type=int, default=d["ref_spp"].default)
    ap.add_argument("--ref-passes", type=int, default=d["ref_passes"].default)
    ap.add_argument("--out", default=d["out"].default)
    ap.add_argument("--cache", default=d["cache"].default)
    ap.add_argument("--full", action="store_true", help="the full study: --ablations and 24 seeds")
    ap.add_argument("--readme", default=None, help="also put the validation half's headline into this README "
                                                   "(between <!-- corpus:begin --> and <!-- corpus:end -->)")
    a = ap.parse_args(argv)
    if a.full:
        a.ablations, a.seeds = True, max(a.seeds, 24)
    try:
        cfg = corpus.CorpusConfig(halves=_list(a.halves), settings=_list(a.settings), counts=_list(a.counts, int),
                                  samplers=_list(a.samplers), ablations=a.ablations, scenes=_list(a.scenes),
                                  res=a.res, seeds=a.seeds, max_depth=a.max_depth, ref_spp=a.ref_spp,
                                  ref_passes=a.ref_passes, out=a.out, cache=a.cache)
        cfg.entries()
        if a.readme:
            from softshadow.study import check_readme
            check_readme(a.readme, markers=corpus.README_MARKERS)
    except ValueError as e:
        ap.error(str(e))
    from tqdm import tqdm
    cells = corpus.run(cfg, progress=tqdm)
    path = corpus.write(cfg, cells)
    print(path.read_text())
    if a.readme:
        corpus.update_readme(a.readme, cells, path)
        print(f"updated {a.readme}")
    return 0


if __name__ == "__main__":
    sys.exit(checkout.run(main))
