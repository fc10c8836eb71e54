"""Hashes and scrambles of 32-bit digits: the sampler's randomization, NumPy and Dr.Jit alike.

* :func:`mix` -- a 32-bit integer hash (Wellons' lowbias32);
* :func:`tea_np` -- Mitsuba's ``sample_tea_32`` (Zafar et al., "GPU Random Numbers via
  the Tiny Encryption Algorithm"), and :func:`hash4_np`, the four keys the samplers
  derive from it per (pixel, dimension);
* :func:`kensler_pow2` and :func:`permute_kensler_np` -- Kensler's hashed permutations
  ("Correlated Multi-Jittered Sampling", Pixar 2013), the first without cycle walking
  (power-of-two lengths), the second Mitsuba's ``permute_kensler``;
* :func:`owen_np` / :func:`owen` -- Owen's nested uniform scramble in the hash-based form
  of Burley (2020, "Practical Hash-based Owen Scrambling", JCGT 9(4)): reverse the bits,
  apply the Laine-Karras permutation keyed by a seed, reverse back; :func:`owen_digits_np`
  / :func:`owen_digits` on a range of digits alone; :func:`owen_index_np`, a nested
  scramble of an index's digits.

:func:`mix` and :func:`kensler_pow2` are written once for both array kinds (uint32
NumPy arrays and Dr.Jit UInt32 arrays wrap alike); the other NumPy references (``*_np``)
compute the bits of their Dr.Jit counterparts.
"""

from __future__ import annotations

import numpy as np

__all__ = ["mix", "mix_np", "tea_np", "hash4_np", "mul_hi_np", "kensler_pow2", "kensler_pow2_np",
           "permute_kensler_np", "owen_np", "owen_digits_np", "owen_index_np", "owen", "owen_digits",
           "laine_karras", "digit_mask", "reverse_bits_np"]

_LK = (0x6C50B47C, 0xB82F1E52, 0xC7AFE638, 0x8D22F6E6)
_M32 = 0xFFFFFFFF


def _u32(x) -> np.ndarray:
    return np.asarray(np.asarray(x, dtype=np.uint64) & np.uint64(_M32), dtype=np.uint32)


def mix(x):
    """A 32-bit integer hash (Wellons' lowbias32): two multiplies, three xor-shifts.
    Any uint32 array: a Dr.Jit UInt32, or a NumPy array (see :func:`mix_np`)."""
    x = x ^ (x >> 16)
    x = x * 0x7FEB352D
    x = x ^ (x >> 15)
    x = x * 0x846CA68B
    return x ^ (x >> 16)


def mix_np(x) -> np.ndarray:
    """:func:`mix` of NumPy values (uint32 array).

    >>> hex(int(mix_np(1)))
    '0x688990c0'
    """
    with np.errstate(over="ignore"):
        return np.asarray(mix(_u32(x).copy()), dtype=np.uint32)


def tea_np(v0, v1, rounds: int = 4):
    """Mitsuba's ``sample_tea_32(v0, v1)``: two uint32 arrays."""
    v0, v1 = np.broadcast_arrays(_u32(v0), _u32(v1))
    v0, v1, s = v0.copy(), v1.copy(), np.zeros_like(v0)
    with np.errstate(over="ignore"):
        for _ in range(rounds):
            s += np.uint32(0x9E3779B9)
            v0 += ((v1 << 4) + np.uint32(0xA341316C)) ^ (v1 + s) ^ ((v1 >> 5) + np.uint32(0xC8013EA4))
            v1 += ((v0 << 4) + np.uint32(0xAD90777D)) ^ (v0 + s) ^ ((v0 >> 5) + np.uint32(0x7E95761E))
    return v0, v1


def hash4_np(seed, dim, salt: int = 0):
    """Four 32-bit keys of (seed, dimension), as the samplers derive them: one TEA
    (:func:`tea_np`) and two cheap mixes (:func:`mix`)."""
    dim = _u32(dim)
    h0, h1 = tea_np(seed, dim ^ np.uint32(salt) if salt else dim)
    with np.errstate(over="ignore"):
        h2 = mix_np(h0 ^ (h1 * np.uint32(0x9E3779B9)))
    return h0, h1, h2, mix_np(h2 ^ np.uint32(0x85EBCA6B))


def mul_hi_np(a, n) -> np.ndarray:
    """``floor(a n / 2^32)`` for uint32 ``a``: a key read as a uniform draw of ``0 .. n-1``."""
    return ((_u32(a).astype(np.uint64) * np.uint64(n)) >> np.uint64(32)).astype(np.uint32)


def _kensler_round(i, p, w):
    """One round of Kensler's permutation hash on the bits under the mask ``w``."""
    i = i ^ p
    i *= 0xE170893D
    i ^= p >> 16
    i ^= (i & w) >> 4
    i ^= p >> 8
    i *= 0x0929EB3F
    i ^= p >> 23
    i ^= (i & w) >> 1
    i *= 1 | (p >> 27)
    i *= 0x6935FA69
    i ^= (i & w) >> 11
    i *= 0x74DCB303
    i ^= (i & w) >> 2
    i *= 0x9E501CC3
    i ^= (i & w) >> 2
    i *= 0xC860A3DF
    i &= w
    i ^= i >> 5
    return i


def kensler_pow2(i, n: int, p):
    """Kensler's hashed permutation of 0..n-1 (n a power of two) -- a bijection on the low
    log2(n) bits, so no cycle walking.  Any uint32 array kind (NumPy: :func:`kensler_pow2_np`)."""
    return _kensler_round(i, p, n - 1) & (n - 1)


def kensler_pow2_np(i, n: int, p) -> np.ndarray:
    """:func:`kensler_pow2` of NumPy values."""
    i, p = np.broadcast_arrays(_u32(i), _u32(p))
    with np.errstate(over="ignore"):
        return np.asarray(kensler_pow2(i.copy(), n, p), dtype=np.uint32)


def permute_kensler_np(i, n: int, p) -> np.ndarray:
    """Mitsuba's ``permute_kensler(i, n, p)``: Kensler's permutation of 0..n-1 for any
    ``n``, cycle-walking out of the power of two above ``n``, then rotated by ``p``."""
    i, p = np.broadcast_arrays(_u32(i), _u32(p))
    if n == 1:
        return np.zeros(i.shape, dtype=np.uint32)
    w = (1 << (n - 1).bit_length()) - 1
    i, p = i.copy(), p.copy()
    with np.errstate(over="ignore"):
        todo = np.ones(i.shape, dtype=bool)
        while todo.any():
            i[todo] = _kensler_round(i[todo], p[todo], w)
            todo &= i >= n
    return ((i.astype(np.uint64) + p) % np.uint64(n)).astype(np.uint32)


def reverse_bits_np(v, bits: int = 32):
    """The ``bits`` low bits of ``v`` reversed (uint64)."""
    v = np.asarray(v, dtype=np.uint64)
    out = np.zeros_like(v)
    for b in range(bits):
        out |= ((v >> np.uint64(b)) & np.uint64(1)) << np.uint64(bits - 1 - b)
    return out


def _brev_np(x):
    return reverse_bits_np(np.asarray(x, dtype=np.uint64) & _M32, 32)


def owen_np(bits, seed) -> np.ndarray:
    """Nested uniform scramble (Burley's hash) of 32-bit fixed-point ``bits`` (uint64)."""
    x = _brev_np(bits)
    x = (x + np.asarray(seed, dtype=np.uint64)) & _M32
    for c in _LK:
        x ^= (x * np.uint64(c)) & _M32
    return _brev_np(x)


def digit_mask(first: int, last: int) -> int:
    """The 32-bit mask of binary digits ``first .. last-1`` (digit 0 the leading one)."""
    if not 0 <= int(first) <= 32 or not 0 <= int(last) <= 32:
        raise ValueError(f"digits must be in [0, 32], got {first}, {last}")
    top = lambda d: (_M32 << (32 - int(d))) & _M32  # noqa: E731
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
    mask = np.uint64(digit_mask(first, last))
    return (b & ~mask & np.uint64(_M32)) | (owen_np(b, seed) & mask)


def owen_index_np(i, n: int, seed) -> np.ndarray:
    """A nested uniform scramble of the log2(n) digits of index ``i`` (n a power of two):
    Burley's hash-based Owen scrambling of ``i / n`` read back as an index (uint32)."""
    m = (n - 1).bit_length()
    i = np.asarray(i, dtype=np.uint64)
    if m == 0:
        return np.zeros(np.broadcast_shapes(i.shape, np.shape(seed)), dtype=np.uint32)
    return (owen_np((i << np.uint64(32 - m)) & np.uint64(_M32), seed) >> np.uint64(32 - m)).astype(np.uint32)


def laine_karras(x, seed):
    """The Laine-Karras permutation (Dr.Jit): an Owen scramble of the bit-reversed value."""
    x = x + seed
    for c in _LK:
        x ^= x * c
    return x


def owen(bits, seed):
    """Dr.Jit :func:`owen_np`."""
    import drjit as dr
    return dr.brev(laine_karras(dr.brev(bits), seed))


def owen_digits(bits, first: int, last: int, seed):
    """Dr.Jit :func:`owen_digits_np`."""
    mask = digit_mask(first, last)
    return (bits & (_M32 ^ mask)) | (owen(bits, seed) & mask)
