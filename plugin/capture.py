"""Capture the samples a Mitsuba sampler delivers, in the `direct` integrator's order.

Under ``direct`` with a pinhole camera (RGB variant), a pixel sample draws the film
position (one 2D dimension), then the ``k`` emitter samples.  Calling
the sampler in that order reproduces exactly what the integrator receives.
"""

from __future__ import annotations

import numpy as np


def light_samples(sampler_desc: dict, p: int, k: int, pixels: int = 1, seed: int = 0,
                  light_dimension: int | None = None):
    """The ``(pixels, p, k, 2)`` light samples that ``pixels`` pixels receive.

    ``sampler_desc`` is a Mitsuba dict (``{'type': 'ldsampler'}``); its
    ``sample_count`` is set to ``p``.  Dimensions before the light group
    (``light_dimension``, default 1: the film position) are drawn and dropped.
    """
    import mitsuba as mi

    import mitsuba_art  # noqa: F401
    desc = dict(sampler_desc, sample_count=p)
    kind = str(desc["type"])
    if kind.startswith("art") or kind == "ld_grouped":
        desc.setdefault("light_samples", k)
    s = mi.load_dict(desc)
    if s.sample_count() != p:
        raise ValueError(f"{desc['type']} rounds sample_count {p} to {s.sample_count()}")
    s.seed(seed, pixels * p)
    for _ in range(1 if light_dimension is None else light_dimension):
        s.next_2d()
    out = np.empty((k, pixels * p, 2))
    for q in range(k):
        v = s.next_2d()
        out[q] = np.stack([v.x.numpy(), v.y.numpy()], -1)
    return out.reshape(k, pixels, p, 2).transpose(1, 2, 0, 3)


def dimensions(sampler_desc: dict, p: int, dims: int, pixels: int = 1, seed: int = 0) -> np.ndarray:
    """The ``(pixels, dims, p, 2)`` samples of the first ``dims`` dimensions, each drawn as
    a 2D sample (``next_2d``), that ``pixels`` pixels of ``p`` samples receive."""
    import mitsuba as mi

    import mitsuba_art  # noqa: F401
    s = mi.load_dict(dict(sampler_desc, sample_count=p))
    s.seed(seed, pixels * p)
    out = np.empty((dims, pixels * p, 2))
    for d in range(dims):
        v = s.next_2d()
        out[d] = np.stack([v.x.numpy(), v.y.numpy()], -1)
    return out.reshape(dims, pixels, p, 2).transpose(1, 0, 2, 3)
