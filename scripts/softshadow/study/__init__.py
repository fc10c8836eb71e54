"""Soft-shadow variance study: ART against Mitsuba's samplers (paper §5.1, Fig. 9).

For every sampler and budget -- ``p`` pixel samples x ``k`` light samples under
the ``direct`` integrator (``emitter_samples = k``, ``bsdf_samples = 0``) --
render ``R`` independent seeds, measure the MSE against a cached high-budget
reference, and write CSV/JSON/Markdown tables, log-log plots, EXRs and the
Fig. 9 inset figure.  ``python scripts/compare.py --help`` is the CLI.

The reference is the mean of ``ref_passes`` renders with an unbiased Mitsuba
sampler (``ref_sampler``, default ``multijitter`` at 1024 x 1); its own noise
(the variance of that mean, estimated from its two
halves) is reported and subtracted from every MSE (``mse_corrected``).

Bias and variance apart: over ``R`` seeds with mean image ``M``,
``variance`` is the per-pixel sample variance of one render (averaged over
pixels and channels) and ``bias2 = mean((M - ref)^2) - variance / R - noise``,
an unbiased estimate of the squared bias, with its standard error
(``bias2_stderr``: the larger of the spread over 8 x 8 pixel tiles and a jackknife over
the seeds, which screen-space samplers need).  ``mse_penumbra`` is the MSE over the pixels where the
light is partly visible (from a visibility render: the fraction of shadow rays
that reach the light, between 2 % and 98 %).  ``pmse1``/``pmse2`` are the
perceptual error: the mean square of the error image after a normalized Gaussian
of sigma = 1 / 2 px (Chizhov et al. 2022), with the error's power spectrum
(``error_spectra.csv``/``.png``) beside them.
"""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np

from ..exr import write_exr

# the study's names as one namespace (softshadow.study.X), each defined in its module
from .config import (  # noqa: F401
    ALL_SAMPLERS,
    ART_SAMPLERS,
    DEFAULT_SAMPLERS,
    MITSUBA_SAMPLERS,
    PATH_SAMPLERS,
    PSF_SIGMAS,
    SCENES_DIR,
    SCREEN_SAMPLERS,
    SPECTRUM_SAMPLERS,
    STUDY_PARAMETERS,
    YARDSTICKS,
    Budget,
    Cell,
    StudyConfig,
    _multiclass_fits,
    _multiclass_table,
    _rendered_count,
    _total,
    check_scene_file,
    check_writable,
    default_budgets,
    parse_budgets,
    path_config,
    plan,
    scenes,
)
from .figures import (  # noqa: F401
    SAMPLER_STYLES,
    _figure_to_array,
    _finish,
    _mosaic,
    _p0,
    _tonemap,
    error_maps,
    fig9,
    figures,
    inset_box,
    plot_mse,
    sampler_style,
    spectrum_budget,
    write_png,
    write_spectra,
)
from .metrics import (  # noqa: F401
    _block_stderr,
    _jackknife_bias2_stderr,
    error_power,
    error_stats,
    gaussian_filter,
    gaussian_kernel,
    perceptual_stats,
    radial_power,
)
from .render import (  # noqa: F401
    REFERENCE_SEED,
    _cache_path,
    _cached,
    _integrator,
    _load,
    _scene_meta,
    _sha,
    _visibility_integrator,
    penumbra_mask,
    reference,
    render,
    scene_files,
    visibility,
)
from .report import (  # noqa: F401
    COLUMNS,
    README_MARKERS,
    RESULTS_PAGE,
    SUMMARY_COLUMNS,
    add_ratios,
    art_rows,
    check_readme,
    markdown,
    replace_section,
    study_headline,
    summarize,
    summary_markdown,
    update_readme,
    write_outputs,
    write_results,
)


def run(cfg: StudyConfig):
    """Run the study on one scene; returns ``(rows, outputs)``: one dict per cell and the files written."""
    cells = plan(cfg)  # raises before rendering
    from tqdm.auto import tqdm
    progress = tqdm if cfg.progress else None
    ref, ref_meta, ref_path, reused = reference(cfg, progress)
    mask = visibility(cfg, progress)
    noise = ref_meta.get("noise_mse", 0.0)
    noise = 0.0 if not np.isfinite(noise) else noise
    out = Path(cfg.out)
    (out / "renders").mkdir(parents=True, exist_ok=True)
    rows, first_images, spectra = [], {}, {}
    left_out = [c.note for c in cells if not c.renders]
    cells = [c for c in cells if c.renders]
    integrator = _integrator(cfg)
    bar = tqdm(total=len(cells) * cfg.seeds, desc=f"renders {Path(cfg.scene).stem} ({cfg.integrator})",
               disable=not cfg.progress)
    for sampler, b, actual, note in cells:
        table = cfg.table or (_multiclass_table(b.p) if sampler.startswith("art_multiclass") else None)
        scene = _load(cfg, sampler, b.p, b.k, table)
        images, times = [], []
        for r in range(cfg.seeds):
            img, dt = render(scene, seed=r + 1, integrator=integrator)
            images.append(img)
            times.append(dt)
            bar.update()
        first_images[(sampler, str(b))] = images[0]
        meta = {"sampler": sampler, "p": actual, "k": b.k, "scene": cfg.scene}
        write_exr(out / "renders" / f"{sampler}_{b}.exr", images[0], dict(meta, seed=1))
        # the mean and the per-pixel sample variance over the seeds: every number of the
        # row can be recomputed from these, the reference and the visibility image
        stack = np.asarray(images, dtype=np.float64)
        seeds = list(range(1, cfg.seeds + 1))
        write_exr(out / "renders" / f"{sampler}_{b}_mean.exr", stack.mean(0), dict(meta, seeds=seeds))
        write_exr(out / "renders" / f"{sampler}_{b}_var.exr", stack.var(0, ddof=1), dict(meta, seeds=seeds))
        warm = times[1:] if len(times) > 1 else times
        spectra[(sampler, str(b))] = error_power(images, ref)
        rows.append({
            "scene": Path(cfg.scene).stem, "integrator": cfg.integrator, "sampler": sampler, "p": actual, "k": b.k,
            "shadow_samples": actual * b.k, "budget": str(b), "seeds": cfg.seeds,
            **error_stats(images, ref, noise, mask), **perceptual_stats(images, ref),
            "penumbra_fraction": float(mask.mean()),
            "rel_mse": float(np.mean((images[0] - ref) ** 2 / (ref ** 2 + 1e-2))),
            "time_first_s": times[0], "time_warm_s": float(np.median(warm)), "note": note})
    bar.close()
    add_ratios(rows)
    outputs = write_outputs(cfg, rows, ref, ref_meta, ref_path, reused, first_images, left_out)
    outputs.update(write_spectra(cfg, rows, ref, first_images, spectra))
    if cfg.figures:
        outputs.update(figures(cfg, rows, progress))
    return rows, outputs


def run_all(cfg: StudyConfig, scene_paths=None):
    """The study on every scene (default: all shipped ones) under ``direct``, each in
    ``out/<scene>/``, then the ``path`` setting on ``cfg.path_scenes`` (in
    ``out/path_<scene>/``), and the summary over scenes (``summary.csv``,
    ``summary.md``).  Returns ``(rows of every scene, summary rows, files)``."""
    scene_paths = list(scene_paths or scenes())
    by_stem = {Path(p).stem: p for p in scenes()}
    for name, given in (("path_scenes", cfg.path_scenes), ("figure_scenes", cfg.figure_scenes or ())):
        unknown = [n for n in given if n not in by_stem]
        if unknown:
            raise ValueError(f"{name} {unknown}: not shipped scenes ({sorted(by_stem)})")
    configs = [dataclasses.replace(cfg, scene=sc, out=str(Path(cfg.out) / Path(sc).stem),
                                   figures=cfg.figures and (cfg.figure_scenes is None or
                                                            Path(sc).stem in cfg.figure_scenes))
               for sc in scene_paths]
    configs += [path_config(cfg, by_stem[n]) for n in cfg.path_scenes]
    for c in configs:  # validate every setting before rendering any
        plan(c)
    all_rows, per_scene, names = [], {}, {}
    for c in configs:
        rows, files = run(c)
        all_rows += rows
        stem = Path(c.scene).stem if c.integrator == "direct" else f"path_{Path(c.scene).stem}"
        per_scene[stem] = files
        names.setdefault(c.integrator, []).append(Path(c.scene).stem)
    summary = summarize(all_rows)
    out = Path(cfg.out)
    with open(out / "summary.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=SUMMARY_COLUMNS)
        w.writeheader()
        w.writerows(summary)
    with open(out / "results_all.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in all_rows:
            w.writerow({c: r.get(c) for c in COLUMNS})
    md = summary_markdown(summary, names)
    md += "\n" + "\n".join(f"### {stem}\n\n" + Path(f["md"]).read_text() for stem, f in per_scene.items())
    (out / "summary.md").write_text(md)
    files = {"summary_csv": out / "summary.csv", "summary_md": out / "summary.md",
             "results_all": out / "results_all.csv", "scenes": per_scene}
    return all_rows, summary, files
