"""Progressive ART sequences: sample ``i`` of a tile (paper Algorithm 2).

The sequence of a top-level tile visits its children in rank order, then hands
control to each child in the same order, recursively::

    while i > 0:
        c  = order[id][i mod r^2]       # child visited at this rank
        id = children[id][c]
        translate by (c mod r, c div r); scale by 1/r
        i  = i div r^2
    return points[id]

so the first ``r^(2m)`` samples put exactly one point in every level-``m``
sub-tile, and sample 0 is the tile's own point.  Offsets are accumulated as
integers and the point is formed once, ``x = (X + p) / r^L``, so the result is
correctly rounded and clamped below 1 even for indices near ``2^32``.

An optional symmetry ``s`` in 0..7 (bit 0: mirror x, bit 1: mirror y,
bit 2: swap axes, applied in that order after the swap) randomizes a sequence
without breaking its stratification.

:func:`sample_np` is the NumPy reference; :func:`sample` is the Dr.Jit
version (any backend, vectorized, no Python branching on array values);
:class:`ART` is a ``scipy.stats.qmc``-style generator on top of the reference.
"""

from __future__ import annotations

import weakref

import numpy as np

from .table import Table, load_table

__all__ = ["sample_np", "sample", "depth_for", "ART", "apply_symmetry_np"]

_ONE_MINUS = np.nextafter(np.float32(1), np.float32(0))  # largest float32 below 1


def _check_tile(table: Table, tile):
    tile = np.asarray(tile, dtype=np.int64)
    if tile.size and (tile.min() < 0 or tile.max() >= table.size):
        raise ValueError(f"tile must be in [0, {table.size}) for table {table.name!r}")
    return tile


def apply_symmetry_np(x, y, symmetry):
    """One of the 8 symmetries of the unit square (swap, then mirror x, mirror y)."""
    s = np.asarray(symmetry, dtype=np.int64)
    x, y = np.where(s & 4, y, x), np.where(s & 4, x, y)
    x = np.where(s & 1, 1.0 - x, x)
    y = np.where(s & 2, 1.0 - y, y)
    return x, y


def sample_np(table: Table, tile, index, symmetry=None, cls: int = 0, depth: bool = False):
    """NumPy reference of Algorithm 2: sample ``index`` of top-level tile ``tile``.

    Parameters
    ----------
    table : Table
    tile, index : int arrays (broadcast together)
        Top-level 2D tile ID and sequence number (``0 <= index < 2^32``).
    symmetry : int array in 0..7, optional
    cls : int
        Point class (0 for progressive tables).
    depth : bool
        Also return the subdivision level of each sample.

    Returns
    -------
    (N, 2) float64 array in [0, 1)^2 (tile coordinates), computed in double
    precision and clamped to the largest float32 below 1 like :func:`sample`.
    """
    tile, index = np.broadcast_arrays(_check_tile(table, tile), np.asarray(index, dtype=np.int64))
    if index.size and (index.min() < 0 or index.max() >= 2**32):
        raise ValueError("index must be in [0, 2^32)")
    r = table.ratio
    r2 = r * r
    k = r.bit_length() - 1
    tid, i = tile.ravel().copy(), index.ravel().copy()
    X = np.zeros_like(i)
    Y = np.zeros_like(i)
    level = np.zeros_like(i)
    while np.any(i > 0):
        act = i > 0
        c = table.order[tid, i & (r2 - 1)].astype(np.int64)
        tid = np.where(act, table.children[tid, c], tid)
        X = np.where(act, X * r + (c & (r - 1)), X)
        Y = np.where(act, Y * r + (c >> k), Y)
        level += act
        i >>= 2 * k
    scale = np.ldexp(1.0, -(k * level))
    p = table.points[tid, cls]
    x = (X + p[:, 0]) * scale
    y = (Y + p[:, 1]) * scale
    if symmetry is not None:
        sym = np.broadcast_to(np.asarray(symmetry, dtype=np.int64), tile.shape).ravel()
        x, y = apply_symmetry_np(x, y, sym)
    out = np.minimum(np.stack([x, y], -1), _ONE_MINUS).reshape(tile.shape + (2,))
    return (out, level.reshape(tile.shape)) if depth else out


# ---------------------------------------------------------------------------------
# Dr.Jit
# ---------------------------------------------------------------------------------

class DeviceTable:
    """A table's arrays uploaded once for one Dr.Jit backend (UInt32/Float types)."""

    _cache = weakref.WeakKeyDictionary()  # Table -> {UInt type: DeviceTable}

    def __init__(self, table: Table, UInt):
        import drjit as dr
        Float = dr.float32_array_t(UInt)
        self.table = table
        self.UInt, self.Float = UInt, Float
        self.r = table.ratio
        self.k = self.r.bit_length() - 1
        self.classes = table.classes
        # One gather per level: step[t*r^2 + rank] = (child ID << 8) | child index.
        rows = np.arange(table.size)[:, None]
        step = (table.children[rows, table.order].astype(np.uint32) << 8) | table.order.astype(np.uint32)
        self.step = UInt(step.ravel())
        p32 = np.minimum(table.points.astype(np.float32), _ONE_MINUS)  # stay below 1 in float32
        self.px = Float(p32[..., 0].ravel())
        self.py = Float(p32[..., 1].ravel())
        self.periodic_ids = UInt(table.periodic_ids.astype(np.uint32))
        dr.make_opaque(self.step, self.px, self.py, self.periodic_ids)

    @classmethod
    def get(cls, table: Table, UInt):
        per_type = cls._cache.setdefault(table, {})
        if UInt not in per_type:
            per_type[UInt] = DeviceTable(table, UInt)
        return per_type[UInt]

    #: Largest prefix table (entries per coordinate) kept per device table.
    PREFIX_LIMIT = 1 << 18

    def prefix(self, count):
        """The first ``count`` samples of every tile, precomputed with :func:`sample_np`
        (``(px, py)`` arrays indexed ``tile * count + i``), or None above PREFIX_LIMIT."""
        if self.table.size * count > self.PREFIX_LIMIT or self.classes > 1:
            return None
        cache = self.__dict__.setdefault("_prefix", {})
        if count not in cache:
            import drjit as dr
            t, i = np.divmod(np.arange(self.table.size * count), count)
            p = sample_np(self.table, t, i).astype(np.float32)
            px, py = self.Float(p[:, 0]), self.Float(p[:, 1])
            dr.make_opaque(px, py)
            cache[count] = (px, py)
        return cache[count]

    def point(self, tid, cls=0):
        import drjit as dr
        j = tid * self.classes + cls if self.classes > 1 else tid
        return dr.gather(self.Float, self.px, j), dr.gather(self.Float, self.py, j)


def _check_uint(x, name):
    """The Dr.Jit UInt32 type of ``x`` (refusing a broken LLVM before any kernel compiles)."""
    import drjit as dr
    from ._llvm import require_working_llvm
    UInt = type(x)
    if not dr.is_array_v(UInt) or dr.type_v(UInt) != dr.VarType.UInt32 or dr.depth_v(UInt) != 1:
        raise TypeError(f"{name} must be a Dr.Jit UInt32 array, got {UInt.__name__}")
    if dr.backend_v(UInt) == dr.JitBackend.LLVM:
        require_working_llvm()
    return UInt


def _array2f(Float):
    import importlib
    return importlib.import_module(Float.__module__).Array2f


def apply_symmetry(x, y, symmetry):
    """Dr.Jit version of :func:`apply_symmetry_np` (branch-free)."""
    import drjit as dr
    swap = (symmetry & 4) != 0
    x, y = dr.select(swap, y, x), dr.select(swap, x, y)
    x = dr.select((symmetry & 1) != 0, 1.0 - x, x)
    y = dr.select((symmetry & 2) != 0, 1.0 - y, y)
    return x, y


def depth_for(table: Table, count: int) -> int:
    """Levels of Algorithm 2 needed for the indices ``0 .. count-1``."""
    r2, d = table.ratio ** 2, 0
    while r2 ** d < count:
        d += 1
    return d


def sample(table: Table, tile, index, symmetry=None, cls: int = 0, depth=None):
    """Dr.Jit Algorithm 2: sample ``index`` of tile ``tile`` (UInt32 arrays).

    Works in every Dr.Jit backend (``drjit.llvm``, ``drjit.cuda``, their ``ad``
    variants, as used by Mitsuba's ``llvm_*``/``cuda_*`` variants); the array
    types are taken from ``tile``.  The recursion is a symbolic
    ``dr.while_loop``: one kernel, each lane stops at its own depth.

    With ``depth`` (a Python int, e.g. :func:`depth_for` of the sample count)
    the caller promises ``index < r^(2*depth)`` and the levels are unrolled:
    every lane descends ``depth`` levels, the extra ones through nominated
    children (rank 0), which leaves the point unchanged by self-similarity
    (§4.2) -- faster for the short sequences of a renderer.

    Returns an ``Array2f`` of the same backend, in [0, 1)^2.

    >>> import drjit as dr
    >>> from drjit.llvm import UInt32
    >>> t = random_table()                          # doctest: +SKIP
    >>> sample(t, UInt32(0, 0), UInt32(0, 1))       # doctest: +SKIP
    """
    import drjit as dr
    UInt = _check_uint(tile, "tile")
    dev = DeviceTable.get(table, UInt)
    Float = dev.Float
    r, k = dev.r, dev.k
    r2m = UInt(r * r - 1)
    index = UInt(index)

    def body(i, tid, X, Y, scale):
        s = dr.gather(UInt, dev.step, tid * (r * r) + (i & r2m))
        c = s & 0xFF
        return (i >> (2 * k), s >> 8, X * r + (c & (r - 1)), Y * r + (c >> k), scale * (1.0 / r))

    pre = dev.prefix(r ** (2 * int(depth))) if depth is not None and cls == 0 else None
    if pre is not None:
        # Short sequences (a renderer's pixel samples): one lookup in the precomputed
        # first r^(2*depth) samples of every tile instead of the descent.
        j = UInt(tile) * (r ** (2 * int(depth))) + index
        x, y = dr.gather(Float, pre[0], j), dr.gather(Float, pre[1], j)
        return finish_point(x, y, None if symmetry is None else UInt(symmetry))

    zero = dr.zeros(UInt, dr.width(index))
    state = (index, UInt(tile), zero, UInt(zero), dr.full(Float, 1.0, dr.width(index)))
    if depth is None:
        i, tid, X, Y, scale = dr.while_loop(
            state=state, cond=lambda i, tid, X, Y, scale: i > 0,
            body=body, labels=("i", "tid", "X", "Y", "scale"), label="art_sample")
    else:
        for _ in range(int(depth)):
            state = body(*state)
        i, tid, X, Y, scale = state
    px, py = dev.point(tid, cls)
    # X*scale is exact (X < 2^16, scale a power of two); one rounding in the fma.
    x = dr.fma(px, scale, Float(X) * scale)
    y = dr.fma(py, scale, Float(Y) * scale)
    return finish_point(x, y, None if symmetry is None else UInt(symmetry))


def finish_point(x, y, symmetry=None):
    """Apply an optional symmetry and clamp below 1 (float32): an ``Array2f`` of x's backend."""
    import drjit as dr
    if symmetry is not None:
        x, y = apply_symmetry(x, y, symmetry)
    one_minus = float(_ONE_MINUS)
    return _array2f(type(x))(dr.minimum(x, one_minus), dr.minimum(y, one_minus))


# ---------------------------------------------------------------------------------
# scipy.stats.qmc-style generator
# ---------------------------------------------------------------------------------

class ART:
    """A randomized progressive ART sequence in [0, 1)^2, ``scipy.stats.qmc`` style.

    The seed draws one top-level tile and one of the 8 symmetries of the
    square; ``random(n)`` returns the next ``n`` samples of that tile's
    sequence.  Every prefix of ``r^(2m)`` samples is stratified over the
    level-``m`` sub-tiles, and every prefix is blue noise.

    Parameters
    ----------
    table : str, path or Table, optional
        A shipped table name (default: the first of :func:`art_core.tables`),
        a table file, or a :class:`Table`.
    seed : None, int or numpy.random.Generator
        Randomization (tile and symmetry).
    tile : int, optional
        Use this top-level tile instead of a random one.
    symmetry : int in 0..7, optional
        Use this symmetry instead of a random one (0 = identity).

    Examples
    --------
    >>> from art_core import ART
    >>> engine = ART(seed=7)
    >>> x = engine.random(16)
    >>> x.shape
    (16, 2)
    >>> engine.reset(); bool((engine.random(4) == x[:4]).all())
    True
    """

    d = 2

    def __init__(self, table=None, seed=None, *, tile=None, symmetry=None):
        self.table = load_table(table)
        rng = np.random.default_rng(seed)
        t = int(rng.integers(self.table.size))
        s = int(rng.integers(8))
        if tile is not None:
            if not 0 <= int(tile) < self.table.size:
                raise ValueError(f"tile must be in [0, {self.table.size}), got {tile}")
            t = int(tile)
        if symmetry is not None:
            if int(symmetry) not in range(8):
                raise ValueError(f"symmetry must be in 0..7, got {symmetry}")
            s = int(symmetry)
        self.tile, self.symmetry = t, s
        self.num_generated = 0

    def random(self, n: int = 1) -> np.ndarray:
        """The next ``n`` samples, shape ``(n, 2)``, float64."""
        if not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError(f"n must be a non-negative integer, got {n!r}")
        if self.num_generated + n > 2**32:
            raise ValueError("an ART sequence has 2^32 samples; this request runs past the end")
        i = np.arange(self.num_generated, self.num_generated + n)
        self.num_generated += n
        return sample_np(self.table, self.tile, i, self.symmetry).reshape(n, 2)

    def reset(self) -> "ART":
        """Back to the first sample of the same sequence."""
        self.num_generated = 0
        return self

    def fast_forward(self, n: int) -> "ART":
        """Skip ``n`` samples."""
        if not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError(f"n must be a non-negative integer, got {n!r}")
        self.num_generated += int(n)
        return self
