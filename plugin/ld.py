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

from art_core.scramble import laine_karras, owen, owen_digits, owen_digits_np, owen_np
from art_core.sequence import SOBOL2, sobol_np

__all__ = ["sobol_bits_np", "owen_np", "owen_digits_np", "sobol_bits", "owen", "owen_digits", "laine_karras", "to_unit"]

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


def to_unit(bits, Float):
    """32-bit fixed point -> float32 in [0, 1) (the top 24 bits, exactly)."""
    return Float(bits >> 8) * (2.0**-24)
