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
import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np

from .exr import read_exr, write_exr

MITSUBA_SAMPLERS = ("independent", "stratified", "multijitter", "orthogonal", "ldsampler")
ART_SAMPLERS = ("art", "art_tiled", "art_multiclass")
#: The p x k yardstick: grouped (0,2)-sequences, Owen-scrambled or digitally shifted (the
#: ``mse_vs_ld_grouped`` ratios compare with the stronger of the two at each budget).
YARDSTICKS = ("ld_grouped", "ld_grouped_xor")
#: The screen-space yardstick (Ahmed & Wonka 2020): the anchor of the perceptual error.
#: ``art_screen``: the ``art`` sampler with ``screen_space='morton'``.
SCREEN_SAMPLERS = ("zsobol", "art_screen", "art_tiled_screen", "art_multiclass_screen")
ALL_SAMPLERS = ART_SAMPLERS + YARDSTICKS + SCREEN_SAMPLERS + MITSUBA_SAMPLERS
DEFAULT_SAMPLERS = ART_SAMPLERS + YARDSTICKS + SCREEN_SAMPLERS[:3] + MITSUBA_SAMPLERS
#: The perceptual error: the error image filtered by a normalized Gaussian of these sigmas
#: (pixels), a simple point-spread function (Chizhov et al. 2022, "Perceptual Error
#: Optimization for Monte Carlo Rendering").
PSF_SIGMAS = (1, 2)
#: The samplers of the error-spectrum figure, in this order (those the study has).
SPECTRUM_SAMPLERS = ("independent", "ldsampler", "ld_grouped", "zsobol", "art", "art_screen")
#: Samplers of the ``path`` setting (the light groups serve ``direct`` only).
PATH_SAMPLERS = ("art", "ld_grouped") + MITSUBA_SAMPLERS
#: The checkout's scenes (the study runs from the checkout: scripts/softshadow/ -> scenes/).
SCENES_DIR = Path(__file__).resolve().parents[2] / "scenes"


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


def scenes():
    """The shipped soft-shadow scenes, by name."""
    return sorted(str(p) for p in SCENES_DIR.glob("*.xml"))


@dataclasses.dataclass
class StudyConfig:
    scene: str = str(SCENES_DIR / "bars.xml")
    samplers: tuple = DEFAULT_SAMPLERS
    # powers of two and prime squares (Mitsuba's orthogonal renders only the latter) at one
    # light sample per pixel sample, and the Fig. 9 series 4 x k
    budgets: tuple = tuple(parse_budgets("1x1,4x1,9x1,16x1,25x1,49x1,64x1,4x4,4x16,16x4,16x16"))
    res: int = 128
    seeds: int = 8
    #: ``direct`` (the scene file's, emitter_samples = k) or ``path`` (max_depth, k = 1)
    integrator: str = "direct"
    max_depth: int = 5
    out: str = "results/softshadow"
    cache: str = "results/references"
    # The reference: the mean of ref_passes renders of Mitsuba's multijitter sampler (unbiased,
    # and at 1024 x 1 its error per render is ~5e-7 on these scenes, so 16 passes put the
    # reference's own noise near 3e-8, below the bias² the study must resolve).
    ref_sampler: str = "multijitter"
    ref_spp: int = 1024
    ref_light_samples: int = 1
    ref_passes: int = 16
    variant: str = "llvm_ad_rgb"
    table: str | None = None
    progress: bool = True
    figures: bool = True
    figure_res: int = 512
    visibility_spp: int = 64
    # the path setting of run_all: these shipped scenes (interreflection) under `path`
    path_scenes: tuple = ("box_room",)
    path_budgets: tuple = tuple(parse_budgets("4x1,9x1,16x1,25x1,49x1,64x1"))
    path_res: int = 64
    path_seeds: int = 8
    path_ref_passes: int = 16
    #: run_all: the scenes whose ``figure_res`` figures it renders (docs/ shows these two);
    #: None: every scene
    figure_scenes: tuple | None = ("box_room", "slanted")
    #: the budgets the screen-space samplers (:data:`SCREEN_SAMPLERS`) render: the perceptual
    #: study's p x 1 and 4 x k (the 16 x k budgets serve the multi-class comparison); None: all
    screen_budgets: tuple | None = tuple(parse_budgets("1x1,4x1,9x1,16x1,25x1,49x1,64x1,4x4,4x16"))

    def __post_init__(self):
        # each sampler and budget once, in the order given
        self.samplers, self.budgets = tuple(dict.fromkeys(self.samplers)), tuple(dict.fromkeys(self.budgets))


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
    from art_core.table import load_table, tables
    check_scene_file(cfg.scene)
    if cfg.variant.startswith("scalar_") or cfg.variant.split("_")[0] not in ("llvm", "cuda"):
        raise ValueError(f"variant {cfg.variant!r}: the study's samplers are vectorized; use an llvm_* or cuda_* "
                         f"variant (e.g. llvm_ad_rgb)")
    if cfg.variant not in mi.variants():
        raise ValueError(f"variant {cfg.variant!r} is not one of Mitsuba's variants {mi.variants()}")
    if not (cfg.variant.endswith("_rgb") or cfg.variant.endswith("_spectral")):
        ok = [v for v in mi.variants() if v.split("_")[0] != "scalar" and v.endswith(("_rgb", "_spectral"))]
        raise ValueError(f"variant {cfg.variant!r}: the study compares RGB images (mono and polarized variants "
                         f"are not supported); accepted: {', '.join(ok)}")
    try:
        mi.set_variant(cfg.variant)
    except (ImportError, RuntimeError) as e:  # e.g. cuda_* without a GPU
        raise ValueError(f"variant {cfg.variant!r} cannot run on this machine: {e}") from None
    if cfg.figures and cfg.figure_res < 16:
        raise ValueError(f"figure_res must be >= 16 (the Fig. 9 renders), got {cfg.figure_res}")
    for name in ("out", "cache"):
        check_writable(getattr(cfg, name), name)
    unknown = [s for s in cfg.samplers if s not in ALL_SAMPLERS]
    if unknown:
        raise ValueError(f"unknown sampler(s) {unknown}; accepted: {', '.join(ALL_SAMPLERS)}")
    if cfg.res < 4 or cfg.seeds < 2:
        raise ValueError("res must be >= 4 and seeds >= 2 (bias and variance need two renders)")
    if cfg.ref_sampler not in MITSUBA_SAMPLERS:
        raise ValueError(f"ref_sampler must be one of Mitsuba's samplers {', '.join(MITSUBA_SAMPLERS)}, "
                         f"got {cfg.ref_sampler!r}")
    if cfg.ref_passes < 2:
        raise ValueError("ref_passes must be >= 2 (the reference's own noise is estimated from two halves)")
    if min(cfg.ref_spp, cfg.ref_light_samples, cfg.ref_passes) < 1 or cfg.ref_light_samples > 256:
        raise ValueError("ref_spp and ref_passes must be >= 1 and ref_light_samples in [1, 256]")
    if cfg.integrator not in ("direct", "path"):
        raise ValueError(f"integrator must be 'direct' or 'path', got {cfg.integrator!r}")
    if cfg.integrator == "path":
        if cfg.max_depth < 2:
            raise ValueError(f"max_depth must be >= 2 under 'path', got {cfg.max_depth}")
        bad = [str(b) for b in cfg.budgets if b.k != 1]
        if bad or cfg.ref_light_samples != 1:
            raise ValueError(f"the 'path' setting draws one light sample per bounce: budgets must be p x 1, got "
                             f"{bad or ['ref_light_samples=' + str(cfg.ref_light_samples)]}")
    if not cfg.samplers or not cfg.budgets:
        raise ValueError(f"no samplers or no budgets given; samplers from: {', '.join(ALL_SAMPLERS)}")
    if mi.variant() != cfg.variant:
        mi.set_variant(cfg.variant)
    table = load_table(cfg.table)
    single = [x for x in cfg.samplers if x.startswith("art") and not x.startswith("art_multiclass")]
    if table.classes > 1 and single:
        raise ValueError(f"table {table.name!r} has {table.classes} classes: samplers {', '.join(single)} need a "
                         f"single-class table; give --table one of "
                         f"{', '.join(t for t in tables() if load_table(t).classes == 1)}, or compare art_multiclass "
                         f"alone")
    cells = []
    for s in cfg.samplers:
        for b in cfg.budgets:
            note, base = "", s.removesuffix("_screen")
            if base in ("art_tiled", "art_multiclass") and math.isqrt(b.k) ** 2 != b.k:
                raise ValueError(f"budget {b}: sampler {s} needs a square light count k (1, 4, 9, 16, ...)")
            if s.endswith("_screen") and b.p & (b.p - 1):
                continue  # the screen-space order serves power-of-two pixel-sample counts
            if s in SCREEN_SAMPLERS and cfg.screen_budgets is not None and b not in cfg.screen_budgets:
                cells.append((s, b, 0, f"{s}: left out at {b} (the screen-space samplers render the "
                                       f"perceptual budgets, --screen-budgets)"))
                continue
            if base == "art_multiclass":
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
                desc["table"] = cfg.table or (_multiclass_table(b.p) if base == "art_multiclass" else table.name)
            actual = _rendered_count(desc)
            if actual != b.p:
                # a sampler is compared only at the counts it renders
                note = f"{s} renders p={b.p} as {actual}: left out at {b}"
            cells.append((s, b, actual, note))
    if not any(actual == b.p for _, b, actual, _ in cells):
        raise ValueError(f"no sampler renders any of the budgets {', '.join(map(str, cfg.budgets))}: "
                         + "; ".join(sorted({n for *_, n in cells if n})))
    return cells


def _rendered_count(desc):
    """The sample count the sampler ``desc`` renders, without Mitsuba's warning that it
    rounds the requested one (the study says so in the cell's note instead)."""
    import mitsuba as mi
    level = mi.log_level()
    mi.set_log_level(mi.LogLevel.Error)
    try:
        return mi.load_dict(desc).sample_count()
    finally:
        mi.set_log_level(level)


#: The parameters the study passes to every scene file (``$name`` in the file).
STUDY_PARAMETERS = ("sampler", "spp", "light_samples", "res")


def check_scene_file(path):
    """A study scene: an existing Mitsuba XML file whose sampler is ``$sampler``
    (``ValueError`` saying what is wrong)."""
    import xml.etree.ElementTree as ET
    scene = Path(path)
    shipped = sorted(p.name for p in SCENES_DIR.glob("*.xml"))
    if scene.is_dir():
        raise ValueError(f"scene {str(scene)!r} is a directory, not a scene file (scenes shipped: {shipped})")
    if not scene.is_file():
        raise ValueError(f"scene {str(scene)!r} does not exist (scenes shipped: {shipped})")
    try:
        root = ET.parse(scene).getroot()
    except (ET.ParseError, UnicodeDecodeError) as e:
        raise ValueError(f"scene {str(scene)!r} is not a Mitsuba XML scene file: {e}") from None
    if root.tag != "scene":
        raise ValueError(f"scene {str(scene)!r} is not a Mitsuba XML scene file (root element <{root.tag}>)")
    if not any(s.get("type") == "$sampler" for s in root.iter("sampler")):
        raise ValueError(f"scene {str(scene)!r} has no <sampler type=\"$sampler\">: the study renders one scene "
                         f"file with every sampler it compares")
    used = {v[1:] for e in root.iter() for v in e.attrib.values() if v.startswith("$")}
    missing = [p for p in STUDY_PARAMETERS if p not in used]
    if missing:
        raise ValueError(f"scene {str(scene)!r} does not use the parameter(s) {', '.join('$' + p for p in missing)}: "
                         f"the study passes {', '.join(STUDY_PARAMETERS)} (the sampler, its sample_count, the direct "
                         f"integrator's emitter_samples and the film's width and height)")


def check_writable(folder, name="out"):
    """``folder`` is, or can be made as, a folder that takes files (``ValueError`` naming
    ``name``); nothing is created."""
    import os
    p = Path(folder).absolute()
    while not p.exists():
        p = p.parent
    if not p.is_dir():
        raise ValueError(f"{name} folder {str(folder)!r} cannot be made: {str(p)!r} is a file")
    if not os.access(p, os.W_OK | os.X_OK):
        raise ValueError(f"{name} folder {str(folder)!r} is not writable ({str(p)!r} is read-only)")
    import tempfile
    try:  # what the permission bits do not tell (/proc, a read-only mount): a probe, removed at once
        tempfile.TemporaryDirectory(dir=p).cleanup()
    except OSError as e:
        raise ValueError(f"{name} folder {str(folder)!r} cannot be made in {str(p)!r}: {e.strerror}") from None


def _multiclass_fits(cfg, p):
    from art_core.table import load_table
    try:
        return load_table(cfg.table or _multiclass_table(p)).classes == p
    except ValueError:
        return False


def _multiclass_table(classes):
    """The shipped multi-class table with ``classes`` classes (the sampler's own lookup)."""
    from mitsuba_art.config import multiclass_table
    return multiclass_table(classes)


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


def _integrator(cfg):
    """The integrator that overrides the scene file's (``path``), or None (``direct``)."""
    import mitsuba as mi
    if cfg.integrator == "direct":
        return None
    return mi.load_dict({"type": "path", "max_depth": cfg.max_depth})


def render(scene, seed, integrator=None):
    import drjit as dr
    import mitsuba as mi
    t = time.perf_counter()
    img = mi.render(scene, seed=seed, integrator=integrator)
    dr.eval(img)
    dr.sync_thread()
    return np.array(img, dtype=np.float32), time.perf_counter() - t


def _cache_path(cfg, kind, meta):
    key = hashlib.sha256(json.dumps(meta, sort_keys=True).encode()).hexdigest()[:16]
    return Path(cfg.cache) / f"{Path(cfg.scene).stem}_{kind}_{cfg.res}_{key}.exr"


def _cached(path, meta):
    """The cached image at ``path`` if its parameters are ``meta``; None if there is none,
    or if the file is unreadable (a truncated or garbage file is rendered anew)."""
    if path.is_file():
        try:
            img, stored = read_exr(path)
        except Exception as e:  # OpenEXR raises plain exceptions on damaged files
            import warnings
            warnings.warn(f"cached image {path} is unreadable ({e}); rendering it again")
            return None
        if {k: stored.get(k) for k in meta} == meta:
            return img, stored
    return None


def scene_files(path, params=None):
    """Every file a Mitsuba XML scene loads, as ``{path: sha256}``: the scene, the files it
    ``<include>``s (recursively), and every ``filename`` parameter (meshes, textures,
    emitters' images), each resolved as Mitsuba does (relative to the including file's
    folder, then the scene's); ``$name`` values from ``params`` and the ``<default>``
    elements of the file and those that include it.  A file that cannot be found is listed as ``"missing"``."""
    import xml.etree.ElementTree as ET
    top = Path(path).resolve()
    params = {k: str(v) for k, v in (params or {}).items()}
    out = {}

    def visit(file, inherited):
        key = str(file)
        if key in out:
            return
        if not file.is_file():
            out[key] = "missing"
            return
        out[key] = _sha(file)
        try:
            root = ET.parse(file).getroot()
        except (ET.ParseError, UnicodeDecodeError):
            return  # a mesh or texture, or Mitsuba's own error at load time
        values = {d.get("name"): d.get("value") for d in root.iter("default")} | inherited | params
        for e in root.iter():
            ref = e.get("filename") if e.tag == "include" else (e.get("value") if e.get("name") == "filename"
                                                               else None)
            if not ref:
                continue
            if ref.startswith("$"):
                ref = values.get(ref[1:], ref)
            cands = [file.parent / ref, top.parent / ref]
            visit(next((c.resolve() for c in cands if c.is_file()), cands[0].resolve()), values)

    visit(top, {})
    return out


def _scene_meta(cfg, res=None):
    import mitsuba as mi
    files = scene_files(cfg.scene, {"res": res or cfg.res})
    digest = hashlib.sha256(json.dumps(sorted(files.items())).encode()).hexdigest()
    return {"scene": str(Path(cfg.scene).resolve()), "scene_sha256": digest, "res": res or cfg.res,
            "variant": cfg.variant, "mitsuba": mi.__version__}


REFERENCE_SEED = 1_000_003  # reference pass i renders with seed REFERENCE_SEED + i


def reference(cfg: StudyConfig, progress=None):
    """The cached reference image of ``cfg.scene`` and its metadata (rendered if the
    cache has no file whose parameters match)."""
    meta = dict(_scene_meta(cfg), sampler=cfg.ref_sampler, spp=cfg.ref_spp, light_samples=cfg.ref_light_samples,
                passes=cfg.ref_passes, integrator=cfg.integrator,
                **({"max_depth": cfg.max_depth} if cfg.integrator != "direct" else {}))
    path = _cache_path(cfg, "reference", meta)
    hit = _cached(path, meta)
    if hit is not None:
        return hit[0], hit[1], path, True
    scene = _load(cfg, cfg.ref_sampler, cfg.ref_spp, cfg.ref_light_samples)
    integrator = _integrator(cfg)
    halves = [[], []]
    it = range(cfg.ref_passes)
    if progress:
        it = progress(it, desc=f"reference {Path(cfg.scene).stem} ({cfg.ref_passes} passes)", leave=False)
    for i in it:
        img, _ = render(scene, seed=REFERENCE_SEED + i, integrator=integrator)
        halves[i % 2].append(img)
    img = np.mean(halves[0] + halves[1], 0)
    if halves[1]:
        # two equal halves: Var(mean of all) = E[(a - b)^2] / 4
        a, b = np.mean(halves[0], 0), np.mean(halves[1], 0)
        noise = float(np.mean((a - b) ** 2) / 4)
    else:
        noise = float("nan")
    stored = dict(meta, noise_mse=noise, samples_per_pixel=cfg.ref_spp * cfg.ref_light_samples * cfg.ref_passes,
                  seeds=[REFERENCE_SEED + i for i in range(cfg.ref_passes)])
    write_exr(path, img, stored)
    return img, stored, path, False


def _visibility_integrator():
    """``art_visibility``: per pixel sample, the fraction of ``emitter_samples`` shadow
    rays from the first hit that reach the light (R) and the fraction of emitter
    samples that face it (G), so that a pixel's partial visibility is R / G."""
    import drjit as dr
    import mitsuba as mi

    class Visibility(mi.SamplingIntegrator):
        def __init__(self, props):
            super().__init__(props)
            self.k = props.get("emitter_samples", 16)

        def sample(self, scene, sampler, ray, medium=None, active=True):
            si = scene.ray_intersect(ray, active)
            valid = si.is_valid()
            seen, facing = mi.Float(0), mi.Float(0)
            for _ in range(self.k):
                ds, w = scene.sample_emitter_direction(si, sampler.next_2d(), False, valid)
                lit = valid & (ds.pdf > 0) & (dr.max(w) > 0)
                blocked = scene.ray_test(si.spawn_ray_to(ds.p), lit)
                seen += dr.select(lit & ~blocked, 1.0, 0.0)
                facing += dr.select(lit, 1.0, 0.0)
            return mi.Color3f(seen / self.k, facing / self.k, 0.0), valid, []

    mi.register_integrator("art_visibility", lambda props: Visibility(props))


def penumbra_mask(vis):
    """Pixels whose light is partly visible: ``0.02 < R/G < 0.98`` of a visibility image."""
    v = vis[..., 0] / np.maximum(vis[..., 1], 1e-9)
    return (vis[..., 1] > 0) & (v > 0.02) & (v < 0.98)


def visibility(cfg: StudyConfig, progress=None):
    """The cached visibility image of ``cfg.scene`` (R: shadow rays that reach the light,
    G: emitter samples facing the point) and the penumbra mask (:func:`penumbra_mask`)."""
    import mitsuba as mi
    meta = dict(_scene_meta(cfg), kind="visibility", spp=cfg.visibility_spp, light_samples=16)
    path = _cache_path(cfg, "visibility", meta)
    hit = _cached(path, meta)
    if hit is None:
        # geometry alone: in a spectral variant the pass runs in its RGB twin
        variant = mi.variant()
        mi.set_variant(variant.replace("spectral", "rgb"))
        try:
            _visibility_integrator()
            scene = _load(cfg, "independent", cfg.visibility_spp, 16)
            integ = mi.load_dict({"type": "art_visibility", "emitter_samples": 16})
            img = np.array(mi.render(scene, integrator=integ, seed=7), dtype=np.float32)
        finally:
            mi.set_variant(variant)
        write_exr(path, img, meta)
    else:
        img = hit[0]
    Path(cfg.out).mkdir(parents=True, exist_ok=True)
    write_exr(Path(cfg.out) / "visibility.exr", img, meta)
    return penumbra_mask(img)


def _sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def error_stats(images, ref, ref_noise, mask=None):
    """MSE, bias and variance of ``R`` renders (``(R, H, W, 3)``) against ``ref``.

    Returns a dict: ``mse`` (mean over renders and pixels of the squared error) and
    its standard error over the renders; ``variance`` (per-pixel sample variance of
    one render, mean over pixels); ``bias2 = mean((M - ref)^2) - variance/R - noise``
    (M: the mean image), an unbiased estimate of the squared bias, with its standard
    error: the larger of the spread over 8 x 8-pixel tiles (neighbouring pixels' errors
    are correlated) and the jackknife over the renders, which holds however far the
    correlation reaches (screen-space samplers share their randomization across blocks
    of up to 64 x 64 pixels, ``zsobol`` across the image);
    ``mse_penumbra`` over ``mask`` (NaN without one).
    """
    imgs = np.asarray(images, dtype=np.float64)
    R = imgs.shape[0]
    if R < 2:
        raise ValueError("bias and variance need at least two renders")
    ref = np.asarray(ref, dtype=np.float64)
    sq = (imgs - ref) ** 2
    per_render = sq.mean(axis=(1, 2, 3))
    var_pix = imgs.var(axis=0, ddof=1)
    d = (imgs.mean(axis=0) - ref) ** 2 - var_pix / R
    out = {"mse": float(per_render.mean()), "mse_stderr": float(per_render.std(ddof=1) / math.sqrt(R)),
           "variance": float(var_pix.mean()), "bias2": float(d.mean() - ref_noise),
           "bias2_stderr": max(_block_stderr(d), _jackknife_bias2_stderr(imgs, ref)),
           "mse_corrected": float(per_render.mean() - ref_noise)}
    if mask is not None and mask.any():
        out["mse_penumbra"] = float(sq[:, mask].mean())
    else:
        out["mse_penumbra"] = float("nan")
    return out


def _jackknife_bias2_stderr(imgs, ref):
    """Jackknife standard error over the renders of ``mean((M - ref)^2 - var / R)``."""
    R = imgs.shape[0]
    total, total_sq = imgs.sum(axis=0), (imgs ** 2).sum(axis=0)
    b = np.empty(R)
    for r in range(R):
        n = R - 1
        m = (total - imgs[r]) / n
        var = ((total_sq - imgs[r] ** 2) - n * m ** 2) / (n - 1) if n > 1 else np.zeros_like(m)
        b[r] = ((m - ref) ** 2 - var / n).mean()
    return float(math.sqrt((R - 1) / R * ((b - b.mean()) ** 2).sum())) if R > 2 else float("nan")


def _block_stderr(d, block=8):
    """Standard error of ``mean(d)`` for a per-pixel field ``d`` (H, W, C) whose errors
    are correlated between neighbouring pixels: the spread of the means of ``block``²
    pixel tiles (rows and columns beyond whole tiles are dropped), over sqrt(#tiles)."""
    H, W = d.shape[:2]
    b = max(1, min(block, H // 2, W // 2))
    t = d[:H // b * b, :W // b * b].reshape(H // b, b, W // b, b, -1).mean(axis=(1, 3, 4)).ravel()
    return float(t.std(ddof=1) / math.sqrt(t.size)) if t.size > 1 else float("nan")


def gaussian_kernel(sigma):
    """The normalized 1D Gaussian of ``sigma`` pixels, truncated at ceil(4 sigma)."""
    r = int(math.ceil(4 * sigma))
    g = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    return g / g.sum()


def gaussian_filter(img, sigma):
    """``img`` (H, W[, C]) convolved with the separable normalized Gaussian
    (:func:`gaussian_kernel`), the borders mirrored (``d c b a | a b c d``): weights sum to
    one at every pixel, so a constant image stays constant."""
    from scipy.ndimage import convolve1d
    g = gaussian_kernel(sigma)
    out = convolve1d(np.asarray(img, dtype=np.float64), g, axis=0, mode="reflect")
    return convolve1d(out, g, axis=1, mode="reflect")


def perceptual_stats(images, ref, sigmas=PSF_SIGMAS):
    """``pmse<s>`` for each sigma s: the mean over renders of the mean square (over pixels and
    RGB) of the error image ``render - ref`` after :func:`gaussian_filter`, its standard
    error over the renders, and the per-render values (``pmse<s>_per_seed``)."""
    ref = np.asarray(ref, dtype=np.float64)
    out = {}
    for sigma in sigmas:
        v = np.array([np.mean(gaussian_filter(np.asarray(img, dtype=np.float64) - ref, sigma) ** 2)
                      for img in images])
        out[f"pmse{sigma}"] = float(v.mean())
        out[f"pmse{sigma}_stderr"] = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else float("nan")
        out[f"pmse{sigma}_per_seed"] = [float(x) for x in v]
    return out


def error_power(images, ref):
    """The error's power spectrum, mean over renders: ``|FFT(e)|^2 / (H W)`` of the error
    image ``e`` (mean over RGB, its own mean removed), zero frequency at the centre.  White
    noise of variance v gives v at every frequency."""
    ref = np.asarray(ref, dtype=np.float64)
    P = 0
    for img in images:
        e = (np.asarray(img, dtype=np.float64) - ref).mean(-1)
        P = P + np.abs(np.fft.fft2(e - e.mean())) ** 2 / e.size
    return np.fft.fftshift(P / len(images))


def radial_power(P):
    """Radially averaged power of a centred spectrum ``P`` (H, W): ``(frequency in cycles
    per pixel, power)`` over annuli one frequency step wide, up to the Nyquist limit 1/2."""
    H, W = P.shape
    fy, fx = np.meshgrid(np.fft.fftshift(np.fft.fftfreq(H)), np.fft.fftshift(np.fft.fftfreq(W)), indexing="ij")
    step = 1.0 / min(H, W)
    ring = np.rint(np.hypot(fx, fy) / step).astype(int)
    n = int(0.5 / step)
    counts = np.bincount(ring.ravel(), minlength=n + 1)[1:n + 1]
    power = np.bincount(ring.ravel(), P.ravel(), minlength=n + 1)[1:n + 1]
    return np.arange(1, n + 1) * step, power / np.maximum(counts, 1)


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
    left_out = [note for _, b, actual, note in cells if actual != b.p]
    cells = [c for c in cells if c[2] == c[1].p]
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


# ---------------------------------------------------------------------------------
# outputs
# ---------------------------------------------------------------------------------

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


def _total(b):
    p, k = (int(v) for v in b.split("x"))
    return p * k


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


# ---------------------------------------------------------------------------------
# all scenes
# ---------------------------------------------------------------------------------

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


def path_config(cfg: StudyConfig, scene):
    """The ``path`` setting of :func:`run_all` for one scene."""
    return dataclasses.replace(
        cfg, scene=scene, integrator="path", budgets=cfg.path_budgets, res=cfg.path_res, seeds=cfg.path_seeds,
        ref_passes=cfg.path_ref_passes, ref_light_samples=1, figures=False,
        samplers=tuple(x for x in cfg.samplers if x in PATH_SAMPLERS),
        out=str(Path(cfg.out) / f"path_{Path(scene).stem}"))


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


def update_readme(readme, md, plot, image_dir="docs"):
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
    headline = (f"The soft-shadow study of the shipped scenes (`direct` and `path`, every Mitsuba sampler): "
                f"[{image_dir}/results.md]({image_dir}/results.md#the-soft-shadow-study).")
    write_results(readme, README_MARKERS, block, headline, image_dir)
