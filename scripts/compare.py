#!/usr/bin/env python3
"""Soft-shadow variance comparison: ART against Mitsuba's samplers (the main command).

    python scripts/compare.py                         # default study: every scene, 128², 8 seeds,
                                                      # and box_room under path (64², 8 seeds)
    python scripts/compare.py --scene scenes/slanted.xml --samplers art,art_tiled,ldsampler \\
        --budgets 4x1,4x4,4x16 --res 64 --seeds 2 --out results/quick

Per scene (in --out/<scene>/ when all scenes run): results.csv/.json/.md (mse, bias2, variance,
mse_penumbra, the perceptual pmse1/pmse2, ratios to independent, ld_grouped and zsobol),
mse_vs_samples.png, fig9_insets.png, error_maps.png, error_spectra.csv/.png (the error's power
spectrum), reference.exr, renders/*.exr, and the Fig. 9 / error-map figures at
--figure-res (PNG + EXR; with --scene all for --figure-scenes).  The screen-space samplers
render the budgets in --screen-budgets.  Over all scenes: summary.csv/.md and results_all.csv.
References and visibility masks are cached in --cache.
"""
import argparse
import sys
from pathlib import Path

import checkout  # noqa: F401  (this checkout's art_core and mitsuba_art, not an installed copy)


def parser(study) -> argparse.ArgumentParser:
    """The options, with the study's defaults."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    d = study.StudyConfig()
    ap.add_argument("--scene", default="all", help="scene XML, or 'all' (default): every shipped scene")
    ap.add_argument("--samplers", default=",".join(d.samplers),
                    help=f"comma-separated, from {', '.join(study.ALL_SAMPLERS)}")
    ap.add_argument("--budgets", default=",".join(map(str, d.budgets)),
                    help="comma-separated PxK: p pixel samples x k light samples (default: powers of two "
                         "and prime squares at k = 1, and the Fig. 9 series 4 x k)")
    ap.add_argument("--integrator", default=d.integrator, choices=("direct", "path"),
                    help="with --scene FILE: the scene's direct integrator (k = its emitter_samples) or "
                         "path (max_depth --max-depth, budgets p x 1)")
    ap.add_argument("--max-depth", type=int, default=d.max_depth)
    ap.add_argument("--path-scenes", default=",".join(d.path_scenes),
                    help="with --scene all: shipped scenes also studied under path (comma-separated, or 'none')")
    ap.add_argument("--path-budgets", default=",".join(map(str, d.path_budgets)))
    ap.add_argument("--res", type=int, default=d.res)
    ap.add_argument("--seeds", type=int, default=d.seeds, help="independent renders per cell")
    ap.add_argument("--out", default=d.out)
    ap.add_argument("--cache", default=d.cache, help="reference cache folder")
    ap.add_argument("--ref-sampler", default=d.ref_sampler, help="Mitsuba sampler of the reference renders")
    ap.add_argument("--ref-spp", type=int, default=d.ref_spp)
    ap.add_argument("--ref-light-samples", type=int, default=d.ref_light_samples)
    ap.add_argument("--ref-passes", type=int, default=d.ref_passes)
    ap.add_argument("--table", default=None, help="ART table name or file (default: the shipped default)")
    ap.add_argument("--variant", default=d.variant)
    ap.add_argument("--no-figures", action="store_true", help="skip the high-resolution Fig. 9 renders")
    ap.add_argument("--figure-res", type=int, default=d.figure_res)
    ap.add_argument("--figure-scenes", default=",".join(d.figure_scenes),
                    help="with --scene all: the scenes whose high-resolution figures are rendered "
                         "(comma-separated, or 'all')")
    ap.add_argument("--screen-budgets", default=",".join(map(str, d.screen_budgets)),
                    help="the budgets the screen-space samplers render (comma-separated PxK, or 'all')")
    ap.add_argument("--readme", default=None, help="also put the table and plot into this README "
                                                   "(between <!-- study:begin --> and <!-- study:end -->)")
    return ap


def config(study, a):
    """The study's configuration from the parsed options (``ValueError`` on a bad budget)."""
    d = study.StudyConfig()
    samplers = tuple(s.strip() for s in a.samplers.split(",") if s.strip())
    return study.StudyConfig(scene=d.scene if a.scene == "all" else a.scene, samplers=samplers,
                             budgets=tuple(study.parse_budgets(a.budgets)), res=a.res, seeds=a.seeds,
                             out=a.out, cache=a.cache, ref_sampler=a.ref_sampler, ref_spp=a.ref_spp,
                             ref_light_samples=a.ref_light_samples,
                             ref_passes=a.ref_passes, variant=a.variant, table=a.table,
                             figures=not a.no_figures, figure_res=a.figure_res,
                             integrator=a.integrator, max_depth=a.max_depth,
                             path_scenes=tuple(n.strip() for n in a.path_scenes.split(",")
                                               if n.strip() and n.strip() != "none"),
                             path_budgets=tuple(study.parse_budgets(a.path_budgets)),
                             figure_scenes=None if a.figure_scenes == "all" else
                             tuple(n.strip() for n in a.figure_scenes.split(",") if n.strip()),
                             screen_budgets=None if a.screen_budgets == "all" else
                             tuple(study.parse_budgets(a.screen_budgets)))


def main(argv=None):
    from softshadow import study  # scripts/softshadow/, beside this script
    ap = parser(study)
    a = ap.parse_args(argv)
    try:
        cfg = config(study, a)
        if a.readme:
            study.check_readme(a.readme)
        summary = None
        if a.scene == "all":
            rows, summary, files = study.run_all(cfg)
            md = Path(files["summary_md"]).read_text()
            plot = next(iter(files["scenes"].values()))["plot"]
        else:
            rows, files = study.run(cfg)
            md, plot = Path(files["md"]).read_text(), files["plot"]
    except ValueError as e:  # every argument is checked before the first render
        ap.error(str(e))
    print(md)
    for k, v in files.items():
        if k != "scenes":
            print(f"{k:14s} {v}")
    if a.readme:
        study.update_readme(a.readme, md, plot, summary_rows=summary)
        print(f"updated {a.readme}")
    return 0


if __name__ == "__main__":
    sys.exit(checkout.run(main))
