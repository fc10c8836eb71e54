"""The NumPy reference of the delivered samples and the ART engine are what the sampler
delivers: hashes and permutations bit for bit, one pixel's dimension float32 for float32."""
import numpy as np
import pytest

import art_core
from art_core import scramble
from art_core.samples import ART, Plan, delivered_np, pixel_keys

mi = pytest.importorskip("mitsuba")
from helpers import u32  # noqa: E402

import mitsuba_art  # noqa: E402,F401
from mitsuba_art.capture import dimensions  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def variant():
    mi.set_variant("llvm_ad_rgb")


def test_hashes_equal_the_drjit_ones(rng):
    from mitsuba_art.common import owen_index as _owen_index
    a, b = u32(rng, 4096), u32(rng, 4096)
    t0, t1 = mi.sample_tea_32(mi.UInt32(a), mi.UInt32(b))
    n0, n1 = scramble.tea_np(a, b)
    assert np.array_equal(t0.numpy(), n0) and np.array_equal(t1.numpy(), n1)
    assert np.array_equal(scramble.mix(mi.UInt32(a)).numpy(), scramble.mix_np(a))
    for n in (1, 3, 7, 9, 12, 25, 100):
        i = (a % n).astype(np.uint32)
        assert np.array_equal(mi.permute_kensler(mi.UInt32(i), n, mi.UInt32(b)).numpy(),
                              scramble.permute_kensler_np(i, n, b)), n
    for n in (1, 2, 16, 1024):
        i = (a % n).astype(np.uint32)
        assert np.array_equal(scramble.kensler_pow2(mi.UInt32(i), n, mi.UInt32(b)).numpy(),
                              scramble.kensler_pow2_np(i, n, b)), n
        assert np.array_equal(_owen_index(mi.UInt32(i), n, mi.UInt32(b)).numpy(), scramble.owen_index_np(i, n, b))


PIXELS, SEED = 4, 5


def _engine_equals_pixels(desc, N, dims, **options):
    """Every (pixel, dimension) of ``dims`` the sampler renders equals its engine."""
    got = dimensions(desc, N, max(dims) + 1, pixels=PIXELS, seed=SEED)
    for p in range(PIXELS):
        for d in dims:
            e = ART(seed=SEED, pixel=p, dimension=d, sample_count=N, **options)
            x = e.random(N)
            assert x.dtype == np.float64 and np.array_equal(x.astype(np.float32), x)
            np.testing.assert_array_equal(x, got[p, d], err_msg=f"pixel {p}, dimension {d}")


@pytest.mark.parametrize("randomize", ["owen", "digits", "none"])
@pytest.mark.parametrize("N", [4, 16, 64, 9])
def test_engine_is_one_pixel_of_art(N, randomize):
    """ART(seed, pixel, dimension, sample_count=N).random(N) is what ``art`` delivers there, float32 for
    float32: nets, spaced flips, Owen digits at 64 and power-of-two counts; at 9 the
    correlated multi-jittered sets, later dimensions on orthogonal-array cells over the
    film's."""
    _engine_equals_pixels({"type": "art", "randomize": randomize}, N, [0, 1, 2], randomize=randomize)


@pytest.mark.parametrize("N,options", [
    (256, {}), (25, {}), (12, {}), (3, {}), (1, {}),
    (16, {"projections": "rooks"}), (16, {"projections": "table"}), (9, {"projections": "table"}),
    (16, {"index_scramble": "xor"}), (12, {"index_scramble": "xor"}), (6, {"index_scramble": "xor"}),
    (12, {"index_scramble": "none"}), (8, {"index_scramble": "none"}),
    (1024, {"randomize": "none"}),           # past the precomputed prefixes: the descent of Algorithm 2
    (2048, {"randomize": "owen"}),
    (16, {"emitter_count": 3}), (25, {"emitter_count": 3}), (9, {"emitter_count": 3})])  # lattice offsets
def test_engine_follows_every_option(N, options):
    _engine_equals_pixels(dict({"type": "art"}, **options), N, [0, 1], **options)


@pytest.mark.parametrize("N", [9, 16, 25])
def test_engine_pairs_the_light_group_as_the_sampler(N):
    """The orthogonal-array pairing covers the light group (``light_samples``) and the
    first (s - 1) / 2 dimensions, and the dimensions after them pair at random, in the
    engine as in the sampler."""
    for k in (1, 4):
        _engine_equals_pixels({"type": "art", "light_samples": k}, N, [1, 2, 3, 4, 5], light_samples=k)


def test_engine_is_a_progressive_dimension_of_the_tiled_modes():
    """Outside the light group the tiled modes' dimensions are progressive: dimension 0 (the
    film) and the one after a group of 4."""
    got = dimensions({"type": "art_tiled", "light_samples": 4}, 16, 6, pixels=PIXELS, seed=SEED)
    for p in range(PIXELS):
        for d in (0, 5):
            np.testing.assert_array_equal(ART(seed=SEED, pixel=p, dimension=d, sample_count=16).random(16), got[p, d])


def test_reference_takes_keys_tile_and_symmetry():
    """:func:`delivered_np` is the engine's reference: the sampler's keys give the engine's
    points (dimension 1 of the table's light variant, paired with the film's cells of the
    table), and a tile and symmetry given replace the keyed ones."""
    from art_core.flips import light_table
    t = art_core.load_table(None)
    plan = Plan.make(light_table(t), 16, film_table=t)
    keys = pixel_keys(SEED, 2, 1)
    np.testing.assert_array_equal(delivered_np(plan, keys, np.arange(16), 1, pixel_keys(SEED, 2, 0)),
                                  ART(seed=SEED, pixel=2, dimension=1, sample_count=16).random(16))
    e = ART(seed=SEED, pixel=2, dimension=1, tile=3, symmetry=0, sample_count=16)
    assert (e.tile, e.symmetry) == (3, 0)
    np.testing.assert_array_equal(e.random(16), delivered_np(plan, keys, np.arange(16), 1, pixel_keys(SEED, 2, 0),
                                                             tile=3, symmetry=0))
    assert not np.array_equal(ART(seed=SEED, pixel=2, dimension=1, sample_count=16).random(16), e.reset().random(16))


def test_engine_sets_are_what_the_sampler_guarantees():
    """A pixel's N = 4^m samples are a (0, 2m, 2)-net (one point in every 2^-m x 2^-m
    cell and every 1/N strip of each axis); N = 9, 12: one per multi-jittered cell."""
    for seed in range(6):
        for N in (4, 16, 64, 256):
            x = ART(seed=seed, sample_count=N).random(N)
            m = int(np.log2(N)) // 2
            assert len({tuple(c) for c in np.floor(x * 2 ** m).astype(int)}) == N
            for a in (0, 1):
                assert len(set(np.floor(x[:, a] * N).astype(int))) == N
        for N, (s, t) in ((9, (3, 3)), (12, (3, 4))):
            x = ART(seed=seed, sample_count=N).random(N)
            assert len({(int(u * s), int(v * t)) for u, v in x}) == N
            assert all(len(set(np.floor(x[:, a] * N).astype(int))) == N for a in (0, 1))


@pytest.mark.parametrize("N", [3, 5, 7, 9, 12, 25, 49, 100, 1000])
def test_in_cell_keeps_every_offset_inside_its_cell(N):
    """(c + local) / N in float32 stays inside its float32 cell [c / N, (c + 1) / N) (the
    edges as the sampler computes them, c times the reciprocal), even for local just below
    1, and NumPy's and Dr.Jit's agree bit for bit."""
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    from art_core.device import ONE_MINUS
    from art_core.samples import _in_cell_np
    from mitsuba_art.common import in_cell
    c = np.arange(N)
    for local in (np.float32(0), np.float32(0.5), ONE_MINUS):
        u = _in_cell_np(c, np.full(N, local, np.float32), N)
        rcp = np.float32(1.0 / N)
        assert np.all(u >= c.astype(np.float32) * rcp) and np.all(u < (c + 1).astype(np.float32) * rcp), (N, local)
        drjit = in_cell(mi.Float(c.astype(np.float32)), mi.Float(np.full(N, local)), N).numpy()
        np.testing.assert_array_equal(u, drjit)
