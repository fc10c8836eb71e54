"""ZSobol: screen-space blue-noise error through a hierarchical ordering of pixels.

Ahmed & Wonka 2020, "Screen-Space Blue-Noise Diffusion of Monte Carlo Sampling
Error via Hierarchical Ordering of Pixels" (ACM TOG 39(6); pbrt-v4's
``ZSobolSampler``), written from the paper: the index of sample ``j`` of pixel
``(x, y)`` is the pixel's Morton code followed by the ``m = ceil(log2 spp)`` bits
of ``j``; each base-4 digit of it (from the top) goes through one of the 24
permutations of {0, 1, 2, 3}, chosen by a hash of the digits above it, of its
level and of the dimension (with an odd ``m`` the last bit is flipped by a hash
of the bits above it).  The result indexes one Owen-scrambled (0,2)-sequence per
dimension, one scramble per dimension for the whole image.  A digit's
permutation depends only on the digits above it, so the map is a bijection that
keeps aligned blocks: the ``4^k spp`` samples of an aligned ``2^k x 2^k`` pixel
block are one aligned block of the sequence, a (0, 2k + m, 2)-net, and
neighbouring blocks take complementary parts of it.  Each sample is uniform
(Owen scrambling with a uniform seed).

NumPy references (``*_np``, uint64 holding 32-bit values) and the Dr.Jit
versions compute identical bits.
"""

from __future__ import annotations

import itertools

import numpy as np

from art_core.device import bits_to_float
from art_core.scramble import mix
from art_core.scramble import mix_np as _mix32

from . import ld

__all__ = ["PERMUTATIONS", "index_bits", "morton_np", "index_np", "point_np", "dimension_key_np",
           "morton", "index", "index_code", "pack_permutation", "point", "dimension_key", "mix"]

_M32 = 0xFFFFFFFF


def pack_permutation(p) -> int:
    """A permutation of {0, 1, 2, 3} as four 2-bit entries (entry d at bits 2d).

    >>> PERMUTATIONS.index(pack_permutation((0, 1, 2, 3)))
    0
    """
    if sorted(p) != [0, 1, 2, 3]:
        raise ValueError(f"not a permutation of 0..3: {p}")
    return sum(v << (2 * d) for d, v in enumerate(p))


#: The 24 permutations of {0, 1, 2, 3}, packed.
PERMUTATIONS = tuple(pack_permutation(p) for p in itertools.permutations(range(4)))
_DIM_SALT, _LEVEL_SALT, _OWEN_Y = 0x55555555, 0x68E31DA4, 0xB5297A4D


def index_bits(width: int, height: int, spp: int):
    """``(levels, m)``: the Morton levels of the film (ceil(log2 max(width, height)))
    and the sample bits (ceil(log2 spp)); the index has ``2 levels + m <= 32`` bits."""
    levels = max(0, max(int(width), int(height)) - 1).bit_length()
    m = max(0, int(spp) - 1).bit_length()
    if 2 * levels + m > 32:
        raise ValueError(f"zsobol sampler: a {width} x {height} film at {spp} spp needs {2 * levels + m} index "
                         f"bits, more than 32")
    return levels, m


# ---- NumPy reference ---------------------------------------------------------------

def mix_np(x):
    """:func:`art_core.scramble.mix_np` (Wellons' lowbias32) on uint64 arrays holding 32-bit values."""
    return _mix32(np.asarray(x, dtype=np.uint64) & _M32).astype(np.uint64)


def morton_np(x, y):
    """Interleave the bits of 16-bit ``x`` (even bits) and ``y`` (odd bits)."""
    x, y = np.asarray(x, dtype=np.uint64), np.asarray(y, dtype=np.uint64)
    out = np.zeros(np.broadcast(x, y).shape, dtype=np.uint64)
    for b in range(16):
        out |= ((x >> np.uint64(b)) & np.uint64(1)) << np.uint64(2 * b)
        out |= ((y >> np.uint64(b)) & np.uint64(1)) << np.uint64(2 * b + 1)
    return out


def dimension_key_np(seed_hash, dim):
    """The per-dimension hash key (``seed_hash``: the sampler's per-render hash)."""
    return mix_np((np.uint64(seed_hash) ^ mix_np(np.uint64(dim) * np.uint64(_DIM_SALT) & _M32)) & _M32)


def index_np(x, y, j, levels, m, key, shared=()):
    """The permuted sequence index of sample ``j`` of pixel ``(x, y)`` (uint64);
    ``shared`` as for :func:`index_code`."""
    code = (morton_np(x, y) << np.uint64(m)) | np.asarray(j, dtype=np.uint64)
    total, low = 2 * levels + m, m & 1
    key = np.uint64(key)
    out = np.zeros_like(code)
    perms = np.array(PERMUTATIONS, dtype=np.uint64)
    for level, shift in enumerate(range(low, total, 2)):
        d = (code >> np.uint64(shift)) & np.uint64(3)
        salted = mix_np((key + np.uint64(shift * _LEVEL_SALT)) & _M32)
        if level < len(shared):
            digit = (np.uint64(shared[level]) >> (np.uint64(2) * d)) & np.uint64(3)
            digit ^= mix_np(salted) >> np.uint64(30)
            out |= digit << np.uint64(shift)
            continue
        higher = code >> np.uint64(shift + 2)
        h = mix_np(higher ^ salted)
        p = perms[((h >> np.uint64(8)) * np.uint64(24)) >> np.uint64(24)]
        out |= ((p >> (np.uint64(2) * d)) & np.uint64(3)) << np.uint64(shift)
    if low:
        out |= (code & np.uint64(1)) ^ (mix_np((code >> np.uint64(1)) ^ key) & np.uint64(1))
    return out


def point_np(n, key, dim2=True):
    """Point ``n`` of the dimension's Owen-scrambled (0,2)-sequence in [0, 1) (float
    64, the top 24 bits as the sampler delivers): x, and y if ``dim2``."""
    x = ld.owen_np(ld.sobol_bits_np(n, 0), key) >> np.uint64(8)
    if not dim2:
        return x * 2.0**-24
    y = ld.owen_np(ld.sobol_bits_np(n, 1), mix_np(np.uint64(key) ^ np.uint64(_OWEN_Y))) >> np.uint64(8)
    return x * 2.0**-24, y * 2.0**-24


# ---- Dr.Jit ------------------------------------------------------------------------

def morton(x, y):
    """Dr.Jit :func:`morton_np` (the usual magic-number bit spreading)."""
    def spread(v):
        v = (v | (v << 8)) & 0x00FF00FF
        v = (v | (v << 4)) & 0x0F0F0F0F
        v = (v | (v << 2)) & 0x33333333
        return (v | (v << 1)) & 0x55555555
    return spread(x & 0xFFFF) | (spread(y & 0xFFFF) << 1)


def dimension_key(seed_hash, dim):
    """Dr.Jit :func:`dimension_key_np`."""
    return mix(seed_hash ^ mix(dim * _DIM_SALT))


def index(x, y, j, levels, m, key):
    """Dr.Jit :func:`index_np` (``levels`` and ``m`` Python ints; the rest UInt32)."""
    return index_code((morton(x, y) << m) | j if m < 32 else j, levels, m, key)


def index_code(code, levels, m, key, shared=(), perms=None):
    """:func:`index` of the unpermuted index ``code`` (Morton code, then sample bits).
    ``shared``: permutations (packed as :data:`PERMUTATIONS`' entries) of the lowest
    ``len(shared)`` base-4 digits, the same under every parent, each followed by an XOR
    with a digit hashed from ``key`` and the level alone (so that each digit stays uniform).
    ``perms``: :data:`PERMUTATIONS` as a UInt32 array the caller holds (a sampler holds
    it as its own member, so that a frozen function sees it as an input)."""
    import drjit as dr
    UInt = type(key)
    total, low = 2 * levels + m, m & 1
    perms = UInt(PERMUTATIONS) if perms is None else perms
    out = UInt(0)
    for level, shift in enumerate(range(low, total, 2)):
        d = (code >> shift) & 3
        if level < len(shared):
            digit = ((UInt(shared[level]) >> (d << 1)) & 3) ^ (mix(mix(key + (shift * _LEVEL_SALT & _M32))) >> 30)
        else:
            higher = code >> (shift + 2) if shift + 2 < 32 else UInt(0)
            h = mix(higher ^ mix(key + (shift * _LEVEL_SALT & _M32)))
            digit = (dr.gather(UInt, perms, ((h >> 8) * 24) >> 24) >> (d << 1)) & 3
        out |= digit << shift
    if low:
        out |= (code & 1) ^ (mix((code >> 1) ^ key) & 1)
    return out


def point(n, key, nbits, Float, dim2=True):
    """Dr.Jit :func:`point_np` for ``n < 2^nbits``."""
    x = bits_to_float(ld.owen(ld.sobol_bits(n, 0), key), Float)
    if not dim2:
        return x
    return x, bits_to_float(ld.owen(ld.sobol_bits(n, 1, max(1, nbits)), mix(key ^ _OWEN_Y)), Float)
