"""Figures in the layout of the ART paper's Fig. 10: point set, spectrum, radial power,
anisotropy (one row per point set).

Matplotlib is imported inside the functions and drawn through the Agg canvas directly
(no ``pyplot``, no global backend switch), so ``import art_core.plots`` is cheap and safe
on headless machines.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from . import analysis
from .validate import integer

__all__ = ["default_fmax", "plot_pointset_analysis", "plot_pointset_comparison"]

FMAX_CAP = 256          # a (2*256+1)^2 periodogram of 10^4 points takes about a second
SPECTRUM_VMAX = 3.0     # spectra are shown linearly, clipped to [0, 3] (white noise = 1)


def default_fmax(n: int) -> int:
    """Default largest frequency for N points: ``ceil(2 sqrt(N))``, clamped to [8, 256].

    The blue-noise ring sits near ``|f| ~ sqrt(N)`` (``1.07 sqrt(N)`` for hexagonal
    packing), so ``2 sqrt(N)`` shows the suppressed low frequencies, the ring and the flat
    high-frequency tail.

    Examples
    --------
    >>> default_fmax(96 * 96)
    192
    """
    n = integer("n", n, 1)
    return int(min(max(math.ceil(2.0 * math.sqrt(n)), 8), FMAX_CAP))


def _split(points):
    """(first set to draw, list of all sets for the spectrum)."""
    sets = analysis._as_set_list(points)
    return sets[0], sets


def plot_pointset_analysis(points, path, title: str | None = None, fmax: int | None = None,
                           tile_grid: int | None = None) -> Path:
    """Write a one-row Fig. 10-style analysis of a point set to a PNG.

    Panels: the points (with optional tile boundaries), the periodogram (DC removed, linear
    scale clipped to [0, 3], white noise = 1), the radial power (white noise = 1, dashed) and
    the anisotropy in dB (white-noise level dashed: 0 dB for one periodogram,
    ``-10 log10(K)`` dB for K averaged ones).

    Parameters
    ----------
    points : array_like, shape (N, 2) or (R, N, 2)
        A point set in [0, 1)^2. With R sets, the first is drawn and the spectrum panels use
        the mean periodogram of all R (lower-variance curves).
    path : str or os.PathLike
        Output PNG file; parent folders are created.
    title : str, optional
        Figure title (also used as the row label).
    fmax : int, optional
        Largest frequency; default :func:`default_fmax` (``~2 sqrt(N)``, at most 256).
    tile_grid : int, optional
        Draw light lines at the boundaries of a ``tile_grid x tile_grid`` tiling.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> from art_core.analysis import jittered
    >>> plot_pointset_analysis(jittered(1024, rng=0), "/tmp/jit.png", "jittered", tile_grid=32)
    PosixPath('/tmp/jit.png')
    """
    return plot_pointset_comparison([(points, title)], path, fmax=fmax, tile_grid=tile_grid,
                                    title=title)


def _parse_rows(rows):
    """``[(shown, sets, label)]`` of validated ``(points, label)`` rows."""
    rows = list(rows)
    if not rows:
        raise ValueError("rows must contain at least one (points, label) pair")
    parsed = []
    for i, row in enumerate(rows):
        if not (isinstance(row, (tuple, list)) and len(row) == 2):
            raise ValueError(f"rows[{i}] must be a (points, label) pair")
        pts, label = row
        if label is not None and not isinstance(label, str):
            raise ValueError(f"rows[{i}] label must be a str or None, got {label!r}")
        shown, sets = _split(pts)
        parsed.append((shown, sets, label))
    return parsed


def _plot_row(fig, axes, shown, sets, label, fmax, tile_grid):
    """One row of :func:`plot_pointset_comparison`: the points, the periodogram, the
    radial power and the anisotropy."""
    f = analysis.frequencies(fmax)
    ax_pts, ax_spec, ax_rad, ax_ani = axes
    n = len(shown)
    k = len(sets)
    P = analysis.mean_periodogram(sets, fmax)
    radius, power = analysis.radial_average(P, fmax)
    _, aniso = analysis.anisotropy(P, fmax)

    # Point set
    if tile_grid is not None and tile_grid > 1:
        ticks = np.arange(1, tile_grid) / tile_grid
        lw = 0.6 if tile_grid <= 32 else 0.3
        for t in ticks:
            ax_pts.axvline(t, color="0.85", lw=lw, zorder=0)
            ax_pts.axhline(t, color="0.85", lw=lw, zorder=0)
    ax_pts.scatter(shown[:, 0], shown[:, 1], s=float(np.clip(3000.0 / n, 0.15, 6.0)),
                   c="k", linewidths=0, rasterized=True)
    ax_pts.set(xlim=(0, 1), ylim=(0, 1), aspect="equal", xticks=[], yticks=[])
    head = f"{label}\n" if label else ""
    ax_pts.set_title(f"{head}N = {n}" + (f", {k} sets" if k > 1 else ""), fontsize=9)

    # Spectrum (DC removed, linear, clipped)
    img = P.copy()
    img[fmax, fmax] = np.nan
    ext = (f[0] - 0.5, f[-1] + 0.5, f[0] - 0.5, f[-1] + 0.5)
    im = ax_spec.imshow(img, origin="lower", extent=ext, cmap="gray", vmin=0.0,
                        vmax=SPECTRUM_VMAX, interpolation="nearest")
    ax_spec.set(xlabel="$f_x$", ylabel="$f_y$", aspect="equal")
    ax_spec.set_title("periodogram (clipped at 3)", fontsize=9)
    fig.colorbar(im, ax=ax_spec, shrink=0.8)

    # Radial power
    ref_f = math.sqrt(n)
    ax_rad.plot(radius, power, color="C0", lw=1.0)
    ax_rad.axhline(1.0, color="0.4", ls="--", lw=0.8, label="white noise")
    ax_rad.axvline(ref_f, color="0.6", ls=":", lw=0.8, label=r"$\sqrt{N}$")
    ax_rad.set(xlim=(0, fmax), ylim=(0, None), xlabel="|f|", ylabel="power")
    ax_rad.set_title("radial power", fontsize=9)
    ax_rad.legend(fontsize=7, loc="lower right")

    # Anisotropy
    ref_db = analysis.white_noise_anisotropy_db(k)
    ax_ani.plot(radius, aniso, color="C3", lw=1.0)
    ax_ani.axhline(ref_db, color="0.4", ls="--", lw=0.8,
                   label=f"white noise ({ref_db:.0f} dB, K={k})")
    ax_ani.axvline(ref_f, color="0.6", ls=":", lw=0.8)
    ax_ani.set(xlim=(0, fmax), xlabel="|f|", ylabel="anisotropy [dB]")
    ax_ani.set_title("anisotropy", fontsize=9)
    ax_ani.legend(fontsize=7, loc="upper right")


def plot_pointset_comparison(rows, path, fmax: int | None = None,
                             tile_grid: int | None = None, title: str | None = None) -> Path:
    """Write a multi-row Fig. 10-style figure, one row per ``(points, label)`` pair.

    Typical use: ``[(before, "before snapping"), (after, "after snapping")]``. All rows
    share ``fmax`` and the colour scale so they can be compared directly.

    Parameters
    ----------
    rows : sequence of (points, label)
        ``points`` as in :func:`plot_pointset_analysis`; ``label`` is a str or None.
    path : str or os.PathLike
        Output PNG file; parent folders are created.
    fmax : int, optional
        Largest frequency for every row; default :func:`default_fmax` of the largest N.
    tile_grid : int, optional
        Tiles per axis for the light boundary grid on the point panels.
    title : str, optional
        Figure title.

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> from art_core.analysis import white_noise, jittered
    >>> rows = [(white_noise(256, rng=0), "white"), (jittered(256, rng=0), "jittered")]
    >>> plot_pointset_comparison(rows, "/tmp/cmp.png").name
    'cmp.png'
    """
    parsed = _parse_rows(rows)
    n_max = max(len(s) for _, sets, _ in parsed for s in sets)
    fmax = default_fmax(n_max) if fmax is None else integer("fmax", fmax, 1)
    if tile_grid is not None:
        tile_grid = integer("tile_grid", tile_grid, 1)
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"path must be a str or os.PathLike, got {path!r}")
    path = Path(path)

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n_rows = len(parsed)
    fig = Figure(figsize=(13.0, 3.3 * n_rows + (0.4 if title else 0.0)), dpi=110,
                 layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_2d(fig.subplots(n_rows, 4, squeeze=False))
    if title:
        fig.suptitle(title)
    for r, (shown, sets, label) in enumerate(parsed):
        _plot_row(fig, axes[r], shown, sets, label, fmax, tile_grid)

    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    return path


def write_png(path, img):
    """Write an image in [0, 1] -- (H, W), (H, W, 3) or (H, W, 4) -- as an 8-bit PNG
    through OpenImageIO; raises ``OSError`` naming the path if it cannot."""
    import OpenImageIO as oiio
    a = np.clip(np.round(np.asarray(img, dtype=np.float64) * 255), 0, 255).astype(np.uint8)
    if a.ndim == 2:
        a = a[..., None]
    a = np.ascontiguousarray(a)
    spec = oiio.ImageSpec(a.shape[1], a.shape[0], a.shape[2], "uint8")
    out = oiio.ImageOutput.create(str(path))
    if out is None or not out.open(str(path), spec) or not out.write_image(a):
        raise OSError(f"cannot write {path}: {oiio.geterror()}")
    out.close()
    return path
