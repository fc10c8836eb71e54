"""Adaptive ART: density-driven sampling, importance sampling and stippling (paper §5.2).

Each top-level tile with its ranked sub-tiles is an ordered-dither matrix with
unbounded thresholds (§5.2, Figs. 6-8): the sample whose sequence number in its
top-level tile is ``i`` (Algorithm 2) is kept where

    i + delta < tau(x),     tau(x) = K * f(x),     K = N * s^2 / integral_R f

``f`` is the density over the rectangle ``R``, ``s`` the side of the square
top-level tiles and ``K`` the number of samples a top-level tile receives at
density 1, normalized so that the expected total over ``R`` is ``N``.
``delta = 1/2`` centres the thresholds as in ordered-dither matrices (for an
integer ``tau`` it is the paper's ``i < tau``); :func:`importance_sample`
draws ``delta ~ U[0, 1)`` so that the point intensity is exactly ``N f / Z``.

**Recursive descent with pruning.**  The sub-tile reached by the ranks
``d1 .. dL`` (level ``L``, side ``s r^-L``) has the sequence number
``j = d1 + r^2 d2 + ... + r^(2(L-1)) dL`` for its own point -- the smallest in
its sub-tree, which holds exactly the numbers ``j + r^(2L) k``.  Its child of
rank ``d >= 1`` has the number ``j + r^(2L) d``, again the smallest of its own
sub-tree; the rank-0 child repeats the parent's point (§4.2), so the smallest
number it has yet to decide is ``j + r^(2L+2)``.  A child is visited only when
that first undecided number passes the threshold somewhere in the parent
(``first + delta < K sup f``), and a sub-tile stays active only while
``j + r^(2L) + delta < K sup f`` over it: whole sub-trees are pruned as soon as
the threshold fails.  ``sup f`` comes from a max-pyramid of the density: exact
(conservative) for images, which are piecewise constant; for a callable it is
the maximum of ``f`` at the corners and centres of a ``resolution``-cell grid
times ``margin`` -- exact when ``f`` varies by less than that factor inside a
grid cell.  Every sample is decided once, at the level where it first appears.

**Tiles.**  The top-level tiles are squares of side ``tile_size`` (default:
the shorter side of ``R``) on the aperiodic Thue-Morse lattice (cell
``(X0 + a, Y0 + b)`` for tile column ``a`` and row ``b``).  The sub-tiles of
every level again form a Thue-Morse lattice across tile boundaries (children
are the morphism's images, §3), so the tile size does not change the point
distribution, only the range of thresholds: one tile across the domain gives
the largest range (a tile whose ``tau`` stays below ``1 - delta`` gets no
point, so small tiles lose low densities); the
index cap ``r^(2 D) <= 2^32`` (``D = 16`` levels for 2x2, 8 for 4x4) bounds
``K * max f`` -- exceeded, the call raises and names the largest
``tile_size`` that fits.  The tile grid does not depend on ``N``, so raising
``N`` only adds points: each sample carries the target count at which it
enters (:attr:`AdaptiveSamples.birth`), and sorting by it gives a global
progressive order.

:func:`adaptive_sample_np` is the NumPy reference (level by level, arrays of
active sub-tiles); :func:`adaptive_sample` the Dr.Jit version (per level one
kernel decides every visited sub-tile, ``dr.compress`` compacts the accepted
samples and the active sub-tiles), which returns the same samples in the same
order: both use the same float64 arithmetic (Dr.Jit's fast-math is switched
off in its kernels).  ``region`` restricts either to a rectangle without generating the
rest (localized subdivision, Fig. 8) -- the result is exactly the global set
restricted to it.

>>> from art_core import random_table
>>> s = adaptive_sample_np(lambda x, y: 0.1 + x * x, 400, table=random_table(5, 2))
>>> 300 < len(s) < 500
True
"""

from __future__ import annotations

import dataclasses
import math
import os
import weakref
from pathlib import Path

import numpy as np

from .lattice import cell_ids_np
from .table import Table, load_table

__all__ = ["Density", "read_density_image", "luminance", "TileGrid", "AdaptiveSamples",
           "ImportanceSamples", "adaptive_sample_np", "adaptive_sample", "importance_sample",
           "max_depth", "benchmark_adaptive", "synthetic_image"]

#: Default cap on the number of output samples (Dr.Jit peak ~35-45 B/sample; NumPy several times more).
MAX_POINTS = 20_000_000
#: Most top-level tiles a grid may have.
MAX_TILES = 1 << 22
#: Most pixels a density image may have.
MAX_PIXELS = 1 << 28
_validated = weakref.WeakSet()  # tables already checked by load_table
_EPS_PX = 1e-6  # pixel-space slack of the pyramid lookups (float64 coordinates are far more exact)
_REC709 = (0.2126, 0.7152, 0.0722)


def max_depth(ratio: int) -> int:
    """Deepest level ``D`` with ``ratio^(2 D) <= 2^32`` (sequence numbers fit 32 bits)."""
    k = int(ratio).bit_length() - 1
    return 32 // (2 * k)


# ---------------------------------------------------------------------------------
# Densities
# ---------------------------------------------------------------------------------

def luminance(img) -> np.ndarray:
    """Rec. 709 luminance of an ``(H, W, C)`` image (``C >= 3``: RGB[A]; else channel 0)."""
    a = np.asarray(img, dtype=np.float64)
    if a.ndim == 2:
        return a
    if a.ndim != 3:
        raise ValueError(f"an image must have 2 or 3 dimensions (H, W[, C]), got shape {a.shape}")
    if a.shape[2] >= 3:
        return a[..., 0] * _REC709[0] + a[..., 1] * _REC709[1] + a[..., 2] * _REC709[2]
    return a[..., 0]


def read_density_image(path, *, gamma: float = 1.0, invert: bool = False) -> np.ndarray:
    """Read any image OpenImageIO reads as a density: luminance, optional inversion, gamma.

    Values are the stored ones (8-bit files map to [0, 1], no linearization).
    ``invert`` gives ``vmax - v`` with ``vmax = max(1, max v)`` (dark = dense, for
    stippling); ``gamma`` then raises to that power (``> 1``: more contrast).

    Raises ``ValueError`` for a missing, unreadable or empty file or a bad density.

    >>> img = read_density_image("photo.png", invert=True, gamma=1.5)   # doctest: +SKIP
    """
    import OpenImageIO as oiio
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"density image {str(path)!r} does not exist or is not a file")
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise ValueError(f"cannot read density image {str(path)!r}: {oiio.geterror() or 'unknown format'}")
    try:
        spec = inp.spec()
        if spec.width <= 0 or spec.height <= 0 or spec.nchannels <= 0:
            raise ValueError(f"density image {str(path)!r} is empty ({spec.width}x{spec.height}x{spec.nchannels})")
        if spec.width * spec.height > MAX_PIXELS:
            raise ValueError(f"density image {str(path)!r} has {spec.width}x{spec.height} pixels, "
                             f"more than {MAX_PIXELS}")
        data = inp.read_image(0, 0, 0, spec.nchannels, "float")
        if data is None:
            raise ValueError(f"cannot read the pixels of {str(path)!r}: {inp.geterror() or oiio.geterror()}")
    finally:
        inp.close()
    data = np.asarray(data, dtype=np.float64).reshape(spec.height, spec.width, -1)
    return _shape_values(luminance(data), gamma, invert, f"density image {str(path)!r}")


def _shape_values(v, gamma, invert, what):
    if not (isinstance(gamma, (int, float, np.floating)) and math.isfinite(gamma) and gamma > 0):
        raise ValueError(f"gamma must be a positive finite number, got {gamma!r}")
    v = np.asarray(v, dtype=np.float64)
    _check_values(v, what)
    if invert:
        v = max(1.0, float(v.max())) - v
    if gamma != 1:
        v = v ** float(gamma)
    return v


def _check_values(v, what):
    if v.size == 0:
        raise ValueError(f"{what} is empty (shape {v.shape})")
    bad = ~np.isfinite(v)
    if bad.any():
        raise ValueError(f"{what} has {int(bad.sum())} NaN or infinite values")
    if (v < 0).any():
        raise ValueError(f"{what} has {int((v < 0).sum())} negative values (min {v.min():.3g}); "
                         f"a density must be >= 0")


def _check_rect(rect, name="rect"):
    try:
        r = tuple(float(c) for c in rect)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be (x0, y0, x1, y1), got {rect!r}") from None
    if len(r) != 4 or not all(math.isfinite(c) for c in r) or r[2] <= r[0] or r[3] <= r[1]:
        raise ValueError(f"{name} must be finite (x0, y0, x1, y1) with x0 < x1 and y0 < y1, got {rect!r}")
    return r


def _block_max(a):
    """2x2 block maxima (zero padding for odd sizes)."""
    H, W = a.shape
    p = np.zeros((H + (H & 1), W + (W & 1)), a.dtype)
    p[:H, :W] = a
    return np.maximum(np.maximum(p[0::2, 0::2], p[0::2, 1::2]), np.maximum(p[1::2, 0::2], p[1::2, 1::2]))


def _dilate(m):
    """``D[i, j] = max(m[i-1:i+1, j-1:j+1])`` with zeros outside, shape ``(H+1, W+1)``."""
    H, W = m.shape
    p = np.zeros((H + 2, W + 2), m.dtype)
    p[1:-1, 1:-1] = m
    return np.maximum(np.maximum(p[:-1, :-1], p[:-1, 1:]), np.maximum(p[1:, :-1], p[1:, 1:]))


class Density:
    """A density over a rectangle, prepared for adaptive ART sampling (§5.2).

    Parameters
    ----------
    source : callable, array or path
        ``f(x, y)`` on float64 arrays (for the Dr.Jit path also on Dr.Jit
        ``Float64`` arrays, e.g. arithmetic only -- or give ``drjit_fn``); a 2D
        array or ``(H, W, C)`` image (row 0 at the top, like ``imshow``), read
        as luminance and looked up per pixel (piecewise constant); or an image
        file OpenImageIO reads (:func:`read_density_image`).
    rect : (x0, y0, x1, y1), optional
        The domain, ``y`` up.  Default: the unit square for callables, an
        aspect-preserving ``(0, 0, W/max(W,H), H/max(W,H))`` for images.
    gamma, invert : image options (also for arrays), see :func:`read_density_image`.
    resolution : int
        Callables: grid cells along the longer side, used for the integral
        (midpoint rule) and the pruning bound.
    margin : float
        Callables: the pruning bound is ``margin`` times the maximum of ``f`` at
        a cell's corners and centre.

    Densities must be finite, non-negative and not zero everywhere (checked on
    the image or grid, and at every evaluated sample).  They may span many
    orders of magnitude (Fig. 7); images are stored as float32 after dividing
    by their maximum.

    >>> d = Density(lambda x, y: 1 + x)
    >>> round(d.integral, 6)
    1.5
    """

    def __init__(self, source, rect=None, *, gamma: float = 1.0, invert: bool = False,
                 resolution: int = 512, margin: float = 1.25, drjit_fn=None):
        if not (isinstance(resolution, (int, np.integer)) and 2 <= resolution <= 8192):
            raise ValueError(f"resolution must be an int in [2, 8192], got {resolution!r}")
        if not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin >= 1):
            raise ValueError(f"margin must be a finite number >= 1, got {margin!r}")
        self.fn = self.drjit_fn = None
        self.image = None
        if callable(source):
            self.kind = "function"
            self.fn, self.drjit_fn = source, drjit_fn or source
            self.rect = _check_rect((0, 0, 1, 1) if rect is None else rect)
            self._prepare_function(int(resolution), float(margin))
        else:
            if isinstance(source, (str, os.PathLike)):
                v = read_density_image(source, gamma=gamma, invert=invert)
                what = f"density image {str(source)!r}"
            else:
                try:
                    a = np.asarray(source, dtype=np.float64)
                except (TypeError, ValueError):
                    raise ValueError(f"density must be a callable, an array or an image path, "
                                     f"got {type(source).__name__}") from None
                what = "density image"
                if a.ndim not in (2, 3) or a.size == 0:
                    raise ValueError(f"{what} must be a non-empty (H, W) or (H, W, C) array, got shape {a.shape}")
                if a.shape[0] * a.shape[1] > MAX_PIXELS:
                    raise ValueError(f"{what} has more than {MAX_PIXELS} pixels")
                _check_values(a, what)
                v = _shape_values(luminance(a), gamma, invert, what)
            self.kind = "image"
            H, W = v.shape
            self.rect = _check_rect((0, 0, W / max(W, H), H / max(W, H)) if rect is None else rect)
            vmax = float(v.max())
            if not vmax > 0:
                raise ValueError(f"{what} is zero everywhere: nothing to sample")
            self.image = (v / vmax).astype(np.float32)
            self._prepare_pyramid(self.image, 1.0)
            x0, y0, x1, y1 = self.rect
            self.integral = float(self.image.sum(dtype=np.float64)) * (x1 - x0) * (y1 - y0) / (H * W)
        if not self.integral > 0:
            raise ValueError("density integrates to zero over the rectangle: nothing to sample")

    # -- preparation -------------------------------------------------------------
    def _prepare_function(self, res, margin):
        x0, y0, x1, y1 = self.rect
        w, h = x1 - x0, y1 - y0
        W = max(1, int(round(res * w / max(w, h))))
        H = max(1, int(round(res * h / max(w, h))))
        gx, gy = np.linspace(x0, x1, W + 1), np.linspace(y1, y0, H + 1)  # rows top to bottom
        cx, cy = (gx[:-1] + gx[1:]) / 2, (gy[:-1] + gy[1:]) / 2
        corners = self._eval_grid(*np.meshgrid(gx, gy))
        centres = self._eval_grid(*np.meshgrid(cx, cy))
        self.integral = float(centres.sum()) * w * h / (W * H)
        if not corners.max() > 0 and not centres.max() > 0:
            raise ValueError("density function is zero everywhere on its grid: nothing to sample")
        cell = np.maximum(np.maximum(corners[:-1, :-1], corners[:-1, 1:]),
                          np.maximum(corners[1:, :-1], corners[1:, 1:]))
        cell = np.maximum(cell, centres) * margin
        # stored as float32 relative to the maximum (any float64 range), rounded up
        scale = float(cell.max())
        rel = cell / scale
        b32 = rel.astype(np.float32)
        b32 = np.where(b32 < rel, np.nextafter(b32, np.float32(np.inf)), b32)
        self._prepare_pyramid(b32, scale)

    def _eval_grid(self, X, Y):
        try:
            v = np.asarray(self.fn(X, Y), dtype=np.float64)
        except Exception as e:
            raise ValueError(f"density function failed on a NumPy grid: {type(e).__name__}: {e}") from None
        if v.shape != X.shape:
            try:
                v = np.broadcast_to(v, X.shape)
            except ValueError:
                raise ValueError(f"density function returned shape {v.shape} for inputs of shape {X.shape}") from None
        _check_values(v, "density function (on its grid)")
        return v

    def _prepare_pyramid(self, base, scale):
        """Dilated max-pyramid: ``levels[q][i+1, j+1]`` bounds blocks ``(i..i+1, j..j+1)`` of ``2^q`` cells,
        in units of ``bound_scale``."""
        self.grid_shape = base.shape
        self._base = base
        self.bound_scale = scale
        levels, m = [], base
        while True:
            levels.append(_dilate(m))
            if m.shape == (1, 1):
                break
            m = _block_max(m)
        self.levels = levels
        self.peak = float(levels[-1].max()) * scale  # an upper bound of f
        x0, y0, x1, y1 = self.rect
        self._cu = base.shape[1] / (x1 - x0)  # cells per unit along x, y
        self._cv = base.shape[0] / (y1 - y0)

    def mass_upper(self, box) -> float:
        """An upper bound (for callables: ~``margin`` times) of the integral over ``box``."""
        x0, y0, x1, y1 = self.rect
        H, W = self.grid_shape
        c0 = max(0, int(math.floor((box[0] - x0) * self._cu)))
        c1 = min(W, int(math.ceil((box[2] - x0) * self._cu)))
        r0 = max(0, int(math.floor((y1 - box[3]) * self._cv)))
        r1 = min(H, int(math.ceil((y1 - box[1]) * self._cv)))
        if c1 <= c0 or r1 <= r0:
            return 0.0
        return float(self._base[r0:r1, c0:c1].sum(dtype=np.float64)) * self.bound_scale / (self._cu * self._cv)

    def __repr__(self):
        return f"Density({self.kind}, rect={self.rect}, grid={self.grid_shape}, integral={self.integral:.6g})"

    # -- evaluation (NumPy) --------------------------------------------------------
    def _pixel(self, x, y):
        x0, y0, x1, y1 = self.rect
        H, W = self.image.shape
        col = np.clip(np.floor((x - x0) * self._cu), 0, W - 1).astype(np.int64)
        row = np.clip(np.floor((y1 - y) * self._cv), 0, H - 1).astype(np.int64)
        return row, col

    def _eval_inside(self, x, y):
        """``f`` at points inside the rectangle, float64, checked."""
        if self.kind == "image":
            row, col = self._pixel(x, y)
            return self.image[row, col].astype(np.float64)
        v = np.asarray(self.fn(x, y), dtype=np.float64)
        v = np.broadcast_to(v, x.shape)
        if not np.all(v >= 0):
            bad = ~(v >= 0)
            raise ValueError(f"density function returned {int(bad.sum())} negative or NaN values at "
                             f"sample points (first at {x[bad][0]:.6g}, {y[bad][0]:.6g})")
        return v

    def __call__(self, x, y) -> np.ndarray:
        """``f(x, y)`` (0 outside the rectangle), float64."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        x0, y0, x1, y1 = self.rect
        inside = (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
        out = np.zeros(x.shape)
        out[inside] = self._eval_inside(x[inside], y[inside])
        return out

    def pdf(self, x, y) -> np.ndarray:
        """Normalized density ``f / integral`` (integrates to 1 over the rectangle)."""
        return self(x, y) / self.integral

    def _level(self, side):
        """Pyramid level whose blocks are at least ``side`` (domain units) wide, plus slack."""
        span = side * max(self._cu, self._cv) + 2 * _EPS_PX
        q = 0
        while (1 << q) < span and q < len(self.levels) - 1:
            q += 1
        return q

    def _bound_np(self, q, xs, ye):
        """Upper bound of ``f / bound_scale`` over squares with left edge ``xs`` and top edge ``ye``."""
        x0, y0, x1, y1 = self.rect
        D = self.levels[q]
        inv = 2.0 ** -q
        bi = np.clip(np.floor(((xs - x0) * self._cu - _EPS_PX) * inv), -1, D.shape[1] - 2) + 1
        bj = np.clip(np.floor(((y1 - ye) * self._cv - _EPS_PX) * inv), -1, D.shape[0] - 2) + 1
        return D[bj.astype(np.int64), bi.astype(np.int64)].astype(np.float64)


def _as_density(density, rect) -> Density:
    if isinstance(density, Density):
        if rect is not None and _check_rect(rect) != density.rect:
            raise ValueError(f"rect {rect} differs from the Density's rect {density.rect}")
        return density
    return Density(density, rect)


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

    points: object
    index: object
    tile: object
    value: object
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


@dataclasses.dataclass
class ImportanceSamples:
    """Samples with ``pdf`` (normalized density) and Monte Carlo ``weights = 1/(n pdf)``:
    ``sum(g(x) * weights)`` estimates the integral of ``g`` over the rectangle, unbiased
    (the sample count is random with expectation ``n``)."""

    points: np.ndarray
    pdf: np.ndarray
    weights: np.ndarray
    n: float

    def __len__(self):
        return len(self.points)

    def estimate(self, g) -> float:
        """Unbiased estimate of the integral of ``g(x, y)`` over the rectangle."""
        v = np.asarray(g(self.points[:, 0], self.points[:, 1]), dtype=np.float64)
        return float(np.sum(v * self.weights))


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


_NP_CHUNK = 1 << 20  # children per NumPy chunk



# ---------------------------------------------------------------------------------
# NumPy reference
# ---------------------------------------------------------------------------------

def adaptive_sample_np(density, n, *, table=None, rect=None, tile_size=None, origin=(0, 0),
                       shift=(0.0, 0.0), dither: float = 0.5, region=None,
                       max_points: int = MAX_POINTS, periodic: bool = False) -> AdaptiveSamples:
    """Adaptive ART samples of ``density`` with ``n`` expected points (NumPy reference, §5.2).

    Parameters
    ----------
    density : Density, callable, array or image path (see :class:`Density`)
    n : float
        Expected number of samples over the rectangle (> 0, <= ``max_points``).
    table : table name, path or Table (default: the shipped default)
    rect : domain for a raw ``density`` (see :class:`Density`)
    tile_size : side of the top-level tiles (default: the rectangle's shorter side)
    origin : lattice cell ``(X0, Y0)`` of tile (0, 0); ``shift`` the grid offset in
        tile units (tile (0, 0) starts at ``rect[:2] - shift * tile_size``)
    dither : threshold offset ``delta`` in ``i + delta < tau(x)``
    region : (x0, y0, x1, y1), optional -- only the samples inside it (Fig. 8)
    max_points : cap on ``n`` and on the output (ValueError beyond 1.25x)
    periodic : top-level IDs from the table's periodic environment

    Returns
    -------
    AdaptiveSamples

    >>> from art_core import random_table
    >>> t = random_table(5, 2)
    >>> a = adaptive_sample_np(lambda x, y: 1 + 0 * x, 64, table=t)   # uniform: one tile, 64 samples
    >>> sorted(a.index.tolist()) == list(range(64))
    True
    """
    S = _Setup(density, n, table, rect, tile_size, origin, shift, dither, region, max_points, periodic)
    t, g, dens = S.table, S.grid, S.density
    r, r2 = S.r, S.r2
    qx0, qy0, qx1, qy1 = S.query
    delta, K = S.dither, S.K

    def evaluate(L, tid, X, Y, j, tile, new):
        scale, side, q = S.level_constants(L)
        a = (tile % g.tx).astype(np.float64)
        b = (tile // g.tx).astype(np.float64)
        p = t.points[tid, 0]
        x = g.ox + (a + (X + p[:, 0]) * scale) * g.tile_size
        y = g.oy + (b + (Y + p[:, 1]) * scale) * g.tile_size
        inside = (x >= qx0) & (x < qx1) & (y >= qy0) & (y < qy1)
        f = np.zeros(len(x))
        test = new & inside
        f[test] = dens._eval_inside(x[test], y[test])
        emit = test & (j + delta < K * f)
        # the sub-tile itself: [xs, xe] x [ys, ye]
        xs = g.ox + (a + X * scale) * g.tile_size
        xe = g.ox + (a + (X + 1) * scale) * g.tile_size
        ys = g.oy + (b + Y * scale) * g.tile_size
        ye = g.oy + (b + (Y + 1) * scale) * g.tile_size
        hit = (xs < qx1) & (xe >= qx0) & (ys < qy1) & (ye >= qy0)
        KB = np.zeros(len(x))
        if L < S.D:
            KB[hit] = S.KB * dens._bound_np(q, xs[hit], ye[hit])
        descend = hit & (j + (float(r2) ** L + delta) < KB)
        return emit, descend, x, y, f, KB

    def expand(L, par_state, lo, hi):
        """Viable children (level L+1, rank order §4.3) of active sub-tiles ``lo:hi``: the
        smallest undecided index of the child's sub-tree -- ``j + r^(2L) d`` (its own point)
        for rank ``d >= 1``, ``j + r^(2L+2)`` for rank 0 (whose point is the parent's) --
        must pass the threshold somewhere in the parent, ``first + delta < K sup f``."""
        tid, X, Y, j, tile, KB = (a[lo:hi] for a in par_state)
        W = hi - lo
        d = np.tile(np.arange(r2), W)
        par = np.repeat(np.arange(W), r2)
        R = r2 ** L
        first = np.where(d == 0, j[par] + (float(R * r2) + delta), (j[par] + R * d) + delta)
        ok = first < KB[par]
        d, par = d[ok], par[ok]
        c = t.order[tid[par], d].astype(np.int64)
        return (t.children[tid[par], c].astype(np.int64), X[par] * r + (c % r), Y[par] * r + (c // r),
                j[par] + (r2 ** L) * d, tile[par]), d != 0

    state = (g.ids.copy(), np.zeros(g.count, np.int64), np.zeros(g.count, np.int64),
             np.zeros(g.count, np.int64), np.arange(g.count, dtype=np.int64))
    out = {"x": [], "y": [], "index": [], "tile": [], "value": []}
    total = visited = max_active = 0
    L, parent = 0, None
    while True:
        # level L: decide every sub-tile of `state` (the level-0 tiles, then the viable
        # children of the active level-(L-1) sub-tiles), in chunks of parents to bound memory
        nxt = []
        W = len(parent[0]) if L else g.count
        chunk = max(1, _NP_CHUNK // (r2 if L else 1))
        for lo in range(0, W, chunk):
            hi = min(W, lo + chunk)
            if L:
                sub, new = expand(L - 1, parent, lo, hi)
            else:
                sub, new = tuple(a[lo:hi] for a in state), np.ones(hi - lo, bool)
            visited += len(sub[0])
            emit, descend, x, y, f, KB = evaluate(L, *sub, new)
            for key, v in (("x", x), ("y", y), ("index", sub[3]), ("tile", sub[4]), ("value", f)):
                out[key].append(v[emit])
            total += int(emit.sum())
            if total > S.hard_cap:
                raise ValueError(f"the adaptive set exceeds {S.hard_cap} samples (max_points = {S.max_points}); "
                                 f"raise max_points")
            nxt.append(tuple(a[descend] for a in sub + (KB,)))
        parent = tuple(np.concatenate(c) for c in zip(*nxt))
        Wn = len(parent[0])
        max_active = max(max_active, Wn)
        if Wn == 0:
            break
        _check_active(S, Wn, L)
        L += 1
    pts = np.stack([np.concatenate(out["x"]), np.concatenate(out["y"])], -1)
    return AdaptiveSamples(points=pts, index=np.concatenate(out["index"]).astype(np.uint32),
                           tile=np.concatenate(out["tile"]).astype(np.uint32),
                           value=np.concatenate(out["value"]), grid=g, n=S.n, K=K, dither=delta,
                           integral=dens.integral,
                           stats={"levels": L + 1, "visited": visited, "max_active": max_active, "count": total})


# ---------------------------------------------------------------------------------
# Dr.Jit
# ---------------------------------------------------------------------------------

_points64 = weakref.WeakKeyDictionary()   # Table -> {module name: (px, py)}
_dev_density = weakref.WeakKeyDictionary()  # Density -> {module name: {...}}


def _backend(backend):
    import importlib

    import drjit as dr
    if isinstance(backend, str):
        if backend not in ("llvm", "cuda", "llvm_ad", "cuda_ad"):
            raise ValueError(f"backend must be 'llvm', 'cuda', 'llvm_ad' or 'cuda_ad', got {backend!r}")
        mod = importlib.import_module("drjit." + backend.replace("_ad", ".ad"))
    else:
        mod = backend
    if not hasattr(mod, "Float64") or not hasattr(mod, "UInt32"):
        raise ValueError(f"backend must be a Dr.Jit array module such as drjit.llvm, got {backend!r}")
    from .device import _check_uint
    _check_uint(mod.UInt32(0), "backend")  # refuses a broken LLVM before any kernel compiles
    return dr, mod


def _device_points(table, m):
    per = _points64.setdefault(table, {})
    if m.__name__ not in per:
        import drjit as dr
        px, py = m.Float64(table.points[:, 0, 0]), m.Float64(table.points[:, 0, 1])
        dr.make_opaque(px, py)
        per[m.__name__] = (px, py)
    return per[m.__name__]


def _device_density(dens, m, q):
    import drjit as dr
    per = _dev_density.setdefault(dens, {}).setdefault(m.__name__, {})
    key = ("level", q)
    if key not in per:
        per[key] = m.Float32(dens.levels[q].ravel())
        dr.make_opaque(per[key])
    if dens.kind == "image" and "image" not in per:
        per["image"] = m.Float32(dens.image.ravel())
        dr.make_opaque(per["image"])
    return per


def adaptive_sample(density, n, *, table=None, rect=None, tile_size=None, origin=(0, 0),
                    shift=(0.0, 0.0), dither: float = 0.5, region=None,
                    max_points: int = MAX_POINTS, periodic: bool = False,
                    backend="llvm", numpy: bool = True, expansion: str = "auto") -> AdaptiveSamples:
    """Dr.Jit version of :func:`adaptive_sample_np`: the same samples, in the same order.

    Level by level, one kernel visits the children of the active sub-tiles and
    decides, per child, whether its point is kept and whether its sub-tree can
    hold kept samples; ``dr.compress`` then compacts both, the kept samples are
    written straight into preallocated outputs, and the new active sub-tiles
    count their viable children (no Python branching on array values; the
    density is an image gather or the traced ``drjit_fn``/callable on
    ``Float64`` arrays).  Every per-call and per-level constant is opaque, so
    the kernels compile once and are reused by every level and every call.

    Parameters
    ----------
    As :func:`adaptive_sample_np`, plus
    backend : 'llvm' (default), 'cuda', or a Dr.Jit array module
    numpy : return NumPy arrays (default) or keep Dr.Jit arrays (points as
        ``Array2f``, float32; ``index``/``tile`` ``UInt32``; ``value`` ``Float32``)
    expansion : 'full' evaluates all ``r^2`` children of an active sub-tile (masking
        the ones the reference skips), 'compact' only the viable ones (a prefix sum maps
        slots to parents); 'auto' (default): full for 2x2, compact for larger ratios
        (measured faster each way).  Same result either way.

    >>> from art_core import random_table
    >>> a = adaptive_sample(lambda x, y: 0.1 + x * x, 400, table=random_table(5, 2))  # doctest: +SKIP
    """
    S = _Setup(density, n, table, rect, tile_size, origin, shift, dither, region, max_points, periodic)
    if expansion not in ("auto", "full", "compact"):
        raise ValueError(f"expansion must be 'auto', 'full' or 'compact', got {expansion!r}")
    compact = expansion == "compact" or (expansion == "auto" and S.r2 > 4)
    dr, m = _backend(backend)
    from .device import DeviceTable, _array2f
    Float, F32, UInt, Bool = m.Float64, m.Float32, m.UInt32, m.Bool
    t, g, dens = S.table, S.grid, S.density
    r, r2, k = S.r, S.r2, S.k
    H, W = dens.grid_shape
    step = DeviceTable.get(t, UInt).step
    px64, py64 = _device_points(t, m)
    image = _device_density(dens, m, 0).get("image")

    with dr.scoped_set_flag(dr.JitFlag.FastMath, False):  # the NumPy reference's float64 arithmetic
        def F(v):
            return dr.opaque(Float, v)

        def U(v):
            return dr.opaque(UInt, v)

        K, KBs, delta, ox, oy, ts = F(S.K), F(S.KB), F(S.dither), F(g.ox), F(g.oy), F(g.tile_size)
        qx0, qy0, qx1, qy1 = (F(v) for v in S.query)
        rx0, ry1, cu, cv = F(dens.rect[0]), F(dens.rect[3]), F(dens._cu), F(dens._cv)
        Wm1, Hm1, Wu, tx = F(W - 1), F(H - 1), U(W), U(g.tx)
        eps = F(_EPS_PX)

        class Level:  # the opaque constants of one level
            def __init__(self, L):
                scale, side, q = S.level_constants(L)
                self.L, self.scale, self.inv = L, F(scale), F(2.0 ** -q)
                self.Rd = F(float(r2) ** L + S.dither)  # new descendants have j >= j + r^(2L)
                self.deep = F(float(r2) ** (L + 1) + S.dither)  # rank 0's first undecided index
                self.R = U(r2 ** L) if L < S.D else None
                Hd, Wd = dens.levels[q].shape
                self.bound = _device_density(dens, m, q)[("level", q)]
                self.bW, self.bWm2, self.bHm2 = U(Wd), F(Wd - 2), F(Hd - 2)

        def density_at(x, y, active):
            if image is not None:
                col = UInt(dr.clip(dr.floor((x - rx0) * cu), 0, Wm1))
                row = UInt(dr.clip(dr.floor((ry1 - y) * cv), 0, Hm1))
                return Float(dr.gather(F32, image, row * Wu + col, active)), None
            v = Float(dens.drjit_fn(x, y))
            return dr.select(active, v, 0.0), active & ~(v >= 0)

        def point(lv, tid, XY, ab):
            a, b = Float(ab & 0xFFFF), Float(ab >> 16)
            x = ox + (a + (Float(XY & 0xFFFF) + dr.gather(Float, px64, tid)) * lv.scale) * ts
            y = oy + (b + (Float(XY >> 16) + dr.gather(Float, py64, tid)) * lv.scale) * ts
            return x, y

        def decide(lv, tid, XY, j, ab, new, via=None):
            """Masks (emit, descend, bad) of the sub-tiles of level ``lv`` (symbolic)."""
            x, y = point(lv, tid, XY, ab)
            test = new & (x >= qx0) & (x < qx1) & (y >= qy0) & (y < qy1)
            if via is not None:
                test &= via
            f, bad = density_at(x, y, test)
            jf = Float(j)
            emit = test & (jf + delta < K * f)
            if lv.R is None:  # deepest level: nothing below
                return emit, dr.zeros(Bool, dr.width(emit)), bad
            descend = jf + lv.Rd < kbound(lv, XY, ab)
            return emit, descend if via is None else descend & via, bad

        def kbound(lv, XY, ab):
            """``K`` times the density bound over each sub-tile (0 outside the query box)."""
            a, b = Float(ab & 0xFFFF), Float(ab >> 16)
            Xf, Yf = Float(XY & 0xFFFF), Float(XY >> 16)
            xs = ox + (a + Xf * lv.scale) * ts
            xe = ox + (a + (Xf + 1) * lv.scale) * ts
            ys = oy + (b + Yf * lv.scale) * ts
            ye = oy + (b + (Yf + 1) * lv.scale) * ts
            hit = (xs < qx1) & (xe >= qx0) & (ys < qy1) & (ye >= qy0)
            bi = dr.clip(dr.floor(((xs - rx0) * cu - eps) * lv.inv), -1, lv.bWm2) + 1
            bj = dr.clip(dr.floor(((ry1 - ye) * cv - eps) * lv.inv), -1, lv.bHm2) + 1
            bnd = Float(dr.gather(F32, lv.bound, UInt(bj) * lv.bW + UInt(bi), hit))
            return dr.select(hit, KBs * bnd, 0.0)

        def viable_count(lv, j, KB):
            """Viable children of each active sub-tile (the reference's ``expand``): all ``r^2``
            when rank 0 is viable, else ranks ``1 .. count`` (their first indices increase)."""
            n1 = dr.zeros(UInt, dr.width(j))
            for d in range(1, r2):
                n1 += dr.select(Float(j + lv.R * d) + delta < KB, UInt(1), UInt(0))
            return dr.select(Float(j) + lv.deep < KB, UInt(r2), n1)

        def children(lv, parent, ex, idx):
            """Child ``idx`` of the active sub-tiles ``parent`` (at level lv.L + 1).

            ``ex = (None, None, count)``: all ``r^2`` children in turn (rank ``idx % r^2``),
            flagged viable from the parent's count; else ``(P, offset, count)`` lists only the
            viable ones: the parent of every slot, each parent's first slot and count."""
            tid, XY, j, ab = parent
            P, off, cnt = ex
            if P is None:
                p, d = idx >> (2 * k), idx & (r2 - 1)
                cp = dr.gather(UInt, cnt, p)
                via = (cp == r2) | ((d != 0) & (d <= cp))
            else:
                p = dr.gather(UInt, P, idx)
                slot = idx - dr.gather(UInt, off, p)
                d = dr.select(dr.gather(UInt, cnt, p) == r2, slot, slot + 1)
                via = None
            s = dr.gather(UInt, step, dr.gather(UInt, tid, p) * r2 + d)
            c = s & 0xFF
            xy = dr.gather(UInt, XY, p)
            X = (xy & 0xFFFF) * r + (c & (r - 1))
            Y = (xy >> 16) * r + (c >> k)
            jc = dr.gather(UInt, j, p) + lv.R * d
            return (s >> 8, X | (Y << 16), jc, dr.gather(UInt, ab, p)), d != 0, via

        def expansion(lv, cnt):
            """Slots of the viable children: the parent of every slot, offsets, counts."""
            off = dr.prefix_sum(cnt)  # exclusive
            C = int(dr.sum(cnt)[0])
            marks = dr.zeros(UInt, C)
            dr.scatter(marks, UInt(1), off, dr.arange(UInt, dr.width(cnt)) > 0)  # counts are >= 1
            P = dr.cumsum(marks)  # inclusive: the parent of each slot
            dr.eval(off, P)
            return (P, off, cnt), C

        # outputs, preallocated (grown if ever needed) and shrunk at the end
        expect = S.n * min(1.0, dens.mass_upper(S.query) / dens.integral)
        cap = min(S.hard_cap, int(expect * 1.02) + 4096)
        kinds = (F32, F32, UInt, UInt, F32)
        outs = [dr.empty(T, cap) for T in kinds]
        total = visited = max_active = peak = 0
        ab0 = np.arange(g.count) % g.tx | (np.arange(g.count) // g.tx) << 16
        state = (UInt(g.ids.astype(np.uint32)), dr.zeros(UInt, g.count), dr.zeros(UInt, g.count),
                 UInt(ab0.astype(np.uint32)))
        new, via = dr.full(Bool, True, g.count), None
        parent = plv = ex = None
        L = 0
        while True:
            lv = Level(L)
            Wc = dr.width(state[0])
            visited += Wc
            emit, descend, bad = decide(lv, *state, new, via)
            dr.eval(emit, descend) if bad is None else dr.eval(emit, descend, bad)
            if bad is not None and dr.any(bad)[0]:
                raise ValueError(f"density function returned negative or NaN values at sample points (level {L})")
            ie, idd = dr.compress(emit), dr.compress(descend)
            E, Wn = dr.width(ie), dr.width(idd)
            if total + E > S.hard_cap:
                raise ValueError(f"the adaptive set exceeds {S.hard_cap} samples (max_points = {S.max_points}); "
                                 f"raise max_points")
            if total + E > cap:  # grow the outputs (rare: the count is close to n)
                new_cap = min(S.hard_cap, max(2 * cap, total + E))
                keep = dr.arange(UInt, total)
                grown = [dr.empty(T, new_cap) for T in kinds]
                for o, gr, T in zip(outs, grown, kinds):
                    dr.scatter(gr, dr.gather(T, o, keep), keep)
                dr.eval(*grown)
                outs, cap = grown, new_cap

            def pick(idx):
                return tuple(dr.gather(UInt, a, idx) for a in state) if L == 0 else children(plv, parent, ex, idx)[0]

            if E:
                tid, XY, j, ab = pick(ie)
                x, y = point(lv, tid, XY, ab)
                f, _ = density_at(x, y, dr.full(Bool, True, E))
                slot = U(total) + dr.arange(UInt, E)
                for o, v in zip(outs, (F32(x), F32(y), j, (ab >> 16) * tx + (ab & 0xFFFF), F32(f))):
                    dr.scatter(o, v, slot)
            total += E
            _check_active(S, Wn, L)
            if Wn:
                tid, XY, j, ab = pick(idd)
                cnt = viable_count(lv, j, kbound(lv, XY, ab))
                active = (tid, XY, j, ab)
                dr.eval(*active, cnt)  # also runs the output scatters
            else:
                dr.eval()
            Wp = dr.width(parent[0]) if parent is not None else 0
            # live now: parents (20 B) and their slots (4 B each when compact), masks,
            # indices, the new active set, outputs
            peak = max(peak, 24 * Wp + 6 * Wc + 4 * (E + Wn) + 20 * Wn + 20 * cap)
            max_active = max(max_active, Wn)
            if not Wn:
                break
            parent, plv = active, lv
            ex, C = expansion(lv, cnt) if compact else ((None, None, cnt), Wn * r2)
            state, new, via = children(lv, parent, ex, dr.arange(UInt, C))
            L += 1
        res = [dr.reshape(T, o, total, shrink=True) for o, T in zip(outs, kinds)]
    peak += 4 * dens.image.size if dens.image is not None else 0
    peak += sum(4 * lvl.size for lvl in dens.levels)
    out = AdaptiveSamples(points=_array2f(F32)(res[0], res[1]), index=res[2], tile=res[3], value=res[4],
                          grid=g, n=S.n, K=S.K, dither=S.dither, integral=dens.integral,
                          stats={"levels": L + 1, "visited": visited, "max_active": max_active,
                                 "count": total, "peak_bytes_estimate": peak})
    return out.numpy() if numpy else out


# ---------------------------------------------------------------------------------
# Importance sampling
# ---------------------------------------------------------------------------------

def importance_sample(density, n, *, table=None, rect=None, seed=None, method: str = "numpy",
                      **kwargs) -> ImportanceSamples:
    """Draw about ``n`` samples distributed as ``density``, with their pdf (§5.2, Fig. 7).

    One randomized adaptive ART set: a uniform random lattice origin (among
    ``2^24`` cells per axis), a uniform grid shift and a uniform threshold
    offset ``delta``.  The shift and origin make the configuration stationary,
    the random ``delta`` turns ``#{i : i + delta < tau(x)}`` into ``tau(x)`` in
    expectation, so the intensity of the set is exactly ``n * pdf(x)``
    (Campbell's theorem) and ``sum g(x_i) / (n pdf(x_i))`` is an unbiased
    estimate of the integral of ``g``.  The count is random, with mean ``n``.

    Parameters
    ----------
    density, n, table, rect : as :func:`adaptive_sample_np`
    seed : None, int or numpy Generator
    method : 'numpy' (reference) or 'drjit' (:func:`adaptive_sample`)
    kwargs : passed on (``tile_size``, ``max_points``, ``backend`` ...)

    >>> from art_core import random_table
    >>> s = importance_sample(lambda x, y: 0.5 + x, 256, table=random_table(5, 2), seed=1)
    >>> abs(s.estimate(lambda x, y: x * y) - 0.25) < 0.05
    True
    """
    if method not in ("numpy", "drjit"):
        raise ValueError(f"method must be 'numpy' or 'drjit', got {method!r}")
    for key in ("origin", "shift", "dither"):
        if key in kwargs:
            raise ValueError(f"importance_sample draws {key} itself (from seed)")
    dens = _as_density(density, rect)
    rng = np.random.default_rng(seed)
    origin = tuple(int(v) for v in rng.integers(0, 1 << 24, 2))
    shift = tuple(float(v) for v in rng.random(2))
    delta = float(rng.random())
    fn = adaptive_sample_np if method == "numpy" else adaptive_sample
    res = fn(dens, n, table=table, origin=origin, shift=shift, dither=delta, **kwargs)
    pdf = res.value / dens.integral
    return ImportanceSamples(points=res.points, pdf=pdf, weights=1.0 / (float(n) * pdf), n=float(n))


# ---------------------------------------------------------------------------------
# Benchmark
# ---------------------------------------------------------------------------------

def benchmark_adaptive(table=None, n: int = 1 << 22, repeats: int = 3, backend="llvm",
                       image_size: int = 1024, peak_n: int = 10_000_000) -> dict:
    """Accepted samples per second of :func:`adaptive_sample` (Dr.Jit, device arrays kept).

    Times (best of ``repeats`` after a warm-up, ``dr.eval``/``dr.sync_thread``
    inside the generator) a smooth density ``0.05 + x^2 + y/2`` (traced
    callable) and an image density (a ``image_size``^2 synthetic image with
    smooth ramps, discs and hard edges), both on the unit square with ``n``
    expected samples.  For a ``peak_n``-sample run (scaled to 10^7 samples):
    ``adaptive_peak_MB_1e7`` is estimated from the sizes of the live device arrays,
    ``adaptive_peak_rss_MB_1e7`` measured as the rise of the process's peak
    resident set (Linux ``/proc``; LLVM backend, where device memory is host memory).

    Returns a dict: ``adaptive_Msps`` (smooth), ``adaptive_image_Msps``,
    ``adaptive_peak_MB_1e7``, ``adaptive_peak_rss_MB_1e7``, ``adaptive_bytes_per_sample``,
    counts and levels.

    >>> fig = benchmark_adaptive(n=1 << 18, repeats=1, peak_n=0)   # doctest: +SKIP
    """
    import time

    import drjit as dr
    table = load_table(table)
    smooth = Density(lambda x, y: 0.05 + x * x + 0.5 * y)
    image = Density(synthetic_image(image_size))
    fig = {"adaptive_n": int(n), "adaptive_table": table.name, "adaptive_threads": dr.thread_count()}

    def timed(dens, count):
        best, res = np.inf, None
        for i in range(repeats + 1):
            dr.sync_thread()
            t0 = time.perf_counter()
            res = adaptive_sample(dens, count, table=table, backend=backend, numpy=False)
            dr.eval(res.points, res.index, res.tile, res.value)
            dr.sync_thread()
            if i:  # the first run traces and compiles
                best = min(best, time.perf_counter() - t0)
        return best, res

    for key, dens in (("adaptive_Msps", smooth), ("adaptive_image_Msps", image)):
        dt, res = timed(dens, n)
        fig[key] = len(res) / dt / 1e6
        fig[key.replace("Msps", "count")] = len(res)
        fig[key.replace("Msps", "levels")] = res.stats["levels"]
    if peak_n:
        del res
        dr.flush_malloc_cache()
        rss0 = _reset_peak_rss()
        res = adaptive_sample(smooth, peak_n, table=table, backend=backend, numpy=False,
                              max_points=max(MAX_POINTS, int(peak_n)))
        dr.sync_thread()
        scale = 1e7 / len(res)
        fig["adaptive_peak_MB_1e7"] = res.stats["peak_bytes_estimate"] / 1e6 * scale
        fig["adaptive_bytes_per_sample"] = res.stats["peak_bytes_estimate"] / len(res)
        hwm = _proc_status_kb("VmHWM")
        if rss0 is not None and hwm is not None:  # measured: rise of the peak resident set
            fig["adaptive_peak_rss_MB_1e7"] = (hwm - rss0) * 1024 / 1e6 * scale
    return fig


def _proc_status_kb(key):
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def _reset_peak_rss():
    """Reset the kernel's peak-RSS mark (Linux); the current RSS in kB, or None."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        return None
    return _proc_status_kb("VmRSS")


def synthetic_image(size: int = 512) -> np.ndarray:
    """A test image in [0, 1] (row 0 at the top): a dark-to-light ramp, a smooth blob,
    two hard-edged discs and a thin ring -- a little of everything a stippler meets.

    >>> synthetic_image(64).shape
    (64, 64)
    """
    if not (isinstance(size, (int, np.integer)) and 8 <= size <= 16384):
        raise ValueError(f"size must be an int in [8, 16384], got {size!r}")
    v, u = (np.mgrid[0:size, 0:size] + 0.5) / size
    img = 0.25 + 0.6 * u
    img -= 0.55 * np.exp(-((u - 0.3) ** 2 + (v - 0.35) ** 2) / 0.02)
    img = np.where((u - 0.72) ** 2 + (v - 0.3) ** 2 < 0.015, 0.05, img)
    img = np.where((u - 0.3) ** 2 + (v - 0.78) ** 2 < 0.01, 0.95, img)
    rad = np.sqrt((u - 0.7) ** 2 + (v - 0.75) ** 2)
    img = np.where(np.abs(rad - 0.15) < 0.012, 0.1, img)
    return np.clip(img, 0.0, 1.0)
