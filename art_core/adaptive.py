"""Adaptive ART: density-driven sampling, importance sampling and stippling (paper §5.2).

Each top-level tile with its ranked sub-tiles is an ordered-dither matrix with
unbounded thresholds (§5.2, Figs. 6-8): the sample whose sequence number in its
top-level tile is ``i`` (Algorithm 2) is kept where

    i + delta < tau(x),     tau(x) = K * f(x),     K = N * s^2 / integral_R f

``f`` is the density over the rectangle ``R``, ``s`` the side of the square
top-level tiles and ``K`` the number of samples a top-level tile receives at
density 1, normalized so that the expected total over ``R`` is ``N``.
``delta = 1/2`` centres the thresholds as in ordered-dither matrices (for an
integer ``tau`` it is the paper's ``i < tau``); :func:`importance_sample`
draws ``delta ~ U[0, 1)`` so that the point intensity is exactly ``N f / Z``.

**Recursive descent with pruning.**  The sub-tile reached by the ranks
``d1 .. dL`` (level ``L``, side ``s r^-L``) has the sequence number
``j = d1 + r^2 d2 + ... + r^(2(L-1)) dL`` for its own point -- the smallest in
its sub-tree, which holds exactly the numbers ``j + r^(2L) k``.  Its child of
rank ``d >= 1`` has the number ``j + r^(2L) d``, again the smallest of its own
sub-tree; the rank-0 child repeats the parent's point (§4.2), so the smallest
number it has yet to decide is ``j + r^(2L+2)``.  A child is visited only when
that first undecided number passes the threshold somewhere in the parent
(``first + delta < K sup f``), and a sub-tile stays active only while
``j + r^(2L) + delta < K sup f`` over it: whole sub-trees are pruned as soon as
the threshold fails.  ``sup f`` comes from a max-pyramid of the density: exact
(conservative) for images, which are piecewise constant; for a callable it is
the maximum of ``f`` at the corners and centres of a ``resolution``-cell grid
times ``margin`` -- exact when ``f`` varies by less than that factor inside a
grid cell.  Every sample is decided once, at the level where it first appears.

**Tiles.**  The top-level tiles are squares of side ``tile_size`` (default:
the shorter side of ``R``) on the aperiodic Thue-Morse lattice (cell
``(X0 + a, Y0 + b)`` for tile column ``a`` and row ``b``).  The sub-tiles of
every level again form a Thue-Morse lattice across tile boundaries (children
are the morphism's images, §3), so the tile size does not change the point
distribution, only the range of thresholds: one tile across the domain gives
the largest range (a tile whose ``tau`` stays below ``1 - delta`` gets no
point, so small tiles lose low densities); the
index cap ``r^(2 D) <= 2^32`` (``D = 16`` levels for 2x2, 8 for 4x4) bounds
``K * max f`` -- exceeded, the call raises and names the largest
``tile_size`` that fits.  The tile grid does not depend on ``N``, so raising
``N`` only adds points: each sample carries the target count at which it
enters (:attr:`AdaptiveSamples.birth`), and sorting by it gives a global
progressive order.

:func:`adaptive_sample_np` is the NumPy reference (level by level, arrays of
active sub-tiles); :func:`adaptive_sample` the Dr.Jit version (per level one
kernel decides every visited sub-tile, ``dr.compress`` compacts the accepted
samples and the active sub-tiles), which returns the same samples in the same
order: both use the same float64 arithmetic (Dr.Jit's fast-math is switched
off in its kernels).  ``region`` restricts either to a rectangle without generating the
rest (localized subdivision, Fig. 8) -- the result is exactly the global set
restricted to it.

>>> from art_core import random_table
>>> s = adaptive_sample_np(lambda x, y: 0.1 + x * x, 400, table=random_table(5, 2))
>>> 300 < len(s) < 500
True
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .adaptive_drjit import adaptive_sample, benchmark_adaptive
from .adaptive_setup import (  # noqa: F401  (the shared set-up, also reachable from here)
    MAX_POINTS,
    MAX_TILES,
    AdaptiveSamples,
    TileGrid,
    _check_active,
    _make_grid,
    _Setup,
    max_depth,
)
from .density import (  # noqa: F401  (the density API, also reachable from here)
    _EPS_PX,
    Density,
    _as_density,
    _check_rect,
    luminance,
    read_density_image,
    synthetic_image,
)

__all__ = ["Density", "read_density_image", "luminance", "TileGrid", "AdaptiveSamples",
           "ImportanceSamples", "adaptive_sample_np", "adaptive_sample", "importance_sample",
           "max_depth", "benchmark_adaptive", "synthetic_image"]


@dataclasses.dataclass
class ImportanceSamples:
    """Samples with ``pdf`` (normalized density) and Monte Carlo ``weights = 1/(n pdf)``:
    ``sum(g(x) * weights)`` estimates the integral of ``g`` over the rectangle, unbiased
    (the sample count is random with expectation ``n``)."""

    points: Any  # (n, 2) float64 (NumPy), or the Dr.Jit method's Array2f
    pdf: np.ndarray
    weights: np.ndarray
    n: float

    def __len__(self):
        return len(self.points)

    def estimate(self, g) -> float:
        """Unbiased estimate of the integral of ``g(x, y)`` over the rectangle."""
        v = np.asarray(g(self.points[:, 0], self.points[:, 1]), dtype=np.float64)
        return float(np.sum(v * self.weights))


_NP_CHUNK = 1 << 20  # children per NumPy chunk



# ---------------------------------------------------------------------------------
# NumPy reference
# ---------------------------------------------------------------------------------

class _NumPyLevels:
    """The two steps of the NumPy descent at level L over arrays of sub-tiles
    ``(tid, X, Y, j, tile)``: decide each (:meth:`evaluate`) and list the viable
    children of the active ones (:meth:`expand`)."""

    def __init__(self, S):
        self.S = S
        self.query = S.query

    def evaluate(self, L, tid, X, Y, j, tile, new):
        """Emit sample j where ``j + delta < K f(x)`` (only ``new`` points: rank 0
        repeats its parent's); descend where ``r^(2L) + j + delta < K_B sup f`` over the
        sub-tile.  Returns ``(emit, descend, x, y, f, K_B sup f)``."""
        S, t, g = self.S, self.S.table, self.S.grid
        qx0, qy0, qx1, qy1 = self.query
        scale, side, q = S.level_constants(L)
        a = (tile % g.tx).astype(np.float64)
        b = (tile // g.tx).astype(np.float64)
        p = t.points[tid, 0]
        x = g.ox + (a + (X + p[:, 0]) * scale) * g.tile_size
        y = g.oy + (b + (Y + p[:, 1]) * scale) * g.tile_size
        inside = (x >= qx0) & (x < qx1) & (y >= qy0) & (y < qy1)
        f = np.zeros(len(x))
        test = new & inside
        f[test] = S.density._eval_inside(x[test], y[test])
        emit = test & (j + S.dither < S.K * f)
        # the sub-tile itself: [xs, xe] x [ys, ye]
        xs = g.ox + (a + X * scale) * g.tile_size
        xe = g.ox + (a + (X + 1) * scale) * g.tile_size
        ys = g.oy + (b + Y * scale) * g.tile_size
        ye = g.oy + (b + (Y + 1) * scale) * g.tile_size
        hit = (xs < qx1) & (xe >= qx0) & (ys < qy1) & (ye >= qy0)
        KB = np.zeros(len(x))
        if L < S.D:
            KB[hit] = S.KB * S.density._bound_np(q, xs[hit], ye[hit])
        descend = hit & (j + (float(S.r2) ** L + S.dither) < KB)
        return emit, descend, x, y, f, KB

    def expand(self, L, par_state, lo, hi):
        """Viable children (level L+1, rank order §4.3) of active sub-tiles ``lo:hi``: the
        smallest undecided index of the child's sub-tree -- ``j + r^(2L) d`` (its own point)
        for rank ``d >= 1``, ``j + r^(2L+2)`` for rank 0 (whose point is the parent's) --
        must pass the threshold somewhere in the parent, ``first + delta < K sup f``."""
        S, t = self.S, self.S.table
        r, r2 = S.r, S.r2
        tid, X, Y, j, tile, KB = (a[lo:hi] for a in par_state)
        W = hi - lo
        d = np.tile(np.arange(r2), W)
        par = np.repeat(np.arange(W), r2)
        R = r2 ** L
        first = np.where(d == 0, j[par] + (float(R * r2) + S.dither), (j[par] + R * d) + S.dither)
        ok = first < KB[par]
        d, par = d[ok], par[ok]
        c = t.order[tid[par], d].astype(np.int64)
        return (t.children[tid[par], c].astype(np.int64), X[par] * r + (c % r), Y[par] * r + (c // r),
                j[par] + (r2 ** L) * d, tile[par]), d != 0


def adaptive_sample_np(density, n, *, table=None, rect=None, tile_size=None, origin=(0, 0),
                       shift=(0.0, 0.0), dither: float = 0.5, region=None,
                       max_points: int = MAX_POINTS, periodic: bool = False) -> AdaptiveSamples:
    """Adaptive ART samples of ``density`` with ``n`` expected points (NumPy reference, §5.2).

    Parameters
    ----------
    density : Density, callable, array or image path (see :class:`Density`)
    n : float
        Expected number of samples over the rectangle (> 0, <= ``max_points``).
    table : table name, path or Table (default: the shipped default)
    rect : domain for a raw ``density`` (see :class:`Density`)
    tile_size : side of the top-level tiles (default: the rectangle's shorter side)
    origin : lattice cell ``(X0, Y0)`` of tile (0, 0); ``shift`` the grid offset in
        tile units (tile (0, 0) starts at ``rect[:2] - shift * tile_size``)
    dither : threshold offset ``delta`` in ``i + delta < tau(x)``
    region : (x0, y0, x1, y1), optional -- only the samples inside it (Fig. 8)
    max_points : cap on ``n`` and on the output (ValueError beyond 1.25x)
    periodic : top-level IDs from the table's periodic environment

    Returns
    -------
    AdaptiveSamples

    >>> from art_core import random_table
    >>> t = random_table(5, 2)
    >>> a = adaptive_sample_np(lambda x, y: 1 + 0 * x, 64, table=t)   # uniform: one tile, 64 samples
    >>> sorted(a.index.tolist()) == list(range(64))
    True
    """
    S = _Setup(density, n, table, rect, tile_size, origin, shift, dither, region, max_points, periodic)
    g, levels = S.grid, _NumPyLevels(S)
    state = (g.ids.copy(), np.zeros(g.count, np.int64), np.zeros(g.count, np.int64),
             np.zeros(g.count, np.int64), np.arange(g.count, dtype=np.int64))
    out: dict[str, list] = {"x": [], "y": [], "index": [], "tile": [], "value": []}
    total = visited = max_active = 0
    L = 0
    parent: tuple[np.ndarray, ...] = ()
    while True:
        # level L: decide every sub-tile of `state` (the level-0 tiles, then the viable
        # children of the active level-(L-1) sub-tiles), in chunks of parents to bound memory
        nxt = []
        W = len(parent[0]) if L else g.count
        chunk = max(1, _NP_CHUNK // (S.r2 if L else 1))
        for lo in range(0, W, chunk):
            hi = min(W, lo + chunk)
            if L:
                sub, new = levels.expand(L - 1, parent, lo, hi)
            else:
                sub, new = tuple(a[lo:hi] for a in state), np.ones(hi - lo, bool)
            visited += len(sub[0])
            tid, X, Y, j, tile = sub
            emit, descend, x, y, f, KB = levels.evaluate(L, tid, X, Y, j, tile, new)
            for key, v in (("x", x), ("y", y), ("index", sub[3]), ("tile", sub[4]), ("value", f)):
                out[key].append(v[emit])
            total += int(emit.sum())
            if total > S.hard_cap:
                raise ValueError(f"the adaptive set exceeds {S.hard_cap} samples (max_points = {S.max_points}); "
                                 f"raise max_points")
            nxt.append(tuple(a[descend] for a in sub + (KB,)))
        parent = tuple(np.concatenate(c) for c in zip(*nxt))
        Wn = len(parent[0])
        max_active = max(max_active, Wn)
        if Wn == 0:
            break
        _check_active(S, Wn, L)
        L += 1
    pts = np.stack([np.concatenate(out["x"]), np.concatenate(out["y"])], -1)
    return AdaptiveSamples(points=pts, index=np.concatenate(out["index"]).astype(np.uint32),
                           tile=np.concatenate(out["tile"]).astype(np.uint32),
                           value=np.concatenate(out["value"]), grid=g, n=S.n, K=S.K, dither=S.dither,
                           integral=S.density.integral,
                           stats={"levels": L + 1, "visited": visited, "max_active": max_active, "count": total})


# ---------------------------------------------------------------------------------
# Dr.Jit
# ---------------------------------------------------------------------------------



def importance_sample(density, n, *, table=None, rect=None, seed=None, method: str = "numpy",
                      **kwargs) -> ImportanceSamples:
    """Draw about ``n`` samples distributed as ``density``, with their pdf (§5.2, Fig. 7).

    One randomized adaptive ART set: a uniform random lattice origin (among
    ``2^24`` cells per axis), a uniform grid shift and a uniform threshold
    offset ``delta``.  The shift and origin make the configuration stationary,
    the random ``delta`` turns ``#{i : i + delta < tau(x)}`` into ``tau(x)`` in
    expectation, so the intensity of the set is exactly ``n * pdf(x)``
    (Campbell's theorem) and ``sum g(x_i) / (n pdf(x_i))`` is an unbiased
    estimate of the integral of ``g``.  The count is random, with mean ``n``.

    Parameters
    ----------
    density, n, table, rect : as :func:`adaptive_sample_np`
    seed : None, int or numpy Generator
    method : 'numpy' (reference) or 'drjit' (:func:`adaptive_sample`)
    kwargs : passed on (``tile_size``, ``max_points``, ``backend`` ...)

    >>> from art_core import random_table
    >>> s = importance_sample(lambda x, y: 0.5 + x, 256, table=random_table(5, 2), seed=1)
    >>> abs(s.estimate(lambda x, y: x * y) - 0.25) < 0.05
    True
    """
    if method not in ("numpy", "drjit"):
        raise ValueError(f"method must be 'numpy' or 'drjit', got {method!r}")
    for key in ("origin", "shift", "dither"):
        if key in kwargs:
            raise ValueError(f"importance_sample draws {key} itself (from seed)")
    dens = _as_density(density, rect)
    rng = np.random.default_rng(seed)
    origin = tuple(int(v) for v in rng.integers(0, 1 << 24, 2))
    shift = tuple(float(v) for v in rng.random(2))
    delta = float(rng.random())
    fn = adaptive_sample_np if method == "numpy" else adaptive_sample
    res = fn(dens, n, table=table, origin=origin, shift=shift, dither=delta, **kwargs)
    pdf = res.value / dens.integral
    return ImportanceSamples(points=res.points, pdf=pdf, weights=1.0 / (float(n) * pdf), n=float(n))

