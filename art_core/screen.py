"""Screen-space order: neighbouring pixels take consecutive parts of one ART sequence.

Ahmed & Wonka 2020 ("Screen-Space Blue-Noise Diffusion of Monte Carlo Sampling Error
via Hierarchical Ordering of Pixels") give the pixels of a ``2^K x 2^K`` block
consecutive, aligned chunks of one sequence in a randomized Morton order, so that
every aligned sub-block of pixels holds one low-discrepancy set and the error
image becomes blue noise.  ART sequences have the structure already (Algorithm 2:
every aligned chunk of ``r^(2m)`` samples puts one point in every level-``m``
sub-tile); here the first ``S = n 4^K`` samples of a tile are made a scrambled
(0, 2)-sequence in chunks of ``n`` (:func:`~art_core.sequence.sequence_projections`),
so that chunk ``c`` -- the ``n`` samples of the pixel at (permuted) Morton code
``c`` -- is a (0, log2 n, 2)-net, every aligned run of ``4^k`` chunks a
(0, log2 n + 2k, 2)-net and all ``S`` one, each point moved as little as the
projection allows.

The sampler draws, per block and dimension, one of :data:`SCREEN_TILES` tiles,
a symmetry and the digital shift and scramble of the whole block's set; pixel
``c``'s sample ``j`` reads entry ``c n + pi(j)``.  With the Morton digits
permuted by hashed random permutations and ``pi`` uniform, that entry is
uniform over ``0 .. S-1`` for every pixel, so the per-pixel argument of the
progressive sampler holds with the prefix ``S``: :func:`screen_uniform_bits`
counts the level at which a (tile, symmetry, entry) draw is uniform.
"""

from __future__ import annotations

import numpy as np

from .device import fixed_np
from .sequence import _uniform_level, sample_np, sequence_projections
from .table import Table, derived
from .validate import integer

__all__ = ["SCREEN_POINTS", "SCREEN_TILES", "screen_levels", "screen_tiles", "screen_prefix_np",
           "screen_cells_np", "screen_uniform_bits", "device_screen"]

#: Most samples one block of pixels shares (its set is precomputed per tile), and the
#: tiles precomputed: 256 x 4096 points, 4 MB on the device at 16 digits.
SCREEN_POINTS, SCREEN_TILES = 1 << 12, 256



def screen_levels(n: int) -> int:
    """``K``: the Morton levels of a block of ``2^K x 2^K`` pixels of ``n`` samples each
    (``n`` a power of two), the largest with ``n 4^K <= SCREEN_POINTS``.

    >>> [screen_levels(n) for n in (1, 4, 16, 64, 1024)]
    [6, 5, 4, 3, 1]
    """
    n = integer("n", n, 1, SCREEN_POINTS)
    if n & (n - 1):
        raise ValueError(f"screen-space order needs a power-of-two sample count, got {n}")
    K = 0
    while n * 4 ** (K + 1) <= SCREEN_POINTS:
        K += 1
    return K


def screen_tiles(table: Table) -> np.ndarray:
    """The tile IDs whose screen sets are precomputed: every ``size / SCREEN_TILES``-th."""
    step = max(1, table.size // SCREEN_TILES)
    return np.arange(0, table.size, step)[:SCREEN_TILES]


def screen_prefix_np(table: Table, n: int) -> np.ndarray:
    """The first ``S = n 4^K`` samples (``K`` = :func:`screen_levels`) of every tile of
    :func:`screen_tiles`, made a scrambled (0, 2)-sequence in ``4^K`` chunks of ``n``:
    ``(tiles, S, 2)`` uint32 binary fractions (read-only, cached).

    >>> from art_core import load_table
    >>> F = screen_prefix_np(load_table(), 16)
    >>> F.shape, len({(int(x) >> 30, int(y) >> 30) for x, y in F[0, 16:32]})   # chunk 1: the 4 x 4 cells
    ((256, 4096, 2), 16)
    """
    n = integer("n", n, 1, SCREEN_POINTS)
    cache = derived(table, "screen")
    if ("prefix", n) not in cache:
        B = 4 ** screen_levels(n)
        tiles = screen_tiles(table)
        t, i = np.divmod(np.arange(len(tiles) * n * B), n * B)
        F = fixed_np(sample_np(table, tiles[t], i)).reshape(len(tiles), n * B, 2)
        F = sequence_projections(F, B)
        F.flags.writeable = False
        cache["prefix", n] = F
    return cache["prefix", n]


def screen_cells_np(table: Table, n: int) -> np.ndarray:
    """:func:`screen_prefix_np` with every chunk's ``n = 4^m`` points listed by their
    ``2^m x 2^m`` cell (entry ``chunk * n + cy * 2^m + cx``): what the orthogonal-array
    pairing of dimensions reads (read-only, cached)."""
    cache = derived(table, "screen")
    if ("cells", n) not in cache:
        m = (n.bit_length() - 1) // 2
        if n != 4 ** m:
            raise ValueError(f"screen_cells_np needs a power of four, got {n}")
        F = screen_prefix_np(table, n)
        C = F.reshape(F.shape[0], -1, n, 2)
        cell = (C[..., 1] >> np.uint32(32 - m)).astype(np.int64) << m | (C[..., 0] >> np.uint32(32 - m)) if m else \
            np.zeros(C.shape[:-1], dtype=np.int64)
        C = np.take_along_axis(C, np.argsort(cell, axis=-1, kind="stable")[..., None], axis=2)
        C = np.ascontiguousarray(C.reshape(F.shape))
        C.flags.writeable = False
        cache["cells", n] = C
    return cache["cells", n]


def screen_uniform_bits(table: Table, n: int) -> int:
    """Binary digits per axis in which a sample of the screen sets is already uniform:
    the largest ``b`` at which a uniform (tile of :func:`screen_tiles`, symmetry, entry
    ``0 .. S-1``) puts the same count into every ``2^-b x 2^-b`` cell, counted on the
    digits (at least ``floor(log4 S)``, the net's level).  Cached."""
    cache = derived(table, "screen")
    if ("bits", n) not in cache:
        cache["bits", n] = _uniform_level(screen_prefix_np(table, n).reshape(-1, 2), 0)
    return cache["bits", n]


def device_screen(dev, n: int, digits: int = 32, cells: bool = False):
    """:func:`screen_prefix_np` (or with ``cells`` :func:`screen_cells_np`) on the device
    table ``dev``: 32-bit x and y side by side, or with ``digits=16`` the leading 16
    digits of both in one UInt32 (x low, y high)."""
    if digits not in (16, 32):
        raise ValueError(f"digits must be 16 or 32, got {digits}")

    def make(table):
        f = (screen_cells_np if cells else screen_prefix_np)(table, n).reshape(-1, 2)
        return (f[:, 0] >> 16) | (f[:, 1] & np.uint32(0xFFFF0000)) if digits == 16 else f
    return dev.derived(("screen", n, digits, cells), make)
