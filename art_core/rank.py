"""Ranking the children of every tile ID (paper §4.3).

After snapping, a tile delivers full octaves; the ranks make every *prefix* of its sequence
well spread.  ``order[t, 0]`` is fixed: the nominated child, whose point is the parent's point.
The remaining ``r*r - 1`` children are ranked void-and-cluster style (Ulichney 1993, as
Ostromoukhov 2007 does for Polyominoes), judged on the environment with its neighbours:

* the **level-1 environment**: every cell ``(X, Y)`` of the ``P x P`` torus subdivided into
  its ``r x r`` children, child ``c`` of the cell showing ``(X, Y) + (offset(c) + point(child))/r``
  (the children of the periodic environment are again a Thue-Morse lattice, so this is the
  lattice every level of every sequence is made of);
* rank by rank, ``j = 1 .. r*r-1``: every ID, in a random order (or largest void first), takes
  among its not yet ranked children the one lying in the largest void of all points ranked so
  far -- the smallest Gaussian energy ``sum exp(-d^2 / (2 sigma_j^2))``, summed over all cells
  holding the ID -- and the chosen child of each of those cells joins the ranked points.

``sigma_j`` follows the density after rank ``j`` (``j + 1`` points per cell):
``sigma_j = sigma * d_hex / sqrt(j + 1)`` with ``d_hex`` the hexagonal spacing at one point
per cell.  The prefix of ranks ``0..j`` is then a well spread set at that density, which is
exactly what Algorithm 2 delivers for partial octaves (sample ``i`` takes rank
``i mod r^2`` at the deepest level, ranks of the upper levels spread the tiles it lands in).

Two additions to the energy, both measured on half-plane integration of partial octaves:

* **net-like stratification** (Bayer 1973; the (0, s, 2)-net property of Sobol prefixes):
  every aligned block of ``2^s`` consecutive ranks should take children in distinct
  elementary intervals ``2^-a x 2^-b`` (``a + b = s``) of the parent -- rank 1 diagonal to
  rank 0 in 2x2, ranks 0-3 in distinct quadrants, rows and columns in 4x4.  A partial octave
  has two points in some sub-tiles and one in others; stratified ranks balance them along
  every row and column.  Measured: 2x2 at N=100 went from 1.11x to 0.95x the MSE of
  jittered sampling, 4x4 at N=1024 from 1.31x to 1.03x that of Owen-Sobol.  A violated
  interval costs ``net_weight`` (soft, so that a near-collision may break it: the hard
  constraint cost 4x4 its spacing at N=1024, 0.386 < 0.40);
* **centred ranks**: the usage-weighted mean position of each rank's children within their
  parents is held at the centre (``mean_weight``), as the refinement does for the points.
"""

from __future__ import annotations

import heapq

import numpy as np
from scipy.spatial import cKDTree

from .snap import nominate

__all__ = ["rank", "level1_environment", "ORDERS"]

#: How the IDs take their turn within one rank.
ORDERS = ("random", "void")
_HEX = float(np.sqrt(2.0 / np.sqrt(3.0)))


def level1_environment(points, children, ratio, periodic_ids):
    """Positions of the level-1 environment, cell units on the ``P``-torus.

    Returns ``(slots, cell_id)``: ``slots[k, c]`` (shape ``(P*P, r*r, 2)``) is child ``c`` of
    cell ``k = Y*P + X``, and ``cell_id[k]`` the 2D ID of the cell.
    """
    pid = np.asarray(periodic_ids, dtype=np.int64)
    P = len(pid)
    m = int(round(np.sqrt(len(points))))
    Y, X = np.divmod(np.arange(P * P), P)
    cell_id = pid[Y] * m + pid[X]
    c = np.arange(ratio * ratio)
    off = np.stack([c % ratio, c // ratio], -1).astype(np.float64)
    child_pts = np.asarray(points)[np.asarray(children)[cell_id]]          # (P*P, r*r, 2)
    slots = np.stack([X, Y], -1)[:, None, :] + (off[None] + child_pts) / ratio
    return slots, cell_id


def rank(points, children, ratio: int, periodic_ids, *, seed=0, sigma: float = 0.35,
         order: str = "random", stratify: bool = True, net_weight: float = 0.5,
         mean_weight: float = 1.0, progress: bool = False) -> np.ndarray:
    """Rank the children of every ID (§4.3); returns ``order`` of shape ``(M, r*r)``, uint8.

    Parameters
    ----------
    points : (M, 2) array
        Snapped (self-similar) class-0 points of the table.
    children : (M, r*r) int array
        2D children (``ThueMorseIDs.children_2d(ratio)``).
    ratio : int
        Subdivision ratio ``r`` (2 gives 3 free ranks, 4 gives 15).
    periodic_ids : (P,) int array
        1D IDs of the periodic environment.
    seed : int or numpy.random.Generator
        Seeds the visiting order; the result is deterministic for a seed.
    sigma : float
        Gaussian width relative to the hexagonal spacing of the ranked density.
    order : {'random', 'void'}
        'random': within a rank the IDs take their turn in a random order; 'void': the ID
        whose best child lies in the largest void goes first (Ulichney's rule; a lazily
        updated priority queue, exact for the energy alone, approximate with the mean penalty).
    stratify : bool
        Net-like stratification of the ranks (as in a Bayer matrix or a Sobol prefix): every
        aligned block of ``2^s`` consecutive ranks takes children in distinct elementary
        intervals of every shape ``2^-a x 2^-b`` with ``a + b = s`` of the parent tile.  For
        2x2: rank 1 is diagonal to rank 0; for 4x4: ranks 0-3 lie in distinct quadrants, rows
        and columns.  A choice the constraint leaves empty (it should not happen) falls back
        to the smaller blocks.
    net_weight : float
        ``inf``: the stratification is a hard constraint; finite: a penalty per violated
        interval shape, added to the energy (a child may break the stratification where all
        stratified choices would sit too close to ranked points).
    mean_weight : float
        Penalty keeping the usage-weighted mean position of each rank's children, within
        their parent tile, at the tile centre (a lean of one rank shifts every partial octave
        coherently).
    progress : bool
        Show a tqdm bar over the ranks.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim == 3:
        points = points[:, 0]
    children = np.asarray(children, dtype=np.int64)
    if not isinstance(ratio, (int, np.integer)) or ratio < 2 or ratio & (ratio - 1) or ratio > 16:
        raise ValueError(f"ratio must be a power of two in 2..16, got {ratio!r}")
    r2 = ratio * ratio
    M = len(points)
    if children.shape != (M, r2):
        raise ValueError(f"children must have shape {(M, r2)}, got {children.shape}")
    if order not in ORDERS:
        raise ValueError(f"order must be one of {ORDERS}, got {order!r}")
    if not sigma > 0:
        raise ValueError(f"sigma must be > 0, got {sigma!r}")
    if not net_weight > 0:
        raise ValueError(f"net_weight must be > 0 (inf: hard constraint), got {net_weight!r}")
    if not mean_weight >= 0:
        raise ValueError(f"mean_weight must be >= 0, got {mean_weight!r}")
    rng = np.random.default_rng(seed)
    slots, cell_id = level1_environment(points, children, ratio, periodic_ids)
    P = len(periodic_ids)
    K = P * P
    flat = slots.reshape(-1, 2) % P
    tree = cKDTree(flat, boxsize=P)
    # cells of every ID (CSR)
    by_id = np.argsort(cell_id, kind="stable")
    start = np.concatenate([[0], np.cumsum(np.bincount(cell_id, minlength=M))])
    cells = [by_id[start[t]:start[t + 1]] for t in range(M)]

    result = np.zeros((M, r2), dtype=np.int64)
    result[:, 0] = nominate(points, ratio)
    taken = np.zeros((M, r2), dtype=bool)
    taken[np.arange(M), result[:, 0]] = True
    ranked = np.zeros(K * r2, dtype=bool)
    ranked[np.arange(K) * r2 + result[cell_id, 0]] = True
    # child positions within the parent tile, and the cells of each ID (usage weights)
    c_all = np.arange(r2)
    inside = (np.stack([c_all % ratio, c_all // ratio], -1)[None] + points[children]) / ratio  # (M, r2, 2)
    mult = np.bincount(cell_id, minlength=M).astype(np.float64)
    n_sites = float(mult.sum())
    # elementary intervals of the child grid: cell[s] is (a, b) -> interval index of child c
    kbits = ratio.bit_length() - 1
    cx, cy = c_all % ratio, c_all // ratio
    shapes = {s: [(a, s - a) for a in range(max(0, s - kbits), min(kbits, s) + 1)]
              for s in range(1, 2 * kbits + 1)} if stratify else {}
    interval = {(a, b): (cx >> (kbits - a)) * (1 << b) + (cy >> (kbits - b))
                for s in shapes for a, b in shapes[s]}

    ranks = range(1, r2)
    if progress:
        from tqdm.auto import tqdm
        ranks = tqdm(ranks, desc=f"rank {ratio}x{ratio}", unit="rank")
    for j in ranks:
        s = sigma * _HEX / np.sqrt(j + 1)
        cut = 3.0 * s
        inv = 1.0 / (2.0 * s * s)
        # energy of every slot from all ranked slots (ranks < j)
        E = np.zeros(K * r2)
        src = np.nonzero(ranked)[0]
        for lo in range(0, len(src), 8192):
            part = src[lo:lo + 8192]
            _add_kernel(E, tree, flat, part, cut, inv, P)

        S = np.zeros(2)                          # summed offset of this rank's picks from 0.5

        def score(t):
            e = E[cells[t][:, None] * r2 + np.arange(r2)[None, :]].sum(0)
            if mean_weight:
                d = S[None, :] + mult[t] * (inside[t] - 0.5)
                e = e + mean_weight * ((d ** 2).sum(-1) - (S ** 2).sum()) / n_sites
            e[taken[t]] = np.inf
            if np.isfinite(net_weight) and shapes:
                viol = np.zeros(r2)
                for s2 in shapes:
                    prev = result[t, j - j % (1 << s2):j]
                    for ab in shapes[s2]:
                        viol += np.isin(interval[ab], interval[ab][prev])
                return e + net_weight * viol
            for s in sorted(shapes, reverse=True):    # largest blocks first; relax if empty
                allowed = np.ones(r2, dtype=bool)
                for s2 in shapes:
                    if s2 > s:
                        continue
                    b0 = j - j % (1 << s2)
                    prev = result[t, b0:j]
                    for ab in shapes[s2]:
                        allowed &= ~np.isin(interval[ab], interval[ab][prev])
                if np.isfinite(e[allowed]).any():
                    e = np.where(allowed, e, np.inf)
                    break
            return e

        def place(t, c):
            S[:] += mult[t] * (inside[t, c] - 0.5)
            result[t, j] = c
            taken[t, c] = True
            new = cells[t] * r2 + c
            ranked[new] = True
            _add_kernel(E, tree, flat, new, cut, inv, P)

        if order == "random":
            for t in rng.permutation(M):
                place(t, int(np.argmin(score(t))))
        else:
            tie = rng.permutation(M)
            heap = []
            for t in range(M):
                e = score(t)
                heap.append((float(e.min()), int(tie[t]), t))
            heapq.heapify(heap)
            done = np.zeros(M, dtype=bool)
            while heap:
                key, tb, t = heapq.heappop(heap)
                if done[t]:
                    continue
                e = score(t)
                best = float(e.min())
                if best > key + 1e-12:          # stale: the energies grew, push back
                    heapq.heappush(heap, (best, tb, t))
                    continue
                place(t, int(np.argmin(e)))
                done[t] = True
    return result.astype(np.uint8)


def _add_kernel(E, tree, flat, sources, cut, inv, P):
    """E[s] += exp(-|x_s - x_q|^2 inv) for every slot s within ``cut`` of every source q."""
    if len(sources) == 0:
        return
    lists = tree.query_ball_point(flat[sources], cut)
    lens = np.fromiter((len(x) for x in lists), dtype=np.int64, count=len(lists))
    if lens.sum() == 0:
        return
    tgt = np.fromiter((i for x in lists for i in x), dtype=np.int64, count=int(lens.sum()))
    q = np.repeat(sources, lens)
    d = flat[tgt] - flat[q]
    d -= P * np.round(d / P)
    np.add.at(E, tgt, np.exp(-(d * d).sum(-1) * inv))
