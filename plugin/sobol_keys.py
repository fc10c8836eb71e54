"""``sobol_keys``: the yardstick of ``art_keys`` -- Owen-scrambled Sobol nets with the same
screen-space keys (Heitz et al. 2019, "A Low-Discrepancy Sampler that Distributes Monte
Carlo Errors as a Blue Noise in Screen Space", here with digital-shift keys), so that a
comparison of the two isolates ART's sets.

Its pool holds Owen scrambles of the first two Sobol dimensions, each with a texture built
by the same optimizer (:func:`art_core.screen_keys.build_keys` with base ``'sobol'``).  In
each dimension the render draws an entry and a symmetry; pixel ``p`` takes the first ``N``
points in its own hashed order, XORs them with its texel's shift and scrambles their digits
from :data:`~art_core.screen_keys.KEY_DIGITS` down.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

from art_core.device import bits_to_float, to_unit
from art_core.samples import OWEN_X, OWEN_Y, SALT_1D
from art_core.scramble import mix
from art_core.screen_keys import KEY_DIGITS

from . import ld
from .config import SobolKeysConfig
from .pixel import PixelSampler
from .screen_keys import ScreenKeys


class SobolKeysSampler(PixelSampler):
    r"""
    .. _sampler-sobol_keys:

    Owen-scrambled Sobol with screen-space keys (:monosp:`sobol_keys`)
    -------------------------------------------------------------------

    The yardstick of ``art_keys``: optimized digital-shift keys, built the same way, over
    an Owen-scrambled Sobol (0, 2)-net.  Every sample is uniform (the texture is a
    permutation of the shifts).

    .. pluginparameters::

     * - sample_count
       - |int|
       - Pixel samples per pixel: 1, 2, 4, 8, 16, 32 or 64 (default: 4).
     * - seed
       - |int|
       - Seed offset (default: 0).
     * - film_width, film_height
       - |int|
       - The film's crop size; 0 = unset (default), filled by ``mitsuba_art.load_file``.
     * - samples_per_pass
       - |int|
       - As for ``art``.
    """

    #: Its texture is uploaded at the first seed, which a frozen recording cannot take as an input.
    freezable = False

    def __init__(self, props=None, config=None):
        props = mi.Properties() if props is None else props
        PixelSampler.__init__(self, props, config or SobolKeysConfig.from_properties(props, mi.is_spectral))
        self.m_texel = mi.UInt32(0)

    def _state(self) -> tuple[str, ...]:
        return PixelSampler._state(self) + ("m_texel",)

    @property
    def _texture(self) -> ScreenKeys:
        if self.__dict__.get("_texture_count") != self.cfg.sample_count:
            self.__dict__["_texture_value"] = ScreenKeys(self.cfg, "sobol")
            self.__dict__["_texture_count"] = self.cfg.sample_count
        return self.__dict__["_texture_value"]

    def _seed_group(self):
        self._texture.seed(self)

    def next_1d(self, active: bool | dr.auto.ad.Bool = True) -> dr.auto.ad.Float:
        dim = self._next_dimension("1d")
        h0, h1, h2, _ = self._keys(dim, SALT_1D, known=self._known)
        return bits_to_float(ld.owen(ld.sobol_bits(self._index(h1, h2), 0), h0), mi.Float)

    def next_2d(self, active: bool | dr.auto.ad.Bool = True) -> mi.Point2f:
        dim = self._next_dimension("2d")
        h0, h1, h2, h3 = self._keys(dim, known=self._known)
        i = self._index(h1, h2)
        (sx, sy), sym, kx, ky = self._texture.draw(self, dim)
        nbits = max(1, (self.cfg.sample_count - 1).bit_length())
        X, Y = ld.owen(ld.sobol_bits(i, 0), sx), ld.owen(ld.sobol_bits(i, 1, nbits), sy)
        p = to_unit(X, Y, sym, kx, ky, lambda X, Y: (ld.owen_digits(X, KEY_DIGITS, 32, mix(h0 ^ OWEN_X)),
                                                     ld.owen_digits(Y, KEY_DIGITS, 32, mix(h3 ^ OWEN_Y))))
        return mi.Point2f(p.x, p.y)

    def to_string(self) -> str:
        c = self.cfg
        return (f"SobolKeysSampler[\n  sample_count = {c.sample_count},\n  film = {c.film_width} x "
                f"{c.film_height},\n  seed = {c.seed}\n]")
