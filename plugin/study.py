"""Soft-shadow variance study: ART against Mitsuba's samplers (paper §5.1, Fig. 9).

For every sampler and budget -- ``p`` pixel samples x ``k`` light samples under
the ``direct`` integrator (``emitter_samples = k``, ``bsdf_samples = 0``) --
render ``R`` independent seeds, measure the MSE against a cached high-budget
reference, and write CSV/JSON/Markdown tables, log-log plots, EXRs and the
Fig. 9 inset figure.  ``python scripts/compare.py --help`` is the CLI.

The reference is the mean of ``ref_passes`` renders with the ``independent``
sampler; its own noise (the variance of that mean, estimated from its two
halves) is reported and subtracted from every MSE (``mse_corrected``).
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np

from .exr import read_exr, write_exr

MITSUBA_SAMPLERS = ("independent", "stratified", "multijitter", "orthogonal", "ldsampler")
ART_SAMPLERS = ("art", "art_tiled", "art_multiclass")
ALL_SAMPLERS = ART_SAMPLERS + MITSUBA_SAMPLERS
DEFAULT_SAMPLERS = ("art", "art_tiled", "art_multiclass", "independent", "stratified", "multijitter",
                    "orthogonal", "ldsampler")
# Installed: the scenes ship inside the package; in a checkout they sit beside plugin/.
SCENES_DIR = next(d for d in (Path(__file__).resolve().parent / "scenes",
                              Path(__file__).resolve().parents[1] / "scenes", Path("scenes")) if d.is_dir() or
                  d == Path("scenes"))


@dataclasses.dataclass(frozen=True)
class Budget:
    """``p`` pixel samples x ``k`` light samples per pixel sample."""
    p: int
    k: int

    @property
    def total(self):
        return self.p * self.k

    def __str__(self):
        return f"{self.p}x{self.k}"


def parse_budgets(text: str):
    """``"4x1,4x4,16x1"`` -> [Budget(4,1), Budget(4,4), Budget(16,1)]."""
    out = []
    for part in str(text).split(","):
        try:
            p, k = (int(v) for v in part.lower().strip().split("x"))
        except ValueError:
            raise ValueError(f"budget {part!r} is not of the form PxK (e.g. 4x16)") from None
        if p < 1 or k < 1:
            raise ValueError(f"budget {part!r}: p and k must be >= 1")
        if k > 256:
            raise ValueError(f"budget {part!r}: k = {k} light samples per pixel sample is more than the "
                             f"direct integrator should unroll (<= 256)")
        out.append(Budget(p, k))
    return out


def default_budgets(p=4, ks=(1, 4, 16, 64)):
    """The paper's Fig. 9 series p x k, plus the equal-budget series p*k x 1."""
    series = [Budget(p, k) for k in ks]
    return series + [Budget(p * k, 1) for k in ks if k > 1]


@dataclasses.dataclass
class StudyConfig:
    scene: str = str(SCENES_DIR / "bars.xml")
    samplers: tuple = DEFAULT_SAMPLERS
    budgets: tuple = tuple(default_budgets())
    res: int = 128
    seeds: int = 4
    out: str = "results/softshadow"
    cache: str = "results/references"
    ref_spp: int = 256
    ref_light_samples: int = 16
    ref_passes: int = 8
    variant: str = "llvm_ad_rgb"
    table: str | None = None
    progress: bool = True


# ---------------------------------------------------------------------------------
# validation (before any rendering)
# ---------------------------------------------------------------------------------

def plan(cfg: StudyConfig):
    """Validate the study and return its cells ``[(sampler, budget, actual_p, note)]``.

    Raises ``ValueError`` for a bad scene path, unknown sampler or impossible
    budget, before anything is rendered.
    """
    import mitsuba as mi
    import mitsuba_art  # noqa: F401  (registers art)
    from art_core.table import load_table
    scene = Path(cfg.scene)
    if not scene.is_file():
        raise ValueError(f"scene {str(scene)!r} does not exist (scenes shipped: "
                         f"{sorted(p.name for p in SCENES_DIR.glob('*.xml'))})")
    unknown = [s for s in cfg.samplers if s not in ALL_SAMPLERS]
    if unknown:
        raise ValueError(f"unknown sampler(s) {unknown}; accepted: {', '.join(ALL_SAMPLERS)}")
    if cfg.res < 4 or cfg.seeds < 1:
        raise ValueError("res must be >= 4 and seeds >= 1")
    if min(cfg.ref_spp, cfg.ref_light_samples, cfg.ref_passes) < 1 or cfg.ref_light_samples > 256:
        raise ValueError("ref_spp and ref_passes must be >= 1 and ref_light_samples in [1, 256]")
    if not cfg.samplers or not cfg.budgets:
        raise ValueError(f"no samplers or no budgets given; samplers from: {', '.join(ALL_SAMPLERS)}")
    if mi.variant() != cfg.variant:
        mi.set_variant(cfg.variant)
    table = load_table(cfg.table)
    cells = []
    for s in cfg.samplers:
        for b in cfg.budgets:
            note = ""
            if s in ("art_tiled", "art_multiclass") and math.isqrt(b.k) ** 2 != b.k:
                raise ValueError(f"budget {b}: sampler {s} needs a square light count k (1, 4, 9, 16, ...)")
            if s == "art_multiclass":
                # one pixel sample per class: budgets of other p are skipped (said in the notes),
                # and an error is raised only when no budget fits
                fits = [bb for bb in cfg.budgets if _multiclass_fits(cfg, bb.p)]
                if not fits:
                    raise ValueError(f"art_multiclass takes one pixel sample per class, and no budget's p "
                                     f"{sorted({bb.p for bb in cfg.budgets})} matches a multi-class table")
                if b not in fits:
                    continue
            desc = {"type": s, "sample_count": b.p}
            if s.startswith("art"):
                desc["table"] = cfg.table or (_multiclass_table(b.p) if s == "art_multiclass" else table.name)
            actual = mi.load_dict(desc).sample_count()
            if actual != b.p:
                note = f"{s} rounds p={b.p} to {actual}"
            cells.append((s, b, actual, note))
    return cells


def _multiclass_fits(cfg, p):
    from art_core.table import load_table
    try:
        return load_table(cfg.table or _multiclass_table(p)).classes == p
    except ValueError:
        return False


def _multiclass_table(classes):
    from art_core.table import tables
    for name in tables():
        if name.startswith(f"art_mc{classes}_"):
            return name
    raise ValueError(f"no shipped multi-class table with {classes} classes (shipped: {tables()})")


# ---------------------------------------------------------------------------------
# rendering
# ---------------------------------------------------------------------------------

def _load(cfg, sampler, p, k, table=None):
    import mitsuba_art
    old = mitsuba_art.set_default_table(table)
    try:
        return mitsuba_art.load_file(cfg.scene, sampler=sampler, spp=p, light_samples=k, res=cfg.res)
    finally:
        mitsuba_art.set_default_table(old)


def render(scene, seed):
    import drjit as dr
    import mitsuba as mi
    t = time.perf_counter()
    img = mi.render(scene, seed=seed)
    dr.eval(img)
    dr.sync_thread()
    return np.array(img, dtype=np.float32), time.perf_counter() - t


def reference(cfg: StudyConfig, progress=None):
    """The cached reference image of ``cfg.scene`` and its metadata (rendered if the
    cache has no file whose parameters match)."""
    meta = {"scene": str(Path(cfg.scene).resolve()), "scene_sha256": _sha(cfg.scene), "res": cfg.res,
            "sampler": "independent", "spp": cfg.ref_spp, "light_samples": cfg.ref_light_samples,
            "passes": cfg.ref_passes, "variant": cfg.variant}
    key = hashlib.sha256(json.dumps(meta, sort_keys=True).encode()).hexdigest()[:16]
    path = Path(cfg.cache) / f"{Path(cfg.scene).stem}_{cfg.res}_{key}.exr"
    if path.is_file():
        img, stored = read_exr(path)
        if {k: stored.get(k) for k in meta} == meta:
            return img, stored, path, True
    scene = _load(cfg, "independent", cfg.ref_spp, cfg.ref_light_samples)
    halves = [[], []]
    it = range(cfg.ref_passes)
    if progress:
        it = progress(it, desc=f"reference {Path(cfg.scene).stem} ({cfg.ref_passes} passes)", leave=False)
    for i in it:
        img, _ = render(scene, seed=1_000_003 + i)
        halves[i % 2].append(img)
    a, b = np.mean(halves[0], 0), np.mean(halves[1], 0) if halves[1] else np.mean(halves[0], 0)
    img = np.mean(halves[0] + halves[1], 0)
    # Var of the mean of all passes ~ E[(a-b)^2] / 4 for two equal halves.
    noise = float(np.mean((a - b) ** 2) / 4) if halves[1] else float("nan")
    stored = dict(meta, noise_mse=noise, samples_per_pixel=cfg.ref_spp * cfg.ref_light_samples * cfg.ref_passes)
    write_exr(path, img, stored)
    return img, stored, path, False


def _sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def run(cfg: StudyConfig):
    """Run the study; returns ``(rows, outputs)``: one dict per cell and the files written."""
    import mitsuba as mi
    cells = plan(cfg)  # raises before rendering
    from tqdm.auto import tqdm
    progress = tqdm if cfg.progress else None
    ref, ref_meta, ref_path, reused = reference(cfg, progress)
    out = Path(cfg.out)
    (out / "renders").mkdir(parents=True, exist_ok=True)
    rows, first_images = [], {}
    bar = tqdm(total=len(cells) * cfg.seeds, desc="renders", disable=not cfg.progress)
    for sampler, b, actual, note in cells:
        table = cfg.table or (_multiclass_table(b.p) if sampler == "art_multiclass" else None)
        scene = _load(cfg, sampler, b.p, b.k, table)
        errs, times = [], []
        for r in range(cfg.seeds):
            img, dt = render(scene, seed=r + 1)
            errs.append(float(np.mean((img - ref) ** 2)))
            times.append(dt)
            if r == 0:
                first_images[(sampler, str(b))] = img
                write_exr(out / "renders" / f"{sampler}_{b}.exr", img,
                          {"sampler": sampler, "p": actual, "k": b.k, "seed": 1, "scene": cfg.scene})
            bar.update()
        e = np.array(errs)
        warm = times[1:] if len(times) > 1 else times
        rows.append({
            "scene": Path(cfg.scene).stem, "sampler": sampler, "p": actual, "k": b.k,
            "shadow_samples": actual * b.k, "budget": str(b), "seeds": cfg.seeds,
            "mse": float(e.mean()), "mse_stderr": float(e.std(ddof=1) / np.sqrt(len(e))) if len(e) > 1 else float("nan"),
            "mse_corrected": float(e.mean() - ref_meta.get("noise_mse", 0.0)),
            "rel_mse": float(np.mean([np.mean((first_images[(sampler, str(b))] - ref) ** 2 / (ref ** 2 + 1e-2))])),
            "time_first_s": times[0], "time_warm_s": float(np.median(warm)), "note": note})
    bar.close()
    # relative to independent at the same budget
    base = {(r["budget"]): r["mse"] for r in rows if r["sampler"] == "independent"}
    for r in rows:
        r["mse_vs_independent"] = r["mse"] / base[r["budget"]] if r["budget"] in base else float("nan")
    outputs = write_outputs(cfg, rows, ref, ref_meta, ref_path, reused, first_images)
    return rows, outputs


# ---------------------------------------------------------------------------------
# outputs
# ---------------------------------------------------------------------------------

COLUMNS = ("scene", "sampler", "p", "k", "shadow_samples", "budget", "seeds", "mse", "mse_stderr",
           "mse_corrected", "mse_vs_independent", "rel_mse", "time_first_s", "time_warm_s", "note")


def markdown(rows, ref_meta):
    budgets = list(dict.fromkeys(r["budget"] for r in rows))
    samplers = list(dict.fromkeys(r["sampler"] for r in rows))
    cell = {(r["sampler"], r["budget"]): r for r in rows}
    head = "| sampler | " + " | ".join(f"{b} ({_total(b)} spp)" for b in budgets) + " |"
    lines = [head, "|" + "---|" * (len(budgets) + 1)]
    for s in samplers:
        vals = []
        for b in budgets:
            r = cell.get((s, b))
            vals.append("" if r is None else f"{r['mse']:.3g} ± {r['mse_stderr']:.1g} ({r['mse_vs_independent']:.2f}×)")
        lines.append(f"| {s} | " + " | ".join(vals) + " |")
    notes = sorted({r["note"] for r in rows if r["note"]})
    foot = [f"MSE ± standard error over {rows[0]['seeds']} seeds (ratio to `independent` at the same budget); "
            f"reference: {ref_meta['samples_per_pixel']} samples/pixel, its own noise "
            f"{ref_meta['noise_mse']:.2g} (already inside these MSEs)."]
    foot += [f"Note: {n}." for n in notes]
    return "\n".join(lines + [""] + foot) + "\n"


def _total(b):
    p, k = (int(v) for v in b.split("x"))
    return p * k


def plot_mse(rows, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    samplers = list(dict.fromkeys(r["sampler"] for r in rows))
    cmap = plt.get_cmap("tab10")
    for i, s in enumerate(samplers):
        for series, style, label in ((lambda r: r["p"] == _p0(rows), "-o", f"{s} (p×k)"),
                                     (lambda r: r["k"] == 1, "--s", None)):
            pts = sorted((r["shadow_samples"], r["mse"], r["mse_stderr"]) for r in rows
                         if r["sampler"] == s and series(r))
            if len(pts) < 1:
                continue
            x, y, e = map(np.array, zip(*pts))
            ax.errorbar(x, y, yerr=np.nan_to_num(e), fmt=style, ms=3.5, lw=1.2, color=cmap(i % 10),
                        label=label, alpha=0.9 if style == "-o" else 0.55, capsize=2)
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
    """Write an (H, W, 3|4) image in [0,1] as PNG through OpenImageIO."""
    import OpenImageIO as oiio
    arr = np.ascontiguousarray((np.clip(rgb01, 0, 1) * 255 + 0.5).astype(np.uint8))
    out = oiio.ImageOutput.create(str(path))
    if out is None:
        raise RuntimeError(f"OpenImageIO cannot write {path}: {oiio.geterror()}")
    spec = oiio.ImageSpec(arr.shape[1], arr.shape[0], arr.shape[2], oiio.UINT8)
    out.open(str(path), spec)
    out.write_image(arr)
    out.close()
    return path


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


def write_outputs(cfg, rows, ref, ref_meta, ref_path, reused, images):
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
            "reference": dict(ref_meta, path=str(ref_path), reused=reused), "rows": rows}
    (out / "results.json").write_text(json.dumps(meta, indent=2))
    files["json"] = out / "results.json"
    (out / "results.md").write_text(markdown(rows, ref_meta))
    files["md"] = out / "results.md"
    files["plot"] = plot_mse(rows, out / "mse_vs_samples.png", f"{Path(cfg.scene).stem}, {cfg.res}², direct")
    files["fig9"] = fig9(rows, ref, images, out / "fig9_insets.png")
    files["error_maps"] = error_maps(rows, ref, images, out / "error_maps.png")
    write_exr(out / "reference.exr", ref, ref_meta)
    files["reference"] = out / "reference.exr"
    return files


def update_readme(readme, md, plot, image_dir="docs"):
    """Replace the README section between ``<!-- study:begin -->`` and ``<!-- study:end -->``
    with the study's table and plot (the plot copied to ``docs/``)."""
    import shutil
    readme = Path(readme)
    img = readme.parent / image_dir / "softshadow_mse.png"
    img.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(plot, img)
    text = readme.read_text()
    begin, end = "<!-- study:begin -->", "<!-- study:end -->"
    if begin not in text or end not in text:
        raise ValueError(f"{readme} has no {begin} ... {end} section")
    block = f"{begin}\n{md}\n![MSE against shadow samples]({image_dir}/softshadow_mse.png)\n{end}"
    head, rest = text.split(begin, 1)
    readme.write_text(head + block + rest.split(end, 1)[1])
