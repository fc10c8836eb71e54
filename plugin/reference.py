"""NumPy references, bit for bit: the grouped modes' light group (``art_tiled``,
``art_multiclass`` and their ``_screen`` forms) and the screen-space order's pixel sets
(``art_screen``'s dimensions, the orthogonal-array pairing included; the grouped screen
modes' film).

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

from art_core.device import bits_to_float_np
from art_core.flips import SHARED_SHIFT_DIGITS
from art_core.samples import (
    OA_PAIR,
    OA_PERM_X,
    OA_PERM_Y,
    OA_X,
    OA_Y,
    OWEN_X,
    OWEN_Y,
    Plan,
    _fixed_point,
    gf_mul_np,
    pixel_keys,
    pixel_seed_np,
    scrambled_index_np,
    seed_hash,
)
from art_core.scramble import hash4_np, kensler_pow2_np, mix_np, mul_hi_np, owen_digits_np
from art_core.screen import screen_cells_np, screen_prefix_np, screen_tiles, screen_uniform_bits
from art_core.sequence import apply_symmetry_digits_np, window_sequences_np, window_stride, window_uniform_bits

from . import zsobol
from .ld import GROUP_KEY

__all__ = ["tiled_group_np", "screen_np", "keys_np", "sobol_keys_np", "WINDOW_KEY", "FILM_ORDER_KEY", "SCREEN_KEY",
           "SHARED_PERMUTATIONS",
           "FILM_PERMUTATIONS"]

#: Hash inputs of the window's keys, the film-cell order and the screen chunks (the sampler's).
WINDOW_KEY, FILM_ORDER_KEY, SCREEN_KEY = 0x7A11ED5, 0x3C6EF372, 0x5C4EE17
#: ``screen_space``: the permutations of the two lowest Morton digits, the same under every
#: parent (then XORed with a digit hashed per block and dimension): pixel (x, y) of a 4 x 4
#: tile takes chunk residue ``x0 + 2 y0 + 4 y1 + 8 x1`` (bits of x, y mod 4), the best of
#: the 24 x 24 pairs by a search (docs/research/sampler.md, "Screen space").
SHARED_PERMUTATIONS = (zsobol.pack_permutation((0, 1, 2, 3)), zsobol.pack_permutation((0, 2, 1, 3)))
#: The film's tile at one sample per pixel (every digit hashed at more): residue
#: ``(x0 ^ y0) + 2 y0 + 4 (x1 ^ y1) + 8 x1``, the jitters' halves of x a checkerboard.  Of
#: the film model's best tiles the one that gained in the renders on every scene; the
#: light dimensions' tile in the film costs up to 1.3x (docs/research/sampler.md, "Screen space").
FILM_PERMUTATIONS = (zsobol.pack_permutation((0, 1, 3, 2)), zsobol.pack_permutation((0, 3, 1, 2)))


def _film_cell(cfg, seed: int, pixel: int, j, n: int):
    """The film's ``2^m x 2^m`` cell ``(a, b)`` of pixel samples ``j`` (after its symmetry)."""
    h0, h1, h2, _ = (np.uint32(h.reshape(())) for h in pixel_keys(seed, pixel, 0))
    plan = Plan.make(cfg.progressive_table, cfg.sample_count, cfg.projections_option, cfg.randomize,
                     cfg.index_scramble)
    idx = scrambled_index_np(j, cfg.sample_count, cfg.index_scramble, h1 >> np.uint32(3), h2)
    X, Y = _fixed_point(plan, int(h0) % plan.table.size, idx.astype(np.int64))
    X, Y = apply_symmetry_digits_np(X, Y, int(h1) & 7)
    m = (n.bit_length() - 1) // 2
    return X >> np.uint32(32 - m), Y >> np.uint32(32 - m), m


def _group_seed(cfg, seed: int, pixel: int):
    """The light group's seed: the pixel's, or with ``screen_space`` its block's of
    ``2^K_g x 2^K_g`` pixels."""
    Kg, w = cfg.group_levels, max(cfg.film_width, 1)
    if not Kg:
        return pixel_seed_np(seed, pixel)
    block = (pixel // w >> Kg) * ((w + (1 << Kg) - 1) >> Kg) + (pixel % w >> Kg)
    with np.errstate(over="ignore"):
        h = seed_hash(np.asarray([seed & 0xFFFFFFFF], dtype=np.uint32)) ^ np.uint32(GROUP_KEY)
    return mix_np(np.uint32(block) ^ h)


def _group_chunk(cfg, seed: int, pixel: int, g0, g1) -> np.ndarray:
    """The window sequence's chunk each pixel sample j reads: the hashed Morton code of the
    film's cell (film and light stratified jointly, N = 4^m >= 16), with ``screen_space``
    j's index (its keys mixed with the pixel's code) in the pixel's chunk of its block's
    sequence, else j's scrambled index."""
    N = cfg.sample_count
    n, j = 1 << max(0, N - 1).bit_length(), np.arange(N, dtype=np.uint32)
    if not cfg.screen_blocks:
        if cfg.net_orthogonal:
            a, c, m = _film_cell(cfg, seed, pixel, j, n)
            return zsobol.index_np(a, c, 0, m, 0, mix_np(g0 ^ np.uint32(FILM_ORDER_KEY))).astype(np.int64)
        return scrambled_index_np(j, N, cfg.index_scramble, g0, g1).astype(np.int64)
    Kg, w = cfg.group_levels, max(cfg.film_width, 1)
    x, y = pixel % w & ((1 << Kg) - 1), pixel // w & ((1 << Kg) - 1)
    code = np.uint32(int(zsobol.morton_np(x, y)))
    chunk = scrambled_index_np(j, N, cfg.index_scramble, _code_mixed(g0, code, 0x9E3779B9),
                               _code_mixed(g1, code, 0x85EBCA6B)).astype(np.int64)
    if Kg:
        mine = int(zsobol.index_np(x, y, 0, Kg, 0, mix_np(g0 ^ np.uint32(SCREEN_KEY)), SHARED_PERMUTATIONS))
        chunk = mine * n + chunk
    return chunk


def tiled_group_np(cfg, seed: int, pixel: int) -> np.ndarray:
    """The ``(sample_count, k, 2)`` float32 light samples of ``pixel`` under sampler seed
    ``seed`` for an ``art_tiled`` or ``art_multiclass`` sampler's resolved config ``cfg``
    (``sampler.cfg``), with or without ``screen_space`` (then ``pixel`` numbers the
    ``cfg.film_width``-wide film row by row): the window sequences (in mode ``multiclass``
    the window's blocks are the tiles' classes; with ``screen_space`` a block of pixels
    shares one, each pixel a chunk) or, where none is precomputed, the window cut from the
    periodic environment."""
    N, k, i = cfg.sample_count, cfg.light_samples, cfg.window_side
    n, classes = 1 << max(0, N - 1).bit_length(), cfg.mode == "multiclass"
    Kg = cfg.group_levels
    ng = n << 2 * Kg                      # samples per window cell of the sequence the group reads
    # the window sequences, where precomputed (multiclass: a sequence of the table's classes)
    fits = cfg.projections == "nets" and not (classes and ng != cfg.table.classes)
    stride = window_stride(cfg.table, ng, i) if fits else None
    if cfg.mode == "progressive" or i * i != k:
        raise ValueError("tiled_group_np covers modes 'tiled' and 'multiclass' (a window of k = i x i cells)")
    if not stride:
        return _tile_windows_np(cfg, seed, pixel, n)
    w0, w1, g0, g1 = (np.uint32(np.asarray(h).reshape(())) for h in hash4_np(_group_seed(cfg, seed, pixel), WINDOW_KEY))
    P = -(-cfg.table.period // stride)
    ox, oy = int(w0 >> np.uint32(8)) % P * 8 + int(w0 & np.uint32(7)), int(w1 >> np.uint32(8)) % P
    sx, sy = int(w0 >> np.uint32(3)) % i, int(w1 >> np.uint32(3)) % i
    b = i.bit_length() - 1
    index_range = {"permute": N, "xor": n, "none": 0}[cfg.index_scramble]
    if index_range and Kg:  # the pixel's chunk is uniform too: every entry
        index_range = ng
    gbits = window_uniform_bits(cfg.table, ng, i, index_range, stride, classes) - b if index_range else 0
    mask = np.uint32(0xFFFFFFFF >> gbits) if cfg.randomize != "none" and gbits < 32 else np.uint32(0)
    gx, gy = mix_np(g0 ^ np.uint32(GROUP_KEY)) & mask, mix_np(g1 ^ np.uint32(GROUP_KEY)) & mask
    chunk = _group_chunk(cfg, seed, pixel, g0, g1)
    W = window_sequences_np(cfg.table, ng, i, stride, classes).reshape(-1, 2)
    out = np.empty((N, k, 2), dtype=np.float32)
    first = b + gbits + SHARED_SHIFT_DIGITS
    for q in range(k):
        wx, wy = (q % i + sx) % i, (q // i + sy) % i
        e = (((oy * P + (ox >> 3)) * ng + chunk) * i + wy) * i + wx
        X, Y = apply_symmetry_digits_np(W[e, 0], W[e, 1], ox & 7)
        X, Y = X ^ (gx >> np.uint32(b)), Y ^ (gy >> np.uint32(b))
        if cfg.randomize == "owen" and first < 32:
            X = owen_digits_np(X, first, 32, mix_np(g0 ^ np.uint32(OWEN_X))).astype(np.uint32)
            Y = owen_digits_np(Y, first, 32, mix_np(g1 ^ np.uint32(OWEN_Y))).astype(np.uint32)
        out[:, q, 0], out[:, q, 1] = bits_to_float_np(X), bits_to_float_np(Y)
    return out


def _screen_entry(cfg, seed: int, x: int, y: int, dim: int, film: bool):
    """Pixel ``(x, y)``'s keys ``(h0, h1, h2, h3)`` (its block's, for ``dim``), its chunk
    of the block's sequence and its Morton code in the block."""
    K, w = cfg.screen_levels, cfg.film_width
    mask = (1 << K) - 1
    block = (y >> K) * ((w + mask) >> K) + (x >> K)
    keys = hash4_np(pixel_seed_np(seed, block), dim)
    h0, h1, h2, h3 = (np.uint32(np.asarray(h).reshape(())) for h in keys)
    tile = (FILM_PERMUTATIONS if cfg.sample_count == 1 else ()) if film else SHARED_PERMUTATIONS
    chunk = int(zsobol.index_np(x & mask, y & mask, 0, K, 0, mix_np(h0 ^ np.uint32(SCREEN_KEY)), tile))
    code = np.uint32(int(zsobol.morton_np(x & mask, y & mask)))
    return (h0, h1, h2, h3), chunk, code


def _code_mixed(key, code, constant: int):
    """A key mixed with the pixel's Morton code (every pixel of a block its own order)."""
    with np.errstate(over="ignore"):
        return mix_np(key ^ (code * np.uint32(constant)))


def _screen_film_cells(cfg, seed: int, x: int, y: int, n: int):
    """The film's (dimension 0's) ``2^m x 2^m`` cells ``(a, b)`` of the pixel's samples
    (after the symmetry) and the pairing's start key ``f0``."""
    (f0, f1, f2, _), chunk, code = _screen_entry(cfg, seed, x, y, 0, film=True)
    j = np.arange(cfg.sample_count, dtype=np.uint32)
    idx = scrambled_index_np(j, cfg.sample_count, cfg.index_scramble, _code_mixed(f1 >> np.uint32(3), code, 0x9E3779B9),
                             _code_mixed(f2, code, 0x85EBCA6B))
    table = cfg.progressive_table
    F = screen_prefix_np(table, n)[int(f0) % len(screen_tiles(table)), chunk * n + idx.astype(np.int64)]
    X, Y = apply_symmetry_digits_np(F[:, 0], F[:, 1], int(f1) & 7)
    m = (n.bit_length() - 1) // 2
    return X >> np.uint32(32 - m), Y >> np.uint32(32 - m), f0


def _screen_paired_cells(cfg, seed: int, x: int, y: int, dim: int, keys, code, n: int) -> np.ndarray:
    """Dimension ``dim``'s own cells ``cy s + cx`` in the pixel's chunk: two columns of the
    orthogonal array over GF(2^m) at the film's cells, the permutations and shifts keyed per
    pixel of the block (its Morton ``code``), then the dimension's symmetry undone."""
    _, h1, h2, h3 = keys
    m = (n.bit_length() - 1) // 2
    s = 1 << m
    a, b, f0 = _screen_film_cells(cfg, seed, x, y, n)
    t = (dim - 1 + int(mul_hi_np(mix_np(f0 ^ np.uint32(OA_PAIR)), s - 1))) % (s - 1)
    l1, l2 = 1 + (2 * t) % (s - 1), 1 + (2 * t + 1) % (s - 1)
    mul = gf_mul_np(m)
    h2, h3 = _code_mixed(h2, code, 0x9E3779B9), _code_mixed(h3, code, 0x85EBCA6B)
    u, v = int(mix_np(h2 ^ np.uint32(OA_X))) >> (32 - m), int(mix_np(h3 ^ np.uint32(OA_Y))) >> (32 - m)
    fx, fy = a ^ mul[l1, b].astype(np.uint32), a ^ mul[l2, b].astype(np.uint32)
    if "oa_permutation" not in cfg.ablate:
        fx = kensler_pow2_np(fx, s, mix_np(h2 ^ np.uint32(OA_PERM_X))).astype(np.uint32)
        fy = kensler_pow2_np(fy, s, mix_np(h3 ^ np.uint32(OA_PERM_Y))).astype(np.uint32)
    fx, fy = fx ^ np.uint32(u), fy ^ np.uint32(v)
    sym = int(h1) & 7
    gx, gy = fx ^ np.uint32(s - 1 if sym & 1 else 0), fy ^ np.uint32(s - 1 if sym & 2 else 0)
    cx, cy = (gy, gx) if sym & 4 else (gx, gy)
    return (cy.astype(np.int64) * s + cx).astype(np.int64)


def screen_np(cfg, seed: int, x: int, y: int, dim: int) -> np.ndarray:
    """The ``(sample_count, 2)`` float32 samples of pixel ``(x, y)`` in progressive dimension
    ``dim`` of a screen-space sampler's resolved config ``cfg`` under sampler seed ``seed``:
    the pixel's chunk (its Morton code in its block, every base-4 digit permuted by a hash
    of those above, the two lowest by the shared tiles) of its block's sequence, entry
    ``pi(j)`` -- or, in dimensions 1 .. ``paired_dimensions`` at 4^m >= 16 spp, the entry of
    the chunk's cell that pairs it with the film's as an orthogonal array -- then the
    symmetry, shift and nested scramble.  In the grouped modes (``art_tiled_screen``,
    ``art_multiclass_screen``) the film (``dim = 0``)."""
    N = cfg.sample_count
    if not cfg.screen_blocks or (cfg.mode != "progressive" and dim != 0):
        raise ValueError("screen_np covers the screen-space samplers' progressive dimensions (the grouped modes': "
                         "the film, dim = 0)")
    n = 1 << max(0, N - 1).bit_length()
    keys, chunk, code = _screen_entry(cfg, seed, x, y, dim, film=dim == 0)
    h0, h1, h2, h3 = keys
    table = cfg.progressive_table
    bits = screen_uniform_bits(table, n)
    tile = int(h0) % len(screen_tiles(table))
    if cfg.net_orthogonal and 1 <= dim <= cfg.paired_dimensions:
        F = screen_cells_np(table, n)[tile, chunk * n + _screen_paired_cells(cfg, seed, x, y, dim, keys, code, n)]
    else:
        j = np.arange(N, dtype=np.uint32)
        idx = scrambled_index_np(j, N, cfg.index_scramble, _code_mixed(h1 >> np.uint32(3), code, 0x9E3779B9),
                                 _code_mixed(h2, code, 0x85EBCA6B))
        F = screen_prefix_np(table, n)[tile, chunk * n + idx.astype(np.int64)]
    X, Y = F[:, 0], F[:, 1]
    if cfg.randomize != "none" and bits <= 16:  # the 16 leading digits the retrieval delivers
        X, Y = X & np.uint32(0xFFFF0000), Y & np.uint32(0xFFFF0000)
    X, Y = apply_symmetry_digits_np(X, Y, int(h1) & 7)
    if cfg.randomize != "none":
        m = np.uint32(0xFFFFFFFF >> bits) if bits < 32 else np.uint32(0)
        X, Y = X ^ ((h2 ^ h0) & m), Y ^ (h3 & m)
    first = bits + SHARED_SHIFT_DIGITS
    if cfg.randomize == "owen" and first < 32:
        X = owen_digits_np(X, first, 32, mix_np(h0 ^ np.uint32(OWEN_X))).astype(np.uint32)
        Y = owen_digits_np(Y, first, 32, mix_np(h3 ^ np.uint32(OWEN_Y))).astype(np.uint32)
    return np.stack([bits_to_float_np(X), bits_to_float_np(Y)], -1)


def _tile_windows_np(cfg, seed: int, pixel: int, n: int) -> np.ndarray:
    """Where no window sequence is precomputed: the window is cut from the periodic
    environment, and cell ``(wx, wy)``'s tile gives its sample ``pi(j)`` (multiclass: its
    class ``j``'s point); for
    ``i = 2^b`` the cell's digits lead the point's, else ``(cell + point) / i`` in float32."""
    import dataclasses

    from art_core.samples import _in_cell_np
    from art_core.sequence import class_points_np, uniform_bits
    N, k, i, table = cfg.sample_count, cfg.light_samples, cfg.window_side, cfg.table
    w0, w1, g0, g1 = (np.uint32(np.asarray(h).reshape(())) for h in hash4_np(pixel_seed_np(seed, pixel), WINDOW_KEY))
    P = table.period
    ox, oy = int(w0 >> np.uint32(8)) % P * 8 + int(w0 & np.uint32(7)), int(w1 >> np.uint32(8)) % P
    sx, sy = int(w0 >> np.uint32(3)) % i, int(w1 >> np.uint32(3)) % i
    index_range = {"permute": N, "xor": n, "none": 0}[cfg.index_scramble]
    classes = cfg.mode == "multiclass"
    gbits = uniform_bits(table, index_range, environment=True, per_class=classes, projections=cfg.projections,
                         count=n)
    mask = np.uint32(0xFFFFFFFF >> gbits) if cfg.randomize != "none" and gbits < 32 else np.uint32(0)
    gx, gy = mix_np(g0 ^ np.uint32(GROUP_KEY)) & mask, mix_np(g1 ^ np.uint32(GROUP_KEY)) & mask
    plan = dataclasses.replace(Plan.make(table, N, cfg.projections, cfg.randomize, cfg.index_scramble),
                               digits=16 if cfg.randomize != "none" and gbits <= 16 else 32)
    key, rot = g0, g1
    if cfg.screen_blocks:  # the keys mixed with the pixel's code in its block (of one pixel here)
        key, rot = _code_mixed(g0, np.uint32(0), 0x9E3779B9), _code_mixed(g1, np.uint32(0), 0x85EBCA6B)
    idx = scrambled_index_np(np.arange(N, dtype=np.uint32), N, cfg.index_scramble, key, rot).astype(np.int64)
    b, sym, owen = i.bit_length() - 1, ox & 7, cfg.randomize == "owen"
    out = np.empty((N, k, 2), dtype=np.float32)
    for q in range(k):
        wx, wy = (q % i + sx) % i, (q // i + sy) % i
        tile = int(table.periodic_ids[(oy + wy) % P]) * table.m + int(table.periodic_ids[((ox >> 3) + wx) % P])
        if classes:  # pixel sample j: class j of the cell's tile
            C = class_points_np(table, cfg.projections)[tile, np.minimum(np.arange(N), table.classes - 1)]
            X, Y = C[:, 0], C[:, 1]
        else:
            X, Y = _fixed_point(plan, tile, idx)
        if i == 1 << b:  # the cell's digits lead, all exact
            if b:
                X = (np.uint32(wx) << np.uint32(32 - b)) | (X >> np.uint32(b))
                Y = (np.uint32(wy) << np.uint32(32 - b)) | (Y >> np.uint32(b))
            first, kx, ky = b + gbits + SHARED_SHIFT_DIGITS, gx >> np.uint32(b), gy >> np.uint32(b)
        else:
            first, kx, ky = gbits + SHARED_SHIFT_DIGITS, gx, gy
        X, Y = apply_symmetry_digits_np(X, Y, sym)
        X, Y = X ^ kx, Y ^ ky
        if owen and first < 32:
            X = owen_digits_np(X, first, 32, mix_np(g0 ^ np.uint32(OWEN_X))).astype(np.uint32)
            Y = owen_digits_np(Y, first, 32, mix_np(g1 ^ np.uint32(OWEN_Y))).astype(np.uint32)
        x, y = bits_to_float_np(X), bits_to_float_np(Y)
        if i != 1 << b:  # (cell + local) / i, kept inside the cell
            cx, cy = (wy, wx) if sym & 4 else (wx, wy)       # the window's symmetry on its cells
            cx, cy = (i - 1 - cx if sym & 1 else cx), (i - 1 - cy if sym & 2 else cy)
            x, y = _in_cell_np(np.full(N, cx, np.float32), x, i), _in_cell_np(np.full(N, cy, np.float32), y, i)
        out[:, q, 0], out[:, q, 1] = x, y
    return out


def _keys_shift(cfg, seed: int, x: int, y: int, dim: int, base: str, kx=0, ky=0):
    """``screen_space='keys'``: dimension ``dim``'s pool shape and symmetry, and pixel
    (x, y)'s shift ``(kx, ky)`` (:meth:`plugin.screen_keys.ScreenKeys.draw`)."""
    from art_core.screen_keys import KEY_DIGITS, LOW_DIGITS, OFFSET_SALT, SIDE, load_keys, texel_shift
    bh = seed_hash(np.asarray([(cfg.seed + seed) & 0xFFFFFFFF], dtype=np.uint32))
    g0, g1, g2, g3 = (int(h.reshape(-1)[0]) for h in hash4_np(bh, dim, OFFSET_SALT))
    keys = load_keys(base, cfg.sample_count)
    j, sym = g2 % len(keys.shapes), g3 & 7
    v = int(keys.texture[j % len(keys.texture), (y + g1) & (SIDE - 1), (x + g0) & (SIDE - 1)])
    tx, ty = (int(t) for t in texel_shift(v, sym))
    top = 32 - KEY_DIGITS
    return keys.shapes[j], sym, (np.uint32((tx << top) | (int(kx) & LOW_DIGITS)),
                                 np.uint32((ty << top) | (int(ky) & LOW_DIGITS)))


def keys_np(cfg, seed: int, x: int, y: int, dim: int) -> np.ndarray:
    """What ``art_keys`` (``screen_space='keys'``, configuration ``cfg``) delivers to pixel
    (x, y) of its film in the 2D draw of dimension ``dim``: ``(sample_count, 2)`` float32,
    bit for bit -- ``art``'s set of the dimension's pool tile and symmetry, the texel's shift (one
    emitter: the emitter lattice is not modelled here)."""
    import dataclasses

    from art_core.samples import progressive_np
    from art_core.screen_keys import KEY_DIGITS
    if cfg.split_strata:
        raise ValueError("keys_np: the emitter lattice (several emitters) is not part of this reference")
    pixel, j = y * cfg.film_width + x, np.arange(cfg.sample_count)
    s = (cfg.seed + seed) & 0xFFFFFFFF
    keys = pixel_keys(s, pixel, dim)
    h0, _, h2, h3 = (int(np.asarray(h).reshape(())) for h in keys)
    (tile,), sym, shift = _keys_shift(cfg, seed, x, y, dim, "art", h2 ^ h0, h3)
    (film_tile,), film_sym, _ = _keys_shift(cfg, seed, x, y, 0, "art")
    # the film's pairing reaches the light group's last dimension (cfg.paired_dimensions)
    plan = dataclasses.replace(cfg.plan, light_end=cfg.light_dimension + max(cfg.light_samples, 1) - 1)
    if dim:
        plan = dataclasses.replace(plan, table=cfg.light_table, film_table=cfg.progressive_table)
    return progressive_np(plan, keys, j, tile, sym, dim, pixel_keys(s, pixel, 0), shift=shift,
                          owen_from=KEY_DIGITS - SHARED_SHIFT_DIGITS, film_shape=(film_tile, film_sym))


def sobol_keys_np(cfg, seed: int, x: int, y: int, dim: int) -> np.ndarray:
    """What ``sobol_keys`` delivers to pixel (x, y) in the 2D draw of dimension ``dim``:
    ``(sample_count, 2)`` float32, bit for bit."""
    from art_core.scramble import owen_np
    from art_core.screen_keys import KEY_DIGITS
    from art_core.sequence import apply_symmetry_digits_np, sobol_np

    from .ld import _index_np
    s, n = (cfg.seed + seed) & 0xFFFFFFFF, cfg.sample_count
    h0, h1, h2, h3 = (np.uint32(h.reshape(())) for h in pixel_keys(s, y * cfg.film_width + x, dim))
    (sx, sy), sym, (kx, ky) = _keys_shift(cfg, seed, x, y, dim, "sobol")
    i = _index_np(np.arange(n, dtype=np.uint32), n, h1, h2).astype(np.uint64)
    X, Y = apply_symmetry_digits_np(owen_np(sobol_np(i, 0).astype(np.uint64), np.uint64(sx)).astype(np.uint32),
                                    owen_np(sobol_np(i, 1).astype(np.uint64), np.uint64(sy)).astype(np.uint32), sym)
    X, Y = X.astype(np.uint64) ^ np.uint64(kx), Y.astype(np.uint64) ^ np.uint64(ky)
    X = owen_digits_np(X, KEY_DIGITS, 32, mix_np(h0 ^ np.uint32(OWEN_X)))
    Y = owen_digits_np(Y, KEY_DIGITS, 32, mix_np(h3 ^ np.uint32(OWEN_Y)))
    return np.stack([bits_to_float_np(X), bits_to_float_np(Y)], -1)
