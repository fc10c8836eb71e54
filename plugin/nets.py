"""Power-of-two counts: each (pixel, dimension) reads its tile's prefix of ``n = 2^m``
samples (Algorithm 2, §4), made a (0, m, 2)-net, and at ``N = 4^m >= 16`` the dimensions
after the film's take the cell of a Bose orthogonal array over GF(2^m) at the film's cell;
with ``screen_space`` the pixel reads its chunk of its block's sequence instead."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from art_core.device import DeviceTable, bits_to_float, gather_pair, to_unit
from art_core.flips import SHARED_SHIFT_DIGITS
from art_core.samples import OA_PAIR, OA_PERM_X, OA_PERM_Y, OA_X, OA_Y, fold_stratified, gf_mul_np, net_inverse_np
from art_core.scramble import kensler_pow2, mix
from art_core.screen import device_screen, screen_tiles, screen_uniform_bits
from art_core.screen_keys import KEY_DIGITS
from art_core.sequence import depth_for, prefix_np, sample_fixed, uniform_bits

from . import ld
from .common import pow2


class ProgressiveNets:
    """The sample of (pixel, dimension, index) on the power-of-two path.  Keys ``h0 ..
    h3`` of the dimension: h0 the tile (and shift and scramble), h1 the symmetry (3 bits)
    and index key, h2 the index rotation and x shift, h3 the y shift and scramble."""

    def __init__(self, cfg, screen=None, keys=None):
        self.cfg, self.screen, self.keys = cfg, screen, keys
        self.n = pow2(cfg.sample_count)
        self.m = (self.n.bit_length() - 1) // 2     # the film's cells: 2^m x 2^m at n = 4^m
        self._plans: dict = {}
        if cfg.net_orthogonal:  # the two column products of pair t, l1 b | l2 b << 16, per (t, b)
            s, mul = 1 << self.m, gf_mul_np(self.m).astype(np.uint32)
            t = np.arange(s - 1)
            l1, l2 = 1 + (2 * t) % (s - 1), 1 + (2 * t + 1) % (s - 1)
            self.pairs = mi.UInt32((mul[l1] | (mul[l2] << np.uint32(16))).ravel())

    def constants(self, table=None):
        """``(n, depth, bits)`` of ``table`` (default: the film's): the prefix, the unrolled
        levels of Algorithm 2 and the digits already uniform (below them the shift and
        scramble act; with ``screen_space`` counted over the block sequences)."""
        cfg = self.cfg
        table = cfg.progressive_table if table is None else table
        if table not in self._plans:
            if self.screen is None and table is cfg.plan.table:  # the film's: the configuration's plan
                bits = cfg.plan.bits
            elif self.screen is None:  # the light variant's own flips
                bits = uniform_bits(table, cfg.index_range, projections=cfg.projections, count=self.n)
            else:
                bits = screen_uniform_bits(table, self.n)
            self._plans[table] = (self.n, depth_for(table, self.n), bits)
        return self._plans[table]

    def point(self, s, dim):
        """Dimension ``dim`` of the pixel as its own randomized ART sequence."""
        cfg = self.cfg
        known = s._known  # the dimension, where known while tracing (else None)
        # the film's own spaced flips, and the light variant's after it (a dimension not
        # known while tracing is inside a recorded loop: never the film's)
        table = cfg.progressive_table if known == 0 else cfg.light_table
        n, depth, bits = self.constants(table)
        h0, h1, h2, h3 = s._keys(dim, known=known)
        chunk = self.screen.chunk(s, h0, film=known == 0) if self.screen else None
        # dimensions 1 .. paired_dimensions take an orthogonal-array cell over the film's
        paired = cfg.net_orthogonal and known != 0 and (known is None or known <= cfg.paired_dimensions)
        if self.keys:  # the pool entry's tile, the render's symmetry, the texel's shift (plugin.screen_keys)
            (tile,), sym, kx, ky = self.keys.draw(s, dim, h2 ^ h0, h3)
            owen_from = KEY_DIGITS - SHARED_SHIFT_DIGITS
        else:
            tile, sym, (kx, ky), owen_from = h0, h1 & 7, s._shift_keys(h2 ^ h0, h3, bits), bits
        if paired:  # the tile's sample in the array's cell, read from its cell-ordered prefix
            X, Y = self.read_cell(s, tile, self.paired_cell(s, dim, sym, h2, h3), chunk, table)
        if not paired or known is None:
            # the shift replaces every digit below `bits` <= 16: 16 stored digits suffice
            Xj, Yj = self.read(s, tile, s._scrambled_index(h1 >> 3, h2), chunk, table)
            if paired:
                own = (dim == 0) | (dim > cfg.paired_dimensions)
                X, Y = dr.select(own, Xj, X), dr.select(own, Yj, Y)
            else:
                X, Y = Xj, Yj
        if cfg.net_orthogonal and known == 0:  # later dimensions read the film's cell from here
            s._film_chunk = None
            s._film_cell = (*cell_after_symmetry(X, Y, sym, self.m),
                            dr.mul_hi(mix(h0 ^ OA_PAIR), mi.UInt32((1 << self.m) - 1)))
        p = to_unit(X, Y, sym, kx, ky, s._scramble(owen_from, h0, h3))
        return mi.Point2f(p.x, p.y)

    def read(self, s, h0, j, chunk=None, table=None):
        """The 32-bit digits (before the symmetry) of sample ``j < n`` of the tile keyed
        by ``h0`` (the tile ``h0 mod size``): of its n-prefix in ``table`` (default: the film's), or with
        ``screen_space`` sample ``chunk * n + j`` of its block's sequence
        (:func:`art_core.screen.screen_prefix_np`)."""
        cfg = self.cfg
        table = cfg.progressive_table if table is None else table
        n, depth, bits = self.constants(table)
        if chunk is None:
            return sample_fixed(table, h0 % table.size, j, depth=depth, check=False,
                                digits=s._digits(bits), count=n, projections=cfg.projections)
        return self.read_screen(s, h0, chunk * n + j, cells=False)

    def read_cell(self, s, h0, cell, chunk=None, table=None):
        """The 32-bit digits of the sample of the tile keyed by ``h0`` in its own cell
        ``cell = cy * 2^m + cx`` (a net has one): one gather from ``table``'s prefix in
        cell order (with ``screen_space``, of the pixel's chunk of the block's sequence)."""
        cfg = self.cfg
        table = cfg.progressive_table if table is None else table
        n, _, bits = self.constants(table)
        if chunk is not None:
            return self.read_screen(s, h0, chunk * n + cell, cells=True)
        digits = s._digits(bits)
        pre = cell_prefix(table, n, digits, cfg.projections)
        j = (h0 % table.size) * n + cell
        if digits == 16:
            v = dr.gather(mi.UInt32, pre, j)
            return v << 16, v & 0xFFFF0000
        return gather_pair(pre, j)

    def read_screen(self, s, h0, entry, cells: bool):
        """Entry ``entry`` of the block sequence (or, with ``cells``, of its cell-ordered
        chunks) of the screen tile keyed by ``h0``."""
        table = self.cfg.progressive_table
        n, _, bits = self.constants(table)
        digits = s._digits(bits)
        pre = device_screen(DeviceTable.get(table, mi.UInt32), n, digits, cells)
        j = (h0 % len(screen_tiles(table))) * (n << 2 * self.cfg.screen_levels) + entry
        if digits == 16:
            v = dr.gather(mi.UInt32, pre, j)
            return v << 16, v & 0xFFFF0000
        return gather_pair(pre, j)

    def film_cell(self, s, tile, sym, chunk, j):
        """The film's final 2^m x 2^m cell (after the symmetry, before the shift) of index
        ``j`` of the tile keyed by ``tile`` under symmetry ``sym``: (cx, cy)."""
        X, Y = self.read(s, tile, j, chunk)
        return cell_after_symmetry(X, Y, sym, self.m)

    def paired_cell(self, s, dim, sym, h2, h3):
        """The tile's own cell ``cy * 2^m + cx`` of dimension ``dim`` >= 1 for N = 4^m: the
        one whose final cell is (pi(a + l1 b) + u, pi'(a + l2 b) + v) over GF(2^m), (a, b) the
        film's cell -- two columns of the orthogonal array OA(s^2, s + 1, s, 2) (Bose),
        l1 != l2 nonzero, a disjoint pair to each of dimensions 1 .. (s - 1) / 2 from a
        random start per pixel.  Uniform: the XOR shifts u, v make the cell uniform and
        independent of the tile and symmetry, and a net's cells are a bijection of its
        indices."""
        m = self.m
        S = 1 << m
        if s._film_cell is not None:  # the film's cell and start, from its draw in this trace
            a, b, start = s._film_cell
        else:  # drawn again
            f0, f1, f2, _ = s._keys(mi.UInt32(0))
            chunk = self.screen.chunk(s, f0, film=True) if self.screen else None
            (tile,), fsym = self.keys.shape(s, mi.UInt32(0)) if self.keys else ((f0,), f1 & 7)
            a, b = self.film_cell(s, tile, fsym, chunk, s._scrambled_index(f1 >> 3, f2))
            start = dr.mul_hi(mix(f0 ^ OA_PAIR), mi.UInt32(S - 1))
        t = (dim - 1 + start) % (S - 1)
        products = dr.gather(mi.UInt32, self.pairs, t * S + b)  # l1 b | l2 b << 16
        if self.screen:  # each pixel of the block pairs its dimensions its own way
            h2, h3 = mix(h2 ^ (s.m_block_code * 0x9E3779B9)), mix(h3 ^ (s.m_block_code * 0x85EBCA6B))
        u, v = mix(h2 ^ OA_X) >> (32 - m), mix(h3 ^ OA_Y) >> (32 - m)
        # the column values permuted per (pixel, dimension), then XOR-shifted
        # (s a power of two: Kensler's hash is a bijection of the m bits, no cycle walking)
        fx, fy = a ^ (products & 0xFFFF), a ^ (products >> 16)
        if "oa_permutation" not in self.cfg.ablate:
            fx, fy = kensler_pow2(fx, S, mix(h2 ^ OA_PERM_X)), kensler_pow2(fy, S, mix(h3 ^ OA_PERM_Y))
        fx, fy = fx ^ u, fy ^ v
        # undo this dimension's symmetry (mirror, then swap) to the tile's own cell
        gx = fx ^ dr.select((sym & 1) != 0, mi.UInt32(S - 1), mi.UInt32(0))
        gy = fy ^ dr.select((sym & 2) != 0, mi.UInt32(S - 1), mi.UInt32(0))
        swap = (sym & 4) != 0
        cx, cy = dr.select(swap, gy, gx), dr.select(swap, gx, gy)
        return cy * S + cx

    def draw_1d(self, s, dim, keys):
        """A 1D draw: u and frac(4u) both stratified (:func:`art_core.samples.fold_stratified`),
        or with ``screen_space`` the pixel's chunk of one Owen-scrambled van der Corput
        sequence per block."""
        h0, h1, h2, h3 = keys
        j = s._scrambled_index(h1, h2)
        if self.screen:
            j = self.screen.chunk(s, h0) * self.cfg.sample_count + j
            return bits_to_float(ld.owen(dr.brev(j), h0), mi.Float)
        return bits_to_float(fold_stratified(j, (self.cfg.sample_count - 1).bit_length(), h0, h3), mi.Float)


def cell_after_symmetry(X, Y, sym, m: int):
    """The 2^m x 2^m cell ``(cx, cy)`` of 32-bit digits ``X, Y`` after the symmetry ``sym``
    (swap, then mirrors: :func:`art_core.device.to_unit`); the shift and scramble act below."""
    swap, full = (sym & 4) != 0, type(X)((1 << m) - 1)
    X, Y = dr.select(swap, Y, X), dr.select(swap, X, Y)
    return ((X >> (32 - m)) ^ dr.select((sym & 1) != 0, full, 0),
            (Y >> (32 - m)) ^ dr.select((sym & 2) != 0, full, 0))


def cell_prefix(table, n: int, digits: int, projections: str):
    """The first ``n = 4^m`` (net) samples of every tile in the order of their cells
    (:func:`art_core.samples.net_inverse_np`), packed as the sampler's prefix is
    (:func:`art_core.sequence.device_prefix`): entry ``tile * n + cy * s + cx``."""

    def make(t):
        pre = prefix_np(t, n, projections)
        P = pre[np.arange(pre.shape[0])[:, None], net_inverse_np(t, n, projections)].reshape(-1, 2)
        return (P[:, 0] >> 16) | (P[:, 1] & np.uint32(0xFFFF0000)) if digits == 16 else P
    return DeviceTable.get(table, mi.UInt32).derived(("cell prefix", n, digits, projections), make)
