"""Tables: the ratios to the best built-in, the per-scene and summary Markdown, the CSV and
JSON files, and the README's and ``docs/results.md``'s generated sections."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np

from ..exr import write_exr
from .config import MITSUBA_SAMPLERS, PSF_SIGMAS, YARDSTICKS, _total, check_writable
from .figures import error_maps, fig9, plot_mse


def add_ratios(rows):
    """Each row's MSE ratios at its budget: to ``independent``; to the stronger ``ld_grouped``
    (Owen or XOR, whichever of them the study has is lower); to the best Mitsuba built-in
    that renders the same count (``best_builtin`` names it)."""
    groups = {
        "independent": ("independent",),
        "ld_grouped": YARDSTICKS,
        "best_builtin": MITSUBA_SAMPLERS,
    }
    for key, names in groups.items():
        best = {}
        for r in rows:
            if r["sampler"] in names and r["mse"] < best.get(r["budget"], (np.inf, ""))[0]:
                best[r["budget"]] = (r["mse"], r["sampler"])
        for r in rows:
            mse, name = best.get(r["budget"], (np.nan, ""))
            r[f"mse_vs_{key}"] = r["mse"] / mse
            if key == "best_builtin":
                r["best_builtin"] = name
    # the perceptual error, to ld_grouped (Owen) at the same budget -- at p x 1 per-pixel
    # Owen-Sobol -- and to the screen-space zsobol
    for ref_name in ("ld_grouped", "zsobol"):
        base = {r["budget"]: r for r in rows if r["sampler"] == ref_name}
        for r in rows:
            b = base.get(r["budget"])
            for sigma in PSF_SIGMAS:
                key = f"pmse{sigma}"
                if key in r:
                    r[f"{key}_vs_{ref_name}"] = r[key] / b[key] if b is not None else float("nan")
            if ref_name == "zsobol":
                r["mse_vs_zsobol"] = r["mse"] / b["mse"] if b is not None else float("nan")


COLUMNS = ("scene", "integrator", "sampler", "p", "k", "shadow_samples", "budget", "seeds", "mse", "mse_stderr",
           "mse_corrected", "bias2", "bias2_stderr", "variance", "mse_penumbra", "penumbra_fraction",
           "mse_vs_independent", "mse_vs_ld_grouped", "mse_vs_best_builtin", "best_builtin", "rel_mse",
           "time_first_s", "time_warm_s", "note", "pmse1", "pmse1_stderr", "pmse2", "pmse2_stderr",
           "pmse1_vs_ld_grouped", "pmse2_vs_ld_grouped", "pmse1_vs_zsobol", "pmse2_vs_zsobol", "mse_vs_zsobol")


def markdown(rows, ref_meta, left_out=()):
    """Per scene: MSE ± standard error (ratios to the best built-in at the same count and
    to the stronger ``ld_grouped``), then bias², variance and penumbra MSE of every cell."""
    budgets = list(dict.fromkeys(r["budget"] for r in rows))
    samplers = list(dict.fromkeys(r["sampler"] for r in rows))
    cell = {(r["sampler"], r["budget"]): r for r in rows}

    def grid(fmt):
        head = "| sampler | " + " | ".join(f"{b} ({_total(b)} spp)" for b in budgets) + " |"
        lines = [head, "|" + "---|" * (len(budgets) + 1)]
        for s in samplers:
            vals = ["" if cell.get((s, b)) is None else fmt(cell[(s, b)]) for b in budgets]
            lines.append(f"| {s} | " + " | ".join(vals) + " |")
        return lines

    lines = ["MSE ± standard error (ratio to the best Mitsuba built-in that renders the count, to the "
             "stronger `ld_grouped`):", ""]
    lines += grid(lambda r: f"{r['mse']:.3g} ± {r['mse_stderr']:.1g} ({r['mse_vs_best_builtin']:.2f}×, "
                            f"{r['mse_vs_ld_grouped']:.2f}×)")
    if all("pmse1" in r for r in rows):
        lines += ["", "Perceptual error: mean square of the error image after a normalized Gaussian of σ = 1 px "
                      "/ 2 px (`pmse1` / `pmse2`), ± standard error, (ratios to `ld_grouped` at the same budget, "
                      "at p × 1 per-pixel Owen-Sobol):", ""]
        lines += grid(lambda r: f"{r['pmse1']:.3g} ± {r['pmse1_stderr']:.1g} / {r['pmse2']:.3g} ± "
                                f"{r['pmse2_stderr']:.1g} ({r['pmse1_vs_ld_grouped']:.2f}×, "
                                f"{r['pmse2_vs_ld_grouped']:.2f}×)")
    lines += ["", "bias² ± standard error / variance of one render / MSE over the penumbra pixels:", ""]
    lines += grid(lambda r: f"{r['bias2']:.1e} ± {r['bias2_stderr']:.0e} / {r['variance']:.2e} / "
                            f"{r['mse_penumbra']:.2e}")
    notes = sorted({r["note"] for r in rows if r["note"]} | set(left_out))
    foot = [f"{rows[0]['seeds']} seeds per cell; reference: {ref_meta['samples_per_pixel']} samples/pixel, "
            f"its own noise {ref_meta['noise_mse']:.2g} (subtracted in bias²); penumbra: "
            f"{100 * rows[0]['penumbra_fraction']:.1f} % of the pixels."]
    foot += [f"Note: {n}." for n in notes]
    return "\n".join(lines + [""] + foot) + "\n"


def write_outputs(cfg, rows, ref, ref_meta, ref_path, reused, images, left_out=()):
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    with open(out / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c) for c in COLUMNS})
    files["csv"] = out / "results.csv"
    meta = {"config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(cfg).items()
                       if k != "budgets"} | {"budgets": [str(b) for b in cfg.budgets]},
            "reference": dict(ref_meta, path=str(ref_path), reused=reused), "rows": rows,
            "left_out": list(left_out)}
    (out / "results.json").write_text(json.dumps(meta, indent=2))
    files["json"] = out / "results.json"
    (out / "results.md").write_text(markdown(rows, ref_meta, left_out))
    files["md"] = out / "results.md"
    files["plot"] = plot_mse(rows, out / "mse_vs_samples.png",
                             f"{Path(cfg.scene).stem}, {cfg.res}², {cfg.integrator}")
    files["fig9"] = fig9(rows, ref, images, out / "fig9_insets.png")
    files["error_maps"] = error_maps(rows, ref, images, out / "error_maps.png")
    write_exr(out / "reference.exr", ref, ref_meta)
    files["reference"] = out / "reference.exr"
    return files


SUMMARY_COLUMNS = ("integrator", "sampler", "budget", "scenes", "gmean_mse_vs_best_builtin",
                   "gmean_mse_vs_independent", "gmean_mse_vs_ld_grouped", "bias2_share", "max_bias2_z",
                   "gmean_pmse1_vs_ld_grouped", "gmean_pmse2_vs_ld_grouped")


def summarize(rows):
    """Per (integrator, sampler, budget) over scenes: geometric means of the MSE ratios to
    the best built-in at the same count, to ``independent`` and to the stronger
    ``ld_grouped``, the mean share of bias² in the MSE, and the largest bias² in standard
    errors (``max_bias2_z``: values below about 3 are noise)."""
    out = []
    keys = list(dict.fromkeys((r.get("integrator", "direct"), r["sampler"], r["budget"]) for r in rows))
    for integ, s, b in keys:
        rs = [r for r in rows if (r.get("integrator", "direct"), r["sampler"], r["budget"]) == (integ, s, b)]

        def gmean(key):
            v = [r[key] for r in rs if np.isfinite(r.get(key, np.nan)) and r[key] > 0]
            return float(np.exp(np.mean(np.log(v)))) if len(v) == len(rs) else float("nan")
        out.append({"integrator": integ, "sampler": s, "budget": b, "scenes": len(rs),
                    "gmean_mse_vs_best_builtin": gmean("mse_vs_best_builtin"),
                    "gmean_mse_vs_independent": gmean("mse_vs_independent"),
                    "gmean_mse_vs_ld_grouped": gmean("mse_vs_ld_grouped"),
                    "bias2_share": float(np.mean([max(r["bias2"], 0.0) / r["mse"] for r in rs])),
                    "max_bias2_z": float(max(r["bias2"] / max(r["bias2_stderr"], 1e-30) for r in rs)),
                    "gmean_pmse1_vs_ld_grouped": gmean("pmse1_vs_ld_grouped"),
                    "gmean_pmse2_vs_ld_grouped": gmean("pmse2_vs_ld_grouped")})
    return out


def summary_markdown(summary, scene_names):
    """One table per integrator setting: ratio to the best built-in / to the stronger
    ``ld_grouped`` / share of bias² in the MSE, geometric means over ``scene_names``
    (``{integrator: [scene, ...]}``)."""
    lines = []
    for integ, names in scene_names.items():
        rows = [r for r in summary if r["integrator"] == integ]
        budgets = list(dict.fromkeys(r["budget"] for r in rows))
        samplers = list(dict.fromkeys(r["sampler"] for r in rows))
        cell = {(r["sampler"], r["budget"]): r for r in rows}

        def table(fmt):
            out = ["| sampler | " + " | ".join(f"{b} ({_total(b)} spp)" for b in budgets) + " |",
                   "|" + "---|" * (len(budgets) + 1)]
            for s in samplers:
                out.append(f"| {s} | " + " | ".join("" if cell.get((s, b)) is None else fmt(cell[(s, b)])
                                                     for b in budgets) + " |")
            return out + [""]
        lines += [f"`{integ}`: geometric mean over {len(names)} scene(s) ({', '.join(names)}) of the MSE ratio to "
                  f"the best Mitsuba built-in rendering the same count / to the stronger `ld_grouped`, and the "
                  f"share of bias² in the MSE (blank: the sampler does not render that count):", ""]
        lines += table(lambda r: f"{r['gmean_mse_vs_best_builtin']:.2f} / {r['gmean_mse_vs_ld_grouped']:.2f} / "
                                 f"{100 * r['bias2_share']:.1f} %")
        if any(np.isfinite(r["gmean_pmse1_vs_ld_grouped"]) for r in rows):
            lines += [f"`{integ}`, perceptual error: geometric mean over the scenes of `pmse1` / `pmse2` (the "
                      f"error filtered by a normalized Gaussian of σ = 1 / 2 px) relative to `ld_grouped` at the "
                      f"same budget (at p × 1: per-pixel Owen-Sobol):", ""]
            lines += table(lambda r: f"{r['gmean_pmse1_vs_ld_grouped']:.2f} / {r['gmean_pmse2_vs_ld_grouped']:.2f}")
    return "\n".join(lines)


README_MARKERS = ("<!-- study:begin -->", "<!-- study:end -->")


def check_readme(readme, image_dir="docs", markers=README_MARKERS) -> str:
    """The text of ``readme`` if :func:`update_readme` can write it and its ``image_dir``
    (``ValueError`` otherwise): checked before the study renders anything."""
    readme = Path(readme)
    if not readme.is_file():
        raise ValueError(f"readme {str(readme)!r} is not a file: give an existing README with a "
                         f"{markers[0]} ... {markers[1]} section")
    text = readme.read_text()
    if any(m not in text for m in markers):
        raise ValueError(f"readme {str(readme)!r} has no {markers[0]} ... {markers[1]} section")
    check_writable(readme.parent / image_dir, "readme's docs")
    return text


def replace_section(text: str, block: str, markers=README_MARKERS) -> str:
    """``text`` with what lies between the two ``markers`` replaced by ``block``."""
    begin, end = markers
    head, rest = text.split(begin, 1)
    return head + f"{begin}\n{block}\n{end}" + rest.split(end, 1)[1]


def art_rows(markdown_text: str) -> str:
    """``markdown_text`` with only the ART samplers' rows left in its tables (the README's
    short form; ``docs/study.md`` keeps every row)."""
    keep = []
    for line in markdown_text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")] if line.startswith("| ") else None
        if cells and cells[0] not in ("sampler", "---") and not cells[0].startswith("art"):
            continue
        keep.append(line)
    return "\n".join(keep)


RESULTS_PAGE = """# Results

Generated by `python scripts/main.py --readme README.md` (the main job's numbers): the
corpus study's held-out half first, then the soft-shadow study of the shipped scenes.  How
they are measured: [study_method.md](study_method.md), [corpus.md](corpus.md).

## Scenes the design never saw

<!-- corpus:begin -->
<!-- corpus:end -->

## The soft-shadow study

<!-- study:begin -->
<!-- study:end -->
"""


def write_results(readme, markers, block: str, headline: str, image_dir: str = "docs") -> Path:
    """Put ``block`` between ``markers`` in ``<image_dir>/results.md`` (created from
    :data:`RESULTS_PAGE` when missing) and the one-paragraph ``headline`` between them in
    ``readme``; returns the results page."""
    readme = Path(readme)
    text = check_readme(readme, image_dir, markers)
    page = readme.parent / image_dir / "results.md"
    if not page.is_file() or any(m not in page.read_text() for m in markers):
        page.write_text(RESULTS_PAGE)
    page.write_text(replace_section(page.read_text(), block, markers))
    readme.write_text(replace_section(text, headline, markers))
    return page


def update_readme(readme, md, plot, image_dir="docs", summary_rows=None):
    """The study's summary (the ART samplers' rows) and plot into ``docs/results.md``
    (:func:`write_results`), a pointer to it into the README between
    :data:`README_MARKERS`; every scene's table goes to ``docs/study.md`` and the plot to
    ``docs/softshadow_mse.png``."""
    import shutil
    readme = Path(readme)
    check_readme(readme, image_dir)
    docs = readme.parent / image_dir
    docs.mkdir(parents=True, exist_ok=True)
    if plot is not None:
        shutil.copyfile(plot, docs / "softshadow_mse.png")
    (docs / "study.md").write_text("# Soft-shadow study: every scene\n\nGenerated by `python scripts/compare.py "
                                   "--readme README.md`.\n\n" + md)
    summary = md.split("\n### ", 1)[0].rstrip()
    block = (f"{art_rows(summary)}\n\nEvery sampler's row, and per scene with bias², variance and penumbra "
             f"MSE: [study.md](study.md).\n\n![MSE against shadow samples](softshadow_mse.png)")
    headline = (f"{study_headline(summary_rows)}The soft-shadow study of the shipped scenes (`direct` and `path`, "
                f"every Mitsuba sampler): [{image_dir}/results.md]({image_dir}/results.md#the-soft-shadow-study).")
    write_results(readme, README_MARKERS, block, headline, image_dir)


def study_headline(summary_rows) -> str:
    """One sentence of the summary (:func:`summarize`): the range over the budgets of the
    geometric mean over the scenes of ``art``'s (at p x 1) and ``art_tiled``'s (at p x k, k > 1)
    MSE ÷ the best built-in under ``direct``; empty without them."""
    def span(sampler, k_one):
        v = [r["gmean_mse_vs_best_builtin"] for r in summary_rows or ()
             if r["integrator"] == "direct" and r["sampler"] == sampler and (r["budget"].endswith("x1") == k_one)
             and np.isfinite(r["gmean_mse_vs_best_builtin"])]
        return f"{min(v):.2f}–{max(v):.2f}" if v else None
    a, t = span("art", True), span("art_tiled", False)
    if not (a and t):
        return ""
    return (f"Under `direct`, `art`'s MSE ÷ the best Mitsuba built-in rendering the same count is {a} at p × 1, "
            f"`art_tiled`'s {t} at p × k (geometric means over the shipped scenes).  ")
