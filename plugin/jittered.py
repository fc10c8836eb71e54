"""Counts that are not powers of two: correlated multi-jittered sets whose sub-strata
permutations come from a random window of the ART lattice, the film paired with later
dimensions through a Bose orthogonal array at prime squares."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

from art_core.device import ONE_MINUS, DeviceTable
from art_core.samples import (
    JITTER,
    OA_PAIR,
    OA_PERM_X,
    OA_PERM_Y,
    OA_X,
    OA_Y,
    OFFSET_X,
    OFFSET_Y,
    STRATA_Y,
    offset_order_np,
)
from art_core.scramble import mix
from art_core.sequence import device_strata

from .common import add_mod, in_cell


class MultiJittered:
    """Dimension ``dim`` for N = s t samples (Kensler 2013, "Correlated Multi-Jittered
    Sampling"): pixel sample j takes cell pi(j) = (cx, cy) of the s x t cells,
    x-sub-stratum rho_x[cy] + tau_x (mod t) of its column and y-sub-stratum rho_y[cx] +
    tau_y (mod s) of its row (rho from a window of the lattice,
    :func:`art_core.sequence.window_strata_np`), jittered within the 1/N x 1/N sub-cell,
    then a symmetry of the square.  Uniform: the cell is uniform (pi(j) is), the rotations
    tau make the sub-strata uniform and independent of it, the jitter the position within
    them; every symmetry maps strata onto strata."""

    def __init__(self, cfg, emitters=None):
        self.cfg = cfg
        (self.s, self.t, self.stride), self.N = cfg.strata, cfg.sample_count
        self.emitters = emitters            # the emitter lattice, where the light group has one
        self.sigma = mi.UInt32(offset_order_np(self.N))  # the strata's radical-inverse order

    def point(self, s, dim):
        cfg, N, S, t = self.cfg, self.N, self.s, self.t
        h0, h1, h2, h3 = s._keys(dim, known=s._known)
        c = s._index(h1 >> 3, h2)
        if cfg.orthogonal:
            c = dr.select((dim == 0) | (dim > cfg.paired_dimensions), c, self.orthogonal_cell(s, dim, h2))
        cy = c // S
        cx = c - cy * S
        F = device_strata(DeviceTable.get(cfg.progressive_table, mi.UInt32), S, t, self.stride)
        W = dr.width(F) // (S + t)  # the windows kept (window_strata_np)
        w = (h0 % W) * (S + t)
        a, b = dr.gather(mi.UInt32, F, w + cy), dr.gather(mi.UInt32, F, w + t + cx)
        tx, ty, dx, dy = self.randomization(h0, h3, c)
        a, b = add_mod(a, tx, t), add_mod(b, ty, S)
        gx, gy = cx * t + a, cy * S + b  # the 1D strata of N, one sample each
        sym = h1 & 7
        if S == t:
            swap = (sym & 4) != 0
            gx, gy, dx, dy = (dr.select(swap, gy, gx), dr.select(swap, gx, gy),
                              dr.select(swap, dy, dx), dr.select(swap, dx, dy))
        gx = dr.select((sym & 1) != 0, N - 1 - gx, gx)
        gy = dr.select((sym & 2) != 0, N - 1 - gy, gy)
        mask = self.emitters.in_light_group(s, dim) if self.emitters else False
        if cfg.randomize != "none" and "stratum_offsets" not in cfg.ablate:
            # the offsets inside the 1D strata: sub-stratum sigma(g) + r of N (the strata's
            # radical-inverse order, uniformly rotated per axis), as a net's ranked offsets
            if mask is not True:  # (x's is replaced by the emitter lattice's in the light group)
                ix = add_mod(dr.gather(mi.UInt32, self.sigma, gx), dr.mul_hi(mix(h2 ^ OFFSET_X), mi.UInt32(N)), N)
                dx = (mi.Float(ix) + dr.minimum(dx, float(ONE_MINUS))) * (1.0 / N)
            iy = add_mod(dr.gather(mi.UInt32, self.sigma, gy), dr.mul_hi(mix(h2 ^ OFFSET_Y), mi.UInt32(N)), N)
            dy = (mi.Float(iy) + dr.minimum(dy, float(ONE_MINUS))) * (1.0 / N)
        if mask is not False:  # a light dimension's lattice offset (see EmitterLattice)
            u = self.emitters.offset(s, dim)
            dx = u if mask is True else dr.select(mask, u, dx)
        return mi.Point2f(in_cell(mi.Float(gx), dx, N), in_cell(mi.Float(gy), dy, N))

    def orthogonal_cell(self, s, dim, key):
        """The cell ``cy * S + cx`` of pixel sample j in dimension ``dim`` >= 1 when N = S^2,
        S an odd prime: two columns of the Bose orthogonal array OA(S^2, S + 1, S, 2) over
        the film's cell (a, b) (Jarosz et al. 2019, "Orthogonal Array Sampling for Monte
        Carlo Rendering"), their values permuted per pixel and dimension:
        cx = pi(a + l b) + u, cy = pi'(a + (l + 1) b) + v (mod S), l = 2k + 1 for the k-th
        of the (S - 1) / 2 disjoint column pairs, one to each of dimensions 1 .. (S - 1) / 2
        from a random start per pixel (later ones pair at random).  Uniform: the film's
        cell is, and the shifts u, v make (cx, cy) uniform and independent of it."""
        S = self.s
        f0, f1, f2, _ = s._keys(mi.UInt32(0))
        c0 = s._index(f1 >> 3, f2)  # the film's cell, as point() gives it
        b = c0 // S
        a = c0 - b * S
        q = (S - 1) // 2
        k = (dim - 1 + dr.mul_hi(mix(f0 ^ OA_PAIR), mi.UInt32(q))) % q
        lam = 2 * k + 1
        u, v = dr.mul_hi(mix(key ^ OA_X), mi.UInt32(S)), dr.mul_hi(mix(key ^ OA_Y), mi.UInt32(S))
        # the column values permuted per (pixel, dimension), then shifted: a linear array
        # lines film and light strata up along lines, as a penumbra's edge does
        cx, cy = (a + lam * b) % S, (a + (lam + 1) * b) % S
        if "oa_permutation" not in self.cfg.ablate:
            cx = mi.permute_kensler(cx, S, mix(key ^ OA_PERM_X))
            cy = mi.permute_kensler(cy, S, mix(key ^ OA_PERM_Y))
        cx, cy = add_mod(cx, u, S), add_mod(cy, v, S)
        return cy * S + cx

    def randomization(self, h0, h3, c):
        """The rotations (tau_x mod t, tau_y mod s) of the sub-strata and the jitter of
        one sample; none with ``randomize='none'`` (offsets centred: finite, biased)."""
        if self.cfg.randomize == "none":
            return mi.UInt32(0), mi.UInt32(0), mi.Float(0.5), mi.Float(0.5)
        return (dr.mul_hi(h3, mi.UInt32(self.t)), dr.mul_hi(mix(h3 ^ STRATA_Y), mi.UInt32(self.s)),
                jitter(h0, c), jitter(h0 ^ STRATA_Y, c))

    def draw_1d(self, s, dim, keys):
        """A 1D draw: stratum pi(j) of N, jittered (odd N: inside one random quarter of
        it, so frac(4u) fills the N strata too); the film's array cell read as the N
        strata where the dimensions are paired."""
        h0, h1, h2, h3 = keys
        N, c = self.N, s._index(h1, h2)
        if self.cfg.orthogonal:
            S = self.s
            oc = self.orthogonal_cell(s, dim, h2)
            c = dr.select((dim == 0) | (dim > self.cfg.paired_dimensions), c, (oc % S) * S + oc // S)
        u = jitter(h0, c)
        if N % 2:
            u = (mi.Float(h3 >> 30) + u) * 0.25
        return in_cell(mi.Float(c), u, N)


def jitter(key, c):
    """A uniform offset in [0, 1) per sample: a hash of the sequence's key and cell."""
    return mi.Float(mix(mix(key ^ JITTER) + c) >> 8) * (2.0**-24)
