"""The light group of the tiled modes (§5.1, Fig. 5d; multi-class: Fig. 5e): pixel sample
j's k = i x i emitter samples come from an i x i window of the ART lattice, one per cell,
read as one scrambled (0, 2)-sequence where it is precomputed."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

from art_core.device import DeviceTable, apply_symmetry, gather_pair, to_unit
from art_core.scramble import mix
from art_core.sequence import (
    depth_for,
    device_fixed,
    device_windows,
    sample_fixed,
    uniform_bits,
    window_stride,
    window_uniform_bits,
)

from . import ld, reference, zsobol
from .common import add_mod, hash4, in_cell, pow2
from .screen_order import SHARED_PERMUTATIONS


class LightWindows:
    """Per pixel (or, with ``screen_space``, per block of ``4^K_g`` pixels): the window's
    origin, cell shift and symmetry (``m_window``) and the group's index key, rotation
    and digital-shift keys (``m_group``), set on the sampler at :meth:`seed`; one index
    map and one shift for the whole group, so pixel sample j takes the same sample of
    every cell and the group moves as one set."""

    def __init__(self, cfg, film=None):
        self.cfg, self.film = cfg, film    # film: the film's construction (its cells, at 4^m)
        c, i = cfg, cfg.window_side
        self.levels = c.group_levels       # K_g: Morton levels of the blocks that share a window
        self.count = pow2(c.sample_count) << 2 * self.levels  # samples per window cell of the sequence
        # the window sequences' stride, where precomputed (multiclass: a sequence of the table's classes)
        fits = c.mode != "progressive" and c.projections == "nets" and not (
            c.mode == "multiclass" and self.count != c.table.classes)
        self.stride = window_stride(c.table, self.count, i) if fits else None
        self.bits = self._shift_bits()     # digits uniform above the group's shift

    def _shift_bits(self):
        """Digits a window tile's sample keeps below its cell's: uniform over the periodic
        environment (multiclass: over it and the symmetries, for every class; window
        sequences: over the windows)."""
        c, r, n = self.cfg, self.cfg.index_range, self.count
        if self.stride:
            b = c.window_side.bit_length() - 1
            if r and self.levels:  # the pixel's chunk is uniform too: every entry
                r = n
            classes = c.mode == "multiclass"
            return window_uniform_bits(c.table, n, c.window_side, r, self.stride, classes) - b if r else 0
        return uniform_bits(c.table, r, environment=True, per_class=c.mode == "multiclass",
                            projections=c.projections, count=pow2(c.sample_count))

    def seed(self, s) -> None:
        i, P = self.cfg.window_side, self.cfg.table.period
        P = -(-P // self.stride) if self.stride else P  # window origins

        def make(seed):
            w0, w1, g0, g1 = hash4(seed, mi.UInt32(reference.WINDOW_KEY))
            gx, gy = s._shift_keys(mix(g0 ^ ld.GROUP_KEY), mix(g1 ^ ld.GROUP_KEY), self.bits)
            # window origin in the periodic environment, or which precomputed window (x with
            # the symmetry in its low bits), and the cyclic shift of the cells
            return (mi.Vector4u((w0 >> 8) % P * 8 + (w0 & 7), (w1 >> 8) % P, (w0 >> 3) % i, (w1 >> 3) % i),
                    mi.Vector4u(g0, g1, gx, gy))
        K = self.levels
        seed_of = (lambda px: s._screen.block_seed(s, px, K, ld.GROUP_KEY)) if K else None
        s.m_window, s.m_group = s._per_pixel(make, seed_of)
        self.index(s)

    def index(self, s) -> None:
        """The sequence index every window tile gives pixel sample j (one map per group)."""
        s.m_group_index = s._scrambled_index(s.m_group.x, s.m_group.y, s.m_group_code)
        if self.levels:  # the pixel's chunk of its block's window sequence
            chunk = zsobol.index_code(s.m_group_code, self.levels, 0, mix(s.m_group.x ^ reference.SCREEN_KEY),
                                      SHARED_PERMUTATIONS)
            s.m_group_index = chunk * pow2(self.cfg.sample_count) + s.m_group_index

    def point(self, s, q):
        """Emitter sample ``q`` (a Python int or a UInt32): cell (q mod i, q div i) of the
        window, cyclically shifted per pixel (which dimension takes which cell is random,
        so every dimension is uniform on its own)."""
        i = self.cfg.window_side
        _, _, sx, sy = s.m_window
        wx, wy = add_mod(q % i, sx, i), add_mod(q // i, sy, i)
        if self.stride:
            return self.sequence_point(s, wx, wy)
        return self.tile_point(s, wx, wy)

    def sequence_point(self, s, wx, wy):
        """Cell ``(wx, wy)``'s sample of the precomputed window sequence (the window's
        digits lead: its 1D strata are 2^(m + 2b)), then the symmetry and the shift."""
        cfg, table, i, n = self.cfg, self.cfg.table, self.cfg.window_side, self.count
        ox, oy, _, _ = s.m_window
        b = i.bit_length() - 1
        Q = -(-table.period // self.stride)
        j = (((oy * Q + (ox >> 3)) * n + self.chunk(s)) * i + wy) * i + wx
        windows = device_windows(DeviceTable.get(table, mi.UInt32), n, i, self.stride, cfg.mode == "multiclass")
        X, Y = gather_pair(windows, j)
        g = s.m_group
        p = to_unit(X, Y, ox & 7, g.z >> b, g.w >> b, s._scramble(b + self.bits, g.x, g.y))
        return mi.Point2f(p.x, p.y)

    def chunk(self, s):
        """The chunk of the window sequence (k points, one per cell) that pixel sample j's
        group reads.  Where the film's N = 4^m samples are a net (16 ... 1024), the hashed
        Morton code of the film's cell (a, b) (Ahmed & Wonka's order, within the pixel):
        every aligned 2^l x 2^l block of film cells reads an aligned run of 4^l chunks, a
        net of 4^l k points, so film and light are stratified jointly.  Uniform: the
        film's cell is, and the hashed code is a bijection of the cells.  Elsewhere (and
        with ``screen_space``) the permuted index j."""
        cfg = self.cfg
        if not cfg.net_orthogonal or cfg.screen_blocks:
            return s.m_group_index
        if s._film_chunk is not None:  # computed at this trace's first light draw
            return s._film_chunk
        if s._film_cell is not None:  # the film's cell, from its draw in this trace
            a, b, _ = s._film_cell
        else:  # drawn again
            f0, f1, f2, _ = s._keys(mi.UInt32(0))
            chunk = self.film.screen.chunk(s, f0, film=True) if self.film.screen else None
            a, b = self.film.film_cell(s, f0, f1 & 7, chunk, s._scrambled_index(f1 >> 3, f2))
        chunk = zsobol.index_code(zsobol.morton(a, b), self.film.m, 0, mix(s.m_group.x ^ reference.FILM_ORDER_KEY))
        if s._film_cell is not None:
            s._film_chunk = chunk
        return chunk

    def tile_point(self, s, wx, wy):
        """Cell ``(wx, wy)``'s tile of the window cut from the periodic environment (for
        i <= 2 rho + 1 its columns and rows are factors of T: a window of the aperiodic
        lattice): the tile's sample j (tiled) or class j's point (multi-class), then the
        window's symmetry on the cell and the point within it, after the shift."""
        cfg, table, i, gbits = self.cfg, self.cfg.table, self.cfg.window_side, self.bits
        ox, oy, _, _ = s.m_window
        dev = DeviceTable.get(table, mi.UInt32)
        n = pow2(cfg.sample_count)
        b = i.bit_length() - 1    # the window's cells: 2^b
        sym_w, g = ox & 7, s.m_group
        ids = dev.periodic(table.period + i)
        wtile = dr.gather(mi.UInt32, ids, oy + wy) * table.m + dr.gather(mi.UInt32, ids, (ox >> 3) + wx)
        if cfg.mode == "tiled":
            X, Y = sample_fixed(table, wtile, s.m_group_index, depth=depth_for(table, n), check=False,
                                digits=s._digits(gbits), count=n, projections=cfg.projections)
        else:
            X, Y = device_fixed(dev, wtile, dr.minimum(s.m_sample_index, table.classes - 1), cfg.projections)
        if i == 1 << b:  # i = 2^b: the cell's digits lead the point's, all exact
            if b > 0:
                X, Y = (mi.UInt32(wx) << (32 - b)) | (X >> b), (mi.UInt32(wy) << (32 - b)) | (Y >> b)
            p = to_unit(X, Y, sym_w, g.z >> b, g.w >> b, s._scramble(b + gbits, g.x, g.y))
            return mi.Point2f(p.x, p.y)
        local = to_unit(X, Y, sym_w, g.z, g.w, s._scramble(gbits, g.x, g.y))
        # otherwise (c + local) / i in float, clamped into the cell (rounding must not cross its edge)
        cx, cy = apply_symmetry(mi.Float(wx), mi.Float(wy), sym_w, extent=float(i - 1))
        return mi.Point2f(in_cell(cx, local.x, i), in_cell(cy, local.y, i))
