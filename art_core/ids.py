"""String-based tile IDs from the Thue-Morse word (paper §3).

A column of the lattice is identified by an ``n``-bit factor (substring) of the
Thue-Morse word ``T``; rows likewise, independently, and a 2D tile ID is the
pair (column ID, row ID).  Because ``T`` is the fixed point of the morphism
``mu: 0 -> 01, 1 -> 10``, applying ``mu`` k times to an ID string yields the IDs
of its ``r = 2^k`` child columns (paper Table 1, Fig. 3).

Conventions (fixed here, used by every other module):

* 1D IDs are numbered ``0 .. m-1`` by order of first appearance in ``T``
  (``A`` = the factor starting at index 0); ``m = p(n)`` is the factor
  complexity of ``T``.
* A 2D ID is ``t = row * m + col``.  Child ``c`` of a tile sits at column
  offset ``c % r`` and row offset ``c // r``.
* Aperiodic lattice: column ``X >= 0`` holds the factor ``T[X .. X+n-1]``
  (the window *ending* at ``X+n-1``; the paper leaves the first ``n-1``
  columns to be assigned by hand, this shift avoids that).
* Periodic lattice of period ``P``: column ``X`` holds the cyclic window of
  ``T[0 .. P-1]`` ending at ``X mod P`` -- the paper's optimization
  environment (``GHEFABCD...`` for n=5, P=24).
"""

from __future__ import annotations

import functools
import string

import numpy as np

__all__ = ["thue_morse", "ThueMorseIDs", "periodic_environment"]


def thue_morse(i):
    """Thue-Morse bit ``T[i] = popcount(i) mod 2`` for an int or integer array.

    >>> "".join(str(thue_morse(i)) for i in range(16))
    '0110100110010110'
    """
    if isinstance(i, (int, np.integer)):
        if i < 0:
            raise ValueError(f"index must be >= 0, got {i}")
        return int(i).bit_count() & 1
    a = np.asarray(i)
    if a.size and a.min() < 0:
        raise ValueError("index must be >= 0")
    return (np.bitwise_count(a.astype(np.uint64)) & 1).astype(np.uint8)


def _bits(start: int, length: int) -> np.ndarray:
    return thue_morse(np.arange(start, start + length, dtype=np.uint64))


def _morph(bits: np.ndarray, k: int) -> np.ndarray:
    """Apply ``mu`` k times: each bit b becomes the 2^k bits ``T[0..2^k) xor b``."""
    block = _bits(0, 1 << k)
    return (bits[:, None] ^ block[None, :]).ravel()


def _value(bits) -> int:
    v = 0
    for b in bits:
        v = (v << 1) | int(b)
    return v


class ThueMorseIDs:
    """The ``n``-bit Thue-Morse tile IDs of one axis.

    Parameters
    ----------
    n : int
        Length of the ID strings (>= 2).  ``n=5`` gives the 12 IDs of the
        paper's Table 1, ``n=21`` the 64 IDs of its main configuration.

    Examples
    --------
    >>> ids = ThueMorseIDs(5)
    >>> ids.m, ids.letters
    (12, 'ABCDEFGHIJKL')
    >>> [ids.letter(c) for c in ids.children(2)[ids.index("10100")]]
    ['I', 'J']
    """

    def __init__(self, n: int):
        if not isinstance(n, (int, np.integer)) or n < 2 or n > 63:
            raise ValueError(f"n must be an integer in [2, 63], got {n!r}")
        self.n = int(n)
        values, first = [], {}
        # Every factor of length n <= 2^(k-1)+1 occurs in a prefix of a few 2^k.
        span = 64 << max(1, (self.n - 1).bit_length())
        bits = _bits(0, span + self.n)
        v, mask = 0, (1 << self.n) - 1
        for pos, b in enumerate(bits):
            v = ((v << 1) | int(b)) & mask
            start = pos - self.n + 1
            if start >= 0 and v not in first:
                first[v] = start
                values.append(v)
        self.values = np.array(values, dtype=np.int64)  # ID -> n-bit integer (MSB first)
        self.first_position = np.array([first[v] for v in values], dtype=np.int64)
        self._index = {int(v): i for i, v in enumerate(values)}
        self.m = len(values)
        # Sorted keys for vectorized lookup of a window value.
        self._order = np.argsort(self.values)
        self._sorted = self.values[self._order]

    # -- naming ---------------------------------------------------------------
    def string(self, i: int) -> str:
        """The bit string of ID ``i``."""
        return format(int(self.values[i]), f"0{self.n}b")

    def letter(self, i: int) -> str:
        """Symbolic name (A, B, ..., then A1, B1, ... past Z)."""
        q, r = divmod(int(i), 26)
        return string.ascii_uppercase[r] + (str(q) if q else "")

    @property
    def letters(self) -> str:
        return "".join(self.letter(i) for i in range(self.m))

    def index(self, s) -> int:
        """ID index of a bit string (``'10100'``) or of its integer value."""
        if isinstance(s, str) and (len(s) != self.n or set(s) - {"0", "1"}):
            raise ValueError(f"ID string must have {self.n} bits (0 or 1), got {s!r}")
        v = int(s, 2) if isinstance(s, str) else int(s)
        try:
            return self._index[v]
        except KeyError:
            raise ValueError(f"{s!r} is not a factor of the Thue-Morse word") from None

    def lookup(self, values) -> np.ndarray:
        """Vectorized ``index`` for an array of window values (all must be factors)."""
        values = np.asarray(values, dtype=np.int64)
        pos = np.searchsorted(self._sorted, values)
        pos = np.minimum(pos, self.m - 1)
        if not np.all(self._sorted[pos] == values):
            raise ValueError("some window values are not Thue-Morse factors")
        return self._order[pos]

    # -- neighbourhood and recursion ------------------------------------------
    def successors(self, i: int) -> dict:
        """``{bit: ID}`` of the IDs that may follow ID ``i`` (Table 1, 'on 0/1')."""
        mask = (1 << self.n) - 1
        out = {}
        for b in (0, 1):
            v = ((int(self.values[i]) << 1) | b) & mask
            if v in self._index:
                out[b] = self._index[v]
        return out

    def children(self, ratio: int) -> np.ndarray:
        """1D children, shape ``(m, ratio)``, for a subdivision ratio ``2^k``.

        Apply ``mu`` k times to the ID string (``n * ratio`` bits); the children
        are the n-bit windows ending at the last ``ratio`` positions (§3).
        Computed once per instance and ratio (read-only array).
        """
        cache = self.__dict__.setdefault("_children", {})
        if ratio not in cache:
            cache[ratio] = self._children_of(ratio)
        return cache[ratio]

    def _children_of(self, ratio: int) -> np.ndarray:
        k = _log2_ratio(ratio)
        out = np.empty((self.m, ratio), dtype=np.int64)
        for i in range(self.m):
            bits = _morph(np.array([int(c) for c in self.string(i)], dtype=np.uint8), k)
            L = len(bits)
            for j in range(ratio):
                end = L - ratio + j
                out[i, j] = self.index(_value(bits[end - self.n + 1:end + 1]))
        out.setflags(write=False)
        return out

    def children_2d(self, ratio: int) -> np.ndarray:
        """2D children, shape ``(m*m, ratio*ratio)``: the Cartesian product (Fig. 3).

        Child ``c`` of ``t = row*m + col`` is ``child[row][c // r] * m + child[col][c % r]``.
        """
        ch = self.children(ratio)
        row, col = np.divmod(np.arange(self.m * self.m), self.m)
        cy, cx = np.divmod(np.arange(ratio * ratio), ratio)
        return ch[row][:, cy] * self.m + ch[col][:, cx]

    # -- lattices --------------------------------------------------------------
    def column_ids(self, X) -> np.ndarray:
        """IDs of aperiodic lattice columns ``X >= 0`` (window ``T[X..X+n-1]``)."""
        X = np.asarray(X, dtype=np.int64)
        if X.size and X.min() < 0:
            raise ValueError("column index X must be >= 0")
        v = np.zeros(X.shape, dtype=np.int64)
        for j in range(self.n):
            v = (v << 1) | thue_morse(X + j).astype(np.int64)
        return self.lookup(v)

    def periodic_ids(self, period: int) -> np.ndarray:
        """IDs of the cyclic prefix ``T[0..period)``: column X = window ending at X."""
        if period < self.n:
            raise ValueError(f"period must be >= n={self.n}, got {period}")
        bits = _bits(0, period)
        ext = np.concatenate([bits[period - self.n + 1:], bits]) if self.n > 1 else bits
        vals = [_value(ext[x:x + self.n]) for x in range(period)]
        return self.lookup(vals)


def _log2_ratio(ratio) -> int:
    if not isinstance(ratio, (int, np.integer)) or ratio < 2 or ratio & (ratio - 1):
        raise ValueError(f"ratio must be a power of two >= 2 (2, 4, 8, ...), got {ratio!r}")
    return int(ratio).bit_length() - 1


def _cyclic_factors(bits: np.ndarray, length: int) -> set:
    P = len(bits)
    ext = np.concatenate([bits, bits[: length - 1]]) if length > 1 else bits
    if length > P:
        ext = np.resize(bits, P + length - 1)
    return {_value(ext[x:x + length]) for x in range(P)}


@functools.lru_cache(maxsize=None)
def _all_factors(length: int) -> frozenset:
    return frozenset(int(v) for v in ThueMorseIDs(length).values)


def periodic_environment(n: int, rho: int, max_period: int = 1 << 14) -> np.ndarray:
    """Column IDs of the optimization environment for ``n``-bit IDs, radius ``rho``.

    The environment is the shortest cyclic prefix of ``T`` whose cyclic factors of
    length ``n + 2*rho`` are exactly the factors of ``T`` of that length: every
    combination of neighbours within ``rho`` tiles occurs, and none that ``T``
    forbids (§4.1).  Returns the 1D ID sequence; the 2D environment is its
    Cartesian product with itself.

    >>> ids = ThueMorseIDs(5)
    >>> "".join(ids.letter(i) for i in periodic_environment(5, 1))
    'GHEFABCDEFGHIJKLABCDIJKL'
    """
    if not isinstance(rho, (int, np.integer)) or rho < 0:
        raise ValueError(f"rho must be an integer >= 0, got {rho!r}")
    length = n + 2 * rho
    want = _all_factors(length)
    for P in range(max(n, 2), max_period + 1):
        bits = _bits(0, P)
        if _cyclic_factors(bits, length) == want:
            return ThueMorseIDs(n).periodic_ids(P)
    raise ValueError(f"no periodic prefix up to {max_period} bits holds all {length}-bit factors")
