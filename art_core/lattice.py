"""Uniform ART lattices: one sample per cell at level 0 (paper §3, §6.2).

Cell ``(X, Y)`` holds the tile ``(column ID of X, row ID of Y)``; its sample is
that tile's point translated to the cell.  Two ID schemes:

* **aperiodic**: the Thue-Morse word itself, evaluated from the index --
  column ``X`` holds ``T[X .. X+n-1]`` (``ThueMorseIDs.column_ids``);
* **periodic**: the table's periodic ID sequence (its optimization
  environment), column ``X`` holding ``periodic_ids[X mod P]``.

Results are lattice coordinates: cell ``(X, Y)`` covers ``[X, X+1) x [Y, Y+1)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .device import DeviceTable, _array2f, _check_uint
from .ids import ThueMorseIDs
from .table import Table, derived

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["cell_ids_np", "lattice_np", "cell_ids", "lattice", "environment_points"]


def cell_ids_np(table: Table, X, Y, periodic: bool = False) -> np.ndarray:
    """2D tile IDs ``row * m + col`` of lattice cells ``(X, Y)``."""
    X, Y = np.broadcast_arrays(np.asarray(X, dtype=np.int64), np.asarray(Y, dtype=np.int64))
    if periodic:
        P = table.period
        col, row = table.periodic_ids[X % P], table.periodic_ids[Y % P]
    else:
        ids = ThueMorseIDs(table.n)
        col, row = ids.column_ids(X), ids.column_ids(Y)
    return row.astype(np.int64) * table.m + col


def lattice_np(table: Table, X, Y, periodic: bool = False, cls: int = 0) -> np.ndarray:
    """NumPy reference: the sample of each cell ``(X, Y)``, shape ``(..., 2)``, float64."""
    X, Y = np.broadcast_arrays(np.asarray(X, dtype=np.int64), np.asarray(Y, dtype=np.int64))
    p = table.points[cell_ids_np(table, X, Y, periodic), cls]
    return np.stack([X + p[..., 0], Y + p[..., 1]], -1)


def environment_points(table: Table, cls: int | Sequence[int] = 0) -> np.ndarray:
    """Level-0 samples of the whole ``P x P`` periodic environment, scaled to [0, 1)^2.

    ``cls`` may be an int or a sequence of classes (their union is returned).
    """
    P = table.period
    Y, X = np.mgrid[0:P, 0:P]
    classes = [cls] if isinstance(cls, (int, np.integer)) else [int(c) for c in cls]
    pts = np.concatenate([lattice_np(table, X.ravel(), Y.ravel(), True, c) for c in classes])
    return pts / P


# ---------------------------------------------------------------------------------
# Dr.Jit
# ---------------------------------------------------------------------------------

class _WindowHash:
    """Perfect hash of the m window values: ``slot = value mod Q``, ``lut[slot] = ID``.

    Evaluating an aperiodic column ID then costs n popcounts, one modulo and
    one gather -- no search.
    """

    def __init__(self, ids: ThueMorseIDs):
        v = ids.values
        Q = ids.m
        while len(np.unique(v % Q)) < ids.m:
            Q += 1
        lut = np.zeros(Q, dtype=np.uint32)
        lut[v % Q] = np.arange(ids.m)
        self.Q, self.lut = Q, lut


_hashes: dict = {}


def _column_ids(n: int, X, UInt, lut):
    """Aperiodic Thue-Morse column IDs of ``X`` (Dr.Jit, branch-free)."""
    import drjit as dr
    v = dr.zeros(UInt, dr.width(X))
    for j in range(n):  # window T[X..X+n-1], most significant bit first
        w = X + j                               # wraps past 2^32 - 1, where T[2^32 + a] = 1 - T[a]
        v = (v << 1) | ((dr.popcnt(w) + dr.select(w < X, 1, 0)) & 1)
    h = _hashes[n]
    return dr.gather(UInt, lut, v % h.Q)


def cell_ids(table: Table, X, Y, periodic: bool = False):
    """Dr.Jit version of :func:`cell_ids_np` for ``UInt32`` arrays ``X, Y``."""
    import drjit as dr
    UInt = _check_uint(X, "X")
    dev = DeviceTable.get(table, UInt)
    Y = UInt(Y)
    m = table.m
    if periodic:
        P = table.period
        col = dr.gather(UInt, dev.periodic_ids, X % P)
        row = dr.gather(UInt, dev.periodic_ids, Y % P)
    else:
        if table.n not in _hashes:
            _hashes[table.n] = _WindowHash(ThueMorseIDs(table.n))
        luts = derived(table, "lattice")
        if UInt not in luts:
            luts[UInt] = UInt(_hashes[table.n].lut)
            dr.make_opaque(luts[UInt])
        col = _column_ids(table.n, X, UInt, luts[UInt])
        row = _column_ids(table.n, Y, UInt, luts[UInt])
    return row * m + col


def lattice(table: Table, X, Y, periodic: bool = False, cls: int = 0):
    """Dr.Jit version of :func:`lattice_np` for ``UInt32`` arrays ``X, Y``.

    Returns an ``Array2f`` (lattice coordinates) of the backend of ``X``.
    """
    if not 0 <= int(cls) < table.classes:
        raise ValueError(f"cls must be in [0, {table.classes}) for table {table.name!r}, got {cls}")
    tid = cell_ids(table, X, Y, periodic)
    dev = DeviceTable.get(table, type(X))
    px, py = dev.point(tid, cls)
    Float = dev.Float
    return _array2f(Float)(Float(X) + px, Float(type(X)(Y)) + py)
