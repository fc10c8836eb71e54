"""Algorithm 2: the NumPy reference, its invariants, and the Dr.Jit version."""
import numpy as np
import pytest

import art_core
from art_core import ART
from art_core.sequence import apply_symmetry_np, sample, sample_np

ONE_MINUS = float(np.nextafter(np.float32(1), np.float32(0)))


def strata_counts(pts, level, ratio):
    k = ratio ** level
    cell = np.floor(pts * k).astype(int)
    return np.bincount(cell[..., 1].ravel() * k + cell[..., 0].ravel(), minlength=k * k)


@pytest.mark.parametrize("symmetric", [False, True])
def test_prefixes_are_stratified_at_every_level(small_table, symmetric):
    t, r = small_table, small_table.ratio
    levels = (1, 2, 3) if r == 2 else (1, 2)
    rng = np.random.default_rng(0)
    for tile in range(t.size):
        sym = int(rng.integers(8)) if symmetric else None
        for m in levels:
            n = r ** (2 * m)
            pts = sample_np(t, tile, np.arange(n), sym)
            assert np.all(strata_counts(pts, m, r) == 1), (tile, m)


def test_sample_zero_is_the_tile_point(small_table):
    t = small_table
    got = sample_np(t, np.arange(t.size), 0)
    # (snapped points may lie within 2^-40 of the tile edge; samples are clamped below 1 in float32)
    np.testing.assert_array_equal(got, np.minimum(t.points[:, 0], ONE_MINUS))


def test_recursion_matches_children_sequences(table2):
    """Sample r^2*q + d of a tile is sample q of its child order[d], scaled into it."""
    t, r = table2, table2.ratio
    q = np.arange(50)
    for tile in (0, 77, 143):
        for d in range(r * r):
            c = t.order[tile, d]
            child = t.children[tile, c]
            inner = sample_np(t, child, q)
            expect = (np.array([c % r, c // r]) + inner) / r
            np.testing.assert_allclose(sample_np(t, tile, r * r * q + d), expect, atol=1e-15)


def test_indices_near_2_32_stay_inside(small_table):
    t = small_table
    i = np.concatenate([2**32 - 1 - np.arange(2000), np.arange(2000) * 2147483])
    tiles = np.arange(len(i)) % t.size
    for s in range(8):
        p = sample_np(t, tiles, i, s)
        assert p.min() >= 0 and p.max() <= ONE_MINUS < 1


def test_symmetries_are_the_eight_of_the_square():
    x, y = np.array([0.1]), np.array([0.3])
    images = {tuple(np.round(np.concatenate(apply_symmetry_np(x, y, s)), 6)) for s in range(8)}
    assert len(images) == 8
    assert images == ({(a, b) for a in (0.1, 0.9) for b in (0.3, 0.7)}
                      | {(a, b) for a in (0.3, 0.7) for b in (0.1, 0.9)})


def test_bad_arguments(table2):
    with pytest.raises(ValueError, match="tile must be in"):
        sample_np(table2, table2.size, 0)
    with pytest.raises(ValueError, match="index must be in"):
        sample_np(table2, 0, 2**32)


# ---- Dr.Jit ---------------------------------------------------------------------

def test_drjit_equals_reference(small_table, llvm, rng):
    t = small_table
    N = 100_000
    tile = rng.integers(0, t.size, N)
    idx = rng.integers(0, 2**32, N)
    idx[: N // 2] = rng.integers(0, 1024, N // 2)  # shallow and deep indices
    sym = rng.integers(0, 8, N)
    ref = sample_np(t, tile, idx, sym)
    U = llvm.UInt32
    got = sample(t, U(tile.astype(np.uint32)), U(idx.astype(np.uint32)), U(sym.astype(np.uint32)))
    got = np.stack([got.x.numpy(), got.y.numpy()], -1)
    assert got.dtype == np.float32 and got.max() < 1.0 and got.min() >= 0.0
    np.testing.assert_allclose(got, ref, rtol=0, atol=2.0**-23)


def test_drjit_without_symmetry_and_other_classes(llvm, rng):
    t = art_core.random_table(5, 2, seed=5, classes=2)
    U = llvm.UInt32
    tile, idx = rng.integers(0, t.size, 1000), rng.integers(0, 5000, 1000)
    for cls in (0, 1):
        got = sample(t, U(tile.astype(np.uint32)), U(idx.astype(np.uint32)), cls=cls)
        np.testing.assert_allclose(np.stack([got.x.numpy(), got.y.numpy()], -1),
                                   sample_np(t, tile, idx, cls=cls), atol=2.0**-23)


def test_drjit_rejects_non_uint_arrays(table2, llvm):
    with pytest.raises(TypeError, match="UInt32"):
        sample(table2, llvm.Float([0.0]), llvm.UInt32([0]))


# ---- the qmc-style engine -----------------------------------------------------------

RAW = dict(randomize="none", projections="table", index_scramble="none")  # the table's own points


def _digits_float(table, tile, index, symmetry):
    """The table's sample as the sampler delivers it unrandomized: 32-bit digits, the
    symmetry, the top 24 digits as float32."""
    from art_core.device import fixed_np
    from art_core.sequence import apply_symmetry_digits_np
    F = fixed_np(sample_np(table, tile, index))
    X, Y = apply_symmetry_digits_np(F[..., 0], F[..., 1], symmetry)
    return np.stack([(X >> 8).astype(np.float32), (Y >> 8).astype(np.float32)], -1) * np.float32(2.0**-24)


def test_engine_is_one_progressive_sequence(table2):
    e = ART(table2, seed=4, sample_count=16, **RAW)
    a = e.random(10)
    b = e.random(6)
    full = _digits_float(table2, e.tile, np.arange(16), e.symmetry)
    np.testing.assert_array_equal(np.concatenate([a, b]), full)
    assert e.num_generated == 16
    e.reset().fast_forward(3)
    np.testing.assert_array_equal(e.random(2), full[3:5])


def test_randomized_engine_keeps_strata_and_is_uniform(table2):
    """A pixel's 4^m samples fill the 2^m x 2^m cells (the net projections), and one
    sample over many seeds is uniform (mean 1/2, second moment 1/3, edge bands filled)."""
    for seed in range(5):
        for m in (1, 2, 3):
            x = ART(table2, seed=seed).random(4 ** m)
            assert len({tuple(c) for c in np.floor(x * 2 ** m).astype(int)}) == 4 ** m
    first = np.array([ART(table2, seed=s).random(4)[2] for s in range(4000)])
    assert abs(first.mean() - 0.5) < 0.015 and abs((first ** 2).mean() - 1 / 3) < 0.015
    assert 0.02 < np.mean(first[:, 0] < 0.05) < 0.08


def test_engine_seed_determinism(table2):
    assert np.array_equal(ART(table2, seed=1).random(32), ART(table2, seed=1).random(32))
    seqs = {ART(table2, seed=s).random(4).tobytes() for s in range(20)}
    assert len(seqs) > 15
    g = np.random.default_rng(3)
    assert 0 <= ART(table2, seed=g).seed < 2**32


def test_engine_arguments(table2):
    e = ART(table2, tile=5, symmetry=0, sample_count=16, **RAW)
    assert (e.tile, e.symmetry, e.sample_count) == (5, 0, 16)
    np.testing.assert_array_equal(e.random(1)[0], _digits_float(table2, 5, 0, 0))
    with pytest.raises(ValueError, match=r"'tile' must be in \[0, 143\]"):
        ART(table2, tile=table2.size)
    with pytest.raises(ValueError, match=r"'tile' must be an integer, got 2.7"):
        ART(table2, tile=2.7)
    with pytest.raises(ValueError, match=r"'symmetry' must be in \[0, 7\]"):
        ART(table2, symmetry=8)
    with pytest.raises(ValueError, match="'symmetry' must be an integer, got 2.7"):
        ART(table2, symmetry=2.7)
    with pytest.raises(ValueError, match=r"'seed' must be in \[0, 4294967295\]"):
        ART(table2, seed=-1)
    with pytest.raises(ValueError, match="unknown 'randomize' 'shift'; accepted values: owen, digits, none"):
        ART(table2, randomize="shift")
    with pytest.raises(ValueError, match="unknown 'projections'"):
        ART(table2, projections="net")
    with pytest.raises(ValueError, match=r"'sample_count' must be in \[1, 2147483648\]"):
        ART(table2, sample_count=0)
    with pytest.raises(ValueError, match=r"'n' must be in \[0, 16777216\]"):
        e.random(-1)
    with pytest.raises(ValueError, match="'n' must be an integer, got True"):
        e.random(True)
    with pytest.raises(ValueError, match=r"'n' must be in \[0, 15\]"):
        e.fast_forward(2**40)
    with pytest.raises(ValueError, match=r"sample_count=16 samples; 1 were drawn, so at most 15 remain, not 16"):
        e.random(16)
    with pytest.raises(ValueError, match=r"'n' must be in \[0, 16777216\]"):
        e.random(2**31)                      # refused before allocating 32 GiB
    with pytest.raises(ValueError, match="progressive sequence .* projections='nets' makes a set of N samples"):
        ART(table2, projections="nets")
    with pytest.raises(ValueError, match="progressive sequence .* index_scramble='permute'"):
        ART(table2, index_scramble="permute")
    f = ART(table2, seed=2)                  # progressive: drawn in any number of calls
    f.fast_forward(1)
    f.random(4)
    assert f.sample_count is None and f.num_generated == 5
    f.fast_forward(ART.PROGRESSIVE_LIMIT - 6)
    f.random(1)
    with pytest.raises(ValueError, match="the progressive sequence has 16777216 samples"):
        f.random(1)
    with pytest.raises(art_core.TableError, match="neither a shipped table"):
        ART("nope")


def test_drjit_unrolled_depth_equals_reference(small_table, llvm, rng):
    """Fixed-depth retrieval (extra levels through nominated children) equals Algorithm 2."""
    from art_core.sequence import depth_for
    t = small_table
    U = llvm.UInt32
    for count in (1, 4, 16, 100, 4096):
        d = depth_for(t, count)
        assert t.ratio ** (2 * d) >= count and (d == 0 or t.ratio ** (2 * (d - 1)) < count)
        tile, idx, sym = rng.integers(0, t.size, 20000), rng.integers(0, count, 20000), rng.integers(0, 8, 20000)
        got = sample(t, U(tile.astype(np.uint32)), U(idx.astype(np.uint32)), U(sym.astype(np.uint32)), depth=d)
        np.testing.assert_allclose(np.stack([got.x.numpy(), got.y.numpy()], -1),
                                   sample_np(t, tile, idx, sym), rtol=0, atol=2.0**-23)


def test_drjit_shift_equals_reference_digit_for_digit(small_table, llvm, rng):
    """``sample(..., shift=keys)`` is :func:`digit_shift_np` of the symmetric reference
    point: the same 24 leading digits (mirrors complement the digits exactly)."""
    from art_core.device import digit_shift_np, fixed_np
    t = small_table
    U = llvm.UInt32
    tile, idx, sym = rng.integers(0, t.size, 5000), rng.integers(0, 4096, 5000), rng.integers(0, 8, 5000)
    bits = 3
    kx, ky = (rng.integers(0, 2**32, 5000, dtype=np.uint64) & np.uint64(0xFFFFFFFF >> bits) for _ in range(2))
    got = sample(t, U(tile.astype(np.uint32)), U(idx.astype(np.uint32)), U(sym.astype(np.uint32)),
                 shift=(U(kx.astype(np.uint32)), U(ky.astype(np.uint32))))
    # the reference: the point's 32-bit digits, mirrored by complement, then shifted
    p = sample_np(t, tile, idx)
    X, Y = fixed_np(p[:, 0]), fixed_np(p[:, 1])
    X, Y = np.where(sym & 4, Y, X), np.where(sym & 4, X, Y)
    X, Y = np.where(sym & 1, ~X, X), np.where(sym & 2, ~Y, Y)
    ref = [digit_shift_np(v / 2.0**32, bits, k) for v, k in ((X, kx), (Y, ky))]
    np.testing.assert_array_equal(got.x.numpy(), ref[0])
    np.testing.assert_array_equal(got.y.numpy(), ref[1])
    # the shift keeps the first `bits` digits: the reference's strata
    sref = np.stack(apply_symmetry_np(p[:, 0], p[:, 1], sym), -1)
    assert np.array_equal(np.floor(got.x.numpy() * 2**bits), np.floor(np.minimum(sref[:, 0], 1 - 2**-32) * 2**bits))


def test_sixteen_digit_prefix_is_the_leading_digits(small_table, llvm, rng):
    """The half-size prefix (16 digits per axis in one UInt32) holds exactly the
    leading 16 digits of the full retrieval, the rest zero."""
    from art_core.sequence import depth_for, sample_fixed
    U, d = llvm.UInt32, depth_for(small_table, 16)
    tile = U(rng.integers(0, small_table.size, 3000).astype(np.uint32))
    idx = U(rng.integers(0, 16, 3000).astype(np.uint32))
    full = [v.numpy() for v in sample_fixed(small_table, tile, idx, depth=d)]
    half = [v.numpy() for v in sample_fixed(small_table, tile, idx, depth=d, digits=16)]
    for f, h in zip(full, half):
        np.testing.assert_array_equal(h, f & np.uint32(0xFFFF0000))


def test_prefix_of_count_samples_equals_the_descent(table4, llvm, rng):
    """A prefix of ``count`` samples per tile (fewer than r^(2*depth)) gives the
    same 24 leading digits (those delivered as float32) as the descent; a count
    past r^(2*depth) is refused."""
    from art_core.device import DeviceTable
    from art_core.sequence import device_prefix, sample_fixed
    U = llvm.UInt32
    tile = U(rng.integers(0, table4.size, 4000).astype(np.uint32))
    idx = U(rng.integers(0, 64, 4000).astype(np.uint32))
    assert device_prefix(DeviceTable.get(table4, U), 64) is not None
    got = [v.numpy() for v in sample_fixed(table4, tile, idx, depth=2, count=64)]
    ref = [v.numpy() for v in sample_fixed(table4, tile, idx)]            # the while_loop descent
    for g, r in zip(got, ref):
        np.testing.assert_array_equal(g >> 8, r >> 8)
    with pytest.raises(ValueError, match="count"):
        sample_fixed(table4, tile, idx, depth=1, count=64)


def test_stratify_projections_makes_n_rooks_and_keeps_the_coarse_strata(rng):
    """Per axis: one point in each 1/N stratum, the next m digits a permutation too,
    every coarser stratum that held its share keeps its points, digits below 2m kept."""
    from art_core.device import fixed_np
    from art_core.sequence import stratify_projections
    for N in (4, 16, 64, 256):
        m = N.bit_length() - 1
        c = m // 2
        # sets with N / 2^c points in each 2^-c stratum per axis (jittered in x and y separately)
        strata = np.stack([rng.permuted(np.repeat(np.arange(2 ** c), N >> c)) for _ in range(2)], -1)
        pts = (strata + rng.random((N, 2))) / 2 ** c
        F = fixed_np(pts)[None]
        G = stratify_projections(F)[0].astype(np.uint64)
        F = F[0].astype(np.uint64)
        for a in (0, 1):
            assert sorted(G[:, a] >> np.uint64(32 - m)) == list(range(N))          # N-rooks
            sub = (G[:, a] >> np.uint64(32 - 2 * m)) & np.uint64(N - 1)
            assert sorted(sub) == list(range(N))                                 # offsets: a permutation
            assert np.array_equal(G[:, a] >> np.uint64(32 - c), F[:, a] >> np.uint64(32 - c))   # coarse kept
            low = np.uint64((1 << (32 - 2 * m)) - 1)
            assert np.array_equal(G[:, a] & low, F[:, a] & low)                  # fine digits kept
            # the order along the axis is kept: ranks never cross
            assert np.array_equal(np.argsort(G[:, a], kind="stable"), np.argsort(F[:, a], kind="stable"))
    odd = fixed_np(rng.random((1, 12, 2)))
    assert np.array_equal(stratify_projections(odd), odd)                          # N not a power of two


def test_net_projections_are_0m2_nets_that_keep_the_y_rooks(table4, rng):
    """projections='nets': every tile's N = 2^m first samples fill every elementary
    interval 2^-a x 2^-(m-a) once (a (0, m, 2)-net), y is the rook projection's, and the
    in-stratum offsets of x and y are permutations."""
    from art_core.sequence import prefix_np
    for N in (4, 16, 64):
        m = N.bit_length() - 1
        nets = prefix_np(table4, N, "nets").astype(np.int64)
        rooks = prefix_np(table4, N, "rooks").astype(np.int64)
        assert np.array_equal(nets[..., 1], rooks[..., 1])
        for a in range(m + 1):
            cell = (nets[..., 0] >> (32 - a)) * (1 << (m - a)) + (nets[..., 1] >> (32 - (m - a)))
            assert all(len(np.unique(c)) == N for c in cell), (N, a)
        for axis in (0, 1):
            sub = (nets[..., axis] >> (32 - 2 * m)) & (N - 1)
            assert (np.sort(sub, axis=1) == np.arange(N)).all()


def _is_net(F, m):
    """Every set along axis -2 of 32-bit digits ``F`` fills every 2^-a x 2^-(m-a) box once."""
    F = F.astype(np.int64)
    for a in range(m + 1):
        cell = (F[..., 0] >> (32 - a)) * (1 << (m - a)) + (F[..., 1] >> (32 - (m - a)))
        if not all(len(np.unique(c)) == c.size for c in cell.reshape(-1, cell.shape[-1])):
            return False
    return True


@pytest.mark.parametrize("M,blocks", [(16, 4), (64, 4), (64, 16), (256, 16), (32, 2)])
def test_sequence_projections_blocks_and_union_are_nets(M, blocks, rng):
    """sequence_projections: the M points are a (0, m, 2)-net, every block of M/blocks a
    (0, m-c, 2)-net with its offsets inside the 1D strata stratified, the offsets of all M
    a permutation; the input, not."""
    from art_core.device import fixed_np
    from art_core.sequence import sequence_projections
    m, S = M.bit_length() - 1, M // blocks
    F = fixed_np(rng.random((12, M, 2)))
    G = sequence_projections(F, blocks)
    assert not _is_net(F, m)
    assert _is_net(G, m)
    assert _is_net(G.reshape(12, blocks, S, 2), (S.bit_length() - 1))
    for axis in (0, 1):
        sub = (G[..., axis].astype(np.int64) >> (32 - 2 * m)) & (M - 1)
        assert (np.sort(sub, axis=1) == np.arange(M)).all()
    h = S.bit_length() - 1                      # each block's offsets inside its 2^-h strata:
    L = min(m - h, h)                           # the next L digits take every value in each
    for axis in (0, 1):                         # run of 2^L strata, as a tile's own set's do
        V = G[..., axis].astype(np.int64).reshape(12, blocks, S)
        V = np.take_along_axis(V, np.argsort(V, axis=-1), -1)      # by stratum
        off = ((V >> (32 - h - L)) & ((1 << L) - 1)).reshape(12, blocks, S >> L, 1 << L)
        assert (np.sort(off, axis=-1) == np.arange(1 << L)).all(), (axis, M, blocks)
    with pytest.raises(ValueError, match="2\\^m <= 2\\^16 points in 2\\^c <= 2\\^m blocks"):
        sequence_projections(F[:, :12], 4)
    with pytest.raises(ValueError, match="blocks"):
        sequence_projections(F, 3)


def test_window_sequences_list_one_point_per_cell_and_sample():
    """Every window of the periodic environment: each sample's i*i points one per cell, in
    cell order, each a (0, 2 log2 i, 2)-net, all p*i*i a net; uniform level counted."""
    from art_core.sequence import window_sequences_np, window_stride, window_uniform_bits
    t = art_core.load_table(None)
    p, i = 4, 4
    W = window_sequences_np(t, p, i)
    assert W.shape == (t.period, t.period, p, i * i, 2) and not W.flags.writeable
    s = window_stride(t, p, i)                            # origins every s-th cell: <= 2^16 points
    assert s == 3 and window_sequences_np(t, p, i, s).shape[0] == 32
    assert np.array_equal(window_sequences_np(t, p, i, s)[1, 2], W[3, 6])
    assert window_stride(t, 16, 2) == 3 and window_stride(t, 4, 2) == 2 and window_stride(t, 16, 4) == 6
    assert window_stride(t, 64, 4) is None                # 64 windows of 1024 points: too few
    assert window_stride(t, 4, 3) is None and window_stride(t, 3, 4) is None
    cell = (W[..., 1].astype(np.int64) >> 30) * i + (W[..., 0].astype(np.int64) >> 30)
    assert (cell == np.arange(i * i)).all()
    assert _is_net(W.reshape(-1, p, i * i, 2)[::37], 4) and _is_net(W.reshape(-1, p * i * i, 2)[::37], 6)
    assert window_uniform_bits(t, p, i, p) == 3          # 64 points: as fine as a net can fill
    with pytest.raises(ValueError, match="powers of two"):
        window_sequences_np(t, 3, 4)
