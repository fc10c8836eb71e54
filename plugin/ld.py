"""Scrambled (0,2)-sequences: the first two Sobol dimensions with Owen scrambling.

Owen's nested uniform scrambling in the hash-based form of Burley (2020,
"Practical Hash-based Owen Scrambling", JCGT 9(4)), from :mod:`art_core.scramble`:
reverse the bits, apply the Laine-Karras permutation keyed by a seed, reverse back.
Every point of a scrambled sequence is uniform in [0,1)^2 and every prefix of ``2^m``
points is a (0, m, 2)-net.  NumPy references (``*_np``) and Dr.Jit versions (taking
their array type from the argument) compute identical bits.
"""

from __future__ import annotations

import numpy as np

from art_core.device import bits_to_float_np
from art_core.samples import SALT_1D, pixel_keys, pixel_seed_np
from art_core.scramble import (
    hash4_np,
    kensler_pow2_np,
    laine_karras,
    mul_hi_np,
    owen,
    owen_digits,
    owen_digits_np,
    owen_np,
    permute_kensler_np,
)
from art_core.sequence import SOBOL2, sobol_np

#: Hash input of the per-pixel keys of the light group's sequence.
GROUP_KEY = 0x6E0C1A55

__all__ = ["grouped_np", "GROUP_KEY", "sobol_bits_np", "owen_np", "owen_digits_np", "sobol_bits",
           "owen", "owen_digits", "laine_karras"]

_V1 = SOBOL2  # second Sobol dimension (first: the identity, bits reversed)


def sobol_bits_np(index, dim: int) -> np.ndarray:
    """32-bit fixed-point coordinates of points ``index`` of Sobol dimension 0 or 1."""
    return sobol_np(index, dim)


def sobol_bits(index, dim: int, nbits: int = 32):
    """Dr.Jit :func:`sobol_bits_np` for ``index < 2^nbits`` (UInt32 array)."""
    import drjit as dr
    if dim == 0:
        return dr.brev(index)
    UInt = type(index)
    y = dr.zeros(UInt, dr.width(index))
    for b in range(nbits):
        y ^= dr.select(((index >> b) & 1) != 0, UInt(_V1[b]), UInt(0))
    return y


def _index_np(j, n: int, key, rot) -> np.ndarray:
    """The samplers' ``_index`` of ``ld_grouped``: Kensler's hash (powers of two without cycle
    walking), then a rotation by ``rot``."""
    j = np.asarray(j, dtype=np.uint32)
    if n & (n - 1) == 0:
        return ((kensler_pow2_np(j, n, key).astype(np.uint64) + rot) & np.uint64(n - 1)).astype(np.uint32)
    return ((permute_kensler_np(j, n, key).astype(np.uint64) + mul_hi_np(rot, n)) % np.uint64(n)).astype(np.uint32)


def grouped_np(seed: int, pixel: int, count: int, light_samples: int, light_dimension: int, draws,
               scramble: str = "owen") -> list:
    """What ``ld_grouped`` delivers to ``pixel`` (sampler seed ``seed``, ``count`` samples per
    pixel) for each draw of ``draws`` ('1d' or '2d', in the order the integrator makes them):
    a list of ``(count,)`` or ``(count, 2)`` float32 arrays, bit for bit.

    2D draws ``light_dimension .. light_dimension + k - 1`` are the light group: pixel sample
    ``j``'s point ``j k + q`` of the pixel's scrambled (0, 2)-sequence; every other dimension
    is its own scrambled sequence, pixel sample ``j`` taking point ``pi(j)``.

    >>> light = grouped_np(1, 0, 4, 4, 1, ["2d"] * 5)[1:]      # film, then 4 light samples of 4 spp
    >>> x = np.concatenate(light)                               # the pixel's 16: a (0, 4, 2)-net
    >>> len(set((x[:, 0] * 16).astype(int))), len(set((x[:, 1] * 16).astype(int)))
    (16, 16)
    """
    k, j = max(1, light_samples), np.arange(count, dtype=np.uint32)
    g0, g1 = (np.uint32(h.reshape(())) for h in hash4_np(pixel_seed_np(seed, pixel), GROUP_KEY)[:2])

    def point(n, sx, sy):
        bx, by = sobol_np(n, 0), sobol_np(n, 1)
        if scramble == "owen":
            return np.stack([bits_to_float_np(owen_np(bx, sx)), bits_to_float_np(owen_np(by, sy))], -1)
        return np.stack([bits_to_float_np(bx ^ np.uint64(sx)), bits_to_float_np(by ^ np.uint64(sy))], -1)

    out = []
    for dim, kind in enumerate(draws):
        if kind == "1d":
            h0, h1, h2, _ = (np.uint32(h.reshape(())) for h in pixel_keys(seed, pixel, dim ^ SALT_1D))
            b = sobol_np(_index_np(j, count, h1, h2), 0)
            out.append(bits_to_float_np(owen_np(b, h0) if scramble == "owen" else b ^ np.uint64(h0)))
            continue
        q = dim - light_dimension
        if light_samples and 0 <= q < light_samples:
            out.append(point(j.astype(np.uint64) * np.uint64(k) + np.uint64(q), g0, g1))
        else:
            h0, h1, h2, h3 = (np.uint32(h.reshape(())) for h in pixel_keys(seed, pixel, dim))
            out.append(point(_index_np(j, count, h1, h2), h0, h3))
    return out
