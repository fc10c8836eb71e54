"""Optimizing the point of every tile ID on the toroidal environment (paper §4.1, Algorithm 1).

The environment is the ``P x P`` Cartesian product of the periodic Thue-Morse prefix that
holds every factor of length ``n + 2 rho`` (:func:`art_core.ids.periodic_environment`):
cell ``(X, Y)`` holds the 2D ID ``periodic_ids[Y] * m + periodic_ids[X]`` and every cell
holding an ID shows that ID's one point.  Coordinates here are *cell units*: the sample of
cell ``(X, Y)`` is ``(X, Y) + points[t]`` on a torus of side ``P``.

Algorithm 1, as implemented by :class:`Optimizer`:

* every iteration visits every ID once, in a random scanning order;
* per visited ID the optimization sequence runs: a **Lloyd** step (move to the centroid of the
  Voronoi cell) and then an **FPO** step (Schlömer et al. 2011: remove the point, move it to
  the centre of the largest empty circle among its former Voronoi neighbours);
* each step proposes one displacement per cell holding the ID; the displacements are
  **averaged** over those cells, and a move that would leave the tile ``[0, 1)^2`` is
  **rejected** (FPO moves are also rejected when they would shrink the ID's nearest-neighbour
  distance, the step's acceptance criterion);
* occasionally the ID points are **Latinized** (Saka et al. 2007, "combating the grid
  structure"): per axis, the sorted coordinates are moved to evenly spaced quantiles, which
  removes the spikes of the tiling's harmonics (the power at multiples of the lattice
  frequency depends only on the marginal distribution of the points in their tiles).

Everything is local: one toroidal KD-tree (``scipy.spatial.cKDTree``, ``boxsize=P``) per
iteration gives every cell its ``k`` nearest neighbours; the Voronoi cell of a point is its
neighbours' bisector half-planes clipped against each other (vectorized Sutherland-Hodgman),
the FPO circles are the empty circumcircles of triples of its Voronoi neighbours.

Batches: IDs are coloured greedily, in the random scanning order, so that no two IDs of one
colour are neighbours (no cell of one lies among the ``k`` nearest neighbours of a cell of
the other).  A step of an ID reads only its own cells and their neighbours, so processing one
colour at once gives exactly the result of visiting its IDs one after another; the whole
iteration equals a serial sweep in the order "colour by colour".  Deterministic for a seed.

Multi-class tables (``classes > 1``, §4.1 "Multi-class blue noise"): every (ID, class) pair is
a unit of its own; an iteration is a pass within each class followed by a pass over the union.

Beyond the paper, :class:`NominationRefiner` optimizes *after* snapping: a snapped table is a
function of the nominated children alone, so a discrete local search over the nominations
improves the spacing of the self-similar set directly, without any further jitter.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
from scipy.spatial import cKDTree

from .ids import ThueMorseIDs, periodic_environment
from .snap import self_similar_points
from .validate import integer

__all__ = ["Environment", "Optimizer", "latinize", "NominationRefiner", "snapped_points",
           "voronoi_cells", "polygon_centroids", "voronoi_ring", "largest_empty_circles",
           "STEPS", "HEX_SPACING", "quadrant_strata", "union_polish"]

#: Optimization steps an :class:`Optimizer` may chain (applied in the given order per ID).
STEPS = ("lloyd", "fpo")
#: Nearest-neighbour distance of hexagonal packing at unit density (one point per cell).
HEX_SPACING = math.sqrt(2.0 / math.sqrt(3.0))

_RING_MAX = 12                       # Voronoi neighbours kept for FPO (a cell has ~6)
_TRIPLES = np.array(list(itertools.combinations(range(_RING_MAX), 3)))
_POLY_MAX = 24                       # vertices of a clipped Voronoi polygon


def toroidal(d, period):
    """Offsets ``d`` wrapped to the nearest image on a torus of the given period."""
    return d - period * np.round(d / period)


# ---------------------------------------------------------------------------------------
# the environment
# ---------------------------------------------------------------------------------------

class Environment:
    """The toroidal ``P x P`` optimization environment of ``n``-bit IDs, radius ``rho`` (§4.1).

    Attributes
    ----------
    periodic_ids : (P,) int64   1D IDs of the cyclic prefix (columns and rows alike)
    m, M, P : int               1D IDs, 2D IDs ``m*m``, environment period
    cell_id : (P*P,) int64      2D ID of cell ``k = Y*P + X``
    cell_xy : (P*P, 2) float64  lower-left corner ``(X, Y)`` of cell ``k``
    multiplicity : (M,) int64   number of cells holding each ID (all >= 1)

    >>> env = Environment(5, 1)
    >>> env.P, env.M, int(env.multiplicity.sum())
    (24, 144, 576)
    """

    def __init__(self, n: int, rho: int):
        self.n, self.rho = int(n), int(rho)
        self.ids = ThueMorseIDs(n)
        self.periodic_ids = np.asarray(periodic_environment(n, rho), dtype=np.int64)
        self.m = self.ids.m
        self.M = self.m * self.m
        self.P = len(self.periodic_ids)
        Y, X = np.divmod(np.arange(self.P * self.P), self.P)
        self.cell_id = self.periodic_ids[Y] * self.m + self.periodic_ids[X]
        self.cell_xy = np.stack([X, Y], -1).astype(np.float64)
        self.multiplicity = np.bincount(self.cell_id, minlength=self.M)
        if self.multiplicity.min() < 1:  # cannot happen for a Thue-Morse environment
            raise ValueError(f"environment n={n}, rho={rho} misses some IDs")
        # CSR list of the cells of every ID
        self.cells_sorted = np.argsort(self.cell_id, kind="stable")
        self.cells_start = np.concatenate([[0], np.cumsum(self.multiplicity)])

    def cells_of(self, ids) -> tuple[np.ndarray, np.ndarray]:
        """Cells holding the given IDs: ``(cells, owner)`` with ``owner`` indexing ``ids``."""
        ids = np.asarray(ids, dtype=np.int64)
        counts = self.multiplicity[ids]
        owner = np.repeat(np.arange(len(ids)), counts)
        first = np.repeat(self.cells_start[ids], counts)
        within = np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
        return self.cells_sorted[first + within], owner

    def positions(self, points) -> np.ndarray:
        """Samples of all cells in cell units, shape ``(P*P, 2)`` (``points`` is ``(M, 2)``)."""
        return self.cell_xy + np.asarray(points)[self.cell_id]

    def unit_points(self, points) -> np.ndarray:
        """The level-0 environment point set scaled to ``[0, 1)^2`` (as for a table:
        :func:`art_core.lattice.environment_points`)."""
        return self.positions(points) / self.P

    def min_distance(self, points) -> float:
        """Normalized toroidal minimum distance of the environment point set (1 = hexagonal)."""
        pos = self.positions(points)
        d, _ = cKDTree(pos, boxsize=self.P).query(pos, k=2)
        return float(d[:, 1].min() / HEX_SPACING)


# ---------------------------------------------------------------------------------------
# geometry: local Voronoi cells and empty circles, vectorized over many sites
# ---------------------------------------------------------------------------------------

def voronoi_cells(rel: np.ndarray, half_size: float = 3.0):
    """Voronoi cells of sites at the origin given their neighbours' offsets ``rel`` (B, K, 2).

    Each cell starts as the square ``[-half_size, half_size]^2`` and is clipped by the
    bisector half-plane ``u . d <= |d|^2 / 2`` of every neighbour ``d`` (Sutherland-Hodgman,
    all sites at once).  Returns ``(poly, count)``: ``poly[b, :count[b]]`` are the vertices in
    counter-clockwise order, relative to the site.
    """
    B, K, _ = rel.shape
    V = _POLY_MAX
    L = float(half_size)
    poly = np.zeros((B, V, 2))
    poly[:, :4] = [[-L, -L], [L, -L], [L, L], [-L, L]]
    count = np.full(B, 4)
    half = 0.5 * np.einsum("bkc,bkc->bk", rel, rel)
    idx = np.arange(V)[None, :]
    rows = np.arange(B)[:, None]
    for j in range(K):
        s = np.einsum("bvc,bc->bv", poly, rel[:, j]) - half[:, j, None]
        if not np.any(s > 0):
            continue
        valid = idx < count[:, None]
        nxt = np.where(idx + 1 < count[:, None], idx + 1, 0)
        s_n = s[rows, nxt]
        p_n = poly[rows, nxt]
        inside, inside_n = s <= 0, s_n <= 0
        cross = (inside != inside_n) & valid
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(cross, s / (s - s_n), 0.0)
        inter = poly + t[..., None] * (p_n - poly)
        out = np.stack([poly, inter], 2).reshape(B, 2 * V, 2)
        keep = np.stack([inside & valid, cross], 2).reshape(B, 2 * V)
        pick = np.argsort(~keep, axis=1, kind="stable")[:, :V]
        poly = out[rows, pick]
        count = np.minimum(keep.sum(1), V)
    return poly, count


def polygon_centroids(poly: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Centroids of the polygons returned by :func:`voronoi_cells`."""
    B, V, _ = poly.shape
    idx = np.arange(V)[None, :]
    valid = idx < count[:, None]
    nxt = np.where(idx + 1 < count[:, None], idx + 1, 0)
    q = poly[np.arange(B)[:, None], nxt]
    cross = np.where(valid, poly[..., 0] * q[..., 1] - q[..., 0] * poly[..., 1], 0.0)
    area = cross.sum(1) / 2.0
    c = ((poly + q) * cross[..., None]).sum(1) / (6.0 * area[:, None])
    return np.where(np.abs(area)[:, None] > 1e-12, c, 0.0)


def voronoi_ring(rel, poly, count, tol: float = 1e-9) -> np.ndarray:
    """Mask (B, K) of the neighbours whose bisector bounds the Voronoi cell (Voronoi neighbours)."""
    V = poly.shape[1]
    valid = np.arange(V)[None, :] < count[:, None]
    s = np.einsum("bvc,bkc->bkv", poly, rel) - 0.5 * np.einsum("bkc,bkc->bk", rel, rel)[..., None]
    s = np.where(valid[:, None, :], s, -np.inf)
    return s.max(-1) >= -tol * (1.0 + np.einsum("bkc,bkc->bk", rel, rel))


def largest_empty_circles(rel: np.ndarray, ring: np.ndarray):
    """FPO targets: centre of the largest circle through three Voronoi neighbours that holds no
    neighbour inside (the site itself removed).  ``rel`` (B, K, 2), ``ring`` (B, K) mask.

    Returns ``(centre, radius)``; radius is 0 where no empty circle was found.
    """
    B, K, _ = rel.shape
    R = _RING_MAX
    pick = np.argsort(~ring, axis=1, kind="stable")[:, :R]        # ring first (nearest first)
    nring = np.minimum(ring.sum(1), R)
    q = np.take_along_axis(rel, pick[..., None], 1)                # (B, R, 2)
    a, b, c = (q[:, _TRIPLES[:, i]] for i in range(3))             # (B, T, 2)
    ok = _TRIPLES[None, :, 2] < nring[:, None]
    aa, bb, cc = (np.einsum("btc,btc->bt", v, v) for v in (a, b, c))
    d = 2.0 * (a[..., 0] * (b[..., 1] - c[..., 1]) + b[..., 0] * (c[..., 1] - a[..., 1])
               + c[..., 0] * (a[..., 1] - b[..., 1]))
    ok &= np.abs(d) > 1e-12
    d = np.where(ok, d, 1.0)
    ux = (aa * (b[..., 1] - c[..., 1]) + bb * (c[..., 1] - a[..., 1]) + cc * (a[..., 1] - b[..., 1])) / d
    uy = (aa * (c[..., 0] - b[..., 0]) + bb * (a[..., 0] - c[..., 0]) + cc * (b[..., 0] - a[..., 0])) / d
    centre = np.stack([ux, uy], -1)                                 # (B, T, 2)
    r2 = np.einsum("btc,btc->bt", centre - a, centre - a)
    dist2 = ((rel[:, None, :, :] - centre[:, :, None, :]) ** 2).sum(-1)  # (B, T, K)
    empty = np.all(dist2 >= r2[..., None] * (1.0 - 1e-9), axis=-1)
    score = np.where(ok & empty, r2, -1.0)
    best = score.argmax(1)
    rows = np.arange(B)
    found = score[rows, best] > 0
    return np.where(found[:, None], centre[rows, best], 0.0), np.sqrt(np.maximum(score[rows, best], 0.0))


# ---------------------------------------------------------------------------------------
# Latinization
# ---------------------------------------------------------------------------------------

def latinize(points: np.ndarray, weights=None, strength: float = 1.0) -> np.ndarray:
    """Latinize the ID points (§4.1, Saka et al. 2007): per axis, move the ``k``-th smallest
    coordinate to the ``k``-th of evenly spaced quantiles (weighted by ``weights``, e.g. the
    number of cells holding each ID), blending by ``strength`` in [0, 1].

    The order of the coordinates is kept, so a point stays in its sub-tile unless it sits on
    a boundary; the marginals become uniform, which cancels the power of the tiling harmonics
    (frequencies that are multiples of the lattice frequency).
    """
    if not 0.0 <= strength <= 1.0:
        raise ValueError(f"strength must be in [0, 1], got {strength!r}")
    p = np.array(points, dtype=np.float64)
    w = np.ones(len(p)) if weights is None else np.asarray(weights, dtype=np.float64)
    out = p.copy()
    for axis in range(2):
        o = np.argsort(p[:, axis], kind="stable")
        cw = np.cumsum(w[o])
        q = (cw - 0.5 * w[o]) / cw[-1]
        out[o, axis] = (1.0 - strength) * p[o, axis] + strength * q
    return np.clip(out, 0.0, np.nextafter(1.0, 0.0))


# ---------------------------------------------------------------------------------------
# Algorithm 1
# ---------------------------------------------------------------------------------------

@dataclasses.dataclass
class SweepStats:
    """What one iteration did: accepted / rejected moves per step, mean move length."""
    accepted: dict
    rejected_outside: dict
    mean_move: dict
    batches: int


class Optimizer:
    """Algorithm 1 on an :class:`Environment` (§4.1).

    Parameters
    ----------
    env : Environment
    steps : sequence of {'lloyd', 'fpo'}
        The optimization sequence applied to each visited ID, in order (default: Lloyd, FPO).
    k : int
        Nearest neighbours of every cell used for the local Voronoi cells (default 16).
    classes : int
        Points per tile (multi-class when > 1).
    """

    def __init__(self, env: Environment, steps=STEPS, k: int = 16, classes: int = 1):
        steps = tuple(steps)
        bad = [s for s in steps if s not in STEPS]
        if not steps or bad:
            raise ValueError(f"steps must be a non-empty sequence of {STEPS}, got {steps!r}")
        self.env = env
        self.steps = steps
        self.k = integer("k", k, 6)
        self.classes = integer("classes", classes, 1)

    # -- sites: one per (cell, class); units: one per (ID, class) --------------------------
    def _site_positions(self, points):
        """points (M, C, 2) -> positions (C*P*P, 2), class-major."""
        env = self.env
        return np.concatenate([env.positions(points[:, c]) for c in range(self.classes)])

    def sweep(self, points: np.ndarray, rng: np.random.Generator, group: str = "union",
              frozen=(), step_scale: float = 1.0):
        """One iteration: every unit visited once, in a random scanning order.

        ``points`` is ``(M, 2)`` or ``(M, C, 2)`` in tile coordinates; a new array is returned
        with the :class:`SweepStats`.  ``group`` is 'union' (neighbours over all classes) or
        'class' (neighbours within the same class only); classes in ``frozen`` keep their
        points (they still act as neighbours).  ``step_scale`` in (0, 1] multiplies every
        averaged displacement: §4.1 makes the union pass of a multi-class iteration take
        "substantially smaller" steps than the class-wise pass, so that the two converge.
        """
        if group not in ("union", "class"):
            raise ValueError(f"group must be 'union' or 'class', got {group!r}")
        if isinstance(step_scale, (bool, np.bool_)) or not 0.0 < float(step_scale) <= 1.0:
            raise ValueError(f"step_scale must be a number in (0, 1], got {step_scale!r}")
        bad = [c for c in frozen if not (isinstance(c, (int, np.integer)) and 0 <= c < self.classes)]
        if bad:
            raise ValueError(f"frozen must hold class indices in 0..{self.classes - 1}, got {tuple(frozen)!r}")
        env, C = self.env, self.classes
        squeeze = np.ndim(points) == 2
        pts = np.array(points, dtype=np.float64).reshape(env.M, C, 2)
        NP = env.P * env.P
        pos = self._site_positions(pts)
        site_unit = np.concatenate([env.cell_id * C + c for c in range(C)])   # unit = t*C + c
        # toroidal k-NN, within a class or over the union
        if group == "class" or C == 1:
            nbr = np.empty((C * NP, self.k), dtype=np.int64)
            for c in range(C):
                sl = slice(c * NP, (c + 1) * NP)
                _, j = cKDTree(pos[sl], boxsize=env.P).query(pos[sl], k=self.k + 1)
                nbr[sl] = j[:, 1:] + c * NP
        else:
            _, j = cKDTree(pos, boxsize=env.P).query(pos, k=self.k + 1)
            nbr = j[:, 1:]
        order = rng.permutation(env.M * C)
        if len(frozen):
            order = order[~np.isin(order % C, list(frozen))]
        batches = self._colour(site_unit, nbr, order)
        stats = SweepStats({s: 0 for s in self.steps}, {s: 0 for s in self.steps},
                           {s: 0.0 for s in self.steps}, len(batches))
        flat = pts.reshape(-1, 2)
        cell_xy = np.concatenate([env.cell_xy] * C)
        for units in batches:
            t, cls = np.divmod(units, C)
            cells, owner = env.cells_of(t)
            sites = cells + cls[owner] * NP
            for step in self.steps:
                rel = pos[nbr[sites]] - pos[sites, None]
                rel = toroidal(rel, env.P)
                poly, count = voronoi_cells(rel)
                if step == "lloyd":
                    disp = polygon_centroids(poly, count)
                else:
                    disp, radius = largest_empty_circles(rel, voronoi_ring(rel, poly, count))
                D: np.ndarray = np.stack([np.bincount(owner, disp[:, a], len(units)) for a in range(2)], -1)
                D /= np.bincount(owner, minlength=len(units))[:, None]
                if step_scale != 1.0:
                    D *= step_scale
                new = flat[units] + D
                ok = np.all((new >= 0.0) & (new < 1.0), axis=1)
                stats.rejected_outside[step] += int((~ok).sum())
                if step == "fpo":  # acceptance: the ID's nearest-neighbour distance must not shrink
                    before = np.sqrt((rel ** 2).sum(-1)).min(1)
                    after = np.sqrt(((rel - D[owner, None]) ** 2).sum(-1)).min(1)
                    worst_b = np.full(len(units), np.inf)
                    worst_a = np.full(len(units), np.inf)
                    np.minimum.at(worst_b, owner, before)
                    np.minimum.at(worst_a, owner, after)
                    ok &= worst_a >= worst_b
                move = units[ok]
                stats.accepted[step] += int(ok.sum())
                stats.mean_move[step] += float(np.linalg.norm(D[ok], axis=1).sum())
                flat[move] = new[ok]
                moved_sites = sites[ok[owner]]
                pos[moved_sites] = cell_xy[moved_sites] + flat[site_unit[moved_sites]]
        for s in self.steps:
            stats.mean_move[s] /= max(1, env.M * C)
        return (pts[:, 0] if squeeze else pts), stats

    def _colour(self, site_unit, nbr, order):
        """Greedy colouring of the unit conflict graph in scanning order -> list of batches."""
        U = int(site_unit.max()) + 1
        a = np.repeat(site_unit, nbr.shape[1])
        b = site_unit[nbr.ravel()]
        pairs = np.unique(np.concatenate([a * U + b, b * U + a]))
        a, b = np.divmod(pairs, U)
        keep = a != b
        a, b = a[keep], b[keep]
        start = np.searchsorted(a, np.arange(U + 1))
        colour = np.full(U, -1, dtype=np.int64)
        adj = [b[start[u]:start[u + 1]] for u in range(U)]
        for u in order:
            used = set(colour[adj[u]].tolist())
            c = 0
            while c in used:
                c += 1
            colour[u] = c
        rank = np.empty(U, dtype=np.int64)
        rank[order] = np.arange(len(order))
        return [np.asarray(sorted(np.nonzero(colour == c)[0], key=lambda u: rank[u]), dtype=np.int64)
                for c in range(colour.max() + 1)]  # uncoloured (frozen) units have colour -1


# ---------------------------------------------------------------------------------------
# snap-aware refinement (an extra optimizer, beyond the paper)
# ---------------------------------------------------------------------------------------

#: Self-similar points of given nominations (§4.2, Eq. 7), as :func:`art_core.snap.snap` computes them.
snapped_points = self_similar_points


class NominationRefiner:
    """Snap-aware refinement: a discrete local search over the nominated children.

    After snapping (§4.2) a point is a function of the nominations alone: ID ``t`` that
    nominates child ``c`` sits at ``(c + point(child_c)) / r``, and every ID whose chain of
    nominations passes through ``t`` moves with it, by ``1/r`` per generation.  A
    :meth:`sweep` visits the IDs in a random order and gives each the nomination (of its
    ``r*r``) that minimizes the energy of the pairs of environment samples it moves (its own
    cells and those of its nominating ancestors up to ``depth`` generations); the table stays
    exactly self-similar throughout.  Not in the paper, which alternates continuous
    optimization and snapping instead; this closes the gap that snapping's jitter leaves.

    Energies: Gaussian repulsion ``sum exp(-d^2 / (2 sigma^2))`` (``sigma`` in cell units), or
    with ``hinge`` (a normalized distance) the spacing deficit ``sum max(0, hinge - d)^2``.
    Both add ``mean_weight * |S|^2 / (P*P)``, ``S`` the summed offset of all environment
    samples from their tile centres: a table whose points lean to one side of their tiles
    shifts every randomized sequence coherently, an integration error that decays only as
    ``1/N`` (measured: 2x the MSE of jittered sampling at N=1024 for a mean offset of 0.39).
    :meth:`polish` then works on the closest pairs with joint moves.
    """

    def __init__(self, env: Environment, children: np.ndarray, ratio: int, sigma: float = 0.35,
                 k: int = 16, depth: int | None = None, mean_weight: float = 1.0,
                 hinge: float | None = None):
        self.env, self.children, self.ratio = env, np.asarray(children, dtype=np.int64), int(ratio)
        if not sigma > 0:
            raise ValueError(f"sigma must be > 0 (cell units), got {sigma!r}")
        self.sigma = float(sigma)
        if not mean_weight >= 0:
            raise ValueError(f"mean_weight must be >= 0, got {mean_weight!r}")
        self.mean_weight = float(mean_weight)
        if hinge is not None and not hinge > 0:
            raise ValueError(f"hinge must be None or a normalized distance > 0, got {hinge!r}")
        self.hinge = None if hinge is None else float(hinge) * HEX_SPACING
        self.k = integer("k", k, 4)
        self.depth = (4 if ratio == 2 else 2) if depth is None else integer("depth", depth, 0)
        digits = np.arange(ratio * ratio)
        self.offsets = np.stack([digits % ratio, digits // ratio], -1).astype(np.float64)

    def energy(self, nominated) -> float:
        """Gaussian energy (width ``sigma``) of the snapped environment, for diagnostics."""
        env = self.env
        pos = env.positions(snapped_points(nominated, self.children, self.ratio))
        pairs = cKDTree(pos, boxsize=env.P).query_pairs(4 * self.sigma, output_type="ndarray")
        d = pos[pairs[:, 0]] - pos[pairs[:, 1]]
        d = toroidal(d, env.P)
        return float(np.exp(-(d ** 2).sum(-1) / (2 * self.sigma ** 2)).sum())

    def sweep(self, nominated: np.ndarray, rng: np.random.Generator):
        """One pass over all IDs in a random order; returns (nominated, changed count)."""
        env, ch, r = self.env, self.children, self.ratio
        nom = np.array(nominated, dtype=np.int64)
        M, P = env.M, env.P
        p = snapped_points(nom, ch, r)
        pos = env.cell_xy + p[env.cell_id]
        _, nbr = cKDTree(pos, boxsize=P).query(pos, k=self.k + 1)
        nbr = nbr[:, 1:]
        inv2s2 = 1.0 / (2.0 * self.sigma ** 2)
        D = int(np.ceil(40 / np.log2(r)))
        cands = np.arange(r * r)
        changed = 0
        mult = env.multiplicity.astype(np.float64)
        n_sites = float(mult.sum())
        S = (mult[:, None] * (p - 0.5)).sum(0)          # summed offset from the tile centre
        for t in rng.permutation(M):
            h = ch[np.arange(M), nom]
            # new point of t for every candidate: digits along the new chain (t's digit replaced)
            newp = np.zeros((r * r, 2))
            cur = ch[t, cands]
            digit = self.offsets[cands]
            scale = 1.0 / r
            newp += scale * digit
            for _ in range(D - 1):
                scale /= r
                c_here = np.where(cur == t, cands, nom[cur])
                newp += scale * self.offsets[c_here]
                cur = np.where(cur == t, ch[t, cands], h[cur])
            newp += 0.5 * r * scale
            delta = newp - p[t]                                   # (C, 2)
            # moved IDs: t and its nominating ancestors, shift / r^generation
            moved_ids, gens = [t], [0]
            frontier = [t]
            for g in range(1, self.depth + 1):
                nxt = np.nonzero(np.isin(h, frontier))[0]
                nxt = nxt[nxt != t]
                if not len(nxt):
                    break
                moved_ids.extend(nxt.tolist())
                gens.extend([g] * len(nxt))
                frontier = nxt
            moved, gen = np.asarray(moved_ids), np.asarray(gens)
            uniq, first = np.unique(moved, return_index=True)
            moved, gen = moved[first], gen[first]
            sites, owner = env.cells_of(moved)
            shift = delta[:, None, :] / (float(r) ** gen[owner])[None, :, None]   # (C, S, 2)
            nb = nbr[sites]                                              # (S, K)
            rel = pos[nb] - pos[sites, None]
            rel = toroidal(rel, P)
            # shift of neighbours that move too
            where = {s: i for i, s in enumerate(sites.tolist())}
            idx = np.array([[where.get(j, -1) for j in row] for row in nb.tolist()])
            nshift = np.where((idx >= 0)[None, ..., None], shift[:, np.maximum(idx, 0)], 0.0)  # (C,S,K,2)
            w = np.where(idx >= 0, 0.5, 1.0)
            new_rel = rel[None] + nshift - shift[:, :, None, :]
            d2 = (new_rel ** 2).sum(-1)
            if self.hinge is None:
                e_new = (w * np.exp(-d2 * inv2s2)).sum((1, 2))
            else:
                e_new = (w * np.maximum(0.0, self.hinge - np.sqrt(d2)) ** 2).sum((1, 2))
            if self.mean_weight:
                dS = (delta[:, None, :] * (mult[moved] / float(r) ** gen)[None, :, None]).sum(1)
                e_new = e_new + self.mean_weight * ((S + dS) ** 2).sum(-1) / n_sites
            best = int(np.argmin(e_new))
            cur_c = nom[t]
            if best != cur_c and e_new[best] < e_new[cur_c] - 1e-12:
                nom[t] = best
                p = snapped_points(nom, ch, r)
                pos = env.cell_xy + p[env.cell_id]
                S = (mult[:, None] * (p - 0.5)).sum(0)
                changed += 1
        return nom, changed

    def _nn(self, nom):
        env = self.env
        p = snapped_points(nom, self.children, self.ratio)
        pos = env.positions(p)
        d, j = cKDTree(pos, boxsize=env.P).query(pos, k=2)
        return p, d[:, 1] / HEX_SPACING, j[:, 1]

    def polish(self, nominated, threshold: float = 0.62, rounds: int = 3, mean_tol: float = 0.002):
        """Max-min polish: for every pair of samples closer than ``threshold`` (normalized
        distance), closest first, try joint nominations of the two IDs and of the IDs around
        them (:meth:`_polish_moves`) and keep the one that most reduces the squared spacing
        deficit ``sum max(0, threshold - d_nn)^2``, with the mean offset kept within
        ``mean_tol`` of the tile centre.  Returns ``(nominated, changed count)``."""
        env = self.env
        state = _Spacing(env, self.children, self.ratio, nominated, threshold)
        changed = 0
        for _ in range(rounds):
            close = np.nonzero(state.nd < threshold)[0]
            if not len(close):
                break
            close = close[np.argsort(state.nd[close], kind="stable")]
            pairs = list(dict.fromkeys(tuple(sorted((int(env.cell_id[s]), int(env.cell_id[state.nn[s]]))))
                                       for s in close))
            improved = False
            for ta, tb in pairs:
                best = (state.deficit, None)
                tol = max(mean_tol, state.dev)
                for trial in self._polish_moves(state.nom, ta, tb):
                    d_t, dev_t = state.evaluate(trial)
                    if dev_t <= tol and d_t < best[0] - 1e-15:
                        best = (d_t, trial)
                if best[1] is not None:
                    state = _Spacing(env, self.children, self.ratio, best[1], threshold)
                    changed += 1
                    improved = True
            if not improved:
                break
        return state.nom, changed

    def _polish_moves(self, nom, ta, tb):
        """Joint nominations of ``ta, tb``; ``ta`` or ``tb`` jointly with the nomination of
        its (new) nominated child; single changes of their chain children (two generations) and
        of the IDs of their cells' nearest neighbours; and ``ta`` or ``tb`` jointly with each
        of those."""
        env, ch, r2 = self.env, self.children, self.ratio * self.ratio
        p = snapped_points(nom, ch, self.ratio)
        pos = env.positions(p)
        tree = cKDTree(pos, boxsize=env.P)
        others = set()
        for t in (ta, tb):
            u = t
            for _ in range(2):
                u = int(ch[u, nom[u]])
                others.add(u)
            cells, _ = env.cells_of([t])
            _, nb = tree.query(pos[cells], k=7)
            others.update(int(x) for x in env.cell_id[nb[:, 1:].ravel()])
        others -= {ta, tb}
        seen = set()

        def emit(changes):
            trial = nom.copy()
            for t, c in changes:
                trial[t] = c
            key = trial.tobytes()
            if key not in seen and not np.array_equal(trial, nom):
                seen.add(key)
                return trial
            return None

        for ca in range(r2):
            for cb in range(r2):
                x = emit([(ta, ca), (tb, cb)])
                if x is not None:
                    yield x
        for t in (ta, tb):                 # two generations: the ID and its new nominated child
            for ct in range(r2):
                u = int(ch[t, ct])
                for cu in range(r2):
                    x = emit([(t, ct), (u, cu)])
                    if x is not None:
                        yield x
        for u in sorted(others):
            for cu in range(r2):
                x = emit([(u, cu)])
                if x is not None:
                    yield x
                for t in (ta, tb):
                    for ct in range(r2):
                        x = emit([(u, cu), (t, ct)])
                        if x is not None:
                            yield x


class _Spacing:
    """Nearest-neighbour distances of the snapped environment for given nominations, with an
    incremental evaluation of the squared spacing deficit below ``threshold`` for a trial
    change (only moved samples and those within ``threshold`` of their new places change)."""

    def __init__(self, env, children, ratio, nom, threshold):
        self.env, self.children, self.ratio = env, children, ratio
        self.nom = np.array(nom, dtype=np.int64)
        self.th = float(threshold) * HEX_SPACING
        self.mult = env.multiplicity.astype(np.float64)
        self.p = snapped_points(self.nom, children, ratio)
        self.pos = env.positions(self.p)
        self.tree = cKDTree(self.pos, boxsize=env.P)
        d, j = self.tree.query(self.pos, k=2)
        self.dist, self.nn = d[:, 1], j[:, 1]
        self.nd = self.dist / HEX_SPACING
        self.deficit = float((np.maximum(0.0, self.th - self.dist) ** 2).sum() / HEX_SPACING ** 2)
        self.dev = self._dev(self.p)

    def _dev(self, p):
        return float(np.abs((self.mult[:, None] * (p - 0.5)).sum(0) / self.mult.sum()).max())

    def evaluate(self, trial):
        env, P = self.env, self.env.P
        p_new = snapped_points(trial, self.children, self.ratio)
        # deep ancestors move by |delta| / r^generation: below 1e-7 cells they are left out of
        # the evaluation (the accepted state is recomputed exactly)
        moved = np.nonzero(np.abs(p_new - self.p).max(1) > 1e-7)[0]
        if not len(moved):
            return self.deficit, self.dev
        C, _ = env.cells_of(moved)
        newC = env.cell_xy[C] + p_new[env.cell_id[C]]
        near = self.tree.query_ball_point(newC % P, self.th)
        A = np.unique(np.concatenate([C, np.nonzero(np.isin(self.nn, C))[0],
                                      np.fromiter((i for x in near for i in x), dtype=np.int64)]))
        posA = self.pos[A].copy()
        inC = np.isin(A, C)
        lookup = {int(c): i for i, c in enumerate(C)}
        for i in np.nonzero(inC)[0]:
            posA[i] = newC[lookup[int(A[i])]]
        # distances to unmoved samples (old tree, moved ones masked) and to the moved ones
        d, j = self.tree.query(posA % P, k=10)
        bad = np.isin(j, C) | (j == A[:, None])
        d = np.where(bad, np.inf, d)
        best = d.min(1)
        dc, jc = cKDTree(newC % P, boxsize=P).query(posA % P, k=2)
        own = np.full(len(A), -1)
        own[inC] = [lookup[int(a)] for a in A[inC]]
        dc = np.where(jc == own[:, None], np.inf, dc)
        best = np.minimum(best, dc.min(1))
        old = (np.maximum(0.0, self.th - self.dist[A]) ** 2).sum()
        new = (np.maximum(0.0, self.th - best) ** 2).sum()
        return self.deficit + float(new - old) / HEX_SPACING ** 2, self._dev(p_new)


# ---------------------------------------------------------------------------------------
# multi-class union polish (beyond the paper)
# ---------------------------------------------------------------------------------------

_QUADRANTS = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5], [0.5, 0.5]])


def quadrant_strata(points: np.ndarray) -> np.ndarray:
    """Quadrants of the tile for the classes of a multi-class table (``C <= 4``).

    ``points`` (M, C, 2).  Class 0 keeps the quadrant it lies in; with two classes class 1
    gets the diagonally opposite quadrant (both axes stratified); with more, per ID, classes
    ``1..C-1`` get distinct other quadrants, the assignment (of all ``4! / (5 - C)!`` candidates) that
    moves the points least when each is clamped into its quadrant.  Returns the lower-left
    corners (M, C, 2) of the assigned quadrants.  With one class per quadrant the union of
    the classes is stratified on the ``2i x 2i`` grid of every ``i x i`` window, as the first
    four samples of tiled (single-class, 2x2) ART are.
    """
    pts = np.asarray(points, dtype=np.float64)
    M, C, _ = pts.shape
    if not 1 <= C <= 4:
        raise ValueError(f"quadrant strata need 1..4 classes, got {C}")
    q0 = np.floor(np.clip(pts[:, 0], 0.0, np.nextafter(1.0, 0.0)) * 2).astype(np.int64) @ np.array([1, 2])
    best = np.full(M, np.inf)
    choice = np.zeros((M, C - 1), dtype=np.int64)
    if C == 2:  # two classes: the diagonally opposite quadrant, stratifying both axes
        choice[:, 0] = 3 - q0
    for p_tuple in (itertools.permutations(range(4), C - 1) if C > 2 else ()):
        perm = np.asarray(p_tuple, dtype=np.int64)
        cost = np.zeros(M)
        for k, q in enumerate(perm):
            p = pts[:, k + 1]
            cost += ((np.clip(p, _QUADRANTS[q], _QUADRANTS[q] + 0.5) - p) ** 2).sum(-1)
        cost[np.any(perm[None, :] == q0[:, None], axis=1)] = np.inf
        better = cost < best
        best[better] = cost[better]
        choice[better] = perm
    lo = np.empty((M, C, 2))
    lo[:, 0] = _QUADRANTS[q0]
    lo[:, 1:] = _QUADRANTS[choice]
    return lo


def union_polish(env: Environment, points: np.ndarray, frozen=(0,), r_union: float = 0.9,
                 r_class: float = 0.6, union_weight: float = 0.8, iterations: int = 200,
                 step: float = 0.3, strata=None) -> np.ndarray:
    """Max-min polish of a multi-class table over the union and within each class.

    Gradient descent on the hinge (soft-disk) energy of the environment samples
    ``w * sum_union max(0, r_u - d)^2 + (1 - w) * sum_same-class max(0, r_c - d)^2``,
    radii normalized (1 = hexagonal packing): ``r_union`` at the union's density (cell units
    ``r_union * HEX_SPACING / sqrt(C)``, the smaller between-class radius of Wei 2010's
    distance matrix), ``r_class`` at one class's.  The force on an ID's point is averaged over
    the cells holding it; classes in ``frozen`` (class 0, the snapped self-similar class) keep
    their points.  Points stay in their tile, or with ``strata`` (lower-left corners (M, C, 2)
    of half-size boxes, :func:`quadrant_strata`) in their stratum.  Deterministic.
    """
    pts = np.array(points, dtype=np.float64)
    M, C, _ = pts.shape
    if M != env.M:
        raise ValueError(f"points must have shape ({env.M}, C, 2), got {pts.shape}")
    NP = env.P * env.P
    cell_xy = np.concatenate([env.cell_xy] * C)
    site_unit = np.concatenate([env.cell_id * C + c for c in range(C)])
    site_cls = np.repeat(np.arange(C), NP)
    ru = float(r_union) * HEX_SPACING / math.sqrt(C)
    rc = float(r_class) * HEX_SPACING
    w = float(union_weight)
    mult = np.bincount(site_unit, minlength=M * C).astype(np.float64)
    free = ~np.isin(np.arange(M * C) % C, list(frozen))
    flat = pts.reshape(-1, 2)
    if strata is None:
        lo, hi = np.zeros_like(flat), np.full_like(flat, 1.0 - 1e-9)
    else:
        lo = np.asarray(strata, dtype=np.float64).reshape(-1, 2)
        hi = lo + 0.5 - 1e-9
    flat[free] = np.clip(flat[free], lo[free], hi[free])
    for _ in range(int(iterations)):
        pos = np.mod(cell_xy + flat[site_unit], env.P)
        pairs = cKDTree(pos, boxsize=env.P).query_pairs(max(ru, rc), output_type="ndarray")
        i, j = pairs[:, 0], pairs[:, 1]
        d = pos[i] - pos[j]
        d = toroidal(d, env.P)
        dist = np.sqrt((d ** 2).sum(-1))
        f = w * np.maximum(0.0, ru - dist) + (1.0 - w) * (site_cls[i] == site_cls[j]) * np.maximum(0.0, rc - dist)
        fu = (f / np.maximum(dist, 1e-12))[:, None] * d
        F = np.stack([np.bincount(i, fu[:, a], len(pos)) - np.bincount(j, fu[:, a], len(pos))
                      for a in range(2)], -1)
        G = np.stack([np.bincount(site_unit, F[:, a], M * C) for a in range(2)], -1) / mult[:, None]
        flat[free] = np.clip(flat[free] + step * G[free], lo[free], hi[free])
    return pts
