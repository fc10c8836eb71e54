"""``screen_space='keys'``: every pixel keeps one of ``art``'s own sets; its digital shift
comes from an optimized key texture (:mod:`art_core.screen_keys`; Heitz et al. 2019).

A count's file holds a pool of shapes (tiles, or for ``sobol_keys`` Owen scrambles of a
Sobol net) and their textures.  In each dimension the render draws a pool entry and a
symmetry, and pixel ``p`` XORs that set with ``texel(p + o) << 25`` (its axes exchanged
where the symmetry swaps), ``o`` a toroidal offset; all three are hashed per dimension and
render seed.  The pixel keeps its own index permutation, orthogonal-array pairing and
randomization of the digits from :data:`~art_core.screen_keys.KEY_DIGITS` down.  Every
sample is uniform: each texture is a permutation of the shifts, and the offset is uniform.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from art_core.screen_keys import KEY_DIGITS, LOW_DIGITS, OFFSET_SALT, SIDE, load_keys

from .common import hash4


def pool_draw(base_hash, dim, pool: int):
    """Dimension ``dim``'s toroidal offset ``(ox, oy)``, pool entry and symmetry (any uint32
    array kind): one hash of the render seed and the dimension."""
    g0, g1, g2, g3 = hash4(base_hash, dim, OFFSET_SALT)
    return g0 & (SIDE - 1), g1 & (SIDE - 1), g2 % pool, g3 & 7


class ScreenKeys:
    """The pool of the configuration's count (shapes, and textures: shape ``j``'s is
    ``j mod`` their number), and each lane's texel
    ``m_texel`` (``x mod 128 | (y mod 128) << 7``, set at :meth:`seed`)."""

    def __init__(self, cfg, base: str = "art"):
        self.cfg = cfg
        keys = load_keys(base, cfg.sample_count)
        self.pool, self.maps = len(keys.shapes), keys.texture.shape[0]
        self.shapes = [mi.UInt32(np.array([sh[k] for sh in keys.shapes], dtype=np.uint32))
                       for k in range(len(keys.shapes[0]))]
        self.texture = mi.UInt32(keys.texture.ravel().astype(np.uint32))

    def seed(self, s) -> None:
        """The film must number the lanes: each lane's texel."""
        w = max(s._check_film(f"{self.cfg.plugin} sampler: screen_space='keys'"), 1)
        px = s._lane_pixel
        s.m_texel = ((px % w) & (SIDE - 1)) | (((px // w) & (SIDE - 1)) << KEY_DIGITS)

    def shape(self, s, dim):
        """Dimension ``dim``'s set: its pool entry's shape (a tuple of UInt32) and symmetry."""
        _, _, j, sym = pool_draw(s._base_hash, dim, self.pool)
        return self._entry(j), sym

    def _entry(self, j):
        return tuple(dr.gather(mi.UInt32, c, j) for c in self.shapes)

    def draw(self, s, dim, kx=0, ky=0):
        """Dimension ``dim``'s shape, symmetry and the pixel's shift keys ``(kx, ky)``: its
        texel's leading digits (exchanged where the symmetry swaps) over the per-pixel
        keys' digits below them (``kx``, ``ky``)."""
        ox, oy, j, sym = pool_draw(s._base_hash, dim, self.pool)
        t = s.m_texel
        texel = ((t + ox) & (SIDE - 1)) | ((((t >> KEY_DIGITS) + oy) & (SIDE - 1)) << KEY_DIGITS)
        v = dr.gather(mi.UInt32, self.texture, (j % self.maps) * (SIDE * SIDE) + texel)
        tx, ty = v & (SIDE - 1), v >> KEY_DIGITS
        swap = (sym & 4) != 0
        tx, ty = dr.select(swap, ty, tx), dr.select(swap, tx, ty)
        top = 32 - KEY_DIGITS
        return self._entry(j), sym, (tx << top) | (kx & LOW_DIGITS), (ty << top) | (ky & LOW_DIGITS)
