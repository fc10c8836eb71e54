"""Figures: MSE against shadow samples, the Fig. 9 insets, error maps and spectra."""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np

from ..exr import write_exr
from .config import SPECTRUM_SAMPLERS, StudyConfig, _multiclass_table, _total
from .metrics import radial_power
from .render import _load, reference, render

#: One colour and marker per sampler (figures a reader can decode: no two share both).
SAMPLER_STYLES = {
    "art": ("#d62728", "o"), "art_tiled": ("#ff7f0e", "s"), "art_multiclass": ("#8c564b", "D"),
    "art_screen": ("#e377c2", "^"), "art_tiled_screen": ("#bcbd22", "v"), "art_multiclass_screen": ("#9467bd", "<"),
    "ld_grouped": ("#1f77b4", "P"), "ld_grouped_xor": ("#17becf", "X"), "zsobol": ("#2ca02c", "*"),
    "independent": ("#7f7f7f", "8"), "stratified": ("#393b79", "h"), "multijitter": ("#637939", "p"),
    "orthogonal": ("#843c39", "d"), "ldsampler": ("#000000", ">"),
}


def sampler_style(name):
    """``(colour, marker)`` of a sampler in every figure."""
    return SAMPLER_STYLES.get(name, ("#aaaaaa", "x"))


def plot_mse(rows, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    samplers = list(dict.fromkeys(r["sampler"] for r in rows))
    samplers.sort(key=lambda s: not s.startswith("art"))   # the ART modes first, drawn on top
    for i, s in enumerate(samplers):
        colour, marker = sampler_style(s)
        for series, style, label in ((lambda r: r["p"] == _p0(rows), "-" + marker, f"{s} (p×k)"),
                                     (lambda r: r["k"] == 1, "--" + marker, None)):
            pts = sorted((r["shadow_samples"], r["mse"], r["mse_stderr"]) for r in rows
                         if r["sampler"] == s and series(r))
            if len(pts) < 1:
                continue
            x, y, e = map(np.array, zip(*pts))
            ax.errorbar(x, y, yerr=np.nan_to_num(e), fmt=style, ms=3.5, lw=1.2, color=colour,
                        label=label, alpha=0.9 if style[1] != "-" else 0.55, capsize=2,
                        zorder=3 if s.startswith("art") else 2)
            # where bias dominates: bias² above half the MSE, drawn as a ring
            biased = [(r["shadow_samples"], r["mse"]) for r in rows if r["sampler"] == s and series(r)
                      and r["bias2"] > 0.5 * r["mse"] and r["bias2"] > 3 * r["bias2_stderr"]]
            if biased:
                bx, by = zip(*biased)
                ax.scatter(bx, by, s=80, facecolors="none", edgecolors="k", lw=1.0, zorder=5,
                           label="bias² > MSE/2" if i == 0 and style[1] != "-" else None)
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("shadow samples per pixel (p · k)")
    ax.set_ylabel("MSE vs reference")
    ax.set_title(title + f"\nsolid: p = {_p0(rows)} pixel samples × k light samples;  dashed: p·k × 1", fontsize=9)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def _p0(rows):
    ps = [r["p"] for r in rows if r["k"] > 1]
    return max(set(ps), key=ps.count) if ps else rows[0]["p"]


def inset_box(ref, size, renders=()):
    """The size x size window to show in the insets: where the given low-budget renders
    err most (penumbrae are where shadow rays disagree), or, without renders, where the
    reference has the largest mean gradient."""
    from scipy.ndimage import uniform_filter
    if len(renders):
        g = np.mean([np.mean((r - ref) ** 2, -1) for r in renders], 0)
    else:
        g = np.hypot(*np.gradient(ref.mean(-1)))
    score = uniform_filter(g, size=size, mode="constant")
    h = size // 2
    score[:h, :] = score[-h:, :] = 0
    score[:, :h] = score[:, -h:] = 0
    y, x = np.unravel_index(np.argmax(score), score.shape)
    return max(0, y - h), max(0, x - h)


def _tonemap(img):
    return np.clip(np.where(img <= 0.0031308, 12.92 * img, 1.055 * np.power(np.maximum(img, 0), 1 / 2.4) - 0.055), 0, 1)


def write_png(path, rgb01):
    """Write an (H, W, 3|4) image in [0,1] as PNG (``art_core.plots.write_png``)."""
    from art_core.plots import write_png as _write
    return _write(path, rgb01)


def _figure_to_array(fig):
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3] / 255.0


def fig9(rows, ref, images, path, size=None):
    """Paper Fig. 9 layout: the reference with the inset marked, then for every light
    budget (rows) and sampler (columns) the same inset crop, labelled with the MSE."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle
    p0 = _p0(rows)
    budgets = sorted({(r["p"], r["k"]) for r in rows if r["p"] == p0}, key=lambda b: b[1])
    samplers = list(dict.fromkeys(r["sampler"] for r in rows))
    mse = {(r["sampler"], r["p"], r["k"]): r["mse"] for r in rows}
    size = size or max(16, ref.shape[0] // 4)
    k0 = budgets[0][1]
    y0, x0 = inset_box(ref, size, [img for (s, b), img in images.items() if b == f"{p0}x{k0}"])
    ncol = len(samplers) + 1
    fig, axes = plt.subplots(len(budgets), ncol, figsize=(1.6 * ncol, 1.75 * len(budgets)), squeeze=False)
    for i, (p, k) in enumerate(budgets):
        ax = axes[i, 0]
        if i == 0:
            ax.imshow(_tonemap(ref))
            ax.add_patch(Rectangle((x0, y0), size, size, fill=False, ec="red", lw=1))
            ax.set_title("reference", fontsize=7)
        else:
            ax.imshow(_tonemap(ref[y0:y0 + size, x0:x0 + size]), interpolation="nearest")
            ax.set_title("reference inset", fontsize=7)
        ax.set_ylabel(f"{p} × {k}", fontsize=8)
        for j, s in enumerate(samplers):
            ax = axes[i, j + 1]
            img = images.get((s, f"{p}x{k}"))
            if img is not None:
                ax.imshow(_tonemap(img[y0:y0 + size, x0:x0 + size]), interpolation="nearest")
                ax.set_xlabel(f"MSE {mse.get((s, p, k), float('nan')):.2e}", fontsize=6)
            if i == 0:
                ax.set_title(s, fontsize=7)
    return _finish(fig, axes, f"Soft shadows, p = {p0} pixel samples × k light samples (rows)", path)


def error_maps(rows, ref, images, path, k=None):
    """Per-pixel |error| maps of every sampler at one budget (default: the largest k of the p series)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    p0 = _p0(rows)
    ks = sorted({r["k"] for r in rows if r["p"] == p0})
    k = k or (16 if 16 in ks else ks[-1])
    samplers = [s for s in dict.fromkeys(r["sampler"] for r in rows) if (s, f"{p0}x{k}") in images]
    errs = [np.abs(images[(s, f"{p0}x{k}")] - ref).mean(-1) for s in samplers]
    vmax = max(float(np.percentile(e, 99.5)) for e in errs) if errs else 1
    fig, axes = plt.subplots(1, len(samplers), figsize=(1.9 * len(samplers), 2.2), squeeze=False)
    for ax, s, e in zip(axes[0], samplers, errs):
        ax.imshow(e, cmap="magma", vmin=0, vmax=vmax)
        ax.set_title(f"{s}\nRMSE {np.sqrt(np.mean(e ** 2)):.3g}", fontsize=7)
    return _finish(fig, axes, f"|error| per pixel, {p0} × {k}, seed 1 (same colour scale)", path)


def _finish(fig, axes, title, path):
    """Image panels without ticks, a title, written as PNG through OpenImageIO."""
    import matplotlib.pyplot as plt
    for ax in axes.ravel():
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title, fontsize=8)
    fig.tight_layout()
    write_png(path, _figure_to_array(fig))
    plt.close(fig)
    return path


def spectrum_budget(budgets):
    """The budget of the error-spectrum figure: 4 x 1 if studied, else the smallest p x 1, else the first."""
    budgets = list(budgets)
    ones = [b for b in budgets if b.endswith("x1")]
    return "4x1" if "4x1" in budgets else (min(ones, key=_total) if ones else budgets[0])


def write_spectra(cfg, rows, ref, images, spectra):
    """The error's radially averaged power spectrum of every cell (``error_spectra.csv``:
    sampler, budget, frequency in cycles per pixel, power; mean over the seeds), and a
    figure (``error_spectra.png``) with, side by side for :data:`SPECTRUM_SAMPLERS` at
    :func:`spectrum_budget`, the error image of the first seed, its power spectrum (mean
    over seeds) and the radial average (Heitz et al. 2019; Ahmed & Wonka 2020)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = Path(cfg.out)
    with open(out / "error_spectra.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(("sampler", "budget", "frequency", "power"))
        for (s, b), P in spectra.items():
            for fr, pw in zip(*radial_power(P)):
                w.writerow((s, b, f"{fr:.6g}", f"{pw:.6g}"))
    b = spectrum_budget(dict.fromkeys(r["budget"] for r in rows))
    samplers = [s for s in SPECTRUM_SAMPLERS + tuple(r["sampler"] for r in rows if r["sampler"] not in
                                                     SPECTRUM_SAMPLERS and r["sampler"].startswith("art_screen"))
                if (s, b) in spectra]
    files = {"spectra_csv": out / "error_spectra.csv"}
    if not samplers:
        return files
    errs = [(images[(s, b)] - ref).mean(-1) for s in samplers]
    vmax = max(float(np.percentile(np.abs(e), 99)) for e in errs) or 1.0
    logs = [np.log10(spectra[(s, b)] + 1e-30) for s in samplers]
    hi = max(float(np.percentile(v, 99.5)) for v in logs)
    n = len(samplers)
    fig, axes = plt.subplots(3, n, figsize=(1.9 * n, 6.0), squeeze=False)
    row = {r["sampler"]: r for r in rows if r["budget"] == b}
    curves = [radial_power(spectra[(s, b)]) for s in samplers]
    top = max(float(c[1].max()) for c in curves)
    for j, s in enumerate(samplers):
        axes[0, j].imshow(errs[j], cmap="RdBu_r", vmin=-vmax, vmax=vmax, interpolation="nearest")
        axes[0, j].set_title(f"{s}\npmse1 {row[s]['pmse1']:.2g}, MSE {row[s]['mse']:.2g}", fontsize=6.5)
        axes[1, j].imshow(logs[j], cmap="viridis", vmin=hi - 3, vmax=hi, interpolation="nearest")
        ax = axes[2, j]
        ax.plot(*curves[j], lw=1)
        ax.set_ylim(0, 1.05 * top)
        ax.set_xlim(0, 0.5)
        ax.tick_params(labelsize=5)
        ax.set_xlabel("cycles / pixel", fontsize=6)
    for ax in axes[:2].ravel():
        ax.set_xticks([])
        ax.set_yticks([])
    axes[0, 0].set_ylabel("error, seed 1", fontsize=7)
    axes[1, 0].set_ylabel("power (log10, 3 decades)", fontsize=7)
    axes[2, 0].set_ylabel("radial power", fontsize=7)
    fig.suptitle(f"{Path(cfg.scene).stem}: error images and their power spectra, {b}", fontsize=8)
    fig.tight_layout()
    files["spectra_png"] = write_png(out / "error_spectra.png", _figure_to_array(fig))
    plt.close(fig)
    return files


def _mosaic(tiles, ncol, gap=2):
    """Equal-sized (h, w, 3) images in rows of ``ncol``, separated by ``gap`` black pixels."""
    h, w = tiles[0].shape[:2]
    nrow = -(-len(tiles) // ncol)
    out = np.zeros((nrow * (h + gap) - gap, ncol * (w + gap) - gap, 3), dtype=np.float32)
    for n, t in enumerate(tiles):
        r, c = divmod(n, ncol)
        out[r * (h + gap):r * (h + gap) + h, c * (w + gap):c * (w + gap) + w] = t
    return out


def figures(cfg: StudyConfig, rows, progress=None):
    """Fig. 9 at ``figure_res`` (insets of a quarter of the image, at least 96², where the
    lowest-budget renders err most -- the penumbrae) and the |error| maps, from renders
    with the study's first seed and its p x k budgets; a PNG and an EXR of each."""
    out = Path(cfg.out)
    res = cfg.figure_res
    fcfg = dataclasses.replace(cfg, res=res)
    p0 = _p0(rows)
    cells = [(r["sampler"], r["p"], r["k"]) for r in rows if r["p"] == p0]
    # its reference: 2 passes of 64 x 16 independent samples, cached as the study's is
    ref = reference(dataclasses.replace(fcfg, ref_sampler="independent", ref_spp=64, ref_light_samples=16,
                                        ref_passes=2))[0]
    images = {}
    it = progress(cells, desc=f"figures {Path(cfg.scene).stem} ({res}²)", leave=False) if progress else cells
    (out / f"renders_{res}").mkdir(parents=True, exist_ok=True)
    for sampler, p, k in it:
        table = cfg.table or (_multiclass_table(p) if sampler.startswith("art_multiclass") else None)
        img, _ = render(_load(fcfg, sampler, p, k, table), seed=1)
        images[(sampler, f"{p}x{k}")] = img
        write_exr(out / f"renders_{res}" / f"{sampler}_{p}x{k}.exr", img,
                  {"sampler": sampler, "p": p, "k": k, "seed": 1, "scene": cfg.scene, "res": res})
    write_exr(out / f"renders_{res}" / "reference.exr", ref,
              {"sampler": "independent", "spp": 64 * 16 * 2, "scene": cfg.scene, "res": res})
    size = max(96, res // 4)
    stem = Path(cfg.scene).stem
    files = {"fig9_hires": fig9(rows, ref, images, out / f"fig9_{stem}_{res}.png", size=size),
             "error_maps_hires": error_maps(rows, ref, images, out / f"error_maps_{stem}_{res}.png")}
    # the same panels as linear HDR data
    ks = sorted({k for _, _, k in cells})
    y0, x0 = inset_box(ref, size, [img for (s, b), img in images.items() if b == f"{p0}x{ks[0]}"])
    samplers = list(dict.fromkeys(s for s, _, _ in cells))
    crop = (slice(y0, y0 + size), slice(x0, x0 + size))
    tiles = []
    for k in ks:
        tiles.append(ref[crop])
        tiles += [images.get((s, f"{p0}x{k}"), np.zeros_like(ref))[crop] for s in samplers]
    write_exr(files["fig9_hires"].with_suffix(".exr"), _mosaic(tiles, len(samplers) + 1),
              {"rows": [f"{p0}x{k}" for k in ks], "columns": ["reference"] + samplers,
               "inset": [int(y0), int(x0), int(size)]})
    k = 16 if 16 in ks else ks[-1]
    errs = [np.abs(images[(s, f"{p0}x{k}")] - ref) for s in samplers if (s, f"{p0}x{k}") in images]
    write_exr(files["error_maps_hires"].with_suffix(".exr"), _mosaic(errs, len(errs)),
              {"budget": f"{p0}x{k}", "columns": samplers})
    return files
