"""The study's configuration: the samplers, budgets and scenes it compares, and the
check of a configuration before anything renders (:func:`plan`, its :class:`Cell` list)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import NamedTuple

from art_core.screen_keys import KEY_COUNTS, load_keys

MITSUBA_SAMPLERS = ("independent", "stratified", "multijitter", "orthogonal", "ldsampler")


ART_SAMPLERS = ("art", "art_tiled", "art_multiclass")


#: The p x k yardstick: grouped (0,2)-sequences, Owen-scrambled or digitally shifted (the
#: ``mse_vs_ld_grouped`` ratios compare with the stronger of the two at each budget).
YARDSTICKS = ("ld_grouped", "ld_grouped_xor")


#: The screen-space yardstick (Ahmed & Wonka 2020): the anchor of the perceptual error.
#: ``art_screen``: the ``art`` sampler with ``screen_space='morton'``; ``art_keys`` with
#: ``screen_space='keys'``, and its yardstick ``sobol_keys`` (Owen-Sobol, the same keys).
SCREEN_SAMPLERS = ("zsobol", "art_keys", "art_screen", "art_tiled_screen", "art_multiclass_screen", "sobol_keys")
#: The samplers with key textures (at the counts of ``KEY_COUNTS``).
KEY_SAMPLERS = ("art_keys", "sobol_keys")


ALL_SAMPLERS = ART_SAMPLERS + YARDSTICKS + SCREEN_SAMPLERS + MITSUBA_SAMPLERS


DEFAULT_SAMPLERS = ART_SAMPLERS + YARDSTICKS + SCREEN_SAMPLERS[:4] + SCREEN_SAMPLERS[5:] + MITSUBA_SAMPLERS


#: The perceptual error: the error image filtered by a normalized Gaussian of these sigmas
#: (pixels), a simple point-spread function (Chizhov et al. 2022, "Perceptual Error
#: Optimization for Monte Carlo Rendering").
PSF_SIGMAS = (1, 2)


#: The samplers of the error-spectrum figure, in this order (those the study has).
SPECTRUM_SAMPLERS = ("independent", "ldsampler", "ld_grouped", "zsobol", "art", "art_screen", "art_keys", "sobol_keys")


#: Samplers of the ``path`` setting (the light groups serve ``direct`` only).
PATH_SAMPLERS = ("art", "ld_grouped") + MITSUBA_SAMPLERS


#: The checkout's scenes (the study runs from the checkout: scripts/softshadow/ -> scenes/).
SCENES_DIR = Path(__file__).resolve().parents[3] / "scenes"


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


class Cell(NamedTuple):
    """One (sampler, budget) of a study: the count the sampler renders at ``budget.p``
    (0: left out) and why it is left out, if it is."""

    sampler: str
    budget: Budget
    rendered: int
    note: str = ""

    @property
    def renders(self) -> bool:
        """Whether the sampler renders the budget's pixel-sample count as asked."""
        return self.rendered == self.budget.p


def plan(cfg: StudyConfig) -> list[Cell]:
    """Validate the study and return its cells.

    Raises ``ValueError`` for a bad scene path, unknown sampler or impossible
    budget, before anything is rendered.
    """
    check_scene_file(cfg.scene)
    _check_variant(cfg.variant)
    _check_options(cfg)
    table = _check_table(cfg)
    cells = [c for s in cfg.samplers for b in cfg.budgets for c in _cell(cfg, s, b, table)]
    if not any(c.renders for c in cells):
        raise ValueError(f"no sampler renders any of the budgets {', '.join(map(str, cfg.budgets))}: "
                         + "; ".join(sorted({c.note for c in cells if c.note})))
    return cells


def _check_variant(variant: str) -> None:
    """A vectorized RGB or spectral Mitsuba variant that runs here, set."""
    import mitsuba as mi

    import mitsuba_art  # noqa: F401  (registers art)
    if variant.startswith("scalar_") or variant.split("_")[0] not in ("llvm", "cuda"):
        raise ValueError(f"variant {variant!r}: the study's samplers are vectorized; use an llvm_* or cuda_* "
                         f"variant (e.g. llvm_ad_rgb)")
    if variant not in mi.variants():
        raise ValueError(f"variant {variant!r} is not one of Mitsuba's variants {mi.variants()}")
    if not (variant.endswith("_rgb") or variant.endswith("_spectral")):
        ok = [v for v in mi.variants() if v.split("_")[0] != "scalar" and v.endswith(("_rgb", "_spectral"))]
        raise ValueError(f"variant {variant!r}: the study compares RGB images (mono and polarized variants "
                         f"are not supported); accepted: {', '.join(ok)}")
    try:
        mi.set_variant(variant)
    except (ImportError, RuntimeError) as e:  # e.g. cuda_* without a GPU
        raise ValueError(f"variant {variant!r} cannot run on this machine: {e}") from None


def _check_options(cfg: StudyConfig) -> None:
    """Every option in its range, the folders writable."""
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


def _check_table(cfg: StudyConfig):
    """The study's table, single-class where a single-class ART mode reads it."""
    from art_core.table import load_table, tables
    table = load_table(cfg.table)
    single = [x for x in cfg.samplers if x.startswith("art") and not x.startswith("art_multiclass")]
    if table.classes > 1 and single:
        raise ValueError(f"table {table.name!r} has {table.classes} classes: samplers {', '.join(single)} need a "
                         f"single-class table; give --table one of "
                         f"{', '.join(t for t in tables() if load_table(t).classes == 1)}, or compare art_multiclass "
                         f"alone")
    return table


def serves(sampler: str, count: int) -> bool:
    """Whether ``sampler`` renders ``count`` pixel samples at all: the screen-space order
    serves powers of two, the key textures the counts of ``KEY_COUNTS``."""
    if sampler in KEY_SAMPLERS:
        return count in KEY_COUNTS
    return not (sampler.endswith("_screen") and count & (count - 1))


def _cell(cfg: StudyConfig, s: str, b: Budget, table) -> list[Cell]:
    """Sampler ``s`` at budget ``b``: one cell, or none where it does not apply."""
    base = s.removesuffix("_screen")
    if base in ("art_tiled", "art_multiclass") and math.isqrt(b.k) ** 2 != b.k:
        raise ValueError(f"budget {b}: sampler {s} needs a square light count k (1, 4, 9, 16, ...)")
    if not serves(s, b.p):
        return []
    key_table = load_keys("art", b.p).provenance.get("table") if s == "art_keys" else None
    if s == "art_keys" and (cfg.table or table.name) != key_table:
        return [Cell(s, b, 0, f"art_keys: left out with table {cfg.table or table.name!r} (its key textures shift "
                              f"a tile of {key_table!r})")]
    if s in SCREEN_SAMPLERS and cfg.screen_budgets is not None and b not in cfg.screen_budgets:
        return [Cell(s, b, 0, f"{s}: left out at {b} (the screen-space samplers render the perceptual budgets, "
                              f"--screen-budgets)")]
    if base == "art_multiclass":
        # one pixel sample per class: budgets of other p are skipped (said in the notes),
        # and an error is raised only when no budget fits
        fits = [bb for bb in cfg.budgets if _multiclass_fits(cfg, bb.p)]
        if not fits:
            raise ValueError(f"art_multiclass takes one pixel sample per class, and no budget's p "
                             f"{sorted({bb.p for bb in cfg.budgets})} matches a multi-class table")
        if b not in fits:
            return []
    desc = {"type": s, "sample_count": b.p}
    if s.startswith("art"):
        desc["table"] = cfg.table or (_multiclass_table(b.p) if base == "art_multiclass" else table.name)
    actual = _rendered_count(desc)
    # a sampler is compared only at the counts it renders
    return [Cell(s, b, actual, f"{s} renders p={b.p} as {actual}: left out at {b}" if actual != b.p else "")]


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


def path_config(cfg: StudyConfig, scene):
    """The ``path`` setting of :func:`run_all` for one scene."""
    return dataclasses.replace(
        cfg, scene=scene, integrator="path", budgets=cfg.path_budgets, res=cfg.path_res, seeds=cfg.path_seeds,
        ref_passes=cfg.path_ref_passes, ref_light_samples=1, figures=False,
        samplers=tuple(x for x in cfg.samplers if x in PATH_SAMPLERS),
        out=str(Path(cfg.out) / f"path_{Path(scene).stem}"))


def _total(b):
    """The shadow samples p k of a budget ``'p x k'``."""
    p, k = (int(v) for v in b.split("x"))
    return p * k
