"""The error measures, pure functions of images: MSE split into bias² and variance with
standard errors, perceptual error (Gaussian-filtered) and the error's power spectrum."""

from __future__ import annotations

import math

import numpy as np

from .config import PSF_SIGMAS


def error_stats(images, ref, ref_noise, mask=None):
    """MSE, bias and variance of ``R`` renders (``(R, H, W, 3)``) against ``ref``.

    Returns a dict: ``mse`` (mean over renders and pixels of the squared error) and
    its standard error over the renders; ``variance`` (per-pixel sample variance of
    one render, mean over pixels); ``bias2 = mean((M - ref)^2) - variance/R - noise``
    (M: the mean image), an unbiased estimate of the squared bias, with its standard
    error: the larger of the spread over 8 x 8-pixel tiles (neighbouring pixels' errors
    are correlated) and the jackknife over the renders, which holds however far the
    correlation reaches (screen-space samplers share their randomization across blocks
    of up to 64 x 64 pixels, ``zsobol`` across the image);
    ``mse_penumbra`` over ``mask`` (NaN without one).
    """
    imgs = np.asarray(images, dtype=np.float64)
    R = imgs.shape[0]
    if R < 2:
        raise ValueError("bias and variance need at least two renders")
    ref = np.asarray(ref, dtype=np.float64)
    sq = (imgs - ref) ** 2
    per_render = sq.mean(axis=(1, 2, 3))
    var_pix = imgs.var(axis=0, ddof=1)
    d = (imgs.mean(axis=0) - ref) ** 2 - var_pix / R
    out = {"mse": float(per_render.mean()), "mse_stderr": float(per_render.std(ddof=1) / math.sqrt(R)),
           "variance": float(var_pix.mean()), "bias2": float(d.mean() - ref_noise),
           "bias2_stderr": max(_block_stderr(d), _jackknife_bias2_stderr(imgs, ref)),
           "mse_corrected": float(per_render.mean() - ref_noise)}
    if mask is not None and mask.any():
        out["mse_penumbra"] = float(sq[:, mask].mean())
    else:
        out["mse_penumbra"] = float("nan")
    return out


def _jackknife_bias2_stderr(imgs, ref):
    """Jackknife standard error over the renders of ``mean((M - ref)^2 - var / R)``."""
    R = imgs.shape[0]
    total, total_sq = imgs.sum(axis=0), (imgs ** 2).sum(axis=0)
    b = np.empty(R)
    for r in range(R):
        n = R - 1
        m = (total - imgs[r]) / n
        var = ((total_sq - imgs[r] ** 2) - n * m ** 2) / (n - 1) if n > 1 else np.zeros_like(m)
        b[r] = ((m - ref) ** 2 - var / n).mean()
    return float(math.sqrt((R - 1) / R * ((b - b.mean()) ** 2).sum())) if R > 2 else float("nan")


def _block_stderr(d, block=8):
    """Standard error of ``mean(d)`` for a per-pixel field ``d`` (H, W, C) whose errors
    are correlated between neighbouring pixels: the spread of the means of ``block``²
    pixel tiles (rows and columns beyond whole tiles are dropped), over sqrt(#tiles)."""
    H, W = d.shape[:2]
    b = max(1, min(block, H // 2, W // 2))
    t = d[:H // b * b, :W // b * b].reshape(H // b, b, W // b, b, -1).mean(axis=(1, 3, 4)).ravel()
    return float(t.std(ddof=1) / math.sqrt(t.size)) if t.size > 1 else float("nan")


def gaussian_kernel(sigma):
    """The normalized 1D Gaussian of ``sigma`` pixels, truncated at ceil(4 sigma)."""
    r = int(math.ceil(4 * sigma))
    g = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    return g / g.sum()


def gaussian_filter(img, sigma):
    """``img`` (H, W[, C]) convolved with the separable normalized Gaussian
    (:func:`gaussian_kernel`), the borders mirrored (``d c b a | a b c d``): weights sum to
    one at every pixel, so a constant image stays constant."""
    from scipy.ndimage import convolve1d
    g = gaussian_kernel(sigma)
    out = convolve1d(np.asarray(img, dtype=np.float64), g, axis=0, mode="reflect")
    return convolve1d(out, g, axis=1, mode="reflect")


def perceptual_stats(images, ref, sigmas=PSF_SIGMAS):
    """``pmse<s>`` for each sigma s: the mean over renders of the mean square (over pixels and
    RGB) of the error image ``render - ref`` after :func:`gaussian_filter`, its standard
    error over the renders, and the per-render values (``pmse<s>_per_seed``)."""
    ref = np.asarray(ref, dtype=np.float64)
    out = {}
    for sigma in sigmas:
        v = np.array([np.mean(gaussian_filter(np.asarray(img, dtype=np.float64) - ref, sigma) ** 2)
                      for img in images])
        out[f"pmse{sigma}"] = float(v.mean())
        out[f"pmse{sigma}_stderr"] = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else float("nan")
        out[f"pmse{sigma}_per_seed"] = [float(x) for x in v]
    return out


def error_power(images, ref):
    """The error's power spectrum, mean over renders: ``|FFT(e)|^2 / (H W)`` of the error
    image ``e`` (mean over RGB, its own mean removed), zero frequency at the centre.  White
    noise of variance v gives v at every frequency."""
    ref = np.asarray(ref, dtype=np.float64)
    P = 0
    for img in images:
        e = (np.asarray(img, dtype=np.float64) - ref).mean(-1)
        P = P + np.abs(np.fft.fft2(e - e.mean())) ** 2 / e.size
    return np.fft.fftshift(P / len(images))


def radial_power(P):
    """Radially averaged power of a centred spectrum ``P`` (H, W): ``(frequency in cycles
    per pixel, power)`` over annuli one frequency step wide, up to the Nyquist limit 1/2."""
    H, W = P.shape
    fy, fx = np.meshgrid(np.fft.fftshift(np.fft.fftfreq(H)), np.fft.fftshift(np.fft.fftfreq(W)), indexing="ij")
    step = 1.0 / min(H, W)
    ring = np.rint(np.hypot(fx, fy) / step).astype(int)
    n = int(0.5 / step)
    counts = np.bincount(ring.ravel(), minlength=n + 1)[1:n + 1]
    power = np.bincount(ring.ravel(), P.ravel(), minlength=n + 1)[1:n + 1]
    return np.arange(1, n + 1) * step, power / np.maximum(counts, 1)
