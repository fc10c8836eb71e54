"""``screen_space='keys'``: every pixel keeps one of ``art``'s own sets; its digital shift
comes from an optimized key texture (:mod:`art_core.screen_keys`; Heitz et al. 2019).

A count's texture fixes the set's shape (a tile and symmetry, or for ``sobol_keys`` an
Owen scramble of a Sobol net).  In each dimension pixel ``p`` XORs the shape with
``texel(p + o) << 25``, ``o`` a toroidal offset hashed per dimension and render seed, and
keeps its own index permutation, orthogonal-array pairing and randomization of the
digits from :data:`~art_core.screen_keys.KEY_DIGITS` down.  Every sample is uniform: the
texture is a permutation of the shifts, and the offset is uniform.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from art_core.screen_keys import KEY_DIGITS, LOW_DIGITS, OFFSET_SALT, SIDE, load_keys

from .common import hash4


def texture_offset(base_hash, dim):
    """Dimension ``dim``'s toroidal offset ``(ox, oy)`` into the texture (any uint32 array kind)."""
    g0, g1, _, _ = hash4(base_hash, dim, OFFSET_SALT)
    return g0 & (SIDE - 1), g1 & (SIDE - 1)


class ScreenKeys:
    """The texture of the configuration's count, its shape, and each lane's texel
    ``m_texel`` (``x mod 128 | (y mod 128) << 7``, set at :meth:`seed`)."""

    def __init__(self, cfg, base: str = "art"):
        self.cfg = cfg
        keys = load_keys(base, cfg.sample_count)
        self.shape = keys.shape
        self.texture = mi.UInt32(keys.texture.ravel().astype(np.uint32))

    def seed(self, s) -> None:
        """The film must number the lanes: each lane's texel."""
        w = max(s._check_film(f"{self.cfg.plugin} sampler: screen_space='keys'"), 1)
        px = s._lane_pixel
        s.m_texel = ((px % w) & (SIDE - 1)) | (((px // w) & (SIDE - 1)) << KEY_DIGITS)

    def shift(self, s, dim, kx=0, ky=0):
        """The pixel's shift keys ``(kx, ky)`` in dimension ``dim``: its texel's leading
        digits over the per-pixel keys' digits below them (``kx``, ``ky``)."""
        ox, oy = texture_offset(s._base_hash, dim)
        t = s.m_texel
        texel = ((t + ox) & (SIDE - 1)) | ((((t >> KEY_DIGITS) + oy) & (SIDE - 1)) << KEY_DIGITS)
        v = dr.gather(mi.UInt32, self.texture, texel)
        top = 32 - KEY_DIGITS
        return (((v & (SIDE - 1)) << top) | (kx & LOW_DIGITS),
                ((v >> KEY_DIGITS) << top) | (ky & LOW_DIGITS))
