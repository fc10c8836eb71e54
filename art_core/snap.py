"""Snapping to self-similar positions (paper §4.2).

Each tile ID ``t`` nominates the child sub-square ``h(t)`` that holds its
optimized point.  Requiring the parent's point to coincide with the point of
its nominated child, recursively, has the closed-form solution (Eq. 7) that for
orthogonal tiles reduces to concatenating base-``r`` digits along the chain of
nominated children::

    x(t) = sum_i r^-(i+1) * cx(h^i(t)),   y(t) likewise with cy,

where ``cx, cy`` are the column and row of the nominated child inside its
parent.  The optimized coordinates only choose the digits; the distance the
point moves is a bounded jitter of about one child tile.
"""

from __future__ import annotations

import numpy as np

__all__ = ["nominate", "snap", "self_similar_points"]


def nominate(points: np.ndarray, ratio: int) -> np.ndarray:
    """Index ``c = cy*r + cx`` of the child sub-square holding each point."""
    cell = np.clip(np.floor(np.asarray(points) * ratio).astype(np.int64), 0, ratio - 1)
    return cell[..., 1] * ratio + cell[..., 0]


def snap(points: np.ndarray, children: np.ndarray, ratio: int):
    """Snap one point per tile ID to its exact self-similar position.

    Parameters
    ----------
    points : (M, 2) array
        Optimized point of each 2D ID, in tile coordinates [0, 1)^2.
    children : (M, r*r) int array
        2D child IDs (``ThueMorseIDs.children_2d``).
    ratio : int
        Subdivision ratio ``r`` per axis.

    Returns
    -------
    snapped : (M, 2) float64
        Self-similar positions: ``snapped[t] == (c + snapped[h(t)]) / r``
        with ``c`` the nominated child's (column, row).
    nominated : (M,) int64
        The nominated child index of each ID (``order[0]`` of the table).
    jitter : (M,) float64
        Distance moved, in tile units.
    """
    points = np.asarray(points, dtype=np.float64)
    nominated = nominate(points, ratio)
    snapped = self_similar_points(nominated, children, ratio)
    jitter = np.linalg.norm(snapped - points, axis=-1)
    return snapped, nominated, jitter


def self_similar_points(nominated, children, ratio: int) -> np.ndarray:
    """The exact self-similar positions of given nominations (Eq. 7 as digit concatenation).

    Summed over D digits, ``r^-D <= 2^-40``, then the centre of the level-D cell:
    self-similar to 1e-12, and strictly inside the tile even where every
    nominated digit is ``r-1`` (the infinite sum would be exactly 1).
    """
    nominated = np.asarray(nominated, dtype=np.int64)
    M = len(nominated)
    h = children[np.arange(M), nominated]
    digits = np.stack([nominated % ratio, nominated // ratio], axis=-1).astype(np.float64)
    D = int(np.ceil(40 / np.log2(ratio)))
    out = np.zeros((M, 2))
    cur = np.arange(M)
    scale = 1.0 / ratio
    for _ in range(D):
        out += scale * digits[cur]
        cur = h[cur]
        scale /= ratio
    return out + 0.5 * ratio * scale


def rook_nominations(nominated, points, ids, ratio: int) -> np.ndarray:
    """Nominations closest to ``nominated`` whose tables are N-rooks at ``N = r^2``.

    The low-discrepancy property the paper's §4.4 leaves open, at the first full
    level: the ``r`` children in one column of any tile share their column ID and
    have the ``r`` children of one row ID as row IDs (a *sibling group*; every
    Thue-Morse ID is the child of one position of one group).  Their points'
    first x-digits are their nominated children's columns, so the ``r^2`` children
    of every tile fill the ``r^2`` vertical strata exactly when, for every column
    ID and sibling group, the group's ``r`` IDs nominate ``r`` distinct columns;
    rows likewise.  Each (column ID, group) is one independent assignment: of the
    ``r!`` bijections from the group's child positions to the columns, the one
    closest to the current points (``points``, tile coordinates) is taken.

    >>> from art_core.ids import ThueMorseIDs
    >>> ids = ThueMorseIDs(15)              # n = 15, 2x2 (and n = 21, 4x4): disjoint sibling groups
    >>> nom = np.zeros(ids.m ** 2, dtype=np.int64)
    >>> new = rook_nominations(nom, np.full((ids.m ** 2, 2), 0.3), ids, 2)
    >>> sorted({int(v) for v in new}) == [0, 1, 2, 3]
    True
    """
    import itertools
    nominated = np.asarray(nominated, dtype=np.int64)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    m, r = ids.m, int(ratio)
    ch = ids.children(r)                                    # (m, r): the sibling groups
    groups = {tuple(int(v) for v in row) for row in ch}
    position, member = np.full(m, -1), np.full(m, -1)
    for gi, group in enumerate(sorted(groups)):
        for j, b in enumerate(group):
            if member[b] not in (-1, gi) or position[b] not in (-1, j):
                raise ValueError(f"ID {b} is a child in two sibling groups or at two positions: the sibling "
                                 f"groups of n={ids.n}, ratio {r} overlap, no rook nomination")
            position[b], member[b] = j, gi
    if (position < 0).any():
        raise ValueError(f"some IDs are no one's child for n={ids.n}")
    perms = np.array(list(itertools.permutations(range(r))))   # (r!, r)
    cx, cy = nominated % r, nominated // r
    for axis, digit in ((0, cx), (1, cy)):
        for group in sorted(groups):
            g = np.array(group)
            for other in range(m):
                # axis 0: IDs (column `other`, rows g); axis 1: IDs (columns g, row `other`)
                t = g * m + other if axis == 0 else other * m + g
                want = pts[t, axis] * r - 0.5                    # the point's column (row) in child units
                cost = ((perms[:, position[g]] - want[None, :]) ** 2).sum(1)
                digit[t] = perms[np.argmin(cost), position[g]]
    return cy * r + cx
