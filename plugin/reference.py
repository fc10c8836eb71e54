"""NumPy reference of the grouped modes' light group (``art_tiled``, ``art_multiclass``), bit for bit.

Where the window and the pixel-sample count are powers of two and the window's sets fit
the precomputed sequences (:func:`art_core.sequence.window_stride`), pixel sample ``j``'s
``k = i x i`` light samples are one block of a scrambled (0, 2)-sequence per window
(:func:`art_core.sequence.window_sequences_np`, §5.1): cell ``(q mod i, q div i)``,
cyclically shifted per pixel, of the window at a random origin of the periodic
environment; the chunk the block's samples come from is the pixel sample's scrambled
index, or, at N = 4^m >= 16, the hashed Morton code of its film cell (film and light
stratified jointly); then the window's symmetry, a digital shift below the uniform level
and the nested scramble below it (:func:`art_core.device.to_unit`).
"""

from __future__ import annotations

import numpy as np

from art_core.flips import SHARED_SHIFT_DIGITS
from art_core.samples import (
    OWEN_X,
    OWEN_Y,
    Plan,
    _fixed,
    _to_float,
    index_np,
    pixel_keys,
    pixel_seed_np,
    scrambled_index_np,
)
from art_core.scramble import hash4_np, mix_np, owen_digits_np
from art_core.sequence import apply_symmetry_digits_np, window_sequences_np, window_stride, window_uniform_bits

from . import zsobol
from .ld import GROUP_KEY

__all__ = ["tiled_group_np", "WINDOW_KEY", "FILM_ORDER_KEY"]

#: Hash inputs of the window's keys and of the film-cell order (as the sampler's).
WINDOW_KEY, FILM_ORDER_KEY = 0x7A11ED5, 0x3C6EF372


def _film_cell(cfg, seed: int, pixel: int, j, n: int):
    """The film's ``2^m x 2^m`` cell ``(a, b)`` of pixel samples ``j`` (after its symmetry)."""
    h0, h1, h2, _ = (np.uint32(h.reshape(())) for h in pixel_keys(seed, pixel, 0))
    plan = Plan.make(cfg.progressive_table, cfg.sample_count, cfg.projections_option, cfg.randomize,
                     cfg.index_scramble)
    idx = scrambled_index_np(j, cfg.sample_count, cfg.index_scramble, h1 >> np.uint32(3), h2)
    X, Y = _fixed(plan, int(h0) % plan.table.size, idx.astype(np.int64))
    X, Y = apply_symmetry_digits_np(X, Y, int(h1) & 7)
    m = (n.bit_length() - 1) // 2
    return X >> np.uint32(32 - m), Y >> np.uint32(32 - m), m


def tiled_group_np(cfg, seed: int, pixel: int) -> np.ndarray:
    """The ``(sample_count, k, 2)`` float32 light samples of ``pixel`` under sampler seed
    ``seed`` for an ``art_tiled`` or ``art_multiclass`` sampler's resolved config ``cfg``
    (``sampler.cfg``) on the window-sequence path (``ValueError`` elsewhere; in mode
    ``multiclass`` the window's blocks are the tiles' classes)."""
    N, k, i = cfg.sample_count, cfg.light_samples, cfg.window
    n, classes = 1 << max(0, N - 1).bit_length(), cfg.mode == "multiclass"
    stride = window_stride(cfg.table, n, i) if cfg.projections == "nets" else None
    if (cfg.mode == "progressive" or cfg.screen_space != "none" or not stride or i * i != k
            or (classes and n != cfg.table.classes)):
        raise ValueError("tiled_group_np covers the window sequences of modes 'tiled' and 'multiclass' (powers "
                         "of two, net projections, p k <= 256; multiclass: p = the table's classes), without "
                         "screen_space")
    w0, w1, g0, g1 = (np.uint32(np.asarray(h).reshape(())) for h in hash4_np(pixel_seed_np(seed, pixel), WINDOW_KEY))
    P = -(-cfg.table.period // stride)
    ox, oy = int(w0 >> np.uint32(8)) % P * 8 + int(w0 & np.uint32(7)), int(w1 >> np.uint32(8)) % P
    sx, sy = int(w0 >> np.uint32(3)) % i, int(w1 >> np.uint32(3)) % i
    b, j = i.bit_length() - 1, np.arange(N, dtype=np.uint32)
    index_range = {"permute": N, "xor": n, "none": 0}[cfg.index_scramble]
    gbits = window_uniform_bits(cfg.table, n, i, index_range, stride, classes) - b if index_range else 0
    mask = np.uint32(0xFFFFFFFF >> gbits) if cfg.randomize != "none" and gbits < 32 else np.uint32(0)
    gx, gy = mix_np(g0 ^ np.uint32(GROUP_KEY)) & mask, mix_np(g1 ^ np.uint32(GROUP_KEY)) & mask
    if cfg.net_orthogonal:  # the hashed Morton code of the film's cell
        a, c, m = _film_cell(cfg, seed, pixel, j, n)
        chunk = zsobol.index_np(a, c, 0, m, 0, mix_np(g0 ^ np.uint32(FILM_ORDER_KEY))).astype(np.int64)
    else:  # the pixel sample's scrambled index
        chunk = (index_np(j, N, g0, g1) if cfg.index_scramble == "permute" else
                 scrambled_index_np(j, N, cfg.index_scramble, g0, g1)).astype(np.int64)
    W = window_sequences_np(cfg.table, n, i, stride, classes).reshape(-1, 2)
    out = np.empty((N, k, 2), dtype=np.float32)
    first = b + gbits + SHARED_SHIFT_DIGITS
    for q in range(k):
        wx, wy = (q % i + sx) % i, (q // i + sy) % i
        e = (((oy * P + (ox >> 3)) * n + chunk) * i + wy) * i + wx
        X, Y = apply_symmetry_digits_np(W[e, 0], W[e, 1], ox & 7)
        X, Y = X ^ (gx >> np.uint32(b)), Y ^ (gy >> np.uint32(b))
        if cfg.randomize == "owen" and first < 32:
            X = owen_digits_np(X, first, 32, mix_np(g0 ^ np.uint32(OWEN_X))).astype(np.uint32)
            Y = owen_digits_np(Y, first, 32, mix_np(g1 ^ np.uint32(OWEN_Y))).astype(np.uint32)
        out[:, q, 0], out[:, q, 1] = _to_float(X), _to_float(Y)
    return out
