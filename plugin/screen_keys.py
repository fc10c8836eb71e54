"""``screen_space='keys'``: every pixel keeps ``art``'s own set; its digital shift comes from
an optimized key texture (:mod:`art_core.screen_keys`; Heitz et al. 2019).

Per dimension and render seed the image shares one tile, symmetry, toroidal texture
offset and uniform 32-digit shift ``delta`` (keys ``g0 .. g3``, :func:`dimension_keys`);
pixel ``p`` XORs its set with ``texel(p + offset) << 25`` and ``delta``, and keeps its own
index permutation, orthogonal-array pairing and nested scramble of the digits from
:data:`~art_core.screen_keys.KEY_DIGITS` down.  Every sample is uniform: ``delta`` is.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from art_core.scramble import mix
from art_core.screen_keys import KEY_DIGITS, SIDE, load_keys

from .common import hash4

#: Hash input of a dimension's image-wide keys, and of its texture offset.
KEYS_SALT, OFFSET_KEY = 0x2545F491, 0x6A09E667


def dimension_keys(base_hash, dim):
    """The image-wide keys ``(g0, g1, g2, g3)`` of dimension ``dim`` (any uint32 array kind)."""
    return hash4(base_hash, dim, KEYS_SALT)


class ScreenKeys:
    """The texture of the configuration's count and each lane's texel ``m_texel``
    (``x mod 128 | (y mod 128) << 7``, set at :meth:`seed`)."""

    def __init__(self, cfg, base: str = "art"):
        self.cfg = cfg
        self.texture = mi.UInt32(load_keys(base, cfg.sample_count).texture.ravel().astype(np.uint32))

    def seed(self, s) -> None:
        """The film must number the lanes: each lane's texel."""
        w = max(s._check_film("art sampler: screen_space='keys'"), 1)
        px = s._lane_pixel
        s.m_texel = ((px % w) & (SIDE - 1)) | (((px // w) & (SIDE - 1)) << KEY_DIGITS)

    def shape(self, s, dim):
        """Dimension ``dim``'s image-wide shape keys ``(g0, g1)`` (``art``: the tile key and,
        in its low 3 bits, the symmetry; ``sobol_keys``: the Owen seeds) and the pixel's
        full shift keys ``(kx, ky)``: its texel's shift XOR the image's ``delta``."""
        g0, g1, g2, g3 = dimension_keys(s._base_hash, dim)
        o = mix(g0 ^ OFFSET_KEY)
        t = s.m_texel
        texel = ((t + o) & (SIDE - 1)) | ((((t >> KEY_DIGITS) + (o >> 16)) & (SIDE - 1)) << KEY_DIGITS)
        v = dr.gather(mi.UInt32, self.texture, texel)
        top = 32 - KEY_DIGITS
        return g0, g1, ((v & (SIDE - 1)) << top) ^ g2, ((v >> KEY_DIGITS) << top) ^ g3
