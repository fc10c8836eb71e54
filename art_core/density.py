"""Densities for adaptive ART (paper §5.2): images and callables, and the max-pyramid
that bounds a density over any sub-tile (the pruning test of the descent).

:class:`Density` wraps an image (piecewise constant, its pyramid exact) or a callable
(sampled on a grid, the pyramid scaled by a safety ``margin``); ``read_density_image``
and ``luminance`` turn image files into densities; ``synthetic_image`` is the
test image of the figures.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

__all__ = ["Density", "read_density_image", "luminance", "synthetic_image", "MAX_PIXELS"]

#: Most pixels a density image may have.
MAX_PIXELS = 1 << 28
_EPS_PX = 1e-6  # pixel-space slack of the pyramid lookups (float64 coordinates are far more exact)
_REC709 = (0.2126, 0.7152, 0.0722)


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
