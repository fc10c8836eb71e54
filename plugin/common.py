"""Small Dr.Jit helpers every construction shares: the per-dimension hashes, the index
permutations, modular sums and the cell-safe float conversion."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

from art_core.device import ONE_MINUS, below
from art_core.samples import pow2  # noqa: F401  (the plugin's, from its one home)
from art_core.scramble import mix

from . import ld


def hash4(seed, dim, salt=0):
    """Four 32-bit hashes of (seed, dimension): one TEA (Mitsuba's) and two cheap mixes."""
    h0, h1 = mi.sample_tea_32(seed, dim ^ salt if salt else dim)
    h2 = mix(h0 ^ (h1 * 0x9E3779B9))
    return h0, h1, h2, mix(h2 ^ 0x85EBCA6B)


def owen_index(i, n: int, p):
    """A nested uniform scramble of the log2(n) digits of index ``i`` (n a power of two)
    keyed by ``p``: Burley's hash-based Owen scrambling of ``i / n`` read back as an index."""
    m = (n - 1).bit_length()
    if m == 0:
        return i & 0
    return ld.owen(i << (32 - m), p) >> (32 - m)


def add_mod(a, b, i):
    """``(a + b) mod i`` for ``a, b < i``."""
    c = a + b
    return dr.select(c >= i, c - i, c)


def in_cell(c, local, i):
    """``(c + local) / i`` for cell ``c`` of ``i``, kept below the cell's upper edge."""
    g = (c + dr.minimum(local, float(ONE_MINUS))) / i
    return dr.minimum(dr.minimum(g, below((c + 1.0) / i)), float(ONE_MINUS))


def code_mixed(key, code, constant: int):
    """A key mixed with a pixel's Morton ``code`` in its block (every pixel its own order)."""
    return mix(key ^ (code * constant))
