"""Scrambled (0,2)-sequences: the first two Sobol dimensions with Owen scrambling.

Owen's nested uniform scrambling in the hash-based form of Burley (2020,
"Practical Hash-based Owen Scrambling", JCGT 9(4)): reverse the bits, apply the
Laine-Karras permutation keyed by a seed, reverse back.  Every point of a
scrambled sequence is uniform in [0,1)^2 and every prefix of ``2^m`` points is a
(0, m, 2)-net.  NumPy references (``*_np``) and Dr.Jit versions (taking their
array type from the argument) compute identical bits.
"""

from __future__ import annotations

import numpy as np

from art_core.sequence import SOBOL2, reverse_bits_np, sobol_np

__all__ = ["sobol_bits_np", "owen_np", "owen_digits_np", "sobol_bits", "owen", "owen_digits", "laine_karras", "to_unit"]

_LK = (0x6C50B47C, 0xB82F1E52, 0xC7AFE638, 0x8D22F6E6)
_M32 = 0xFFFFFFFF


_V1 = SOBOL2  # second Sobol dimension (first: the identity, bits reversed)


def _brev_np(x):
    return reverse_bits_np(np.asarray(x, dtype=np.uint64) & _M32, 32)


def sobol_bits_np(index, dim: int) -> np.ndarray:
    """32-bit fixed-point coordinates of points ``index`` of Sobol dimension 0 or 1."""
    return sobol_np(index, dim)


def owen_np(bits, seed) -> np.ndarray:
    """Nested uniform scramble (Burley's hash) of 32-bit fixed-point ``bits``."""
    x = _brev_np(bits)
    x = (x + np.asarray(seed, dtype=np.uint64)) & _M32
    for c in _LK:
        x ^= (x * np.uint64(c)) & _M32
    return _brev_np(x)


def _digit_mask(first: int, last: int) -> int:
    """The 32-bit mask of binary digits ``first .. last-1`` (digit 0 the leading one)."""
    if not 0 <= int(first) <= 32 or not 0 <= int(last) <= 32:
        raise ValueError(f"digits must be in [0, 32], got {first}, {last}")
    top = lambda d: (_M32 << (32 - int(d))) & _M32
    return top(last) & ~top(first) & _M32


def owen_digits_np(bits, first: int, last: int, seed) -> np.ndarray:
    """:func:`owen_np` on the digits ``first .. last-1`` of 32-bit ``bits`` alone: the
    others stay, and the flip of each scrambled digit is nested on the whole prefix
    above it.  For a uniform 32-bit ``seed`` the scrambled digits are uniform whatever
    ``bits`` is, and values that share their first ``d`` digits still do (every
    stratum, and so every net, survives).

    >>> int(owen_digits_np(0xC0000000, 2, 8, 12345)) >> 30     # the first two digits stay
    3
    """
    b = np.asarray(bits, dtype=np.uint64) & _M32
    mask = np.uint64(_digit_mask(first, last))
    return (b & ~mask & np.uint64(_M32)) | (owen_np(b, seed) & mask)


def owen_digits(bits, first: int, last: int, seed):
    """Dr.Jit :func:`owen_digits_np`."""
    mask = _digit_mask(first, last)
    return (bits & (_M32 ^ mask)) | (owen(bits, seed) & mask)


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


def laine_karras(x, seed):
    """The Laine-Karras permutation: an Owen scramble of the bit-reversed value."""
    x = x + seed
    for c in _LK:
        x ^= x * c
    return x


def owen(bits, seed):
    """Dr.Jit :func:`owen_np`."""
    import drjit as dr
    return dr.brev(laine_karras(dr.brev(bits), seed))


def to_unit(bits, Float):
    """32-bit fixed point -> float32 in [0, 1) (the top 24 bits, exactly)."""
    return Float(bits >> 8) * (2.0**-24)
