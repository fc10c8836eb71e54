"""Point-set analysis: spectra, spacing, and integration error.

Everything here works on 2D point sets in the unit square, stored as float arrays of
shape ``(N, 2)`` (one set) or ``(R, N, 2)`` (R randomizations of the same sampler).
Only NumPy and SciPy are used, so the module can be imported without Mitsuba/Dr.Jit.

Contents
--------
Spectrum (the paper's Fig. 10)
    :func:`frequencies`, :func:`periodogram`, :func:`mean_periodogram`,
    :func:`radial_average`, :func:`anisotropy`.
Spacing
    :func:`normalized_min_distance`, :func:`mean_normalized_min_distance`.
Reference samplers
    :func:`white_noise`, :func:`jittered`, :func:`sobol_owen`.
Integration error ("shadow-edge proxy")
    :func:`integrands`, :class:`Integrands`, :func:`integration_mse`,
    :class:`IntegrationError`, :func:`halfplane_area`.

Conventions
-----------
* Frequencies are integers ``f = (fx, fy)`` with ``-fmax <= fx, fy <= fmax``; arrays over
  the frequency grid are indexed ``P[iy, ix]`` with ``fy = iy - fmax`` and
  ``fx = ix - fmax`` (row = fy, so ``plt.imshow(P, origin='lower')`` shows fx to the right
  and fy upwards).
* Periodograms are normalized by N, so white noise has expected power 1 at every
  ``f != 0`` and the DC term equals N exactly.
* ``rng`` arguments accept anything :func:`numpy.random.default_rng` accepts: an int seed,
  a :class:`numpy.random.Generator`, or ``None`` (fresh OS entropy).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree
from scipy.special import erf

from .validate import integer

__all__ = [
    "frequencies",
    "periodogram",
    "mean_periodogram",
    "radial_average",
    "anisotropy",
    "white_noise_anisotropy_db",
    "normalized_min_distance",
    "mean_normalized_min_distance",
    "hexagonal_spacing",
    "white_noise",
    "jittered",
    "sobol_owen",
    "halfplane_area",
    "Integrands",
    "integrands",
    "IntegrationError",
    "integration_mse",
    "INTEGRAND_KINDS",
    "strata_occupancy",
]

INTEGRAND_KINDS = ("halfplane", "disk", "gaussian", "ramp")

# Largest number of float64 elements in one temporary (R_chunk * N * F); 2**22 doubles
# = 32 MiB, so even with a handful of temporaries alive peak memory stays ~200 MiB.
_CHUNK_ELEMENTS = 1 << 22


# ----------------------------------------------------------------------------------------
# argument checking
# ----------------------------------------------------------------------------------------

def _as_generator(rng) -> np.random.Generator:
    try:
        return np.random.default_rng(rng)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"rng must be an int seed, a numpy.random.Generator or None, got {rng!r}"
        ) from exc


def _check_points(points, name: str = "points", unit: bool = False) -> np.ndarray:
    """Return ``points`` as a float64 (N, 2) array, or raise ValueError."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
        raise ValueError(f"{name} must have shape (N, 2) with N >= 1, got {pts.shape}")
    return _check_point_sets(pts, name, unit)[0]


def _check_point_sets(point_sets, name: str = "point_sets", unit: bool = False) -> np.ndarray:
    """Return ``point_sets`` as a float64 (R, N, 2) array; an (N, 2) array means R = 1."""
    sets = np.asarray(point_sets, dtype=np.float64)
    if sets.ndim == 2:
        sets = sets[None]
    if sets.ndim != 3 or sets.shape[2] != 2 or sets.shape[0] < 1 or sets.shape[1] < 1:
        raise ValueError(
            f"{name} must have shape (R, N, 2) or (N, 2), got {np.shape(point_sets)}"
        )
    if not np.all(np.isfinite(sets)):
        raise ValueError(f"{name} must be finite")
    if unit and (sets.min() < 0.0 or sets.max() >= 1.0):
        raise ValueError(
            f"{name} must lie in [0, 1)^2, got range [{sets.min():g}, {sets.max():g}]"
        )
    return sets


def _check_spectrum(P, fmax) -> tuple[np.ndarray, int]:
    P = np.asarray(P, dtype=np.float64)
    if P.ndim != 2 or P.shape[0] != P.shape[1] or P.shape[0] % 2 != 1:
        raise ValueError(f"P must be a square (2*fmax+1, 2*fmax+1) array, got {P.shape}")
    if fmax is None:
        fmax = (P.shape[0] - 1) // 2
    fmax = integer("fmax", fmax, 1)
    if P.shape != (2 * fmax + 1, 2 * fmax + 1):
        raise ValueError(
            f"P has shape {P.shape}, which does not match fmax={fmax} "
            f"(expected {(2 * fmax + 1, 2 * fmax + 1)})"
        )
    return P, fmax


# ----------------------------------------------------------------------------------------
# spectrum
# ----------------------------------------------------------------------------------------

def frequencies(fmax: int) -> np.ndarray:
    """Integer frequencies ``-fmax, ..., fmax`` along one axis.

    Parameters
    ----------
    fmax : int
        Largest frequency, >= 1.

    Returns
    -------
    ndarray of int, shape (2*fmax+1,)
        ``f[i] = i - fmax``; the same vector indexes both axes of :func:`periodogram`.

    Examples
    --------
    >>> frequencies(2)
    array([-2, -1,  0,  1,  2])
    """
    fmax = integer("fmax", fmax, 1)
    return np.arange(-fmax, fmax + 1)


def _radius_grid(fmax: int) -> np.ndarray:
    f = frequencies(fmax)
    return np.hypot(f[None, :], f[:, None])  # [iy, ix] -> |f|


def periodogram(points, fmax: int) -> np.ndarray:
    """Periodogram of a point set on the integer frequency grid.

    ``P(f) = |sum_j exp(-2 pi i f . x_j)|^2 / N`` for ``f = (fx, fy)`` with
    ``-fmax <= fx, fy <= fmax``. The 2D sum is separable,
    ``exp(-2 pi i f.x) = exp(-2 pi i fx x) exp(-2 pi i fy y)``, so with
    ``Ex[j, a] = exp(-2 pi i x_j fx_a)`` and ``Ey[j, b] = exp(-2 pi i y_j fy_b)`` (both N x F)
    the whole grid is the single matrix product ``Ey^T @ Ex``.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Point set, normally in [0, 1)^2. Because frequencies are integers, P is
        1-periodic in every coordinate: points outside the square act as if wrapped.
    fmax : int
        Largest frequency along each axis, >= 1.

    Returns
    -------
    P : ndarray, shape (2*fmax+1, 2*fmax+1)
        ``P[iy, ix]`` is the power at ``fx = ix - fmax``, ``fy = iy - fmax``. The DC term
        ``P[fmax, fmax]`` is left as computed, i.e. exactly ``N``; remove it before
        display. White noise has ``E[P(f)] = 1`` for ``f != 0``, and ``P(f) = P(-f)``.

    Examples
    --------
    >>> P = periodogram(white_noise(256, rng=1), fmax=32)
    >>> P.shape, float(P[32, 32])
    ((65, 65), 256.0)
    """
    pts = _check_points(points)
    fmax = integer("fmax", fmax, 1)
    f = frequencies(fmax).astype(np.float64)
    # Reduce x * f modulo 1 before exponentiating so the phase stays accurate for large f.
    Ex = np.exp(-2j * np.pi * np.mod(np.outer(pts[:, 0], f), 1.0))  # (N, F): fx
    Ey = np.exp(-2j * np.pi * np.mod(np.outer(pts[:, 1], f), 1.0))  # (N, F): fy
    S = Ey.T @ Ex  # S[iy, ix] = sum_j exp(-2 pi i (fx x_j + fy y_j))
    P = (S.real**2 + S.imag**2) / pts.shape[0]
    P[fmax, fmax] = pts.shape[0]  # exact value of |sum_j 1|^2 / N, free of rounding
    return P


def mean_periodogram(point_sets, fmax: int) -> np.ndarray:
    """Periodogram averaged over several point sets (same convention as :func:`periodogram`).

    Averaging K independent realizations reduces the variance of the estimate by K, which
    is what Ulichney's and Heck et al.'s radial power and anisotropy plots use.

    Parameters
    ----------
    point_sets : array_like, shape (R, N, 2) or (N, 2), or a list of (N_r, 2) arrays
        Realizations; sets of different sizes are allowed in a list.
    fmax : int
        Largest frequency, >= 1.

    Returns
    -------
    ndarray, shape (2*fmax+1, 2*fmax+1)

    Examples
    --------
    >>> sets = white_noise(128, rng=0, n_sets=8)
    >>> mean_periodogram(sets, fmax=16).shape
    (33, 33)
    """
    sets = _as_set_list(point_sets)
    return np.mean([periodogram(s, fmax) for s in sets], axis=0)


def _annuli(fmax: int):
    """Radii k = 1..fmax and the annulus index round(|f|) of every grid frequency."""
    ring = np.floor(_radius_grid(fmax) + 0.5).astype(int)  # k - 1/2 <= |f| < k + 1/2
    return np.arange(1, fmax + 1), ring


def radial_average(P, fmax: int | None = None, min_count: int = 2):
    """Mean power over annuli of unit width (the "radial power" panel of Fig. 10).

    Annulus ``k`` (``k = 1 .. fmax``) contains the integer frequencies with
    ``k - 1/2 <= |f| < k + 1/2``. Only complete annuli (``k <= fmax``) are used, the DC term
    is excluded (it is the only frequency with ``|f| < 1/2``).

    Parameters
    ----------
    P : array_like, shape (2*fmax+1, 2*fmax+1)
        Output of :func:`periodogram` or :func:`mean_periodogram`.
    fmax : int, optional
        Must match ``P``; inferred from its shape if omitted.
    min_count : int, default 2
        Annuli with fewer frequencies are reported as NaN. (On the integer grid every
        annulus k >= 1 has at least 4, so this only matters for custom calls.)

    Returns
    -------
    radius : ndarray of float, shape (fmax,)
        ``1, 2, ..., fmax``.
    power : ndarray, shape (fmax,)
        Mean of P over each annulus; 1 for white noise.

    Examples
    --------
    >>> P = periodogram(white_noise(4096, rng=0), fmax=64)
    >>> radius, power = radial_average(P)
    >>> bool(abs(power[10:].mean() - 1) < 0.05)
    True
    """
    P, fmax = _check_spectrum(P, fmax)
    min_count = integer("min_count", min_count, 1)
    radii, ring = _annuli(fmax)
    counts = np.bincount(ring.ravel(), minlength=fmax + 2)[1 : fmax + 1]
    sums = np.bincount(ring.ravel(), weights=P.ravel(), minlength=fmax + 2)[1 : fmax + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        power = np.where(counts >= min_count, sums / counts, np.nan)
    return radii.astype(np.float64), power


def anisotropy(P, fmax: int | None = None, min_count: int = 2):
    """Anisotropy per annulus in dB (the "anisotropy" panel of Fig. 10; Ulichney 1987).

    ``A(k) = 10 log10( s^2(k) / Pbar(k)^2 )`` where ``Pbar(k)`` is the mean and ``s^2(k)`` the
    unbiased sample variance (``ddof=1``) of P over annulus k (same annuli as
    :func:`radial_average`). It measures how far the spectrum is from radially symmetric.

    Reference level: for white noise the periodogram at f != 0 is exponentially distributed,
    so ``s^2 ~ Pbar^2`` and ``A ~ 0 dB`` for a single periodogram; averaging K periodograms
    (:func:`mean_periodogram`) lowers it to ``-10 log10(K)`` dB (the familiar -10 dB line is
    K = 10). See :func:`white_noise_anisotropy_db`. Peaks above the reference reveal spikes,
    e.g. harmonics of the tiling.

    Parameters
    ----------
    P : array_like, shape (2*fmax+1, 2*fmax+1)
        Output of :func:`periodogram` or :func:`mean_periodogram`.
    fmax : int, optional
        Must match ``P``; inferred from its shape if omitted.
    min_count : int, default 2
        Annuli with fewer frequencies (too few for a variance) are NaN; so are annuli with
        zero mean power. Zero variance gives ``-inf``.

    Returns
    -------
    radius : ndarray of float, shape (fmax,)
    anisotropy_db : ndarray, shape (fmax,)

    Examples
    --------
    >>> P = periodogram(white_noise(4096, rng=0), fmax=64)
    >>> radius, a = anisotropy(P)
    >>> bool(abs(np.nanmean(a[10:])) < 1.5)
    True
    """
    P, fmax = _check_spectrum(P, fmax)
    min_count = integer("min_count", min_count, 2)
    radii, ring = _annuli(fmax)
    flat_ring, flat_P = ring.ravel(), P.ravel()
    n = np.bincount(flat_ring, minlength=fmax + 2)[1 : fmax + 1].astype(np.float64)
    s1 = np.bincount(flat_ring, weights=flat_P, minlength=fmax + 2)[1 : fmax + 1]
    mean = s1 / n
    # Two-pass variance for accuracy: sum (P - mean_k)^2 per annulus.
    mean_of_ring = np.zeros(ring.max() + 1)
    mean_of_ring[1 : fmax + 1] = mean
    s2 = np.bincount(flat_ring, weights=(flat_P - mean_of_ring[flat_ring]) ** 2,
                     minlength=fmax + 2)[1 : fmax + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        var = s2 / (n - 1)
        a = 10.0 * np.log10(var / mean**2)
    a = np.where((n >= min_count) & (mean > 0), a, np.nan)
    return radii.astype(np.float64), a


def white_noise_anisotropy_db(n_periodograms: int = 1) -> float:
    """Expected anisotropy of white noise, ``-10 log10(K)`` dB for K averaged periodograms.

    Examples
    --------
    >>> white_noise_anisotropy_db(10)
    -10.0
    """
    k = integer("n_periodograms", n_periodograms, 1)
    return 0.0 - 10.0 * math.log10(k)  # 0.0 - ... avoids "-0.0"


# ----------------------------------------------------------------------------------------
# spacing
# ----------------------------------------------------------------------------------------

def hexagonal_spacing(n: int) -> float:
    """Nearest-neighbour distance of N points in hexagonal packing of the unit square.

    ``d_hex = sqrt(2 / (sqrt(3) N))`` (each point owns a hexagon of area
    ``sqrt(3)/2 d^2 = 1/N``).

    Examples
    --------
    >>> round(hexagonal_spacing(1024), 5)
    0.03358
    """
    n = integer("n", n, 1)
    return math.sqrt(2.0 / (math.sqrt(3.0) * n))


def normalized_min_distance(points, toroidal: bool = False) -> float:
    """Smallest pairwise distance divided by the hexagonal spacing.

    ``min_{i != j} |x_i - x_j| / sqrt(2 / (sqrt(3) N))``; 1.0 is hexagonal packing, the
    maximum achievable; good blue noise reaches roughly 0.75-0.85, white noise tends to 0.

    Parameters
    ----------
    points : array_like, shape (N, 2), N >= 2
    toroidal : bool, default False
        Measure distances on the unit torus (wrap-around), as is right for tileable sets;
        points must then lie in [0, 1)^2.

    Returns
    -------
    float

    Examples
    --------
    >>> g = (np.stack(np.meshgrid(np.arange(8), np.arange(8)), -1).reshape(-1, 2) + 0.5) / 8
    >>> round(normalized_min_distance(g, toroidal=True), 4)  # square grid: sqrt(sqrt(3)/2)
    0.9306
    """
    if not isinstance(toroidal, (bool, np.bool_)):
        raise ValueError(f"toroidal must be True or False, got {toroidal!r}")
    pts = _check_points(points, unit=bool(toroidal))
    if pts.shape[0] < 2:
        raise ValueError(f"points must contain at least 2 points, got {pts.shape[0]}")
    tree = cKDTree(pts, boxsize=1.0 if toroidal else None)
    dist, _ = tree.query(pts, k=2)
    return float(dist[:, 1].min() / hexagonal_spacing(pts.shape[0]))


def mean_normalized_min_distance(point_sets, toroidal: bool = False) -> float:
    """Mean of :func:`normalized_min_distance` over several point sets.

    Parameters
    ----------
    point_sets : array_like, shape (R, N, 2), or a list of (N_r, 2) arrays
    toroidal : bool, default False

    Returns
    -------
    float

    Examples
    --------
    >>> sets = jittered(64, rng=0, n_sets=16)
    >>> 0.0 < mean_normalized_min_distance(sets) < 1.0
    True
    """
    sets = _as_set_list(point_sets)
    return float(np.mean([normalized_min_distance(s, toroidal) for s in sets]))


def _as_set_list(point_sets) -> list[np.ndarray]:
    if isinstance(point_sets, (list, tuple)):
        if len(point_sets) == 0:
            raise ValueError("point_sets must contain at least one set")
        if all(np.ndim(s) == 2 for s in point_sets):
            return [_check_points(s, "point_sets[i]") for s in point_sets]
    return list(_check_point_sets(point_sets))


# ----------------------------------------------------------------------------------------
# reference samplers
# ----------------------------------------------------------------------------------------

_BELOW_ONE = np.nextafter(1.0, 0.0)


def _many(make, n_sets, rng):
    gen = _as_generator(rng)
    if n_sets is None:
        return make(gen)
    n_sets = integer("n_sets", n_sets, 1)
    return np.stack([make(gen) for _ in range(n_sets)])


def white_noise(n: int, rng=None, n_sets: int | None = None) -> np.ndarray:
    """Independent uniform points in [0, 1)^2.

    Parameters
    ----------
    n : int
        Number of points, >= 1.
    rng : int, numpy.random.Generator or None
    n_sets : int, optional
        If given, return that many independent sets.

    Returns
    -------
    ndarray, shape (n, 2), or (n_sets, n, 2) if ``n_sets`` is given

    Examples
    --------
    >>> white_noise(4, rng=0).shape
    (4, 2)
    """
    n = integer("n", n, 1)
    return _many(lambda g: g.random((n, 2)), n_sets, rng)


def jittered(n: int, rng=None, n_sets: int | None = None) -> np.ndarray:
    """Jittered (stratified) sampling: one uniform point in each cell of a k x k grid.

    Parameters
    ----------
    n : int
        Number of points; must be a perfect square ``k * k``.
    rng : int, numpy.random.Generator or None
    n_sets : int, optional
        If given, return that many independent sets.

    Returns
    -------
    ndarray, shape (n, 2), or (n_sets, n, 2)
        Cells in row-major order (x fastest).

    Examples
    --------
    >>> p = jittered(16, rng=0)
    >>> np.array_equal(np.sort(np.floor(p[:, 0] * 4)), np.repeat(np.arange(4.0), 4))
    True
    """
    n = integer("n", n, 1)
    k = math.isqrt(n)
    if k * k != n:
        raise ValueError(f"n must be a perfect square for jittered sampling, got {n}")
    iy, ix = np.divmod(np.arange(n), k)
    cells = np.stack([ix, iy], axis=1).astype(np.float64)

    def make(g):
        return np.minimum((cells + g.random((n, 2))) / k, _BELOW_ONE)

    return _many(make, n_sets, rng)


def sobol_owen(n: int, rng=None, n_sets: int | None = None) -> np.ndarray:
    """First n points of an Owen-scrambled 2D Sobol sequence (``scipy.stats.qmc.Sobol``).

    Each set uses a fresh random scramble drawn from ``rng``. Powers of two keep the
    (0, m, 2)-net property; other n are allowed (scipy's balance warning is silenced).

    Parameters
    ----------
    n : int
        Number of points, >= 1.
    rng : int, numpy.random.Generator or None
    n_sets : int, optional
        If given, return that many independently scrambled sets.

    Returns
    -------
    ndarray, shape (n, 2), or (n_sets, n, 2)

    Examples
    --------
    >>> p = sobol_owen(64, rng=0)
    >>> np.array_equal(np.sort(np.floor(p[:, 0] * 64)), np.arange(64.0))  # stratified
    True
    """
    n = integer("n", n, 1)
    from scipy.stats import qmc

    def make(g):
        try:
            engine = qmc.Sobol(d=2, scramble=True, rng=g)
        except TypeError:  # scipy < 1.15 spells it `seed`
            engine = qmc.Sobol(d=2, scramble=True, seed=g)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*balance properties of Sobol")
            return engine.random(n)

    return _many(make, n_sets, rng)


# ----------------------------------------------------------------------------------------
# integration error: the shadow-edge proxy
# ----------------------------------------------------------------------------------------

_SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])  # counter-clockwise


def strata_occupancy(point_sets) -> float:
    """Mean fraction of the N one-dimensional strata ``[k/N, (k+1)/N)`` of each axis that
    hold a point (1.0: every set is N-rooks; white noise: about 1 - 1/e).

    >>> strata_occupancy(jittered(16, rng=0, n_sets=4)) < 1.0
    True
    >>> strata_occupancy(sobol_owen(16, rng=0, n_sets=4))
    1.0
    """
    sets = _check_point_sets(point_sets, unit=True)
    R, N, _ = sets.shape
    k = np.minimum(np.floor(sets * N).astype(np.int64), N - 1)         # (R, N, 2)
    filled = [len(np.unique(k[r, :, a])) for r in range(R) for a in (0, 1)]
    return float(np.mean(filled) / N)


def halfplane_area(normal, c) -> np.ndarray:
    """Area of ``{x in [0,1]^2 : normal . x < c}`` for many lines at once.

    The unit square is clipped by each half-plane (one Sutherland-Hodgman pass: keep the
    inside corners, insert the crossing point on every edge whose ends lie on opposite
    sides), and the area of the clipped polygon follows from the shoelace formula.

    Parameters
    ----------
    normal : array_like, shape (F, 2) or (2,)
        Line normals (need not be unit length, must be non-zero).
    c : array_like, shape (F,) or scalar
        Offsets.

    Returns
    -------
    ndarray, shape (F,) (or a 0-d array for a single line)

    Examples
    --------
    >>> round(float(halfplane_area([1.0, 0.0], 0.3)), 12)  # x < 0.3
    0.3
    >>> float(halfplane_area([1.0, 1.0], 1.0))  # below the anti-diagonal
    0.5
    """
    normal = np.asarray(normal, dtype=np.float64)
    c = np.asarray(c, dtype=np.float64)
    scalar = normal.ndim == 1
    normal = np.atleast_2d(normal)
    c = np.broadcast_to(np.atleast_1d(c), (normal.shape[0],))
    if normal.shape[1] != 2 or not np.all(np.isfinite(normal)) or not np.all(np.isfinite(c)):
        raise ValueError(f"normal must be finite with shape (F, 2), got {normal.shape}")
    if np.any(np.hypot(normal[:, 0], normal[:, 1]) == 0):
        raise ValueError("normal must be non-zero")

    # Signed distance-like value of each corner: s > 0 inside (normal . v < c).
    s = c[:, None] - normal @ _SQUARE.T                      # (F, 4)
    s_next = np.roll(s, -1, axis=1)
    v, v_next = _SQUARE, np.roll(_SQUARE, -1, axis=0)         # edges v_k -> v_{k+1}
    inside = s > 0
    crosses = (s > 0) != (s_next > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(crosses, s / (s - s_next), 0.0)          # (F, 4), in [0, 1]
    crossing = v[None] + t[..., None] * (v_next - v)[None]    # (F, 4, 2)

    # Candidate vertices in boundary order: v0, X01, v1, X12, v2, X23, v3, X30.
    cand = np.stack([np.broadcast_to(v, crossing.shape), crossing], axis=2).reshape(-1, 8, 2)
    keep = np.stack([inside, crosses], axis=2).reshape(-1, 8)
    # Replace dropped slots by a neighbouring kept vertex: a repeated vertex adds nothing to
    # the shoelace sum, so the fixed-length polygon has the area of the clipped one.
    slot = np.where(keep, np.arange(8), -1)
    slot = np.maximum.accumulate(slot, axis=1)
    slot = np.where(slot < 0, np.argmax(keep, axis=1)[:, None], slot)
    poly = np.take_along_axis(cand, slot[..., None], axis=1)  # (F, 8, 2)
    x, y = poly[..., 0], poly[..., 1]
    area = 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1))
    area = np.where(keep.any(axis=1), area, 0.0)
    return area[0] if scalar else area


@dataclass(frozen=True)
class Integrands:
    """A batch of F test functions on [0,1]^2 with known integrals.

    Call it on points of shape ``(..., 2)`` to get values of shape ``(..., F)``.

    Attributes
    ----------
    kind : str
        ``'halfplane'``, ``'disk'`` or ``'gaussian'``.
    params : dict of str -> ndarray
        ``halfplane``: ``normal`` (F, 2) unit normals, ``c`` (F,), f(x) = [normal.x < c];
        ``disk``: ``center`` (F, 2), ``radius`` (F,), f(x) = [|x - center| < radius];
        ``gaussian``: ``mean`` (F, 2), ``sigma`` (F,), f(x) = exp(-|x-mean|^2 / (2 sigma^2));
        ``ramp``: ``normal`` (F, 2), ``through`` (F, 2), f(x) = normal . (x - through).
    exact : ndarray, shape (F,)
        The integrals over [0, 1]^2.

    Examples
    --------
    >>> fs = integrands("disk", 3, rng=0)
    >>> fs(np.array([[0.5, 0.5]])).shape
    (1, 3)
    """

    kind: str
    params: dict = field(repr=False)
    exact: np.ndarray = field(repr=False)

    def __len__(self) -> int:
        return int(self.exact.shape[0])

    def __call__(self, points) -> np.ndarray:
        x = np.asarray(points, dtype=np.float64)
        if x.shape[-1:] != (2,):
            raise ValueError(f"points must have shape (..., 2), got {x.shape}")
        p = self.params
        if self.kind == "halfplane":
            return (x @ p["normal"].T < p["c"]).astype(np.float64)
        if self.kind == "disk":
            d2 = (x[..., :1] - p["center"][:, 0]) ** 2 + (x[..., 1:] - p["center"][:, 1]) ** 2
            return (d2 < p["radius"] ** 2).astype(np.float64)
        if self.kind == "ramp":
            return x @ p["normal"].T - np.einsum("fi,fi->f", p["normal"], p["through"])
        d2 = (x[..., :1] - p["mean"][:, 0]) ** 2 + (x[..., 1:] - p["mean"][:, 1]) ** 2
        return np.exp(-d2 / (2.0 * p["sigma"] ** 2))

    def estimate(self, point_sets) -> np.ndarray:
        """Monte-Carlo estimates ``mean_j f(x_j)`` for every set and function.

        Parameters
        ----------
        point_sets : array_like, shape (R, N, 2) or (N, 2)

        Returns
        -------
        ndarray, shape (R, F)
            Computed in chunks of sets so temporaries stay at a few tens of MiB.
        """
        sets = _check_point_sets(point_sets)
        R, N, _ = sets.shape
        step = max(1, _CHUNK_ELEMENTS // max(1, N * len(self)))
        out = np.empty((R, len(self)))
        for r0 in range(0, R, step):
            chunk = sets[r0 : r0 + step]
            if N * len(self) > _CHUNK_ELEMENTS:  # one set is already big: split its points
                m = max(1, _CHUNK_ELEMENTS // len(self))
                out[r0] = sum(self(chunk[0, j : j + m]).sum(axis=0)
                              for j in range(0, N, m)) / N
            else:
                out[r0 : r0 + step] = self(chunk).mean(axis=1)
        return out


def integrands(kind: str, count: int, rng=None) -> Integrands:
    """Draw ``count`` random test functions of one kind (the "shadow-edge proxy" of §5.1).

    * ``'halfplane'``: indicator of ``n . x < c``; the direction angle of n is uniform in
      [0, 2 pi) and the line passes through a uniform random point of the square. Exact
      integral: area of the clipped square (:func:`halfplane_area`). This models a hard
      shadow edge crossing a pixel/light footprint.
    * ``'disk'``: indicator of a disk inside the square, radius uniform in [0.05, 0.45],
      centre uniform in ``[r, 1 - r]^2``. Exact integral ``pi r^2``.
    * ``'ramp'``: the linear function ``n . (x - p)``, direction uniform, ``p`` uniform in the
      square (smooth shading across a footprint). Exact integral ``n . (1/2 - p)``.
    * ``'gaussian'``: ``exp(-|x - mu|^2 / (2 sigma^2))`` with sigma uniform in [0.05, 0.3]
      and mu uniform in the square (smooth integrand). Exact integral
      ``prod_axes sigma sqrt(pi/2) [erf((1 - mu)/(sigma sqrt 2)) + erf(mu/(sigma sqrt 2))]``.

    Parameters
    ----------
    kind : {'halfplane', 'disk', 'gaussian', 'ramp'}
    count : int
        Number of functions F, >= 1.
    rng : int, numpy.random.Generator or None

    Returns
    -------
    Integrands

    Examples
    --------
    >>> fs = integrands("gaussian", 4, rng=0)
    >>> len(fs), fs.exact.shape
    (4, (4,))
    """
    if kind not in INTEGRAND_KINDS:
        raise ValueError(f"kind must be one of {INTEGRAND_KINDS}, got {kind!r}")
    count = integer("count", count, 1)
    g = _as_generator(rng)
    if kind == "halfplane":
        theta = g.uniform(0.0, 2.0 * np.pi, count)
        normal = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        through = g.random((count, 2))
        c = np.einsum("fi,fi->f", normal, through)
        return Integrands(kind, {"normal": normal, "c": c}, halfplane_area(normal, c))
    if kind == "ramp":
        theta = g.uniform(0.0, 2.0 * np.pi, count)
        normal = np.stack([np.cos(theta), np.sin(theta)], axis=1)
        through = g.random((count, 2))
        return Integrands(kind, {"normal": normal, "through": through},
                          np.einsum("fi,fi->f", normal, 0.5 - through))
    if kind == "disk":
        radius = g.uniform(0.05, 0.45, count)
        center = radius[:, None] + g.random((count, 2)) * (1.0 - 2.0 * radius[:, None])
        return Integrands(kind, {"center": center, "radius": radius}, np.pi * radius**2)
    sigma = g.uniform(0.05, 0.3, count)
    mean = g.random((count, 2))
    s2 = (sigma * np.sqrt(2.0))[:, None]
    per_axis = sigma[:, None] * np.sqrt(np.pi / 2.0) * (erf((1.0 - mean) / s2) + erf(mean / s2))
    return Integrands(kind, {"mean": mean, "sigma": sigma}, per_axis.prod(axis=1))


@dataclass(frozen=True)
class IntegrationError:
    """Result of :func:`integration_mse`.

    Attributes
    ----------
    mse : float
        Squared error of the N-point estimate, averaged over all functions and sets.
    stderr : float
        Standard error of ``mse`` with respect to the randomization of the point sets:
        ``std(e_r, ddof=1) / sqrt(R)`` where ``e_r`` is the function-averaged squared error of
        set r (the functions are held fixed). NaN when R = 1.
    per_set : ndarray, shape (R,)
        The ``e_r``.
    kind : str
    n_sets, n_points, n_functions : int
    """

    mse: float
    stderr: float
    per_set: np.ndarray = field(repr=False)
    kind: str
    n_sets: int
    n_points: int
    n_functions: int

    @property
    def rmse(self) -> float:
        """Root mean squared error."""
        return math.sqrt(self.mse)


def integration_mse(point_sets, kind: str = "halfplane", n_functions: int = 256,
                    rng=0) -> IntegrationError:
    """Mean squared integration error of point sets on random test functions.

    For every set r and function f: ``I_hat = mean_j f(x_j)``, error ``I_hat - I(f)``. With the
    default fixed ``rng`` every sampler is scored on the *same* functions, so comparisons
    between samplers are paired.

    Parameters
    ----------
    point_sets : array_like, shape (R, N, 2) or (N, 2)
        Points in [0, 1)^2 (e.g. R randomizations / random tiles of one sampler).
    kind : {'halfplane', 'disk', 'gaussian'}, default 'halfplane'
        See :func:`integrands`.
    n_functions : int, default 256
    rng : int, numpy.random.Generator or None, default 0
        Seeds the test functions only.

    Returns
    -------
    IntegrationError
        ``.mse`` and ``.stderr`` are the headline numbers.

    Examples
    --------
    >>> j = integration_mse(jittered(64, rng=1, n_sets=32))
    >>> w = integration_mse(white_noise(64, rng=1, n_sets=32))
    >>> bool(j.mse < w.mse)
    True
    """
    sets = _check_point_sets(point_sets, unit=True)
    if kind not in INTEGRAND_KINDS:
        raise ValueError(f"kind must be one of {INTEGRAND_KINDS}, got {kind!r}")
    n_functions = integer("n_functions", n_functions, 1)
    fs = integrands(kind, n_functions, rng)
    sq_err = (fs.estimate(sets) - fs.exact) ** 2          # (R, F)
    per_set = sq_err.mean(axis=1)
    R = sets.shape[0]
    stderr = float(per_set.std(ddof=1) / math.sqrt(R)) if R > 1 else float("nan")
    return IntegrationError(float(per_set.mean()), stderr, per_set, kind,
                            R, sets.shape[1], n_functions)
