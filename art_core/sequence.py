"""Progressive ART sequences: sample ``i`` of a tile (paper Algorithm 2).

The sequence of a top-level tile visits its children in rank order, then hands
control to each child in the same order, recursively::

    while i > 0:
        c  = order[id][i mod r^2]       # child visited at this rank
        id = children[id][c]
        translate by (c mod r, c div r); scale by 1/r
        i  = i div r^2
    return points[id]

so the first ``r^(2m)`` samples put exactly one point in every level-``m``
sub-tile, and sample 0 is the tile's own point.  Offsets are accumulated as
integers and the point is formed once, ``x = (X + p) / r^L``: in the NumPy
reference in float64, in Dr.Jit as a 32-bit binary fraction (the offset's
digits, then the point's), so the result stays in its sub-tile even for
indices near ``2^32``.

An optional symmetry ``s`` in 0..7 (bit 0: mirror x, bit 1: mirror y,
bit 2: swap axes, applied in that order after the swap) randomizes a sequence
without breaking its stratification.

:func:`sample_np` is the NumPy reference; :func:`sample` is the Dr.Jit
version (any backend, vectorized, no Python branching on array values).  What the
sampler delivers from these sequences, and the ``scipy.stats.qmc``-style engine
:class:`~art_core.samples.ART`, are in :mod:`art_core.samples`.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from .device import DeviceTable, _check_uint, check_range, fixed_np, gather_pair, stratified_bits, to_unit
from .flips import net_flips
from .lattice import cell_ids_np
from .scramble import reverse_bits_np
from .table import Table, derived
from .validate import integer

__all__ = ["sample_np", "sample", "sample_fixed", "depth_for", "uniform_bits", "prefix_np", "stratify_projections",
           "sequence_projections", "window_sequences_np", "window_stride", "window_uniform_bits", "class_points_np",
           "strata_grid", "strata_moment_score", "window_strata_np", "device_prefix", "device_windows",
           "device_strata", "device_fixed", "apply_symmetry_np", "apply_symmetry_digits_np", "SOBOL2"]

from .device import ONE_MINUS as _ONE_MINUS  # largest float32 below 1


def _check_tile(table: Table, tile):
    tile = np.asarray(tile, dtype=np.int64)
    if tile.size and (tile.min() < 0 or tile.max() >= table.size):
        raise ValueError(f"tile must be in [0, {table.size}) for table {table.name!r}")
    return tile


def apply_symmetry_np(x, y, symmetry):
    """One of the 8 symmetries of the unit square (swap, then mirror x, mirror y), in float64
    (the Dr.Jit version mirrors float32 coordinates as ``(1 - 2^-24) - x``)."""
    s = np.asarray(symmetry, dtype=np.int64)
    x, y = np.where(s & 4, y, x), np.where(s & 4, x, y)
    x = np.where(s & 1, 1.0 - x, x)
    y = np.where(s & 2, 1.0 - y, y)
    return x, y


def apply_symmetry_digits_np(X, Y, symmetry):
    """:func:`apply_symmetry_np` on 32-bit digits (uint32 arrays): swap, then a mirror
    complements every digit -- exactly what the Dr.Jit retrieval does
    (:func:`~art_core.device.to_unit`)."""
    s = np.asarray(symmetry, dtype=np.int64)
    X, Y = np.where(s & 4, Y, X), np.where(s & 4, X, Y)
    return np.where(s & 1, ~X, X), np.where(s & 2, ~Y, Y)


def sample_np(table: Table, tile, index, symmetry=None, cls: int = 0, depth: bool = False):
    """NumPy reference of Algorithm 2: sample ``index`` of top-level tile ``tile``.

    Parameters
    ----------
    table : Table
    tile, index : int arrays (broadcast together)
        Top-level 2D tile ID and sequence number (``0 <= index < 2^32``).
    symmetry : int array in 0..7, optional
    cls : int
        Point class (0 for progressive tables).
    depth : bool
        Also return the subdivision level of each sample.

    Returns
    -------
    (N, 2) float64 array in [0, 1)^2 (tile coordinates), computed in double
    precision and clamped to the largest float32 below 1 like :func:`sample`.
    """
    tile, index = np.broadcast_arrays(_check_tile(table, tile), np.asarray(index, dtype=np.int64))
    if index.size and (index.min() < 0 or index.max() >= 2**32):
        raise ValueError("index must be in [0, 2^32)")
    r = table.ratio
    r2 = r * r
    k = r.bit_length() - 1
    tid, i = tile.ravel().copy(), index.ravel().copy()
    X = np.zeros_like(i)
    Y = np.zeros_like(i)
    level = np.zeros_like(i)
    while np.any(i > 0):
        act = i > 0
        c = table.order[tid, i & (r2 - 1)].astype(np.int64)
        tid = np.where(act, table.children[tid, c], tid)
        X = np.where(act, X * r + (c & (r - 1)), X)
        Y = np.where(act, Y * r + (c >> k), Y)
        level += act
        i >>= 2 * k
    scale = np.ldexp(1.0, -(k * level))
    p = table.points[tid, cls]
    x = (X + p[:, 0]) * scale
    y = (Y + p[:, 1]) * scale
    if symmetry is not None:
        sym = np.broadcast_to(np.asarray(symmetry, dtype=np.int64), tile.shape).ravel()
        x, y = apply_symmetry_np(x, y, sym)
    out = np.minimum(np.stack([x, y], -1), _ONE_MINUS).reshape(tile.shape + (2,))
    return (out, level.reshape(tile.shape)) if depth else out


# ---------------------------------------------------------------------------------
# Dr.Jit
# ---------------------------------------------------------------------------------

PROJECTIONS = ("nets", "rooks", "table")


def stratify_projections(F, nets: bool = False) -> np.ndarray:
    """N-rooks projections of point sets given as 32-bit digits (paper §4.4, enforced).

    ``F``: ``(..., N, 2)`` uint32 binary fractions, ``N = 2^m``.  Along each axis,
    independently, the leading ``m`` digits of a point become its rank among the
    ``N`` (so the points fall one into each of the ``N`` strata of width ``1/N``,
    in their order) and the next ``m`` the rank of its remaining digits (so the
    offsets inside the strata are a permutation of ``N`` sub-strata too); the
    digits below ``2m`` stay.  A set that already has its share of points in
    every stratum of width ``2^-c`` keeps its first ``c`` digits -- the ART
    sub-tiles, blue-noise arrangement and all -- and each point moves by less
    than one stratum of width ``2^-c`` (of ``1/N`` along an axis that is N-rooks
    already).  Other ``N``: returned unchanged.

    With ``nets`` the sets become (0, m, 2)-nets: y as above, and x's leading
    ``m`` digits those of a net with these y -- the bit-reversed leading digits of
    y, Owen-scrambled (which keeps the net) with the flip of every node chosen,
    from the top, to agree with most of the x digits the points had -- before the
    offsets are ranked as above.

    >>> F = fixed_np(np.array([[[0.1, 0.7], [0.2, 0.9], [0.6, 0.2], [0.95, 0.4]]]))
    >>> (stratify_projections(F) >> 30).tolist()        # the 1/4 strata: one point each
    [[[0, 2], [1, 3], [2, 0], [3, 1]]]
    """
    F = np.asarray(F, dtype=np.uint32)
    N = F.shape[-2]
    m = N.bit_length() - 1
    if N < 2 or N != 1 << m or m > 16:
        return F
    out = np.empty_like(F)
    for a in (0, 1):
        X = F[..., a].astype(np.uint64)
        out[..., a] = ((_rank(X) << np.uint64(32 - m)) | _ranked_offsets(X, m)).astype(np.uint32)
    if nets:  # x's leading digits from the net; its offsets, already ranked, stay
        X, Y = out[..., 0].astype(np.uint64), out[..., 1].astype(np.uint64)
        lead = _closest_owen(reverse_bits_np(Y >> np.uint64(32 - m), m), X >> np.uint64(32 - m), m)
        out[..., 0] = ((lead << np.uint64(32 - m)) | (X & np.uint64((1 << (32 - m)) - 1))).astype(np.uint32)
    return out


def _rank(v):
    """Position of every entry in its set's (last axis) stable sort order, uint64."""
    order = np.argsort(v, axis=-1, kind="stable")
    r = np.empty(v.shape, dtype=np.uint64)
    np.put_along_axis(r, order, np.broadcast_to(np.arange(v.shape[-1], dtype=np.uint64), v.shape), axis=-1)
    return r


def _ranked_offsets(X, m):
    """The digits below the ``m`` leading ones of 32-bit ``X`` (uint64), the next ``m`` of them
    replaced by their rank in the set: the offsets inside the strata become a permutation."""
    lo = X & np.uint64((1 << (32 - m)) - 1)
    return (_rank(lo) << np.uint64(32 - 2 * m)) | (lo & np.uint64((1 << (32 - 2 * m)) - 1))


def _closest_owen(base, want, m, latin=None):
    """An Owen scramble of the ``m``-digit values ``base`` (uint64, sets along the last
    axis) with the flip of every node chosen, top down, to agree with most of the
    digits of ``want`` there: nested flips keep every net and stratum of ``base``.

    ``latin = (h, L)``, ``L <= h``: the ``L`` digits below the leading ``h`` are flipped
    by a map ``f`` of the ``h``-digit prefix that takes every ``L``-digit value once in
    each run of ``2^L`` prefixes (the closest such map, :func:`_latin_flips`).  Where
    those digits of ``base`` are constant over a block whose leading ``h`` digits are a
    permutation (a chunk of a (0, 2)-sequence), the block's offsets inside its ``2^-h``
    strata become stratified, as the ranked offsets of a tile's own set are."""
    shape = base.shape
    b, w = base.astype(np.int64).ravel(), want.astype(np.int64).ravel()
    node = np.repeat(np.arange(b.size // shape[-1], dtype=np.int64), shape[-1])  # the set, then the new digits
    new = np.zeros_like(b)
    h, L = latin if latin else (m, 0)
    d = 0
    while d < m:
        if d == h and L:
            sh = m - h - L
            f = _latin_flips(node, (b >> sh) & ((1 << L) - 1), (w >> sh) & ((1 << L) - 1),
                             b.size // shape[-1], h, L)
            bits = ((b >> sh) & ((1 << L) - 1)) ^ f
            new |= bits << sh
            node = (node << L) | bits
            d += L
            continue
        sh, nodes = m - 1 - d, (b.size // shape[-1]) << d
        cand = (b >> sh) & 1
        agree = np.bincount(node[cand == ((w >> sh) & 1)], minlength=nodes)
        flip = (2 * agree < np.bincount(node, minlength=nodes)).astype(np.int64)
        bit = cand ^ flip[node]
        new |= bit << sh
        node = 2 * node + bit
        d += 1
    return new.reshape(shape).astype(np.uint64)


def _latin_flips(node, b, w, sets, h, L):
    """Per point, the ``L``-digit flip ``f(prefix)`` of :func:`_closest_owen`'s ``latin``:
    in every set, each run of ``2^L`` prefixes (``node``) sharing their leading ``h - L``
    digits takes every flip once -- the assignment that puts the points' digits ``b ^ f``
    closest to ``w`` in total."""
    V = 1 << L
    cost = np.stack([np.bincount(node, weights=np.abs((b ^ v) - w), minlength=sets << h)
                     for v in range(V)], -1).reshape(-1, V, V)                  # run, prefix, flip
    if V <= 4:  # every permutation at once
        perms = np.array(list(itertools.permutations(range(V))))
        f = perms[np.argmin(cost[:, np.arange(V), perms].sum(-1), axis=1)]
    else:
        from scipy.optimize import linear_sum_assignment
        f = np.stack([linear_sum_assignment(c)[1] for c in cost])
    return f.reshape(-1)[node]


def _sobol2_columns():
    v, out = 1 << 31, []
    for _ in range(32):
        out.append(v)
        v ^= v >> 1
    return tuple(out)


#: Generator columns of the second Sobol dimension (32-bit; the first is the bit reversal).
SOBOL2 = _sobol2_columns()


def sobol_np(n, dim: int, bits: int = 32):
    """The leading ``bits`` digits of point ``n < 2^bits`` of Sobol dimension ``dim``
    (0: ``reverse(n)``, 1: ``C n``), as uint64 integers below ``2^bits``."""
    n = np.asarray(n, dtype=np.uint64)
    if dim == 0:
        return reverse_bits_np(n, bits)
    y = np.zeros_like(n)
    for b in range(bits):
        y ^= np.where((n >> np.uint64(b)) & np.uint64(1), np.uint64(SOBOL2[b] >> (32 - bits)), np.uint64(0))
    return y


def sequence_projections(F, blocks: int) -> np.ndarray:
    """Point sets made the first ``M = 2^m`` points of a scrambled (0, 2)-sequence.

    ``F``: ``(..., M, 2)`` uint32 binary fractions, ``M = 2^m``, in ``blocks = 2^c``
    consecutive blocks of ``M / blocks`` points.  Returned: the same points with
    their leading ``m`` digits those of an Owen-scrambled pair of the first two
    Sobol dimensions -- point ``n`` at ``(reverse(n), C n)`` --, where the points
    of block ``j`` take the indices ``n`` of block ``j`` (so every block is a (0,
    m-c, 2)-net and all ``M`` a (0, m, 2)-net), ordered within the block by their
    x, and every flip of the two scrambles chosen, top down, to keep most of the
    points' own digits -- except the ``min(c, m - c)`` digits below a block's strata,
    whose flips are chosen so that every block's offsets inside its strata are
    stratified too (each run of ``2^L`` strata takes every ``L``-digit offset once, as
    the ranked offsets of a tile's own set do; in the Sobol pair those digits are the
    block's index alone, the same for all its points); then the next ``m`` digits of
    each axis from the rank of the rest, as in :func:`stratify_projections`.  A window
    of the light group's cells (one block per pixel sample) becomes what a
    (0, 2)-sequence gives p x k samples, its points moved as little as these choices
    allow.

    >>> F = fixed_np(np.random.default_rng(0).random((16, 2)))
    >>> G = sequence_projections(F, 4) >> 30            # 4 blocks of 4: each fills the 2 x 2 cells
    >>> [len({(int(a), int(b)) for a, b in G[4 * j:4 * j + 4]}) for j in range(4)]
    [4, 4, 4, 4]
    """
    F = np.asarray(F, dtype=np.uint32)
    M = F.shape[-2]
    m, c = M.bit_length() - 1, int(blocks).bit_length() - 1
    if M != 1 << m or m > 16 or blocks != 1 << c or c > m:
        raise ValueError(f"sequence_projections needs 2^m <= 2^16 points in 2^c <= 2^m blocks, "
                         f"got {M} points, {blocks} blocks")
    S = M >> c
    X, Y = F[..., 0].astype(np.uint64), F[..., 1].astype(np.uint64)
    j = np.arange(M, dtype=np.uint64) // np.uint64(S)                 # block of each point
    q = _rank(X.reshape(X.shape[:-1] + (1 << c, S))).reshape(X.shape)  # x order within its block
    n = reverse_bits_np(q, m - c) | (j << np.uint64(m - c))           # x = reverse(n): its strata in that order
    hi = np.uint64(32 - m)
    latin = (m - c, min(c, m - c))                                     # each block's offsets stratified
    xt, yt = (_closest_owen(sobol_np(n, a, m), V >> hi, m, latin) for a, V in ((0, X), (1, Y)))
    return np.stack([(xt << hi) | _ranked_offsets(X, m), (yt << hi) | _ranked_offsets(Y, m)], -1).astype(np.uint32)



#: Most entries (points) :func:`window_stride` lets the window sequences hold -- their
#: one-time NumPy precompute stays within ~40 ms -- and the fewest windows it accepts.
WINDOW_ENTRIES, MIN_WINDOWS = 1 << 16, 256


def window_stride(table: Table, p: int, i: int):
    """The stride of the window origins :func:`window_sequences_np` precomputes for ``p``
    samples and ``i x i`` windows: the least ``s`` with at most :data:`WINDOW_ENTRIES`
    points in all, or None when that leaves fewer than :data:`MIN_WINDOWS` windows
    (or ``p``, ``i`` are not powers of two, or ``i < 2``)."""
    if p < 1 or p & (p - 1) or i < 2 or i & (i - 1):
        return None
    if p * i * i * MIN_WINDOWS > WINDOW_ENTRIES:  # not even the coarsest stride fits
        return None
    P, s = table.period, 1
    while (-(-P // s)) ** 2 * p * i * i > WINDOW_ENTRIES:
        s += 1
    return s if (-(-P // s)) ** 2 >= MIN_WINDOWS else None


def window_sequences_np(table: Table, p: int, i: int, stride: int = 1, classes: bool = False) -> np.ndarray:
    """The light group's sets of windows of the periodic environment, as one scrambled
    (0, 2)-sequence each: ``(Q, Q, p, i*i, 2)`` uint32, ``Q = ceil(P / stride)``
    (read-only, cached).

    Entry ``[v, u, j, q]`` is sample ``j`` in cell ``q = wy * i + wx`` of the ``i x i``
    window at origin ``(stride * u, stride * v)``, in the window's unit square (the
    cell's digits lead): the first ``p`` samples of the cells' tiles through
    :func:`sequence_projections`, one block per sample index ``j``, each block's
    points then listed by the cell they fall in.  So the ``i^2`` points of every pixel sample form
    a (0, 2 log2 i, 2)-net, all ``p i^2`` a (0, log2(p i^2), 2)-net, and each cell
    holds one point of every pixel sample.  ``p`` and ``i`` powers of two.

    With ``classes`` (a multi-class table, ``p`` its class count): block ``j`` holds
    class ``j``'s points of the cells' tiles instead of their sample ``j`` -- the
    multi-class light group of §5.1 (Fig. 5e) made a (0, 2)-sequence the same way.
    """
    p, i, stride = integer("p", p, 1), integer("i", i, 1), integer("stride", stride, 1)
    if p & (p - 1) or i & (i - 1):
        raise ValueError(f"window_sequences_np needs powers of two, got p={p}, i={i}")
    if classes and p != table.classes:
        raise ValueError(f"window_sequences_np: classes=True takes p = the table's {table.classes} classes, got {p}")
    cache = derived(table, "window sequences")
    if (p, i, stride, bool(classes)) not in cache:
        b, k, Q = i.bit_length() - 1, i * i, -(-table.period // stride)
        wy, wx = np.divmod(np.arange(k), i)
        oy, ox = (stride * v for v in np.divmod(np.arange(Q * Q), Q))
        tile = cell_ids_np(table, ox[:, None] + wx, oy[:, None] + wy, periodic=True)     # (Q*Q, k)
        pts = (class_points_np(table) if classes else prefix_np(table, p)).astype(np.uint64)
        pts = pts[tile].transpose(0, 2, 1, 3)                                              # (Q*Q, p, k, 2)
        lead = lambda w: (w.astype(np.uint64) << np.uint64(32 - b)) if b else np.uint64(0)  # noqa: E731
        F = np.stack([lead(wx) | (pts[..., 0] >> np.uint64(b)),
                      lead(wy) | (pts[..., 1] >> np.uint64(b))], -1).astype(np.uint32)
        F = sequence_projections(F.reshape(Q * Q, p * k, 2), p).reshape(Q * Q, p, k, 2)
        if b:  # points may change cells: entry q of every block is its point in cell q again
            cell = (F[..., 1] >> np.uint32(32 - b)).astype(np.int64) * i + (F[..., 0] >> np.uint32(32 - b))
            F = np.take_along_axis(F, np.argsort(cell, axis=-1)[..., None], axis=2)
        F = np.ascontiguousarray(F.reshape(Q, Q, p, k, 2))
        F.flags.writeable = False
        cache[(p, i, stride, bool(classes))] = F
    return cache[(p, i, stride, bool(classes))]


def strata_grid(n: int):
    """``(s, t)`` with ``s t = n`` and ``s`` the largest divisor of ``n`` at most sqrt(n): the
    ``s x t`` cells (``s`` columns, ``t`` rows) of a pixel's ``n`` samples where ``n`` is not a
    power of two (:func:`window_strata_np`).

    >>> [strata_grid(n) for n in (3, 9, 12, 100)]
    [(1, 3), (3, 3), (3, 4), (10, 10)]
    """
    n = integer("n", n, 1)
    s = next(d for d in range(math.isqrt(n), 0, -1) if n % d == 0)
    return s, n // s




def strata_moment_score(rho, n: int) -> np.ndarray:
    """How much sub-strata permutations ``rho`` (``(..., n)``) add to a correlated
    multi-jittered set's bilinear moment ``mean (x - 1/2)(y - 1/2)``: the mean over the
    sampler's rotations ``tau`` of the squared covariance of a row's index with its
    sub-stratum ``(rho + tau) mod n``, relative to the index's variance squared (a random
    permutation scores ``1 / (n - 1)``).  In a set of ``s x t`` cells, row ``cy``'s points
    all sit at x-sub-stratum ``rho_x[cy]``: the covariance of the two lines up x with y.

    >>> float(strata_moment_score(np.arange(5), 5)) > float(strata_moment_score(np.array([0, 3, 1, 4, 2]), 5))
    True
    """
    a = np.arange(n) - (n - 1) / 2
    var = max(float((a * a).mean()), 1e-12)
    rho = np.asarray(rho, dtype=np.int64)
    return np.mean([((a * ((rho + tau) % n - (n - 1) / 2)).mean(-1) / var) ** 2 for tau in range(n)], 0)


def window_strata_np(table: Table, s: int, t: int, stride: int = 1) -> np.ndarray:
    """The sub-strata permutations of correlated multi-jittered sets (Kensler 2013) read off
    the ART lattice: ``(W, t + s)`` uint32, one row per kept window of ``s x t`` tiles of
    the periodic environment (origins ``stride`` apart), read-only, cached.

    Entries ``0 .. t-1`` are ``rho_x``: the rank of each row of tiles by the mean x of its
    tiles' points (a permutation of ``0 .. t-1``); entries ``t .. t+s-1`` are ``rho_y``: each
    column's rank by its mean y.  Cell ``(cx, cy)`` of the set takes x-sub-stratum
    ``rho_x[cy]`` of its column and y-sub-stratum ``rho_y[cx]`` of its row, so that the ``s t``
    points are jittered in ``s x t`` cells and N-rooks along both axes, each row's points
    shifted along x as the window's row of tiles is, each column's along y.  Kept: the
    windows whose :func:`strata_moment_score` (x and y summed) is at most the
    :data:`MIN_WINDOWS`-th lowest, so that the permutations add little to the set's
    bilinear moment (a smooth integrand's cross term; every window where the scores tie).
    """
    s, t, stride = integer("s", s, 1), integer("t", t, 1), integer("stride", stride, 1)
    cache = derived(table, "window strata")
    if (s, t, stride) not in cache:
        Q = -(-table.period // stride)
        oy, ox = (stride * v for v in np.divmod(np.arange(Q * Q), Q))
        wy, wx = np.divmod(np.arange(s * t), s)
        u = table.points[cell_ids_np(table, ox[:, None] + wx, oy[:, None] + wy, periodic=True), 0]  # (W, t*s, 2)
        u = u.reshape(Q * Q, t, s, 2)
        rank = lambda v: np.argsort(np.argsort(v, axis=-1, kind="stable"), axis=-1, kind="stable")  # noqa: E731
        F = np.concatenate([rank(u[..., 0].mean(2)), rank(u[..., 1].mean(1))], -1).astype(np.uint32)
        score = strata_moment_score(F[:, :t], t) + strata_moment_score(F[:, t:], s)
        F = np.ascontiguousarray(F[score <= np.sort(score)[min(MIN_WINDOWS, len(score)) - 1]])
        F.flags.writeable = False
        cache[(s, t, stride)] = F
    return cache[(s, t, stride)]


def strata_stride(table: Table, s: int, t: int):
    """The stride of the window origins :func:`window_strata_np` precomputes for ``s x t``
    cells: the least with at most :data:`WINDOW_ENTRIES` * 32 entries, or None when that leaves
    fewer than :data:`MIN_WINDOWS` windows."""
    P, k = table.period, 1
    while (-(-P // k)) ** 2 * (s + t) > 32 * WINDOW_ENTRIES:
        k += 1
    return k if (-(-P // k)) ** 2 >= MIN_WINDOWS else None




def prefix_np(table: Table, count: int, projections: str = "table", spaced: bool = True) -> np.ndarray:
    """The first ``count`` samples of every tile as 32-bit digits, ``(size, count, 2)``
    uint32 (:func:`~art_core.device.fixed_np` of :func:`sample_np`); with
    ``projections="rooks"`` or ``"nets"`` each tile's set through
    :func:`stratify_projections`, and with ``"nets"`` and ``spaced`` through the table's
    spaced flips where it has them for ``count`` (:func:`art_core.flips.net_flips`).
    Read-only, cached per table."""
    if projections not in PROJECTIONS:
        raise ValueError(f"projections must be one of {PROJECTIONS}, got {projections!r}")
    cache = derived(table, "prefixes")  # the sampler's device prefix and uniform_bits share it
    key = (count, projections, bool(spaced) and projections == "nets")
    if key not in cache:
        t, i = np.divmod(np.arange(table.size * count), count)
        F = fixed_np(sample_np(table, t, i)).reshape(table.size, count, 2)
        F = stratify_projections(F, nets=projections == "nets") if projections != "table" else F
        if key[2]:
            nf, m = net_flips(table), count.bit_length() - 1
            if nf is not None and count == 1 << m and m in nf.flips:
                F = nf.apply(F, m)
        F.flags.writeable = False
        cache[key] = F
    return cache[key]


def class_points_np(table: Table, projections: str = "table") -> np.ndarray:
    """Every tile's level-0 points of all classes as 32-bit digits, ``(size, classes, 2)``
    uint32; with ``projections="rooks"`` or ``"nets"`` each tile's class points through
    :func:`stratify_projections` (classes a power of two)."""
    if projections not in PROJECTIONS:
        raise ValueError(f"projections must be one of {PROJECTIONS}, got {projections!r}")
    F = fixed_np(table.points)
    return stratify_projections(F, nets=projections == "nets") if projections != "table" else F


#: Largest enumeration (tiles x indices) :func:`uniform_bits` performs; above, the guarantee.
UNIFORM_BITS_LIMIT = 1 << 20


def uniform_bits(table: Table, index_range: int, environment: bool = False, per_class: bool = False,
                 projections: str = "table", count=None) -> int:
    """Binary digits per axis in which one randomized sample is already uniform.

    The samplers draw a top-level tile -- uniformly among the table's IDs, or with
    ``environment`` as the cells of the periodic environment hold them (a window's
    tile) --, one of the 8 symmetries and an index uniform over ``0 ..
    index_range-1``.  Returned is the largest ``b`` for which every ``2^-b x 2^-b``
    cell receives the same number of these (tile, symmetry, index) draws, counted
    exactly on the 32-bit digits, so that a digital shift of the digits below ``b``
    (:func:`~art_core.device.digit_shift_np`) makes the sample uniform.  At least
    :func:`~art_core.device.stratified_bits`, which Algorithm 2 guarantees; the
    rook tables, and every table with ``projections="nets"``, reach
    ``floor(log4 N)`` (a square grid of strata).  With ``per_class`` the sample is a level-0
    point of one class (multi-class tables: pixel sample *j* takes class *j*), and
    the index is not drawn: the least ``b`` over the classes.  ``projections`` and
    ``count`` (default ``index_range``) name the prefix the index reads
    (:func:`prefix_np`).  Enumerations
    larger than :data:`UNIFORM_BITS_LIMIT` return the guarantee (for a whole net
    prefix ``2^m``, ``floor(m/2)``).  Cached per table.

    >>> from art_core import load_table
    >>> uniform_bits(load_table("art64_4x4_rooks"), 64)   # counted: 3 (the guarantee is 2: 16 divides 64)
    3
    """
    index_range = integer("index_range", index_range, 0)
    count = index_range if count is None else integer("count", count, index_range)
    key = (index_range, bool(environment), bool(per_class), projections, count)
    cache = derived(table, "uniform levels")
    if key not in cache:
        if per_class:
            cache[key] = min(_enumerate_uniform_bits(table, 0, environment, c, projections)
                         for c in range(table.classes))
        else:
            cache[key] = _enumerate_uniform_bits(table, index_range, environment, None, projections, count)
    return cache[key]


def window_uniform_bits(table: Table, p: int, i: int, index_range: int, stride: int = 1,
                        classes: bool = False) -> int:
    """:func:`uniform_bits` of the light group's sample read from
    :func:`window_sequences_np` (``stride``, ``classes``): over a uniform window, cell,
    symmetry and index ``0 .. index_range-1``, the largest ``b`` at which every
    ``2^-b x 2^-b`` cell of the window's unit square receives the same number of draws
    (counted on the 32-bit digits; at least the cell's ``log2 i`` digits).
    ``index_range`` 0: the index is not drawn (pixel sample j reads block j), and
    the least ``b`` over the blocks is returned.  Cached per table."""
    key = ("window", p, i, index_range, stride, bool(classes))
    cache = derived(table, "uniform levels")
    if key not in cache:
        W = window_sequences_np(table, p, i, stride, classes)
        if index_range:
            cache[key] = _uniform_level(W[:, :, :index_range].reshape(-1, 2), 0)
        else:
            cache[key] = min(_uniform_level(W[:, :, j].reshape(-1, 2), 0) for j in range(p))
    return cache[key]


def _enumerate_uniform_bits(table, index_range, environment, cls=None, projections="table", count=None):
    bits = stratified_bits(index_range, table.ratio) if cls is None else 0
    if index_range == 0 and cls is None:
        return bits
    if environment:
        Y, X = np.mgrid[0:table.period, 0:table.period]
        tiles = cell_ids_np(table, X.ravel(), Y.ravel(), periodic=True)
    else:
        tiles = np.arange(table.size)
    if max(len(tiles), table.size) * max(index_range, count or 0, 1) > UNIFORM_BITS_LIMIT:
        return max(bits, _net_bits(index_range, count, projections)) if cls is None else bits
    if cls is None:
        F = prefix_np(table, count or index_range, projections)[tiles, :index_range].reshape(-1, 2)
    else:
        F = class_points_np(table, projections)[tiles, cls]
    return _uniform_level(F, bits)


def _net_bits(index_range, count, projections) -> int:
    """The level a (0, m, 2)-net guarantees when the index runs over the whole net
    prefix ``2^m`` (``projections='nets'``): one point of every tile's set in every
    ``2^-floor(m/2) x 2^-floor(m/2)`` square, under every symmetry.  0 otherwise."""
    count = count or index_range
    m = count.bit_length() - 1
    return m // 2 if projections == "nets" and index_range == count == 1 << m and m <= 16 else 0


def _uniform_level(F, bits):
    """The largest ``b >= bits`` (at most 16) at which the points ``F`` ((n, 2) uint32) under
    all 8 symmetries put the same count into every ``2^-b x 2^-b`` cell."""
    images = [apply_symmetry_digits_np(F[:, 0], F[:, 1], sym) for sym in range(8)]
    for b in range(bits + 1, 17):
        counts = sum(np.bincount((X >> np.uint32(32 - b)).astype(np.int64) << b | (Y >> np.uint32(32 - b)),
                                 minlength=1 << (2 * b)) for X, Y in images)
        if counts.min() != counts.max():
            break
        bits = b
    return bits


def depth_for(table: Table, count: int) -> int:
    """Levels of Algorithm 2 needed for the indices ``0 .. count-1``."""
    r2, d = table.ratio ** 2, 0
    while r2 ** d < count:
        d += 1
    return d


def device_prefix(dev: DeviceTable, count: int, digits: int = 32, projections: str = "table"):
    """The first ``count`` samples of every tile of the device table ``dev``
    (:func:`prefix_np`, with its ``projections``) as 32-bit fractions, x and y side by
    side at ``2 * (tile * count + i)`` -- one packet gather per sample -- or None above
    :attr:`~art_core.device.DeviceTable.PREFIX_LIMIT`.  With ``digits=16`` the leading 16
    digits of x and y share one UInt32 (x low, y high): half the memory, for callers that
    replace the digits below the 16th (a digital shift)."""
    if not dev.fits(dev.size, count, digits) or dev.classes > 1:
        return None
    if digits not in (16, 32):
        raise ValueError(f"digits must be 16 or 32, got {digits}")

    def make(table):
        f = prefix_np(table, count, projections).reshape(-1, 2)
        return (f[:, 0] >> 16) | (f[:, 1] & np.uint32(0xFFFF0000)) if digits == 16 else f
    return dev.derived(("prefix", count, digits, projections), make)


def device_windows(dev: DeviceTable, p: int, i: int, stride: int, classes: bool = False):
    """:func:`window_sequences_np` of ``p`` samples (or classes) and ``i x i`` windows on the
    device table ``dev``, as 32-bit fractions, x and y side by side (one packet gather per sample)."""
    return dev.derived(("windows", p, i, stride, bool(classes)),
                       lambda table: window_sequences_np(table, p, i, stride, classes))


def device_strata(dev: DeviceTable, s: int, t: int, stride: int):
    """:func:`window_strata_np` of ``s x t`` cells on the device table ``dev``, one row of
    ``t + s`` permutation entries per window."""
    return dev.derived(("strata", s, t, stride), lambda table: window_strata_np(table, s, t, stride))


def device_fixed(dev: DeviceTable, tid, cls=0, projections: str = "table"):
    """:meth:`~art_core.device.DeviceTable.fixed` of the device table ``dev``; with
    ``projections`` other than ``"table"`` each tile's class points projected
    (:func:`class_points_np`)."""
    if projections == "table":
        return dev.fixed(tid, cls)
    j = tid * dev.classes + cls if dev.classes > 1 else tid
    return gather_pair(dev.derived(("classes", projections), lambda table: class_points_np(table, projections)), j)


def sample(table: Table, tile, index, symmetry=None, cls: int = 0, depth=None, check: bool = True, shift=None):
    """Dr.Jit Algorithm 2: sample ``index`` of tile ``tile`` (UInt32 arrays).

    Works in every Dr.Jit backend (``drjit.llvm``, ``drjit.cuda``, their ``ad``
    variants, as used by Mitsuba's ``llvm_*``/``cuda_*`` variants); the array
    types are taken from ``tile``.  The recursion is a symbolic
    ``dr.while_loop``: one kernel, each lane stops at its own depth.

    With ``depth`` (a Python int, e.g. :func:`depth_for` of the sample count)
    the caller promises ``index < r^(2*depth)`` and the levels are unrolled:
    every lane descends ``depth`` levels, the extra ones through nominated
    children (rank 0), which leaves the point unchanged by self-similarity
    (§4.2) -- faster for the short sequences of a renderer.

    The point is formed as a 32-bit binary fraction (:func:`sample_fixed`);
    ``shift = (kx, ky)`` XORs UInt32 keys into its digits (a digital shift,
    :func:`~art_core.device.digit_shift_np`) after the symmetry, before the one
    conversion to float32 (:func:`~art_core.device.to_unit`).

    With ``check`` (default) a tile past the table, a symmetry past 7 or a class
    past the table's classes raises ``ValueError`` (one reduction over the
    inputs); the renderer, whose indices are in range by construction, passes
    ``check=False``.

    Returns an ``Array2f`` of the same backend, in [0, 1)^2.

    >>> from drjit.llvm import UInt32
    >>> from art_core import random_table
    >>> t = random_table(5, 2, seed=1)
    >>> p = sample(t, UInt32(0, 5), UInt32(0, 3))
    >>> bool(abs(p.x[1] - sample_np(t, 5, 3)[0]) < 1e-6)
    True
    """
    UInt = _check_uint(tile, "tile")
    if check and symmetry is not None:
        check_range(UInt(symmetry), 8, "symmetry")
    X, Y = sample_fixed(table, tile, index, cls, depth, check)
    kx, ky = (None, None) if shift is None else shift
    return to_unit(X, Y, None if symmetry is None else UInt(symmetry), kx, ky)


def sample_fixed(table: Table, tile, index, cls: int = 0, depth=None, check: bool = True, digits: int = 32,
                 count=None, projections: str = "table"):
    """:func:`sample` before the symmetry: ``(X, Y)``, UInt32 binary fractions of the point.

    The level-``L`` offsets are the leading ``L log2(r)`` digits and the table
    point's digits follow (self-similar points are digit strings, §4.2): exact,
    and inside its sub-tile for every index below ``2^32``.  ``digits=16`` lets
    the precomputed prefix deliver only the leading 16 digits (the rest zero), for
    callers whose digital shift replaces them.  ``count`` (with ``depth``): the
    caller promises ``index < count`` (default ``r^(2*depth)``), and the prefix
    holds that many samples per tile; ``projections`` other than ``"table"`` read
    the projected prefix (:func:`stratify_projections`), which needs that prefix (raises
    ``ValueError`` past :attr:`~art_core.device.DeviceTable.PREFIX_LIMIT`).
    """
    import drjit as dr
    UInt = _check_uint(tile, "tile")
    if not 0 <= int(cls) < table.classes:
        raise ValueError(f"cls must be in [0, {table.classes}) for table {table.name!r}, got {cls}")
    if check:
        check_range(UInt(tile), table.size, f"tile (table {table.name!r})")
    dev = DeviceTable.get(table, UInt)
    r, k = dev.r, dev.k
    r2m = UInt(r * r - 1)
    index = UInt(index)

    if depth is not None:
        count = r ** (2 * int(depth)) if count is None else int(count)
        if not 0 < count <= r ** (2 * int(depth)):
            raise ValueError(f"count must be in [1, r^(2*depth)] = [1, {r ** (2 * int(depth))}], got {count}")
    pre = device_prefix(dev, count, digits, projections) if depth is not None and cls == 0 else None
    if pre is None and projections != "table":
        raise ValueError(f"projections={projections!r} needs a precomputed prefix (depth given, class 0, at most "
                         f"{DeviceTable.PREFIX_LIMIT * (32 // digits)} samples in all); got count={count}")
    if pre is not None:
        # Short sequences (a renderer's pixel samples): one lookup in the precomputed
        # first `count` samples of every tile instead of the descent.
        j = UInt(tile) * count + index
        if digits == 16:
            v = dr.gather(UInt, pre, j)
            return v << 16, v & 0xFFFF0000
        return gather_pair(pre, j)

    def body(i, tid, X, Y, bits):
        s = dr.gather(UInt, dev.step, tid * (r * r) + (i & r2m))
        c = s & 0xFF
        return (i >> (2 * k), s >> 8, X * r + (c & (r - 1)), Y * r + (c >> k), bits + k)

    zero = dr.zeros(UInt, dr.width(index))
    state = (index, UInt(tile), zero, UInt(zero), UInt(zero))
    if depth is None:
        def cond(i, tid, X, Y, bits):
            return i > 0

        i, tid, X, Y, bits = dr.while_loop(
            state=state, cond=cond, body=body, labels=("i", "tid", "X", "Y", "bits"), label="art_sample")
    else:
        for _ in range(int(depth)):
            state = body(*state)
        i, tid, X, Y, bits = state
    px, py = dev.fixed(tid, cls)
    # x = (X + p) / r^L as a binary fraction: X's L*log2(r) digits, then p's (bits <= 16).
    lead = lambda D: dr.select(bits == 0, UInt(0), (D << (31 - bits)) << 1)  # noqa: E731 (no shift by 32)
    return lead(X) | (px >> bits), lead(Y) | (py >> bits)
