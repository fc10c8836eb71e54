"""Several emitters (``emitter_count``): Mitsuba picks one of n emitters with the light
sample's x and reuses ``n x - index``, so the light group's x offsets form a lattice
where n does not divide its strata (:func:`art_core.samples.split_strata`)."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

from art_core.samples import SPLIT

from .common import in_cell


class EmitterLattice:
    """The light group's x offset inside each of its ``M = cfg.split_strata`` strata is
    one u per pixel, ``(floor(M x) + u) / M``.  Uniform: the stratum is (x is), and u is
    uniform and independent of it.  M is a power of two where it applies to a net:
    ``floor(M x)`` is exact."""

    def __init__(self, cfg):
        self.cfg = cfg
        self.strata = cfg.split_strata
        self.first, self.count = cfg.light_dimension, max(cfg.light_samples, 1)

    def in_light_group(self, s, dim):
        """Whether ``dim`` is in the light group: a bool where the dimension is known
        while tracing, else a mask."""
        a, k = self.first, self.count
        if s._known is not None:
            return a <= s._known < a + k
        return (dim >= a) & (dim < a + k)

    def offset(self, s, dim):
        """The lattice offset u in [0, 1): a TEA of the pixel's seed and the salted
        dimension (in the grouped modes the group's first), independent of the keys that
        place the samples."""
        cfg = self.cfg
        key = mi.UInt32(cfg.light_dimension) if cfg.grouped and cfg.light_samples > 1 else dim
        return mi.Float(s._keys(key, SPLIT)[0] >> 8) * (2.0**-24)

    def apply(self, s, p, dim):
        """Point ``p`` of dimension ``dim``, its x on the lattice inside the light group."""
        mask = self.in_light_group(s, dim)
        if mask is False:
            return p
        M = self.strata
        x = in_cell(dr.floor(p.x * M), self.offset(s, dim), M)
        return mi.Point2f(x if mask is True else dr.select(mask, x, p.x), p.y)
