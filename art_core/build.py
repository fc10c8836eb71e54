"""Table construction, end to end: optimize <-> snap, refine, rank (paper §4.1-4.3).

:func:`build` runs, deterministically for a seed:

1. **Algorithm 1 alternating with snapping** (§4.1, §4.2: "we ended up applying the snapping
   step after each iteration"): random points per ID; per iteration one Lloyd + FPO sweep over
   the toroidal environment (:class:`art_core.optimize.Optimizer`), optional Latinization, then
   :func:`art_core.snap.snap` -- the next iteration continues from the snapped points.  The
   jitter of every snap (mean, max) and the environment spacing before/after are recorded.
2. **Snap-aware refinement** (beyond the paper, :class:`art_core.optimize.NominationRefiner`):
   a discrete local search over the nominated children, which keeps the table exactly
   self-similar: Gaussian-energy sweeps with a shrinking width, then hinge-energy sweeps and a
   max-min polish of the closest pairs.  A penalty keeps the usage-weighted mean offset of the
   points in their tiles at the tile centre: a table whose points lean to one side gives every
   randomized sequence a coherent shift, an integration error that decays only as ``1/N``.
3. **Ranking** (§4.3, :func:`art_core.rank.rank`).

Multi-class (``classes > 1``, §4.1 "Multi-class blue noise", Wei 2010): ``c`` points per tile,
one per class.  Each iteration is a pass within each class (optimizer ``steps``) and then one over
the union (optimizer ``union_steps``) whose displacements are scaled by ``union_step`` < 1 --
"displacements of the global pass are substantially smaller than in the class-wise pass, hence the
optimization converges".  Class 0 is the progressive class: it is snapped, refined and ranked as a
single-class table, so the table's invariants hold; the other classes are level-0 points and get
``final_passes`` class + union passes around the final class 0 (frozen).  The options of
:data:`MULTICLASS_DEFAULTS` apply (and are recorded) only when ``classes > 1``.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from ._version import __version__
from .optimize import (
    HEX_SPACING,
    Environment,
    NominationRefiner,
    Optimizer,
    latinize,
    quadrant_strata,
    snapped_points,
    union_polish,
)
from .rank import ORDERS, rank
from .snap import rook_nominations, snap
from .table import Table

__all__ = ["build", "build_table", "BuildResult", "DEFAULTS", "MULTICLASS_DEFAULTS", "SHIPPED"]

#: Default construction parameters (every one is recorded in the table's provenance).
DEFAULTS = dict(
    iterations=8,                      # Algorithm 1 <-> snapping cycles
    k=16,                              # neighbours for the local Voronoi cells
    steps=("lloyd", "fpo"),
    latinize_every=1,                  # Latinize every this many iterations (0: never)
    latinize_strength=1.0,
    refine_sigmas=(0.4, 0.3, 0.25, 0.2),  # Gaussian widths of the refinement, cell units
    refine_sweeps=2,                   # sweeps per width
    mean_weight=1.0,                   # penalty on the mean offset from the tile centre
    hinge=0.65,                        # normalized distance of the hinge-energy sweeps
    hinge_sweeps=3,
    polish_threshold=0.62,             # max-min polish of pairs closer than this (0: off)
    polish_rounds=3,
    cycles=2,                          # extra optimize -> snap -> hinge -> polish cycles, best kept
    rank_sigma=0.35,                   # ranking energy width (relative to the ranked spacing)
    rank_order="random",
    rank_net_weight=0.5,               # net-like stratification of the ranks (inf: hard)
    rank_mean_weight=1.0,
    rooks=False,                       # rook nominations: N-rooks at N = r^2 (snap.rook_nominations)
)


#: Multi-class options (§4.1), accepted and recorded only when ``classes > 1``.
MULTICLASS_DEFAULTS = dict(
    union_steps=("lloyd", "fpo"),      # optimizer of the union pass (the class pass uses `steps`)
    union_step=0.5,                    # displacement factor of the union pass, in (0, 1]
    final_passes=2,                    # class + union passes of classes 1.. around the final class 0
    # union polish (beyond the paper; optimize.union_polish): hinge-energy descent of classes 1..
    # over the union (radius union_radius at the union's density, weight union_weight) and
    # within each class (class_radius, weight 1 - union_weight), after the final passes
    union_polish_iterations=0,         # 0: off
    union_radius=0.9,
    class_radius=0.65,
    union_weight=0.75,
    union_polish_step=0.3,
    stratify=False,                    # one class per tile quadrant (optimize.quadrant_strata; C <= 4)
)

#: The shipped tables: name -> the arguments of :func:`build` (recorded seeds).
#: ``scripts/build_tables.py`` rebuilds them; ``--check`` verifies the checksums.
SHIPPED = {
    "art64_2x2": dict(n=21, ratio=2, rho=6, seed=20260101),
    # 4x4: spacing is naturally higher (hinge at 0.78), polish not needed; Latinization measured
    # slightly worse here (environment spacing 0.720 vs 0.736, seed 7), so it is off.
    "art64_4x4": dict(n=21, ratio=4, rho=6, seed=20260102, latinize_every=0, hinge=0.78,
                      polish_threshold=0, cycles=1, rank_net_weight=0.2),
    # The 4x4 table with rook nominations (N-rooks for every tile's first 16 samples) and the
    # hard net-like rank stratification (ranks 0-3 in distinct rows and columns: N-rooks at 4).
    "art64_4x4_rooks": dict(n=21, ratio=4, rho=6, seed=20260106, latinize_every=0, hinge=0.78,
                            polish_threshold=0, cycles=1, rooks=True, rank_net_weight=float("inf")),
    # The 2x2 table with rook nominations: N-rooks for every tile's first 4 samples.
    "art64_2x2_rooks": dict(n=21, ratio=2, rho=6, seed=20260107, rooks=True, rank_net_weight=float("inf")),
    # Multi-class (§4.1, Fig. 5): the paper's 44x44 IDs (n=15) on a 48x48 environment (rho=1:
    # periodic_environment(15, 1) has length 48); the sampler's i x i windows are cut from this
    # periodic environment, so every window is part of the optimized torus.  Union steps at full
    # size (union_step=1) and 3 final passes: measured over 8x8 windows (c=4, seed 1) union min
    # distance 0.35 vs 0.24 and union MSE 3.29e-5 vs 3.57e-5 with union_step=0.5, classes 0.49 vs 0.59.
    # Then the union polish with one class per tile quadrant (stratify): without it the union's
    # closest pair on the environment was 0.029 (near-collisions between classes) and its
    # min distance / half-plane MSE over i x i windows worse than tiled ART's; the quadrants
    # stratify the union on the 2i x 2i grid like tiled ART's first four samples (measured, c=4,
    # 128 windows: i=8 union min distance 0.669 vs tiled 0.639, MSE 2.57e-5 vs 2.75e-5, classes
    # 0.58; unstratified polish reached the min distance but not the MSE).
    "art_mc4_n15": dict(n=15, ratio=2, rho=1, seed=20260104, classes=4, union_step=1.0, final_passes=3,
                        union_polish_iterations=200, stratify=True),
    "art_mc2_n15": dict(n=15, ratio=2, rho=1, seed=20260105, classes=2, union_step=1.0, final_passes=3,
                        union_polish_iterations=200, stratify=True),
    # 8 and 16 classes, for art_multiclass at 8 and 16 spp: the same passes, no quadrant strata
    # (one per class needs C <= 4); the sampler's window sequences stratify the union instead.
    "art_mc8_n15": dict(n=15, ratio=2, rho=1, seed=20261218, classes=8, union_step=1.0, final_passes=3,
                        union_polish_iterations=200),
    "art_mc16_n15": dict(n=15, ratio=2, rho=1, seed=20261219, classes=16, union_step=1.0, final_passes=3,
                         union_polish_iterations=200),
    "art_mc64_n15": dict(n=15, ratio=2, rho=1, seed=20261220, classes=64, union_step=1.0, final_passes=3,
                         union_polish_iterations=200),
}


@dataclasses.dataclass
class BuildResult:
    """A built table plus what the build saw on the way.

    ``unsnapped``: the optimized points of the last iteration before its snap (M, C, 2), for
    the before/after comparison of Fig. 10; ``history``: per-stage statistics; ``seconds``:
    wall time per stage (not part of the table, which is deterministic).
    """
    table: Table
    unsnapped: np.ndarray
    history: dict
    seconds: dict


def _r(x, nd=6):
    return float(round(float(x), nd))


def _check(name, value, ok, accepted):
    if not ok:
        raise ValueError(f"{name} must be {accepted}, got {value!r}")


def build(name: str, n: int = 21, ratio: int = 2, rho: int = 6, seed: int = 0,
          iterations: int | None = None, classes: int = 1, progress: bool = True,
          **options) -> BuildResult:
    """Build an ART table (see the module docstring); returns a :class:`BuildResult`.

    Parameters
    ----------
    name : str
        Table name (stored in the file).
    n : int
        ID string length; ``n=21`` gives 64 x 64 IDs.
    ratio : int
        Subdivision ratio per axis, 2 or 4 (any power of two is accepted).
    rho : int
        Neighbourhood radius of the environment in tiles (``n=21, rho=6``: 96 x 96 cells).
    seed : int
        Seeds every random choice; same seed, same parameters -> identical checksum.
    iterations : int
        Optimize <-> snap cycles (default ``DEFAULTS['iterations']``).
    classes : int
        Points per tile.
    progress : bool
        tqdm progress bars.
    **options
        Any key of :data:`DEFAULTS`.
    """
    _check("name", name, isinstance(name, str) and name != "", "a non-empty string")
    _check("seed", seed, isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0,
           "an integer >= 0")
    _check("rho", rho, isinstance(rho, (int, np.integer)) and rho >= 1, "an integer >= 1")
    _check("classes", classes, isinstance(classes, (int, np.integer)) and 1 <= classes <= 64,
           "an integer in 1..64")
    accepted = dict(DEFAULTS, **(MULTICLASS_DEFAULTS if classes > 1 else {}))
    unknown = sorted(set(options) - set(accepted))
    if unknown:
        extra = " (multi-class options need classes > 1)" if set(unknown) & set(MULTICLASS_DEFAULTS) else ""
        raise ValueError(f"unknown option(s) {unknown}; accepted: {sorted(accepted)}{extra}")
    opt: dict[str, Any] = dict(accepted, **options)
    if iterations is not None:
        opt["iterations"] = iterations
    _check("iterations", opt["iterations"], isinstance(opt["iterations"], (int, np.integer))
           and opt["iterations"] >= 1, "an integer >= 1")
    _check("rank_order", opt["rank_order"], opt["rank_order"] in ORDERS, f"one of {ORDERS}")
    _check("rooks", opt["rooks"], isinstance(opt["rooks"], (bool, np.bool_)), "a bool")
    _check("latinize_every", opt["latinize_every"], isinstance(opt["latinize_every"], (int, np.integer))
           and opt["latinize_every"] >= 0, "an integer >= 0")

    if classes > 1:
        us = opt["union_step"]
        _check("union_step", us, isinstance(us, (int, float, np.floating)) and not isinstance(us, bool)
               and 0 < us <= 1, "a number in (0, 1]")
        fp = opt["final_passes"]
        _check("final_passes", fp, isinstance(fp, (int, np.integer)) and not isinstance(fp, bool) and fp >= 0,
               "an integer >= 0")
        pi = opt["union_polish_iterations"]
        _check("union_polish_iterations", pi, isinstance(pi, (int, np.integer)) and not isinstance(pi, bool)
               and pi >= 0, "an integer >= 0")
        for key in ("union_radius", "class_radius", "union_polish_step"):
            v = opt[key]
            _check(key, v, isinstance(v, (int, float, np.floating)) and not isinstance(v, bool) and v > 0,
                   "a number > 0")
        uw = opt["union_weight"]
        _check("union_weight", uw, isinstance(uw, (int, float, np.floating)) and not isinstance(uw, bool)
               and 0 <= uw <= 1, "a number in [0, 1]")
        _check("stratify", opt["stratify"], isinstance(opt["stratify"], (bool, np.bool_))
               and (not opt["stratify"] or classes <= 4), "a bool (True only for classes <= 4)")
    env = Environment(n, rho)                       # validates n
    children = env.ids.children_2d(ratio)           # validates ratio
    rng = np.random.default_rng(seed)
    C = int(classes)
    optimizer = Optimizer(env, steps=opt["steps"], k=opt["k"], classes=C)
    union = Optimizer(env, steps=opt["union_steps"], k=opt["k"], classes=C) if C > 1 else optimizer
    union_step = float(opt["union_step"]) if C > 1 else 1.0
    bar = _bars(progress)
    hist: dict[str, Any] = {"iterations": []}
    seconds: dict[str, float] = {}

    # 1. Algorithm 1 <-> snapping ------------------------------------------------------------
    t0 = time.perf_counter()
    points = rng.random((env.M, C, 2))
    unsnapped = points.copy()
    its = bar(range(opt["iterations"]), desc=f"{name}: optimize+snap", unit="it")
    for it in its:
        if C > 1:  # §4.1: within each class, then over the union with smaller displacements
            points, _ = optimizer.sweep(points, rng, group="class")
            points, stats = union.sweep(points, rng, group="union", step_scale=union_step)
        else:
            points, stats = optimizer.sweep(points, rng, group="union")
        if opt["latinize_every"] and (it + 1) % opt["latinize_every"] == 0:
            for c in range(C):
                points[:, c] = latinize(points[:, c], env.multiplicity, opt["latinize_strength"])
        unsnapped = points.copy()
        before = env.min_distance(points[:, 0])
        points[:, 0], nominated, jitter = snap(points[:, 0], children, ratio)
        after = env.min_distance(points[:, 0])
        rec = {"iteration": it + 1, "jitter_mean": _r(jitter.mean()), "jitter_max": _r(jitter.max()),
               "min_distance_before_snap": _r(before), "min_distance_after_snap": _r(after),
               "accepted": {s: int(v) for s, v in stats.accepted.items()},
               "rejected_outside": {s: int(v) for s, v in stats.rejected_outside.items()},
               "batches": int(stats.batches)}
        hist["iterations"].append(rec)
        if hasattr(its, "set_postfix"):
            its.set_postfix(jitter=f"{rec['jitter_mean']:.3f}/{rec['jitter_max']:.3f}",
                            before=f"{before:.3f}", after=f"{after:.3f}")
    seconds["optimize"] = time.perf_counter() - t0

    # 2. snap-aware refinement ------------------------------------------------------------------
    t0 = time.perf_counter()
    nom = nominated
    hist["refine"] = []
    stages = [("gauss", s, opt["refine_sweeps"]) for s in opt["refine_sigmas"]]
    if opt["hinge"] and opt["hinge_sweeps"]:
        stages.append(("hinge", opt["hinge"], opt["hinge_sweeps"]))
    total = sum(s[2] for s in stages)
    with bar(total=total, desc=f"{name}: refine", unit="sweep") as pbar:
        for kind, value, sweeps in stages:
            refiner = NominationRefiner(env, children, ratio, k=opt["k"], mean_weight=opt["mean_weight"],
                                        **({"sigma": value} if kind == "gauss" else {"hinge": value}))
            for _ in range(sweeps):
                nom, changed = refiner.sweep(nom, rng)
                md = env.min_distance(snapped_points(nom, children, ratio))
                hist["refine"].append({"energy": kind, "param": _r(value), "changed": int(changed),
                                       "min_distance": _r(md)})
                pbar.update(1)
                pbar.set_postfix(min_distance=f"{md:.3f}")
    nom = _polish(env, children, ratio, nom, opt, hist, "polish")
    # basin hopping: feed the table back through optimization and snapping (§6.2), keep the best
    best = (env.min_distance(snapped_points(nom, children, ratio)), nom)
    hist["cycles"] = []
    for _ in bar(range(opt["cycles"]), desc=f"{name}: cycles", unit="cycle"):
        p = points.copy()
        p[:, 0] = snapped_points(best[1], children, ratio)
        # class 0 alone (for one class, 'class' and 'union' are the same pass)
        p, _ = optimizer.sweep(p, rng, group="class", frozen=tuple(range(1, C)))
        _, nom, _ = snap(p[:, 0], children, ratio)
        if opt["hinge"] and opt["hinge_sweeps"]:
            refiner = NominationRefiner(env, children, ratio, k=opt["k"], mean_weight=opt["mean_weight"],
                                        hinge=opt["hinge"])
            for _ in range(opt["hinge_sweeps"]):
                nom, _ = refiner.sweep(nom, rng)
        nom = _polish(env, children, ratio, nom, opt, hist, None)
        q = snapped_points(nom, children, ratio)
        md = env.min_distance(q)
        dev = float(np.abs((env.multiplicity[:, None] * (q - 0.5)).sum(0) / env.multiplicity.sum()).max())
        kept = md > best[0] and dev <= 0.002
        hist["cycles"].append({"min_distance": _r(md), "mean_offset_deviation": _r(dev), "kept": bool(kept)})
        if kept:
            best = (md, nom)
    nom = best[1]
    if opt["rooks"]:  # the low-discrepancy property at the first full level (§4.4)
        nom = rook_nominations(nom, snapped_points(nom, children, ratio), env.ids, ratio)
        hist["rooks"] = {"min_distance": _r(env.min_distance(snapped_points(nom, children, ratio)))}
    points[:, 0] = snapped_points(nom, children, ratio)
    if C > 1:  # the other classes settle around the final class 0
        for _ in range(opt["final_passes"]):
            points, _ = optimizer.sweep(points, rng, group="class", frozen=(0,))
            points, _ = union.sweep(points, rng, group="union", frozen=(0,), step_scale=union_step)
        if opt["union_polish_iterations"]:
            strata = quadrant_strata(points) if opt["stratify"] else None
            points = union_polish(env, points, frozen=(0,), r_union=opt["union_radius"],
                                  r_class=opt["class_radius"], union_weight=opt["union_weight"],
                                  iterations=opt["union_polish_iterations"], step=opt["union_polish_step"],
                                  strata=strata)
    seconds["refine"] = time.perf_counter() - t0

    # 3. ranking ---------------------------------------------------------------------------------
    t0 = time.perf_counter()
    order = rank(points[:, 0], children, ratio, env.periodic_ids, seed=rng, sigma=opt["rank_sigma"],
                 order=opt["rank_order"], net_weight=opt["rank_net_weight"],
                 mean_weight=opt["rank_mean_weight"], progress=progress)
    seconds["rank"] = time.perf_counter() - t0

    w = env.multiplicity[:, None]
    hist["final"] = {
        "min_distance_unsnapped": _r(env.min_distance(unsnapped[:, 0])),
        "min_distance": _r(env.min_distance(points[:, 0])),
        "mean_offset": [_r(v) for v in (points[:, 0] * w).sum(0) / w.sum()],
    }
    if C > 1:
        hist["final"]["class_min_distance"] = [_r(env.min_distance(points[:, c])) for c in range(C)]
        hist["final"]["union_min_distance"] = _r(multiclass_min_distance(env, points))
    params = {k: (list(v) if isinstance(v, tuple) else v) for k, v in opt.items()}
    provenance = {
        "builder": "art_core.build.build_table",
        "art_core_version": __version__,
        "seed": int(seed),
        "parameters": dict(params, n=int(n), ratio=int(ratio), rho=int(rho), classes=C),
        "environment": {"period": env.P, "ids_per_axis": env.m},
        "history": hist,
    }
    table = Table(name=name, n=int(n), ratio=int(ratio), points=points, children=children, order=order,
                  periodic_ids=env.periodic_ids, provenance=provenance).validate()
    return BuildResult(table, unsnapped, hist, seconds)


def multiclass_min_distance(env: Environment, points) -> float:
    """Normalized toroidal minimum distance of the union of all classes on the environment
    (``points`` (M, C, 2); 1 = hexagonal packing at the union's density)."""
    from scipy.spatial import cKDTree
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 3 or pts.shape[0] != env.M or pts.shape[2] != 2:
        raise ValueError(f"points must have shape ({env.M}, C, 2), got {pts.shape}")
    C = pts.shape[1]
    pos = np.concatenate([env.positions(pts[:, c]) for c in range(C)])
    d, _ = cKDTree(pos, boxsize=env.P).query(pos, k=2)
    return float(d[:, 1].min() / HEX_SPACING * np.sqrt(C))


def _polish(env, children, ratio, nom, opt, hist, key):
    if not opt["polish_threshold"]:
        return nom
    refiner = NominationRefiner(env, children, ratio, k=opt["k"])
    nom, changed = refiner.polish(nom, threshold=opt["polish_threshold"], rounds=opt["polish_rounds"])
    if key:
        hist[key] = {"changed": int(changed),
                     "min_distance": _r(env.min_distance(snapped_points(nom, children, ratio)))}
    return nom


def build_table(name: str, n: int = 21, ratio: int = 2, rho: int = 6, seed: int = 0,
                iterations: int | None = None, classes: int = 1, progress: bool = True,
                **options) -> Table:
    """Build an ART table; the :class:`~art_core.table.Table` of :func:`build`.

    >>> t = build_table("tiny", n=5, ratio=2, rho=1, seed=1, iterations=2, progress=False)
    >>> t.validate().size
    144
    """
    return build(name, n, ratio, rho, seed, iterations, classes, progress, **options).table


class _NoBar:
    def __init__(self, iterable=None, **kw):
        self.iterable = iterable

    def __iter__(self):
        return iter(self.iterable)

    def __enter__(self):
        return self

    def __exit__(self, *a):
        return False

    def update(self, k=1):
        pass

    def set_postfix(self, **kw):
        pass


def _bars(progress):
    if progress:
        from tqdm.auto import tqdm
        return tqdm
    return _NoBar
