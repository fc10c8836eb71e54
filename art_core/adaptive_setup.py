"""The set-up both paths of adaptive ART share (paper §5.2): the tile grid, the
validated arguments and the result type of :func:`~art_core.adaptive.adaptive_sample_np`
(NumPy) and :func:`~art_core.adaptive_drjit.adaptive_sample` (Dr.Jit)."""

from __future__ import annotations

import dataclasses
import math
import weakref
from typing import Any

import numpy as np

from .density import _as_density, _check_rect
from .lattice import cell_ids_np
from .table import Table, load_table

#: Default cap on the number of output samples (Dr.Jit peak ~35-45 B/sample; NumPy several times more).
MAX_POINTS = 20_000_000
#: Most top-level tiles a grid may have.
MAX_TILES = 1 << 22
_validated: weakref.WeakSet[Table] = weakref.WeakSet()  # tables already checked by load_table


def max_depth(ratio: int) -> int:
    """Deepest level ``D`` with ``ratio^(2 D) <= 2^32`` (sequence numbers fit 32 bits)."""
    k = int(ratio).bit_length() - 1
    return 32 // (2 * k)


# ---------------------------------------------------------------------------------
# Tile grid and results
# ---------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class TileGrid:
    """Top-level tiles covering ``rect``: tile ``t = b * tx + a`` covers
    ``[ox + a s, ox + (a+1) s) x [oy + b s, oy + (b+1) s)`` and holds the tile ID of
    lattice cell ``(X0 + a, Y0 + b)``."""

    rect: tuple
    tile_size: float
    ox: float
    oy: float
    tx: int
    ty: int
    origin: tuple
    periodic: bool
    ids: np.ndarray  # (ty*tx,) int64 table IDs

    @property
    def count(self) -> int:
        return self.tx * self.ty

    def tile_rect(self, t: int) -> tuple:
        a, b = t % self.tx, t // self.tx
        s = self.tile_size
        return (self.ox + a * s, self.oy + b * s, self.ox + (a + 1) * s, self.oy + (b + 1) * s)


def _make_grid(table, rect, tile_size, origin, shift, periodic) -> TileGrid:
    x0, y0, x1, y1 = rect
    s = min(x1 - x0, y1 - y0) if tile_size is None else tile_size
    if not (isinstance(s, (int, float, np.floating)) and math.isfinite(s) and s > 0):
        raise ValueError(f"tile_size must be a positive finite number, got {tile_size!r}")
    s = float(s)
    try:
        sx, sy = (float(v) for v in shift)
    except (TypeError, ValueError):
        raise ValueError(f"shift must be two numbers in [0, 1), got {shift!r}") from None
    if not (0 <= sx < 1 and 0 <= sy < 1):
        raise ValueError(f"shift must be two numbers in [0, 1) (tile units), got {shift!r}")
    try:
        X0, Y0 = (int(v) for v in origin)
    except (TypeError, ValueError):
        raise ValueError(f"origin must be two non-negative integers, got {origin!r}") from None
    ox, oy = x0 - sx * s, y0 - sy * s
    tx = max(1, math.ceil((x1 - ox) / s * (1 - 1e-12)))
    ty = max(1, math.ceil((y1 - oy) / s * (1 - 1e-12)))
    if tx * ty > MAX_TILES or tx > 1 << 16 or ty > 1 << 16:
        raise ValueError(f"tile_size {s:.3g} needs {tx}x{ty} top-level tiles, more than {MAX_TILES} "
                         f"(or 2^16 per axis); use a larger tile_size")
    if not (0 <= X0 and 0 <= Y0 and X0 + tx < 2**31 and Y0 + ty < 2**31):
        raise ValueError(f"origin must be non-negative and below 2^31 - tiles, got {origin!r}")
    b, a = np.divmod(np.arange(tx * ty), tx)
    ids = cell_ids_np(table, X0 + a, Y0 + b, periodic).astype(np.int64)
    return TileGrid(rect, s, ox, oy, tx, ty, (X0, Y0), bool(periodic), ids)


@dataclasses.dataclass
class AdaptiveSamples:
    """Samples of an adaptive ART set, in generation order (level by level).

    Attributes
    ----------
    points : (K, 2) float64 array (NumPy path) or ``Array2f`` (Dr.Jit, float32)
    index : sequence number in the top-level tile (uint32; the paper's
        ``i``, built from the ranks of the sample's ancestry)
    tile : top-level tile number in :attr:`grid` (uint32)
    value : density ``f`` at the sample
    grid : the :class:`TileGrid`; ``K`` the samples per tile at density 1;
    n, dither, integral : the target count, threshold offset and density integral;
    stats : levels, sub-tiles visited, largest active set, count (and, Dr.Jit,
        ``peak_bytes_estimate`` from the live array sizes).
    """

    points: Any
    index: Any
    tile: Any
    value: Any
    grid: TileGrid
    n: float
    K: float
    dither: float
    integral: float
    stats: dict

    def __len__(self):
        if isinstance(self.index, np.ndarray):
            return len(self.index)
        import drjit as dr
        return dr.width(self.index)

    @property
    def rank(self):
        """Alias of :attr:`index` (the sample's sequence number)."""
        return self.index

    def numpy(self) -> "AdaptiveSamples":
        """A copy with NumPy arrays (points as float64 from the stored precision)."""
        if isinstance(self.index, np.ndarray):
            return self
        pts = np.stack([np.asarray(self.points[0], dtype=np.float64), np.asarray(self.points[1], dtype=np.float64)], -1)
        return dataclasses.replace(self, points=pts.reshape(-1, 2), index=np.asarray(self.index, dtype=np.uint32),
                                   tile=np.asarray(self.tile, dtype=np.uint32),
                                   value=np.asarray(self.value, dtype=np.float64))

    @property
    def keys(self) -> np.ndarray:
        """``tile << 32 | index`` (uint64): one key per sample, for set comparisons."""
        s = self.numpy()
        return (s.tile.astype(np.uint64) << np.uint64(32)) | s.index.astype(np.uint64)

    @property
    def birth(self) -> np.ndarray:
        """Target count at which each sample enters the set: it is in the set for ``N``
        when ``birth < N`` (same density, grid and dither; up to rounding, and to float32
        precision on the Dr.Jit path, whose ``value`` is float32).  Sorting by it gives a
        global progressive order."""
        s = self.numpy()
        with np.errstate(divide="ignore"):
            return (s.index + self.dither) * self.integral / (s.value * self.grid.tile_size ** 2)


# ---------------------------------------------------------------------------------
# Shared set-up
# ---------------------------------------------------------------------------------

class _Setup:
    """Validated arguments shared by both paths."""

    def __init__(self, density, n, table, rect, tile_size, origin, shift, dither, region,
                 max_points, periodic):
        if isinstance(table, Table) and table in _validated:
            self.table = table
        else:
            self.table = load_table(table)
            _validated.add(self.table)
        if self.table.classes != 1:
            raise ValueError(f"adaptive sampling needs a progressive (1-class) table, "
                             f"{self.table.name!r} has {self.table.classes} classes")
        self.density = _as_density(density, rect)
        if not (isinstance(max_points, (int, np.integer)) and 1 <= max_points <= 2**31 // 4):
            raise ValueError(f"max_points must be an int in [1, 2^29], got {max_points!r}")
        if isinstance(n, bool) or not isinstance(n, (int, float, np.integer, np.floating)) or not math.isfinite(n):
            raise ValueError(f"n (target sample count) must be a finite number, got {n!r}")
        if not n > 0:
            raise ValueError(f"n (target sample count) must be positive, got {n!r}")
        if n > max_points:
            raise ValueError(f"n = {n:.4g} samples exceeds max_points = {max_points}; "
                             f"raise max_points if you mean it")
        if not (isinstance(dither, (int, float, np.floating)) and 0 <= dither < 1):
            raise ValueError(f"dither must be in [0, 1), got {dither!r}")
        self.n, self.dither, self.max_points = float(n), float(dither), int(max_points)
        self.hard_cap = int(1.25 * max_points) + 1000
        self.grid = _make_grid(self.table, self.density.rect, tile_size, origin, shift, periodic)
        r = self.table.ratio
        self.r, self.k, self.r2 = r, r.bit_length() - 1, r * r
        self.D = max_depth(r)
        s = self.grid.tile_size
        self.K = self.n * s * s / self.density.integral
        self.KB = self.K * self.density.bound_scale  # K in the units of the bound pyramid
        tau_max = self.K * self.density.peak
        if tau_max > float(self.r2) ** self.D:
            fit = s * math.sqrt(float(self.r2) ** self.D / tau_max)
            raise ValueError(f"n = {n:.4g} needs up to {tau_max:.3g} samples in one top-level tile where the "
                             f"density peaks, more than the {self.r2}^{self.D} sequence numbers of a tile; "
                             f"use tile_size <= {fit:.4g}")
        x0, y0, x1, y1 = self.density.rect
        if region is not None:
            g = _check_rect(region, "region")
            x0, y0, x1, y1 = max(x0, g[0]), max(y0, g[1]), min(x1, g[2]), min(y1, g[3])
            if not (x0 < x1 and y0 < y1):
                raise ValueError(f"region {region} does not intersect the density's rect {self.density.rect}")
        self.query = (x0, y0, x1, y1)

    def level_constants(self, L):
        g, dens = self.grid, self.density
        scale = 2.0 ** (-self.k * L)            # sub-tile side in tile units
        side = g.tile_size * scale
        return scale, side, dens._level(side)


def _check_active(S, W, L):
    """Bounded memory: the active sub-tiles of a level are at most about the output size
    (the dilated bound adds a constant factor near peaks)."""
    if W > min(16 * S.hard_cap + S.grid.count, 2**31 // S.r2):
        raise ValueError(f"the adaptive descent needs {W} active sub-tiles at level {L + 1}; "
                         f"raise max_points or coarsen the density")
