"""How Mitsuba reads samples: no consumer sees a pixel's draws collapse.

Mitsuba rescales and folds the sampler's values before using them:

- spectral variants trace a sample's four wavelengths at ``u + i/4 mod 1``
  (``math::sample_shifted``): two samples with the same ``frac(4 u)`` trace the same four;
- ``Scene::sample_emitter`` takes emitter ``floor(n x)`` and reuses ``frac(n x)``;
- an environment map's hierarchical warp rescales by 2 at every level: ``frac(2^k x)``;
- a BSDF's lobe choice and Russian roulette compare ``u`` with a probability and reuse
  ``u / p``;
- the thin lens maps a 2D draw to the aperture disk (every digit of both axes matters).

A set whose points share one offset inside their 1/N strata (``δ + i/N``) gives every
one of these the same value from every sample.  Each check below asks, for every pixel,
that the consumer's values from the pixel's N samples are N distinct values (up to the
24-bit float grid's rare collisions), in every mode and count regime, for 1D and 2D
draws, and that the 1D draws are what their NumPy reference gives bit for bit.
"""
import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")

import mitsuba_art  # noqa: E402,F401
from art_core.samples import Plan, draw_1d_np  # noqa: E402
from art_core.table import load_table  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def variant():
    mi.set_variant("llvm_ad_rgb")


PIXELS = 512
FILM = {"film_width": 32, "film_height": 16}          # 512 pixels (the screen-space modes)


def _frac(v):
    return np.mod(v, 1.0)


def _consumers(N):
    """name -> f(values of one pixel, shape (N,)) -> the values the consumer reads."""
    out = {"spectral u + i/4": lambda u: _frac(4 * u),
           "emitter reuse frac(3 x)": lambda u: _frac(3 * u),
           "emitter reuse frac(N x)": lambda u: _frac(N * u),
           "lobe reuse u / 0.3": lambda u: np.where(u < 0.3, u / 0.3, (u - 0.3) / 0.7)}
    k = 1
    while (1 << k) <= 4 * N:  # the environment map's levels, down past the strata
        out[f"hierarchy frac(2^{k} x)"] = (lambda kk: lambda u: _frac(float(1 << kk) * u))(k)
        k += 1
    return out


def _concentric_radius(x, y):
    """The radius of Shirley and Chiu's concentric map of the square onto the disk, which
    Mitsuba's thin lens uses for its aperture sample: max(|2x - 1|, |2y - 1|)."""
    return np.maximum(np.abs(2 * x - 1), np.abs(2 * y - 1))


def _distinct_share(values):
    """The share of pixels (rows) whose values are all distinct."""
    return float(np.mean([len(np.unique(r)) == len(r) for r in values]))


def _draws(desc, N, kinds, seed=3):
    """The (pixels, N) values of each draw in ``kinds`` ('1d' or '2d'; a 2D draw gives x and y)."""
    s = mi.load_dict(dict(desc, sample_count=N))
    assert s.sample_count() == N
    s.seed(seed, N * PIXELS)
    out = []
    for kind in kinds:
        if kind == "1d":
            out.append(s.next_1d().numpy().reshape(PIXELS, N))
        else:
            v = s.next_2d()
            out += [v.x.numpy().reshape(PIXELS, N), v.y.numpy().reshape(PIXELS, N)]
    return out


SAMPLERS = [
    ({"type": "art"}, [4, 16, 64, 8, 9, 25, 12]),
    ({"type": "art", "index_scramble": "xor"}, [4, 16]),
    ({"type": "art", "index_scramble": "none"}, [4, 16]),
    # the table's own projections are no nets (two tiles of one column may share their x
    # digits), and a digital shift alone keeps the table's self-similar deep digits:
    # their 2D draws are not covered, their 1D draws are
    ({"type": "art", "projections": "table"}, [4, 16]),
    ({"type": "art", "randomize": "digits"}, [4, 16]),
    ({"type": "art_tiled", "light_samples": 1}, [4, 16, 9]),
    ({"type": "art_multiclass", "light_samples": 1}, [4]),
    ({"type": "art_screen", **FILM}, [4, 16]),
    ({"type": "ld_grouped", "light_samples": 1}, [4, 16]),
    ({"type": "zsobol", **FILM}, [4, 16]),
]


@pytest.mark.parametrize("desc,N", [(d, n) for d, counts in SAMPLERS for n in counts],
                         ids=lambda v: v["type"] + "".join(f"-{k}={v[k]}" for k in sorted(v) if k not in (
                             "type", "film_width", "film_height", "light_samples")) if isinstance(v, dict) else str(v))
def test_no_consumer_sees_a_pixel_collapse(desc, N):
    """The film (2D), a 1D draw, a light sample (2D) and one more 1D draw, as ``direct``
    with one emitter sample and a BSDF sample reads them."""
    draws = _draws(desc, N, ["2d", "2d", "1d", "1d"])
    names = ["film x", "film y", "light x", "light y", "1D after the light", "second 1D"]
    only_1d = desc.get("projections") == "table" or desc.get("randomize") == "digits"
    bad = {}
    for name, values in zip(names, draws):
        if only_1d and "1D" not in name:
            continue
        for what, f in _consumers(N).items():
            share = _distinct_share(f(values))
            if share < 0.95:
                bad[(name, what)] = share
    if not only_1d:  # the thin lens: a 2D draw mapped to the aperture disk, then its radius
        for name, (x, y) in (("film", draws[:2]), ("light", draws[2:4])):
            share = _distinct_share(np.round(_concentric_radius(x, y), 6))
            if share < 0.95:
                bad[(name, "aperture radius")] = share
    assert not bad, bad


def test_the_battery_sees_a_shifted_lattice():
    """The check fails on the draws it guards against: δ + i/N, one δ per pixel."""
    N, rng = 4, np.random.default_rng(0)
    lattice = _frac(rng.random((PIXELS, 1)) + np.arange(N) / N)
    assert _distinct_share(_consumers(N)["spectral u + i/4"](lattice)) == 0.0
    assert _distinct_share(_consumers(N)["hierarchy frac(2^2 x)"](lattice)) == 0.0


@pytest.mark.parametrize("N", [1, 4, 16, 64, 8, 9, 25, 12, 3])
@pytest.mark.parametrize("index_scramble", ["permute", "xor", "none"])
def test_1d_draws_equal_their_reference(N, index_scramble):
    """``next_1d`` is :func:`art_core.samples.draw_1d_np`, bit for bit, including the
    float conversion: after the film (dimension 1) and after a 2D draw (dimension 2,
    inside the orthogonal-array pairing at 9 and 25)."""
    if index_scramble != "permute" and N & (N - 1):
        pytest.skip("counts that are not powers of two permute their strata")
    pixels, seed = 8, 11
    s = mi.load_dict({"type": "art", "sample_count": N, "index_scramble": index_scramble})
    s.seed(seed, N * pixels)
    u1 = s.next_1d().numpy().reshape(pixels, N)
    s.next_2d()
    u3 = s.next_1d().numpy().reshape(pixels, N)
    plan = Plan.make(load_table(), N, index_scramble=index_scramble)
    for p in range(pixels):
        np.testing.assert_array_equal(u1[p], draw_1d_np(plan, seed, p, 0, np.arange(N)))
        np.testing.assert_array_equal(u3[p], draw_1d_np(plan, seed, p, 2, np.arange(N)))


@pytest.mark.parametrize("N", [4, 16, 64])
def test_1d_offsets_are_distinct_and_uniform(N):
    """Inside its 1/N stratum each sample's offset ``frac(N u)`` is distinct within the
    pixel and, over pixels, uniform on its own and for every sample j (a chi-square of
    16 bins), while every pixel keeps one sample per stratum."""
    from helpers import chi2, chi2_limit
    pixels = 1 << 12
    s = mi.load_dict({"type": "art", "sample_count": N})
    s.seed(7, N * pixels)
    s.next_2d()
    u = s.next_1d().numpy().reshape(pixels, N)
    assert all(len(set((r * N).astype(int))) == N for r in u)
    off = _frac(N * u)
    assert _distinct_share(off) > 0.95
    for j in {0, N // 2, N - 1}:
        counts = np.bincount((off[:, j] * 16).astype(int), minlength=16)
        assert chi2(counts)[0] < chi2_limit(15), (j, counts)


@pytest.mark.parametrize("N", [2, 4, 16, 64, 9, 25, 49])
def test_1d_draws_stratify_u_and_its_fold(N):
    """Power-of-two and odd counts: a pixel's N draws put one sample in each 1/N stratum of u
    and of frac(4 u), so the spectral variants' 4N wavelengths u + i/4 are stratified too."""
    u = _draws({"type": "art"}, N, ["2d", "1d"])[2]
    assert all(len(set((r * N).astype(int))) == N for r in u)
    assert all(len(set((_frac(4 * r) * N).astype(int))) == N for r in u)
