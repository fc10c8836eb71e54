"""``screen_space``: blocks of pixels share one randomized ART sequence per dimension,
each pixel a chunk of it in a hashed Morton order (Ahmed & Wonka 2020, "Screen-Space
Blue-Noise Diffusion of Monte Carlo Sampling Error via Hierarchical Ordering of Pixels")."""

from __future__ import annotations

from art_core.samples import pixel_seed
from art_core.scramble import mix

from . import reference, zsobol

#: The permutations of the two lowest Morton digits (light dimensions; the film at 1 spp).
SHARED_PERMUTATIONS, FILM_PERMUTATIONS = reference.SHARED_PERMUTATIONS, reference.FILM_PERMUTATIONS


class ScreenOrder:
    """The pixel's place in its block: its Morton code ``m_block_code`` in the block of
    ``2^K x 2^K`` pixels (``K = cfg.screen_levels``) and ``m_group_code`` in the light
    group's block (``cfg.group_levels``), set on the sampler at :meth:`seed`."""

    def __init__(self, cfg):
        self.cfg = cfg
        self.levels, self.group_levels = cfg.screen_levels, cfg.group_levels

    def block_seed(self, s, pixel, K: int, salt: int = 0):
        """The hash of the 2^K x 2^K block of pixels that holds ``pixel``."""
        w = max(self.cfg.film_width, 1)
        x, y = pixel % w, pixel // w
        return pixel_seed(s._base_hash ^ salt, (y >> K) * ((w + (1 << K) - 1) >> K) + (x >> K))

    def seed(self, s) -> None:
        """The film must number the lanes; each lane's Morton codes in its blocks."""
        w = s._check_film("art sampler: screen_space")
        px = s._lane_pixel
        x, y = px % max(w, 1), px // max(w, 1)
        mask, gmask = (1 << self.levels) - 1, (1 << self.group_levels) - 1
        s.m_block_code = zsobol.morton(x & mask, y & mask)
        s.m_group_code = zsobol.morton(x & gmask, y & gmask)

    def chunk(self, s, key, film: bool = False):
        """This lane's pixel's chunk in its block's sequence for the dimension keyed by
        ``key``: its Morton code, every base-4 digit permuted by a hash of the digits above
        it, the lowest two by one 4 x 4 tile under every parent (every 2 x 2 and 4 x 4
        window of pixels, aligned or not, holds every chunk residue mod 4 and 16):
        :data:`SHARED_PERMUTATIONS`, or in the ``film`` :data:`FILM_PERMUTATIONS` at one
        sample per pixel and none at more.  Uniform over the block's 4^K chunks."""
        tile = (FILM_PERMUTATIONS if self.cfg.sample_count == 1 else ()) if film else SHARED_PERMUTATIONS
        return zsobol.index_code(s.m_block_code, self.levels, 0, mix(key ^ reference.SCREEN_KEY), tile)
