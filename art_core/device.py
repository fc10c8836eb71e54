"""Dr.Jit building blocks shared by sequences, lattices, adaptive sampling and the plugin.

* :class:`DeviceTable` -- a table's arrays uploaded once per Dr.Jit backend, freed
  when the table is;
* :func:`apply_symmetry` -- the 8 symmetries of the square on float coordinates;
* :func:`fixed_np` / :func:`to_unit` -- coordinates as 32-bit binary fractions, the
  form in which ART points are digit strings (§4.2): sub-tile offsets concatenate,
  a mirror complements the digits and a random digital shift (:func:`digit_shift_np`)
  XORs them, all exact; one conversion to float32 at the end.

Every function takes its array types from its arguments, so one code path serves
``drjit.llvm``, ``drjit.cuda`` and their ``ad`` variants.
"""

from __future__ import annotations

import weakref

import numpy as np

from .table import derived

__all__ = ["DeviceTable", "apply_symmetry", "fixed_np", "to_unit", "digit_shift_np",
           "stratified_bits", "ONE_MINUS"]

ONE_MINUS = np.nextafter(np.float32(1), np.float32(0))  # largest float32 below 1


class DeviceTable:
    """A table's arrays uploaded once for one Dr.Jit backend (UInt32/Float types).

    Cached per (table, backend type) without holding the table: when the last
    reference to a :class:`~art_core.table.Table` goes, its device copies go too.
    """

    #: Largest prefix table (samples of 32-bit digits; twice as many of 16) per device table.
    PREFIX_LIMIT = 1 << 21

    def __init__(self, table, UInt):
        import drjit as dr
        Float = dr.float32_array_t(UInt)
        self._table = weakref.ref(table)
        self.UInt, self.Float = UInt, Float
        self.size, self.r = table.size, table.ratio
        self.k = self.r.bit_length() - 1
        self.classes = table.classes
        # One gather per level: step[t*r^2 + rank] = (child ID << 8) | child index.
        rows = np.arange(table.size)[:, None]
        step = (table.children[rows, table.order].astype(np.uint32) << 8) | table.order.astype(np.uint32)
        self.step = UInt(step.ravel())
        p32 = float32_down(table.points)  # never rounded up onto a dyadic edge
        self.px = Float(p32[..., 0].ravel())
        self.py = Float(p32[..., 1].ravel())
        self.pxy = UInt(fixed_np(table.points).ravel())  # (x, y) of (ID, class) side by side
        self.periodic_ids = UInt(table.periodic_ids.astype(np.uint32))
        dr.make_opaque(self.step, self.px, self.py, self.pxy, self.periodic_ids)
        self._derived, self._periodic = {}, {}

    @classmethod
    def get(cls, table, UInt):
        per_type = derived(table, "device")  # {UInt type: DeviceTable}
        if UInt not in per_type:
            per_type[UInt] = DeviceTable(table, UInt)
        return per_type[UInt]

    @classmethod
    def fits(cls, size, count, digits=32):
        """Whether :func:`~art_core.sequence.device_prefix` keeps ``count`` samples of ``size``
        tiles (of ``digits``)."""
        return size * count <= cls.PREFIX_LIMIT * (32 // digits)

    def derived(self, key, make):
        """A UInt32 array derived from the table, ``make(table)`` (uint32 NumPy), uploaded
        once per ``key`` and freed with the table: the precomputed prefixes, windows,
        strata and projected class points of :mod:`art_core.sequence`."""
        if key not in self._derived:
            import drjit as dr
            self._derived[key] = self.UInt(make(self._table()).ravel())
            dr.make_opaque(self._derived[key])
        return self._derived[key]

    def periodic(self, length):
        """``periodic_ids`` repeated to ``length`` entries: the column IDs of ``x`` and of
        ``x + d`` for ``x`` below the period and ``x + d < length``, without a modulo."""
        if length not in self._periodic:
            import drjit as dr
            self._periodic[length] = self.UInt(np.resize(self._table().periodic_ids.astype(np.uint32), length))
            dr.make_opaque(self._periodic[length])
        return self._periodic[length]

    def point(self, tid, cls=0):
        """Class ``cls`` point of 2D IDs ``tid`` (``cls``: a Python int, checked, or a
        UInt array that the caller keeps below the table's classes)."""
        import drjit as dr
        if isinstance(cls, (int, np.integer)) and not 0 <= int(cls) < self.classes:
            raise ValueError(f"cls must be in [0, {self.classes}) for this table, got {cls}")
        j = tid * self.classes + cls if self.classes > 1 else tid
        return dr.gather(self.Float, self.px, j), dr.gather(self.Float, self.py, j)

    def fixed(self, tid, cls=0):
        """:meth:`point` as 32-bit fractions (:func:`fixed_np`): a ``(X, Y)`` UInt pair
        (projected class points: :func:`~art_core.sequence.device_fixed`)."""
        j = tid * self.classes + cls if self.classes > 1 else tid
        return gather_pair(self.pxy, j)


def gather_pair(flat, j):
    """Entries ``2j`` and ``2j + 1`` of a UInt32 array: one packet gather."""
    import importlib

    import drjit as dr
    UInt = type(flat)
    v = dr.gather(importlib.import_module(UInt.__module__).Array2u, flat, j)
    return v.x, v.y


def below(x):
    """The largest float32 below ``x > 0`` (Dr.Jit): an upper bound that stays inside a stratum."""
    import drjit as dr
    UInt = dr.uint32_array_t(type(x))
    return dr.reinterpret_array(type(x), dr.reinterpret_array(UInt, x) - 1)


def float32_down(a) -> np.ndarray:
    """float64 values in [0, 1) as float32 rounded *down*: a point just below a dyadic
    boundary stays in its stratum (round-to-nearest would put it on the edge of the next)."""
    a = np.asarray(a, dtype=np.float64)
    f = a.astype(np.float32)
    f = np.where(f > a, np.nextafter(f, np.float32(0)), f)
    return np.minimum(f, ONE_MINUS).astype(np.float32)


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


def check_range(x, bound: int, name: str):
    """Raise ``ValueError`` if a UInt array holds a value >= ``bound``.

    Evaluates ``x`` (one reduction), so public entry points call it on their
    inputs and the renderer, whose indices are in range by construction, skips
    it.  Inside a symbolic scope (a recorded loop) nothing can be read: no check.
    """
    import drjit as dr
    if dr.flag(dr.JitFlag.SymbolicScope) or dr.width(x) == 0:
        return
    hi = int(dr.max(x)[0])
    if hi >= bound:
        raise ValueError(f"{name} must be in [0, {bound}), got {hi}")


def _array2f(Float):
    import importlib
    return importlib.import_module(Float.__module__).Array2f


def apply_symmetry(x, y, symmetry, extent=None):
    """Dr.Jit version of :func:`art_core.sequence.apply_symmetry_np` (branch-free).

    A mirror is ``extent - x``: for coordinates in the unit square ``extent`` is the
    largest float32 below 1 (default), so that a point on a dyadic boundary -- a
    chain of zero digits in float32 -- stays in the mirrored stratum instead of
    landing on the next one's edge; ``i - 1`` for the integer cells of an ``i x i``
    window.
    """
    extent = float(ONE_MINUS) if extent is None else extent
    import drjit as dr
    swap = (symmetry & 4) != 0
    x, y = dr.select(swap, y, x), dr.select(swap, x, y)
    x = dr.select((symmetry & 1) != 0, extent - dr.minimum(x, extent), x)
    y = dr.select((symmetry & 2) != 0, extent - dr.minimum(y, extent), y)
    return x, y


def _shift_mask(bits: int) -> int:
    if not 0 <= int(bits) <= 32:
        raise ValueError(f"bits must be in [0, 32], got {bits}")
    return (0xFFFFFFFF >> int(bits)) if bits < 32 else 0


def digit_shift_np(x, bits: int, key) -> np.ndarray:
    """Random digital shift of the binary digits of ``x`` below the first ``bits``.

    ``x`` in [0, 1) is read as a 32-bit fixed-point number ``X``; ``X xor (key &
    mask)``, with ``mask`` the low ``32 - bits`` bits, is truncated to its top 24
    bits and converted back to float32 exactly (rounding could carry a point
    across a dyadic boundary; truncation never does).  For a uniformly random ``key`` the result is uniform
    over the dyadic interval of length ``2^-bits`` that holds ``x``: the first
    ``bits`` digits -- which stratum of ``2^bits`` the sample is in -- are kept,
    the rest become uniform.  A shared ``key`` maps every dyadic stratum at or
    above that level onto itself, so stratification and (0, m, 2)-nets survive.

    >>> float(digit_shift_np(0.75, 1, 0))
    0.75
    >>> 0.5 <= float(digit_shift_np(0.75, 1, 0xFFFFFFFF)) < 1.0
    True
    """
    X = np.floor(np.asarray(x, dtype=np.float64) * 2.0**32).astype(np.uint64)
    X ^= np.asarray(key, dtype=np.uint64) & np.uint64(_shift_mask(bits))
    return (X >> np.uint64(8)).astype(np.float32) * np.float32(2.0**-24)


def fixed_np(a) -> np.ndarray:
    """Coordinates in [0, 1) as 32-bit binary fractions ``floor(a * 2^32)`` (uint32)."""
    a = np.asarray(a, dtype=np.float64)
    return np.minimum(np.floor(a * 2.0**32), 2.0**32 - 1).astype(np.uint64).astype(np.uint32)


def bits_to_float(bits, Float):
    """32-bit binary fractions -> float32 in [0, 1): the top 24 digits, exactly (never 1.0)."""
    return Float(bits >> 8) * (2.0**-24)


def bits_to_float_np(bits) -> np.ndarray:
    """:func:`bits_to_float` in NumPy (float32).

    >>> float(bits_to_float_np(0xFFFFFFFF)) < 1.0
    True
    """
    return (np.asarray(bits, dtype=np.uint64) >> np.uint64(8)).astype(np.float32) * np.float32(2.0**-24)


def to_unit(X, Y, symmetry=None, kx=None, ky=None, scramble=None):
    """Points given as 32-bit binary fractions ``X, Y`` (UInt32) to an ``Array2f`` in [0, 1).

    Exact digit operations first: the ``symmetry`` (swap, then mirror x, mirror y:
    a mirror complements every digit, ``1 - 2^-32 - x``), then a digital shift,
    ``X xor kx`` (keys already masked to the digits they may change), then
    ``scramble(X, Y) -> (X, Y)`` if given (a further digit permutation, e.g. a nested
    scramble of the finest digits), then the
    top 24 digits as float32 (truncated, so no stratum is ever left) -- the Dr.Jit
    form of :func:`digit_shift_np` after :func:`art_core.sequence.apply_symmetry_np`.
    """
    import drjit as dr
    UInt = type(X)
    if symmetry is not None:
        swap = (symmetry & 4) != 0
        X, Y = dr.select(swap, Y, X), dr.select(swap, X, Y)
        X = X ^ dr.select((symmetry & 1) != 0, UInt(0xFFFFFFFF), UInt(0))
        Y = Y ^ dr.select((symmetry & 2) != 0, UInt(0xFFFFFFFF), UInt(0))
    if kx is not None:
        X, Y = X ^ kx, Y ^ ky
    if scramble is not None:
        X, Y = scramble(X, Y)
    Float = dr.float32_array_t(UInt)
    return _array2f(Float)(Float(X >> 8) * (2.0**-24), Float(Y >> 8) * (2.0**-24))


def stratified_bits(index_range: int, ratio: int) -> int:
    """Binary digits per axis that an index uniform over ``0 .. index_range-1`` fixes.

    Every aligned block of ``r^(2L)`` indices of an ART sequence puts one point in
    each level-``L`` sub-tile (Algorithm 2), so with ``r^(2L)`` dividing the range
    the sub-tile of a sample is uniform; the digits below ``L * log2(r)`` are left
    to the digital shift.  0 when the index is not random.
    """
    L, r2 = 0, ratio * ratio
    while index_range > 0 and index_range % (r2 ** (L + 1)) == 0:
        L += 1
    return L * (ratio.bit_length() - 1)
