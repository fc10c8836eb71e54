"""Every sample is uniform over the sampler's randomization, in every mode; the group
structure survives the randomization; the LD yardstick is what it says."""
import math
import weakref

import numpy as np
import pytest

import art_core

mi = pytest.importorskip("mitsuba")
from helpers import check_film_errors, check_nested_scramble, chi2, chi2_limit, nets, u32  # noqa: E402

import mitsuba_art  # noqa: E402,F401
from art_core.device import stratified_bits  # noqa: E402
from art_core.scramble import digit_mask  # noqa: E402
from mitsuba_art import ld  # noqa: E402
from mitsuba_art.capture import light_samples  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def variant():
    mi.set_variant("llvm_ad_rgb")


def moments_ok(x, n_eff):
    """Mean 1/2, second moment 1/3, and the edge bands [0, .03) and [.97, 1) each with
    3 % of the samples, to within 5 standard errors of ``n_eff`` independent samples."""
    se = lambda var: 5 * np.sqrt(var / n_eff)
    checks = {"mean": (x.mean(), 0.5, se(1 / 12)), "x2": ((x ** 2).mean(), 1 / 3, se(4 / 45)),
              "low band": ((x < 0.03).mean(), 0.03, se(0.03 * 0.97)),
              "high band": ((x >= 0.97).mean(), 0.03, se(0.03 * 0.97))}
    bad = {k: v for k, v in checks.items() if abs(v[0] - v[1]) > v[2]}
    assert not bad, bad


FILM = {"film_width": 128, "film_height": 64}


# Pixels are independent draws of the randomization; within a pixel the samples are
# stratified (not independent), so the effective count is the number of pixels.
@pytest.mark.parametrize("desc,p,k", [
    ({"type": "art"}, 4, 1), ({"type": "art"}, 16, 1), ({"type": "art", "index_scramble": "xor"}, 8, 1),
    ({"type": "art", "index_scramble": "none"}, 4, 1), ({"type": "art_tiled"}, 4, 16),
    ({"type": "art_tiled"}, 16, 4), ({"type": "art_multiclass"}, 4, 4), ({"type": "art_multiclass"}, 2, 9),
    ({"type": "art", "randomize": "owen"}, 256, 1), ({"type": "art"}, 1024, 1),   # 1024: the net's level, 5
    ({"type": "art_tiled", "randomize": "owen"}, 128, 4),
    ({"type": "ld_grouped"}, 4, 16), ({"type": "ld_grouped", "scramble": "xor"}, 4, 4),
    ({"type": "art"}, 3, 1), ({"type": "art"}, 9, 1), ({"type": "art"}, 25, 1), ({"type": "art"}, 49, 1),
    ({"type": "art"}, 100, 1), ({"type": "art", "randomize": "digits"}, 12, 1), ({"type": "art_tiled"}, 9, 4),
    # screen-space order: the 2^13 pixels a 128 x 64 film (blocks of pixels share one sequence)
    ({"type": "art_screen", **FILM}, 4, 1), ({"type": "art_screen", **FILM}, 64, 1),
    ({"type": "art_tiled_screen", **FILM}, 4, 16), ({"type": "art_multiclass_screen", **FILM}, 4, 4),
    # several emitters: the light group's x offsets a lattice (one offset per pixel)
    ({"type": "art", "emitter_count": 3}, 4, 1), ({"type": "art", "emitter_count": 3}, 64, 1),
    ({"type": "art", "emitter_count": 3}, 25, 1), ({"type": "art", "emitter_count": 5}, 49, 1),
    ({"type": "art_tiled", "emitter_count": 3}, 4, 16), ({"type": "art_tiled", "emitter_count": 3}, 16, 4)])
def test_one_sample_is_uniform_including_the_edge_bands(desc, p, k):
    """Each light dimension and pixel sample on its own: uniform over pixels and seeds
    (in the tiled modes one dimension is stratified within a pixel, so uniformity is a
    property across pixels, which is what an unbiased estimate needs)."""
    pixels = 1 << 13
    pts = light_samples(desc, p, k, pixels=pixels, seed=3)          # (pixels, p, k, 2)
    for j in {0, p - 1}:
        for q in {0, k - 1}:
            for axis in (0, 1):
                moments_ok(pts[:, j, q, axis], pixels)


def test_the_unrandomized_table_is_biased_and_the_test_sees_it():
    """The test above fails on the raw table points (a finite set that keeps away from
    tile edges), so it can tell an unbiased sampler from a biased one."""
    pts = light_samples({"type": "art", "randomize": "none", "table": "art64_2x2"}, 4, 1, pixels=1 << 13, seed=3)
    with pytest.raises(AssertionError):
        for axis in (0, 1):
            moments_ok(pts[:, 0, 0, axis], 1 << 13)


def test_1d_samples_are_uniform():
    s = mi.load_dict({"type": "art", "sample_count": 4})
    s.seed(5, 4 << 13)
    s.next_2d()
    x = s.next_1d().numpy().reshape(-1, 4)
    moments_ok(x[:, 0], len(x))
    t = mi.load_dict({"type": "ld_grouped", "sample_count": 4, "light_samples": 1})
    t.seed(5, 4 << 13)
    t.next_2d()
    moments_ok(t.next_1d().numpy().reshape(-1, 4)[:, 1], 1 << 13)


@pytest.mark.parametrize("N", [1, 2, 4, 16, 64, 9, 25, 12])
@pytest.mark.parametrize("desc", [{"type": "art"}, {"type": "art", "index_scramble": "none"},
                                  {"type": "art_tiled", "light_samples": 1}])
def test_1d_draws_are_uniform_for_every_sample_and_fold(desc, N):
    """Every pixel sample j's 1D draw, and its fold frac(4 u) (what the spectral variants
    trace), is uniform over pixels: a chi-square of 32 bins per j."""
    pixels = 1 << 12
    s = mi.load_dict(dict(desc, sample_count=N))
    s.seed(9, N * pixels)
    s.next_2d()
    u = s.next_1d().numpy().reshape(pixels, N)
    for j in sorted({0, N // 2, N - 1}):
        for v in (u[:, j], np.mod(4 * u[:, j], 1.0)):
            stat, dof = chi2(np.bincount((v * 32).astype(int), minlength=32))
            assert stat < chi2_limit(dof), (j, stat)
        moments_ok(u[:, j], pixels)


@pytest.mark.parametrize("p", [3, 9, 25, 49, 100])
def test_1d_samples_are_uniform_and_stratified_at_other_counts(p):
    """Counts that are not powers of two: a 1D draw of pixel sample j is stratum pi(j) of N,
    jittered -- uniform, and a pixel's N draws fill the N strata."""
    pixels = 1 << 12
    s = mi.load_dict({"type": "art", "sample_count": p})
    s.seed(5, p * pixels)
    s.next_2d()
    x = s.next_1d().numpy().reshape(pixels, p)
    for j in {0, p - 1}:
        moments_ok(x[:, j], pixels)
    assert all(len(set(np.floor(v * p).astype(int))) == p for v in x)


def test_enumerated_uniformity_of_the_digital_shift():
    """Exhaustively over the randomization that matters: with the index uniform over a
    block of 4^L and every digit below L shifted, the sub-tile of a sample is uniform
    and, within it, each of the 2^b finer cells is equally likely (b digits enumerated)."""
    t = art_core.random_table(5, 2, seed=4)
    L, b = 2, 3
    bits = stratified_bits(4 ** L, 2)
    assert bits == L
    pts = art_core.sample_np(t, 7, np.arange(4 ** L))             # one tile, all indices of the block
    keys = np.arange(2 ** b, dtype=np.uint64) << np.uint64(32 - L - b)   # the b digits below L
    for axis in (0, 1):
        x = np.stack([art_core.device.digit_shift_np(pts[:, axis], bits, kk) for kk in keys])
        cells = np.floor(x * 2 ** (L + b)).astype(int).ravel()
        counts = np.bincount(cells, minlength=2 ** (L + b))
        assert (counts == counts[0]).all()                          # every fine cell equally often
    assert stratified_bits(12, 2) == 1 and stratified_bits(8, 2) == 1 and stratified_bits(0, 2) == 0
    assert stratified_bits(256, 4) == 4 and stratified_bits(100, 2) == 1


def chi2_fine_cells(pts, b):
    """Chi-square of 2^b x 2^b cell counts against uniform, and its degrees of freedom."""
    cells = np.minimum((pts * 2 ** b).astype(int), 2 ** b - 1)
    counts = np.bincount(cells[:, 0] * 2 ** b + cells[:, 1], minlength=4 ** b)
    expect = len(pts) / 4 ** b
    return ((counts - expect) ** 2 / expect).sum(), 4 ** b - 1


@pytest.mark.parametrize("p,dim", [(4, 0), (16, 0), (4, 1), (16, 1)])
def test_uniform_bits_are_exact_and_the_test_sees_one_too_many(p, dim, monkeypatch):
    """The shift keeps the digits in which the (tile, symmetry, index) draws are
    uniform, counted exactly: one sample falls uniformly into the cells one digit
    finer (chi-square); claiming that digit too is caught.  Dimension 0 reads the
    table's spaced nets (uniform to log4 N digits, as a net guarantees; within 3.5 % of
    uniform one digit finer at 16 samples: the bias to catch is small), dimension 1 its
    light variant, whose sets at 4 and 16 samples count uniform one digit further."""
    from art_core import sequence
    from art_core.flips import light_table
    table = art_core.load_table(None)
    table = light_table(table) if dim else table
    bits = sequence.uniform_bits(table, p, projections="nets", count=p)
    assert bits == {4: 1, 16: 2}[p] + (dim > 0)
    pixels = {4: 1 << 15, 16: 1 << 19}[p]
    pts = light_samples({"type": "art"}, p, 1, pixels=pixels, seed=7, light_dimension=dim)[:, 0, 0]
    fine = bits + 1
    chi2, dof = chi2_fine_cells(pts, fine)
    assert chi2 < dof + 5 * np.sqrt(2 * dof), chi2
    real = sequence._enumerate_uniform_bits
    monkeypatch.setattr(art_core.table, "_DERIVED", weakref.WeakKeyDictionary())
    monkeypatch.setattr(sequence, "_enumerate_uniform_bits", lambda *args: real(*args) + 1)
    pts = light_samples({"type": "art"}, p, 1, pixels=pixels, seed=7, light_dimension=dim)[:, 0, 0]
    assert chi2_fine_cells(pts, fine)[0] > dof + 5 * np.sqrt(2 * dof)


@pytest.mark.parametrize("mode,p,k,bins", [("art", 256, 1, 256), ("art_tiled", 256, 4, 512), ("art_tiled", 3, 16, 64)])
def test_owen_randomization_is_uniform_in_the_scrambled_digits(mode, p, k, bins, monkeypatch):
    """randomize='owen': the digits from three below the uniform level to the 1D strata
    come from the nested scramble (256 spp; tiled 256 x 4: each tile's net; 3 x 16: the
    window sequences, whose level three samples of four leave lower).  One sample is
    uniform over those strata (``bins`` per axis over the unit square; chi-square, both
    axes), and a scramble that dropped those digits is caught."""
    pixels = 1 << 13
    desc = {"type": mode, "randomize": "owen"}

    def chi2s():
        pts = light_samples(desc, p, k, pixels=pixels, seed=11)[:, 0, 0]
        counts = [np.bincount((pts[:, a] * bins).astype(int), minlength=bins) for a in (0, 1)]
        return [((c - pixels / bins) ** 2 / (pixels / bins)).sum() for c in counts]
    limit = bins - 1 + 5 * np.sqrt(2 * (bins - 1))
    assert max(chi2s()) < limit
    dropped = lambda bits, first, last, seed: bits & (0xFFFFFFFF ^ digit_mask(first, last))  # noqa: E731
    monkeypatch.setattr(ld, "owen_digits", dropped)
    assert min(chi2s()) > limit


def _drjit(f):
    """A Dr.Jit scramble ``f(bits, seed)`` on NumPy uint32 arrays."""
    return lambda bits, seed: np.asarray(f(mi.UInt32(bits), mi.UInt32(seed))).astype(np.uint32)


def _np(f):
    return lambda bits, seed: f(bits, seed).astype(np.uint32)


@pytest.mark.parametrize("first,last", [(0, 32), (3, 10), (12, 20)])
def test_owen_scrambles_are_nested_and_uniform(first, last):
    """Burley's hash-based Owen scramble, NumPy and Dr.Jit, whole and on a digit range:
    the flip of a digit depends on the digits above it alone, and is uniform over the seed."""
    scrambles = [lambda b, s: ld.owen_digits_np(b, first, last, s).astype(np.uint32),
                 _drjit(lambda b, s: ld.owen_digits(b, first, last, s))]
    if (first, last) == (0, 32):
        scrambles += [_np(ld.owen_np), _drjit(ld.owen)]
    for f in scrambles:
        check_nested_scramble(f, first, last)


@pytest.mark.parametrize("n", [2, 16, 256])
def test_owen_index_scramble_is_nested_and_uniform(n):
    """The art sampler's power-of-two index permutation: a nested uniform scramble of the
    log2 n index digits (the index read as the fraction i / n)."""
    from mitsuba_art.common import owen_index as _owen_index
    m = n.bit_length() - 1

    def f(bits, seed):  # the index is the leading m digits; the rest stays zero
        i = np.asarray(_owen_index(mi.UInt32(bits >> np.uint32(32 - m)), n, mi.UInt32(seed)))
        return (i.astype(np.uint32) << np.uint32(32 - m)) | (bits & np.uint32(0xFFFFFFFF >> m))
    check_nested_scramble(f, 0, m)


def test_owen_digits_numpy_and_drjit_agree():
    rng = np.random.default_rng(5)
    bits = rng.integers(0, 2**32, size=4096, dtype=np.uint64)
    for first, last in ((0, 32), (3, 10), (12, 20), (5, 5)):
        for seed in (0, 0xDEADBEEF):
            a = ld.owen_digits_np(bits, first, last, seed)
            b = ld.owen_digits(mi.UInt32(bits.astype(np.uint32)), first, last, mi.UInt32(seed))
            assert np.array_equal(a.astype(np.uint32), np.asarray(b))
            assert len(np.unique(a)) == len(np.unique(bits))                          # a bijection
    assert not np.array_equal(ld.owen_digits_np(bits, 3, 10, 1), ld.owen_digits_np(bits, 3, 10, 2))


@pytest.mark.parametrize("plugin", ["art", "ld_grouped"])
@pytest.mark.parametrize("N", [3, 6, 16, 24, 64, 100])
def test_index_permutation_is_uniform_for_every_pixel_sample(plugin, N):
    """Pixel sample j's sequence index is a permutation of 0..N-1 per key and, over
    random keys, uniform for every j (chi-square over 2^16 keys per j; at N = 24 Kensler's
    hash alone is not: the random rotation after it makes the index uniform)."""
    s = mi.load_dict({"type": plugin, "sample_count": N, "light_samples": 1})
    K = 1 << 16
    rng = np.random.default_rng(N)
    key, rot = np.repeat(u32(rng, K), N), np.repeat(u32(rng, K), N)
    j = np.tile(np.arange(N, dtype=np.uint32), K)
    idx = np.asarray(s._index(mi.UInt32(key), mi.UInt32(rot), mi.UInt32(j))).reshape(K, N).astype(np.int64)
    assert (np.sort(idx[:256], axis=1) == np.arange(N)).all()                   # a permutation per key
    counts = np.zeros((N, N))
    np.add.at(counts, (j.astype(np.int64), idx.ravel()), 1)                     # (j, index)
    c, dof = chi2(counts)
    assert c < chi2_limit(dof), (c, dof)


@pytest.mark.parametrize("table_seed", [0, 1, 3, 4, 6, 11])
@pytest.mark.parametrize("randomize", ["digits", "none"])
def test_tiled_group_same_index_every_tile_and_points_in_cells(tmp_path, table_seed, randomize):
    """Tiled mode, several table seeds: every point lies inside its window cell, each
    pixel sample has one point per cell, and pixel sample j takes the *same* sequence
    index in every window tile (one index map and one shift for the whole group)."""
    path = tmp_path / "t.npz"
    table = art_core.random_table(5, 2, seed=table_seed).save(path) and art_core.load_table(path)
    k, p, pixels, i = 9, 4, 64, 3
    pts = light_samples({"type": "art_tiled", "table": str(path), "randomize": randomize}, p, k, pixels=pixels)
    cells = np.floor(pts * i).astype(int)
    for px in range(pixels):
        for j in range(p):
            assert len({tuple(c) for c in cells[px, j]}) == k
    local = pts * i - cells                                         # (pixels, p, k, 2) in [0,1)
    assert local.min() >= 0 and local.max() < 1
    if randomize == "none":
        # identify the index of every point in its tile's set (up to the window symmetry): the
        # first p samples made a net (the default projections)
        from art_core.sequence import apply_symmetry_np, prefix_np
        pre = prefix_np(table, p, "nets") / 2.0**32
        ref = np.stack([np.stack(apply_symmetry_np(pre[t, :, 0], pre[t, :, 1], s), -1)
                        for t in range(table.size) for s in range(8)])
        for px in range(8):
            # several tiles share their first children (the same set of p points in
            # another order): keep every index map a tile explains, then ask for one
            # map that explains every tile of the window
            common = None
            for q in range(k):
                err = np.abs(ref[:, None, :, :] - local[px, :, q][None, :, None, :]).max(-1)  # (T*8, p, p)
                fits = np.nonzero(err.min(-1).max(-1) < 1e-5)[0]
                assert len(fits), (px, q)
                maps = {tuple(np.argmin(err[f], axis=1)) for f in fits}
                common = maps if common is None else common & maps
            assert common, f"pixel {px}: no index map shared by every window tile"


@pytest.mark.parametrize("table,p,r", [("art64_2x2", 4, 2), ("art64_4x4", 16, 4)])
def test_tiled_digit_shift_is_shared_by_the_group(table, p, r):
    """With the digital shift, the p = r^2 points of every window tile still fill the
    tile's level-1 sub-tiles (one each), in every tile of the window."""
    pts = light_samples({"type": "art_tiled", "table": table}, p, 16, pixels=32)
    local = pts * 4 - np.floor(pts * 4)
    sub = np.floor(local * r).astype(int)                           # (pixels, p, k, 2)
    for px in range(32):
        for q in range(16):
            assert len({tuple(c) for c in sub[px, :, q]}) == p


def test_progressive_prefix_keeps_its_strata_after_the_shift():
    """Progressive art, 16 spp: a pixel's 16 samples of one dimension fill the 4 x 4 strata."""
    s = mi.load_dict({"type": "art", "sample_count": 16})
    s.seed(2, 16 * 50)
    for _ in range(3):
        p = s.next_2d()
        v = np.stack([p.x.numpy(), p.y.numpy()], -1).reshape(50, 16, 2)
        for px in range(50):
            assert len({tuple(c) for c in np.floor(v[px] * 4).astype(int)}) == 16


# ---- counts that are not powers of two: correlated multi-jittered sets --------------------

@pytest.mark.parametrize("p", [3, 6, 9, 12, 25, 49, 100])
def test_other_counts_are_multi_jittered(p):
    """N not a power of two: a pixel's N samples of a dimension fill the N 1D strata of each
    axis and the s x t cells (s t = N, s the largest divisor <= sqrt(N)), one sample each."""
    from art_core.sequence import strata_grid
    sx, sy = strata_grid(p)
    pixels = 48
    for desc, dims in (({"type": "art"}, 1), ({"type": "art"}, 2), ({"type": "art_tiled"}, 2)):
        # the film position and the light sample (in mode tiled a group of one sample)
        v = light_samples(desc, p, 1, pixels=pixels, seed=2, light_dimension=dims - 1)[:, :, 0]
        for px in range(pixels):
            for a in (0, 1):
                assert len(set(np.floor(v[px, :, a] * p).astype(int))) == p
            cells = np.floor(v[px, :, 0] * sx).astype(int) * sy + np.floor(v[px, :, 1] * sy).astype(int)
            assert len(set(cells)) == p


def _draws(p, kinds, pixels, seed=4, light_samples=0):
    """One pixel's p samples of each draw in ``kinds`` (``'1d'``/``'2d'``), per pixel."""
    s = mi.load_dict({"type": "art", "sample_count": p, "light_samples": light_samples})
    s.set_samples_per_wavefront(p)
    s.seed(seed, p * pixels)
    out = []
    for k in kinds:
        v = np.array(s.next_2d() if k == "2d" else [s.next_1d()])
        out += [c.reshape(pixels, p) for c in v]
    return out                                           # coordinates, each (pixels, p)


@pytest.mark.parametrize("p", [25, 64])
def test_array_columns_are_permuted(p):
    """The array's column values are permuted per (pixel, dimension): the light's x
    stratum is an affine function of the film's cell (a, b) -- over GF(s) at 25, GF(2^3)
    at 64: what the linear array gives, which lines film and light strata up along
    lines -- only by chance."""
    from art_core.samples import gf_mul_np
    s, pixels = math.isqrt(p), 48
    mul = (np.arange(s)[:, None] * np.arange(s)[None, :]) % s if p == 25 else gf_mul_np(3).astype(int)
    add = (lambda u, v: (u + v) % s) if p == 25 else np.bitwise_xor
    c = _draws(p, ["2d", "2d"], pixels)
    a, b, cx = (np.floor(c[i] * s).astype(int) for i in (0, 1, 2))
    affine = [any(np.array_equal(cx[i], add(add(mul[al, a[i]], mul[be, b[i]]), ga))
                  for al in range(s) for be in range(s) for ga in range(s)) for i in range(pixels)]
    assert np.mean(affine) < 0.4, np.mean(affine)


@pytest.mark.parametrize("p", [9, 25, 49, 16, 64, 256])
def test_square_counts_stratify_the_film_jointly_with_later_dimensions(p):
    """N = s^2 with s an odd prime, or N = 4^m >= 16: every coordinate of each of the
    first (s - 1) / 2 later dimensions (2D, and for odd primes 1D draws) is stratified
    s x s jointly with film x and with film y (an orthogonal array of strength 2, over
    GF(s) or GF(2^m)), and so are those dimensions with each other; the dimensions after
    them, which would repeat a column pair, pair at random.  Independent pairing (N = 36,
    s = 6 not prime; N = 4) fills far fewer joint cells: the check sees the pairing."""
    def joint_full(u, v, s):
        return np.mean([len(set(zip(np.floor(u[i] * s).astype(int), np.floor(v[i] * s).astype(int)))) == s * s
                        for i in range(len(u))])
    pixels, s = 32, math.isqrt(p)
    paired = (s - 1) // 2
    c = _draws(p, ["2d", "2d", "2d", "1d", "2d"], pixels)   # film, then 2D, 2D, 1D, 2D dimensions
    later = [c[2:4], c[4:6], c[6:7] if p & (p - 1) else [], c[7:9]]   # dimensions 1..4 (1D: odd primes)
    for d, coords in enumerate(later, 1):
        for v in coords:
            full = min(joint_full(c[0], v, s), joint_full(c[1], v, s))
            assert full == 1.0 if d <= paired else full < 0.6, (d, full)
    if paired >= 2:
        assert joint_full(c[2], c[4], s) == 1.0 and joint_full(c[3], c[5], s) == 1.0
    # a light group of 4 (direct's emitter samples) cycles the pairs: all 4 are paired
    c = _draws(p, ["2d"] * 5, pixels, light_samples=4)
    for v in c[2:]:
        assert joint_full(c[0], v, s) == 1.0 and joint_full(c[1], v, s) == 1.0
    for q, r in ((36, 6), (4, 2)):
        free = _draws(q, ["2d", "2d"], pixels)
        assert joint_full(free[0], free[2], r) < 0.6


def test_only_other_counts_take_the_multi_jittered_sets():
    """Powers of two keep the ART nets (their output is unchanged); so do the index maps that
    are not a permutation and the table's own points."""
    load = lambda **kw: mi.load_dict({"type": "art", **kw}).cfg.strata  # noqa: E731
    assert [load(sample_count=n) for n in (1, 2, 4, 16, 64, 1024)] == [None] * 6
    assert load(sample_count=9) == (3, 3, 1) and load(sample_count=3)[:2] == (1, 3)
    assert load(sample_count=12)[:2] == (3, 4) and load(sample_count=100)[:2] == (10, 10)
    assert load(sample_count=9, index_scramble="xor") is None and load(sample_count=9, projections="table") is None
    s = mi.load_dict({"type": "art", "sample_count": 16})
    s.set_sample_count(25)
    assert s.cfg.strata[:2] == (5, 5)


@pytest.mark.parametrize("p", [3, 9, 25, 49])
def test_other_counts_sub_cells_are_uniform_and_the_test_sees_the_randomization(p, monkeypatch):
    """One sample falls uniformly into the N x N sub-cells of the multi-jittered set (2N x 2N
    bins, chi-square) and, along x, into the N^2 sub-strata of its offsets (2N^2 bins): the
    rotations of the sub-strata, the rotated permutation of the offsets and the jitter make
    it uniform.  Without the jitter the samples sit at the offsets' centres; without the
    rotations (at N = 9) the sub-strata keep the bias of the lattice window's ranks -- both
    are caught."""
    pixels = 1 << 16

    def points():
        return light_samples({"type": "art"}, p, 1, pixels=pixels, seed=13)[:, 0, 0]

    def chi2_x(pts, n):
        counts = np.bincount(np.minimum((pts[:, 0] * n).astype(int), n - 1), minlength=n)
        return ((counts - len(pts) / n) ** 2 / (len(pts) / n)).sum()
    bins, fine = 2 * p, 2 * p * p
    dof = bins * bins - 1
    limit = dof + 5 * np.sqrt(2 * dof)
    limit_x = fine - 1 + 5 * np.sqrt(2 * (fine - 1))
    pts = points()
    assert chi2_fine_cells_n(pts, bins) < limit and chi2_x(pts, fine) < limit_x
    from mitsuba_art.jittered import MultiJittered
    cls = MultiJittered
    real = cls.randomization
    monkeypatch.setattr(cls, "randomization",
                        lambda self, *a: real(self, *a)[:2] + (mi.Float(0.5), mi.Float(0.5)))
    assert chi2_x(points(), fine) > limit_x
    chi2 = lambda bins: chi2_fine_cells_n(points(), bins)  # noqa: E731
    if p == 9:
        monkeypatch.setattr(cls, "randomization",
                            lambda self, *a: (mi.UInt32(0), mi.UInt32(0)) + real(self, *a)[2:])
        assert chi2(p) > p * p - 1 + 5 * np.sqrt(2 * (p * p - 1))


def chi2_fine_cells_n(pts, n):
    """Chi-square of n x n cell counts against uniform."""
    cells = np.minimum((pts * n).astype(int), n - 1)
    counts = np.bincount(cells[:, 0] * n + cells[:, 1], minlength=n * n)
    expect = len(pts) / (n * n)
    return ((counts - expect) ** 2 / expect).sum()


# ---- ld_grouped -------------------------------------------------------------------------

def test_owen_reference_matches_drjit_and_is_a_net():
    n = np.arange(256, dtype=np.uint64)
    for dim in (0, 1):
        for seed in (0, 12345, 0xDEADBEEF):
            a = ld.owen_np(ld.sobol_bits_np(n, dim), seed)
            b = ld.owen(ld.sobol_bits(mi.UInt32(n.astype(np.uint32)), dim, 8), mi.UInt32(seed))
            assert np.array_equal(a.astype(np.uint32), np.asarray(b))
    for sx, sy in ((7, 99), (0, 0), (0xDEADBEEF, 12345)):
        x = ld.owen_np(ld.sobol_bits_np(n, 0), sx) / 2.0**32
        y = ld.owen_np(ld.sobol_bits_np(n, 1), sy) / 2.0**32
        for a in range(9):                                          # every 2^-a x 2^-(8-a) box once
            boxes = {(int(u * 2 ** a), int(v * 2 ** (8 - a))) for u, v in zip(x, y)}
            assert len(boxes) == 256, (sx, sy, a)


def test_ld_grouped_pixel_samples_take_consecutive_points():
    """Pixel sample j's k points are points j*k .. j*k+k-1 of one (0,2)-sequence: each
    block of k = 4 is a (0,2,2)-net, the pixel's p*k = 16 points a (0,4,2)-net."""
    pts = light_samples({"type": "ld_grouped"}, 4, 4, pixels=20)    # (pixels, p, k, 2)
    for px in range(20):
        allp = pts[px].reshape(-1, 2)
        for a in range(5):
            assert len({(int(u * 2 ** a), int(v * 2 ** (4 - a))) for u, v in allp}) == 16
        for j in range(4):
            assert len({(int(u * 2), int(v * 2)) for u, v in pts[px, j]}) == 4


def test_ld_grouped_loads_and_validates():
    s = mi.load_string('<sampler type="ld_grouped" version="3.0.0"><integer name="sample_count" value="8"/>'
                       '<integer name="light_samples" value="4"/><string name="scramble" value="xor"/></sampler>')
    assert s.sample_count() == 8 and s.cfg.scramble == "xor" and "LDGroupedSampler" in str(s)
    with pytest.raises(RuntimeError, match="unknown 'scramble' 'sobol'; accepted values: owen, xor"):
        mi.load_dict({"type": "ld_grouped", "scramble": "sobol"})
    with pytest.raises(RuntimeError, match=r"'light_dimension' must be in \[1, 4\]"):
        mi.load_dict({"type": "ld_grouped", "light_dimension": 9})


@pytest.mark.parametrize("table_seed", [0, 3, 7])
def test_multiclass_group_classes_of_one_tile_in_cells(tmp_path, table_seed):
    """Multiclass mode, several table seeds, unrandomized: pixel sample j takes class j of
    the same window tile in every cell, one point per cell, every point inside its cell
    (the tile's class points made a (0,2,2)-net: the default projections)."""
    from art_core.sequence import apply_symmetry_np, class_points_np
    path = tmp_path / "mc.npz"
    art_core.random_table(5, 2, seed=table_seed, classes=4).save(path)
    table = art_core.load_table(path)
    k, p, i, pixels = 9, 4, 3, 6
    pts = light_samples({"type": "art_multiclass", "table": str(path), "randomize": "none"}, p, k, pixels=pixels)
    cells = np.floor(pts * i).astype(int)
    local = pts * i - cells
    assert local.min() >= 0 and local.max() < 1
    P = class_points_np(table, "nets") / 2.0**32
    sym_pts = np.stack([np.stack(apply_symmetry_np(P[..., 0], P[..., 1], s), -1)
                        for s in range(8)])                          # (8, M, C, 2)
    for px in range(pixels):
        for q in range(k):                                           # the p classes fill the tile's 1D strata
            for a in (0, 1):
                assert sorted(np.floor(local[px, :, q, a] * p).astype(int)) == list(range(p))
        for j in range(p):
            assert len({tuple(c) for c in cells[px, j]}) == k
        for q in range(k):
            assert (cells[px, :, q] == cells[px, 0, q]).all()
            err = np.abs(sym_pts - local[px, :, q][None, None]).max(axis=(2, 3))   # (8, M)
            assert err.min() < 1e-6, (px, q)


@pytest.mark.parametrize("table", [None, "art64_4x4"])
def test_default_projections_fill_every_1d_stratum_of_a_pixel(table):
    """Progressive art, 64 spp (past the tables' own rook level): with the default
    projections and the digital shift, a pixel's 64 samples of a dimension fill the 64
    strata of each axis; with projections='table' they do not."""
    def filled(desc):
        s = mi.load_dict({"type": "art", "sample_count": 64, **desc})
        s.seed(4, 64 * 40)
        p = s.next_2d()
        v = np.stack([p.x.numpy(), p.y.numpy()], -1).reshape(40, 64, 2)
        return min(len(set(np.floor(v[px, :, a] * 64).astype(int))) for px in range(40) for a in (0, 1))
    desc = {} if table is None else {"table": table}
    assert filled(desc) == 64
    assert filled({**desc, "projections": "table"}) < 64


def test_projections_parameter_is_validated():
    """Mitsuba's loader wraps the plugin's ValueError in a RuntimeError."""
    accepted = "unknown 'projections' 'lattice'; accepted values: auto, nets, rooks, table"
    with pytest.raises(RuntimeError, match=accepted):
        mi.load_dict({"type": "art", "projections": "lattice"})
    with pytest.raises(RuntimeError, match="projections='rooks' allows sample_count <= 1024"):
        mi.load_dict({"type": "art", "projections": "rooks", "sample_count": 4096})
    s = mi.load_dict({"type": "art", "sample_count": 4096})           # auto: the table's points beyond the limit
    assert s.cfg.projections == "table"
    assert mi.load_dict({"type": "art", "sample_count": 1024}).cfg.projections == "nets"
    assert mi.load_dict({"type": "art", "sample_count": 16, "projections": "rooks"}).cfg.projections == "rooks"


@pytest.mark.parametrize("mode,p,k,randomize", [("art", 16, 1, "digits"), ("art", 64, 1, "digits"),
                                                ("art_tiled", 16, 4, "digits"), ("art", 256, 1, "owen"),
                                                ("art_tiled", 16, 4, "owen")])
def test_delivered_pixel_sets_are_nets(mode, p, k, randomize):
    """What a render receives: with the default net projections and the shared digital shift,
    a pixel's p samples of a light dimension (tiled: of one window tile, in its cell) fill
    every elementary interval 2^-a x 2^-(m-a) once -- a (0, m, 2)-net."""
    pts = light_samples({"type": mode, "randomize": randomize}, p, k, pixels=32, seed=9)  # (pixels, p, k, 2)
    i = int(np.sqrt(k))
    local = pts * i - np.floor(pts * i)
    m = p.bit_length() - 1
    for px in range(32):
        for q in range(k):
            v = local[px, :, q]
            for a in range(m + 1):
                cells = np.floor(v[:, 0] * 2 ** a).astype(int) * 2 ** (m - a) + np.floor(v[:, 1] * 2 ** (m - a))
                assert len(np.unique(cells)) == p, (px, q, a)


_nets = nets


@pytest.mark.parametrize("p,k,randomize", [(4, 4, "owen"), (4, 16, "owen"), (16, 4, "digits"), (2, 16, "none"),
                                           (16, 16, "owen"), (3, 16, "owen")])
def test_tiled_window_is_a_02_sequence(p, k, randomize):
    """Tiled mode: each pixel sample's k light samples are a (0, log2 k, 2)-net, the pixel's
    p*k a (0, log2 pk, 2)-net (p a power of two), and light sample q of every pixel sample
    lies in one cell; the per-tile projections (projections='rooks') give neither net."""
    pts = light_samples({"type": "art_tiled", "randomize": randomize}, p, k, pixels=48, seed=5)  # (px, p, k, 2)
    mk, mpk = k.bit_length() - 1, (p * k).bit_length() - 1
    assert _nets(pts, mk) and (p & (p - 1) or _nets(pts.reshape(48, p * k, 2), mpk))
    i = int(np.sqrt(k))
    cells = np.floor(pts * i).astype(int)
    assert (cells == cells[:, :1]).all()
    rooks = light_samples({"type": "art_tiled", "projections": "rooks"}, p, k, pixels=48, seed=5)
    assert not _nets(rooks, mk) and not _nets(rooks.reshape(48, p * k, 2), mpk)


@pytest.mark.parametrize("plugin,p,k", [("art_tiled", 16, 4), ("art_tiled", 16, 16), ("art_multiclass", 16, 4),
                                        ("art_tiled", 64, 4)])
def test_grouped_modes_stratify_film_and_light_jointly(plugin, p, k):
    """N = 4^m >= 16 pixel samples: the film's cell orders the light groups (a hashed
    Morton code), so the p / 4 samples in each quadrant of the film read an aligned run of
    the window sequence's chunks: their p k / 4 light samples are one (0, 2)-net.  A
    random pairing rarely gives that."""
    from mitsuba_art.capture import dimensions
    pixels = 24
    got = dimensions({"type": plugin, "light_samples": k}, p, 1 + k, pixels=pixels, seed=3)  # (px, dims, p, 2)
    film, light = got[:, 0], got[:, 1:].transpose(0, 2, 1, 3)                                # light (px, p, k, 2)
    quadrant = np.floor(film * 2).astype(int) @ np.array([1, 2])                              # (px, p)
    m = (p * k // 4).bit_length() - 1
    for px in range(pixels):
        for q in range(4):
            pts = light[px, quadrant[px] == q].reshape(1, -1, 2)
            assert pts.shape[1] == p * k // 4 and nets(pts, m), (px, q)
    # and every light sample stays uniform: pixel samples 0 and p - 1, one digit finer than
    # the counted level of the window sequences (chi-square)
    from art_core import sequence
    if plugin == "art_tiled" and k == 4 and p == 16:
        t, i = art_core.load_table(None), int(np.sqrt(k))
        b = sequence.window_uniform_bits(t, p, i, p, sequence.window_stride(t, p, i))
        got = light_samples({"type": plugin}, p, k, pixels=1 << 13, seed=7)
        for j in (0, p - 1):
            chi2v, dof = chi2_fine_cells(got[:, j, 0], b + 1)
            assert chi2v < dof + 5 * np.sqrt(2 * dof), (j, chi2v)


@pytest.mark.parametrize("p,k", [(2, 4), (4, 4), (4, 16), (8, 4), (8, 16)])
def test_multiclass_window_is_a_02_sequence_of_the_classes(p, k):
    """Multi-class mode: the window's class points made one (0, 2)-sequence -- each pixel
    sample's k light samples (one class, one per cell) a net, the pixel's p k a net -- and
    every sample uniform in the cells one digit finer than the counted level (chi-square)."""
    from art_core import sequence
    pts = light_samples({"type": "art_multiclass"}, p, k, pixels=48, seed=5)             # (px, p, k, 2)
    mk, mpk = k.bit_length() - 1, (p * k).bit_length() - 1
    assert _nets(pts, mk) and _nets(pts.reshape(48, p * k, 2), mpk)
    i = int(np.sqrt(k))
    assert (np.floor(pts * i).astype(int) == np.floor(pts[:, :1] * i).astype(int)).all()   # q's cell, every j
    from mitsuba_art.config import multiclass_table
    t = art_core.load_table(multiclass_table(p))
    b = sequence.window_uniform_bits(t, p, i, p, sequence.window_stride(t, p, i), classes=True)
    assert b >= mpk // 2                                             # at least what the union's net guarantees
    pixels = 1 << 14
    got = light_samples({"type": "art_multiclass"}, p, k, pixels=pixels, seed=7)
    for j in {0, p - 1}:
        chi2v, dof = chi2_fine_cells(got[:, j, 0], b + 1)
        assert chi2v < dof + 5 * np.sqrt(2 * dof), (j, chi2v)


@pytest.mark.parametrize("p,k", [(4, 4), (4, 16)])
def test_window_uniform_bits_are_exact_and_the_test_sees_one_too_many(p, k, monkeypatch):
    """Tiled mode reading window sequences: one light sample falls uniformly into the 2D
    cells one digit finer than the counted uniform level (chi-square); claiming that
    digit too is caught at 4 x 16 with 2^19 draws (at 4 x 4 the blocks' stratified
    offsets leave that digit too close to uniform for the test to see)."""
    from art_core import sequence
    t, i = art_core.load_table(None), int(np.sqrt(k))
    b = sequence.window_uniform_bits(t, p, i, p, sequence.window_stride(t, p, i))   # the sampler's windows
    pixels = 1 << 15
    chi2, dof = chi2_fine_cells(light_samples({"type": "art_tiled"}, p, k, pixels=pixels, seed=7)[:, 0, 0], b + 1)
    assert chi2 < dof + 5 * np.sqrt(2 * dof), chi2
    real = sequence._uniform_level
    monkeypatch.setattr(art_core.table, "_DERIVED", weakref.WeakKeyDictionary())
    monkeypatch.setattr(sequence, "_uniform_level", lambda *args: real(*args) + 1)
    if k == 16:
        pts = light_samples({"type": "art_tiled"}, p, k, pixels=1 << 19, seed=7)[:, 0, 0]
        assert chi2_fine_cells(pts, b + 1)[0] > dof + 5 * np.sqrt(2 * dof)


# ---- zsobol -----------------------------------------------------------------------------

def _zsobol_draws(w, h, spp, seed, kinds=("2d", "1d", "2d")):
    """What a ``zsobol`` sampler delivers to a w x h film: per draw an array (h, w, spp[, 2])."""
    s = mi.load_dict({"type": "zsobol", "sample_count": spp, "film_width": w, "film_height": h})
    s.seed(seed, w * h * spp)
    out = []
    for kind in kinds:
        v = s.next_2d() if kind == "2d" else s.next_1d()
        v = np.stack([v.x.numpy(), v.y.numpy()], -1) if kind == "2d" else v.numpy()
        out.append(v.reshape((h, w, spp) + v.shape[1:]))
    return s, out


@pytest.mark.parametrize("w,h,spp", [(12, 10, 8), (16, 16, 2), (5, 9, 1), (8, 3, 3), (33, 17, 64)])
def test_zsobol_reference_matches_drjit(w, h, spp):
    """The NumPy reference (Morton index, nested digit permutations, Owen-scrambled
    (0,2)-sequences) gives the sampler's bits, in every dimension."""
    from mitsuba_art import zsobol
    s, draws = _zsobol_draws(w, h, spp, seed=3)
    levels, m = zsobol.index_bits(w, h, spp)
    y, x, j = np.meshgrid(np.arange(h), np.arange(w), np.arange(spp), indexing="ij")
    bh = int(s.m_seed_hash.numpy()[0])
    for dim, v in enumerate(draws):
        key = zsobol.dimension_key_np(bh, dim)
        n = zsobol.index_np(x, y, j, levels, m, key)
        ref = zsobol.point_np(n, key, dim2=v.ndim == 4)
        ref = np.stack(ref, -1) if v.ndim == 4 else ref
        assert np.array_equal(ref.astype(np.float32), v), dim


def test_zsobol_index_is_a_block_preserving_bijection():
    """The digit permutations map the index range onto itself, and every aligned block of
    4^k pixels x spp samples onto an aligned range of the sequence."""
    from mitsuba_art import zsobol
    for spp in (1, 2, 4, 8):
        levels, m = zsobol.index_bits(8, 8, spp)
        y, x, j = np.meshgrid(np.arange(8), np.arange(8), np.arange(spp), indexing="ij")
        n = zsobol.index_np(x, y, j, levels, m, 0xC0FFEE)
        assert np.array_equal(np.sort(n.ravel()), np.arange(64 * spp))
        for k in range(4):
            b = 1 << k
            blocks = n.reshape(8 // b, b, 8 // b, b, spp).transpose(0, 2, 1, 3, 4).reshape(-1, b * b * spp)
            assert (blocks.max(1) - blocks.min(1) == b * b * spp - 1).all()
            assert (blocks.min(1) % (b * b * spp) == 0).all()


@pytest.mark.parametrize("w,h,spp", [(16, 16, 4), (16, 8, 2), (12, 12, 1), (8, 8, 16)])
def test_zsobol_pixel_blocks_are_nets(w, h, spp):
    """Every aligned 2^k x 2^k block of pixels inside the film holds a (0, 2k + log2 spp, 2)-net
    in each 2D dimension (and 1D strata of that many), whatever the film's size."""
    _, draws = _zsobol_draws(w, h, spp, seed=11)
    m = spp.bit_length() - 1
    for k in range(0, 4):
        b = 1 << k
        for v in draws:
            blocks = v[:h // b * b, :w // b * b].reshape(h // b, b, w // b, b, spp, *v.shape[3:])
            blocks = blocks.transpose(0, 2, 1, 3, 4, *range(5, blocks.ndim)).reshape(-1, b * b * spp,
                                                                                    *v.shape[3:])
            M = 2 * k + m
            if v.ndim == 4:
                assert _nets(blocks, M), (k, M)
            else:
                strata = np.floor(blocks * 2 ** M).astype(int)
                assert all(len(np.unique(s)) == s.size for s in strata), (k, M)
    # blocks that are not aligned are not nets (the test can fail)
    v = draws[0][1:h - 1, 1:w - 1].reshape((h - 2) // 2, 2, (w - 2) // 2, 2, spp, 2)
    assert not _nets(v.transpose(0, 2, 1, 3, 4, 5).reshape(-1, 4 * spp, 2), 2 + m)


@pytest.mark.parametrize("spp", [2, 4])
def test_zsobol_each_sample_is_uniform(spp):
    """Over seeds, one sample of one pixel is uniform in every dimension: moments, edge bands
    and a chi-square over 8 x 8 cells (Owen scrambling with a uniform seed)."""
    w = h = 4
    seeds = 4096
    picks = [(0, 0, 0), (h - 1, w - 1, spp - 1), (1, 2, spp // 2)]
    got = {d: [] for d in range(3)}
    for seed in range(seeds):
        _, draws = _zsobol_draws(w, h, spp, seed)
        for d, v in enumerate(draws):
            got[d].append([v[p] for p in picks])
    for d in range(3):
        v = np.asarray(got[d])                                       # (seeds, picks[, 2])
        for i in range(len(picks)):
            pts = v[:, i].reshape(seeds, -1)
            for axis in range(pts.shape[1]):
                moments_ok(pts[:, axis], seeds)
            if pts.shape[1] == 2:
                c, dof = chi2_fine_cells(pts, 3)
                assert c < chi2_limit(dof), (d, i, c)


def test_zsobol_loads_and_validates():
    s = mi.load_string('<sampler type="zsobol" version="3.0.0"><integer name="sample_count" value="8"/>'
                       '<integer name="film_width" value="64"/><integer name="film_height" value="32"/></sampler>')
    assert s.sample_count() == 8 and "ZSobolSampler" in str(s) and s.cfg.film_width == 64
    with pytest.raises(RuntimeError, match="more than 32"):
        mi.load_dict({"type": "zsobol", "film_width": 65536, "film_height": 4, "sample_count": 4})
    check_film_errors(mi, "zsobol")


@pytest.mark.parametrize("desc,p,k,split", [
    ({"type": "art"}, 16, 1, 16), ({"type": "art"}, 25, 1, 25), ({"type": "art"}, 9, 1, 0),
    ({"type": "art_tiled"}, 4, 16, 64), ({"type": "art_tiled"}, 16, 4, 64), ({"type": "art"}, 4, 4, 0),
    ({"type": "art_multiclass"}, 4, 1, 0)])
def test_several_emitters_take_a_lattice_of_offsets(desc, p, k, split):
    """With ``emitter_count`` n = 3 the pixel's light-group x values are a shifted lattice
    over its M strata where n does not divide M: one per 1/M strip, all at one offset, so
    the map x -> n x mod 1 of Mitsuba's emitter pick keeps them a lattice and the
    emitters' counts differ by at most one.  Elsewhere (n | M, k > 1 progressive
    dimensions, multi-class points) the offsets stay the set's own."""
    pixels = 512
    pts = light_samples(dict(desc, emitter_count=3), p, k, pixels=pixels, seed=9)[..., 0].reshape(pixels, -1)
    own = light_samples(dict(desc, emitter_count=1), p, k, pixels=pixels, seed=9)[..., 0].reshape(pixels, -1)
    M = p * k
    np.testing.assert_array_equal(np.floor(pts * M), np.floor(own * M))     # the strata are kept
    offsets = pts * M - np.floor(pts * M)
    lattice = np.ptp(offsets, axis=1) < 1e-3
    if split:
        assert lattice.all()
        counts = np.stack([(np.floor(3 * pts) == e).sum(1) for e in range(3)], 1)
        assert counts.max(1).max() - counts.min(1).min() <= 1
        np.testing.assert_array_equal(np.sort(np.floor(pts * M), 1), np.broadcast_to(np.arange(M), pts.shape))
    else:
        np.testing.assert_array_equal(pts, own)
    assert not (np.ptp(own * M - np.floor(own * M), axis=1) < 1e-3).any()   # the test sees jittered offsets


@pytest.mark.parametrize("n", [25, 49, 100])
def test_kept_strata_windows_lower_the_bilinear_moment(n):
    """The multi-jittered windows kept score at most 0.6 of a random permutation's on the
    bilinear moment (:func:`~art_core.sequence.strata_moment_score`), at least 256 of them;
    at 49 and 100 the delivered sets' rms of c = mean (x - 1/2)(y - 1/2) over pixels is below
    what every window gives (measured over 16384 pixels: 6.2e-3 / 4.0e-3 with all of them,
    4.9e-3 / 2.7e-3 kept).  Where the scores tie (s = 3) every window is kept."""
    from art_core.sequence import strata_grid, strata_moment_score, strata_stride, window_strata_np
    t = art_core.load_table(None)
    s, q = strata_grid(n)
    F = window_strata_np(t, s, q, strata_stride(t, s, q))
    score = strata_moment_score(F[:, :q], q) + strata_moment_score(F[:, q:], s)
    assert len(F) >= 256 and score.max() <= 0.6 * (1 / (q - 1) + 1 / (s - 1))
    if n in (49, 100):
        pts = light_samples({"type": "art"}, n, 1, pixels=1 << 14, seed=3)[:, :, 0]
        c = np.sqrt((((pts[..., 0] - 0.5) * (pts[..., 1] - 0.5)).mean(1) ** 2).mean())
        assert c < {49: 5.5e-3, 100: 3.3e-3}[n], c
    assert len(window_strata_np(t, 3, 3, strata_stride(t, 3, 3))) == (-(-t.period // strata_stride(t, 3, 3))) ** 2



@pytest.mark.parametrize("p", [9, 25, 12])
def test_other_counts_offsets_inside_the_strata_are_a_permutation(p):
    """In a pixel's multi-jittered set the offsets inside the N 1D strata of each axis fall
    in N different sub-strata of 1/N^2 (as a net's ranked offsets): x and y are stratified
    two levels deep.  Jittered independently they would collide (about 1 - 1/e of them)."""
    pts = light_samples({"type": "art"}, p, 1, pixels=256, seed=5)[:, :, 0]      # (pixels, p, 2)
    for a in (0, 1):
        sub = np.floor(pts[..., a] * p * p).astype(int) % p
        assert all(len(set(row)) == p for row in sub), a
