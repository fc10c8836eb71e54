"""Spaced nets: the free flips of the net projections, their file and what the sampler reads."""
import numpy as np
import pytest
from test_sequence import _is_net  # every set a (0, m, 2)-net

from art_core import load_table, nets
from art_core.sequence import prefix_np, uniform_bits
from art_core.table import TableError


def _energy(F, m, keys):
    from art_core.analysis import hexagonal_spacing
    return nets._energy(np.asarray(F, np.uint64), keys, m, np.float32(nets.R0[m] * hexagonal_spacing(1 << m)))


def _brute_energy(F, m, keys, r0):
    E = np.zeros(len(F))
    for kx, ky in keys:
        P = np.stack([F[..., 0] ^ kx, F[..., 1] ^ ky], -1).astype(np.float64) * 2.0**-32
        d = np.sqrt(((P[:, :, None] - P[:, None]) ** 2).sum(-1))
        iu = np.triu_indices(F.shape[1], 1)
        E += (np.maximum(0, r0 - d[:, iu[0], iu[1]]) ** 2).sum(1)
    return E


@pytest.mark.parametrize("m", [2, 4, 6])
def test_energy_counts_every_overlapping_pair_once(table4, m):
    """The grid energy (8 neighbouring squares of a net) equals the all-pairs energy."""
    from art_core.analysis import hexagonal_spacing
    F = prefix_np(table4, 1 << m, "nets", spaced=False)[:40].astype(np.uint64)
    keys = nets._keys(np.random.default_rng(m), 3, m // 2)
    r0 = nets.R0[m] * hexagonal_spacing(1 << m)
    np.testing.assert_allclose(_energy(F, m, keys), _brute_energy(F, m, keys, r0), rtol=2e-4, atol=1e-9)


@pytest.mark.parametrize("m", [2, 4])
def test_optimize_keeps_nets_and_lowers_every_sets_energy(table4, m):
    F = prefix_np(table4, 1 << m, "nets", spaced=False)
    keys = nets._keys(np.random.default_rng(1), 8, m // 2)
    G = nets.optimize(F, m, keys, sweeps=1)
    assert _is_net(G, m) and not np.array_equal(G, F)
    e0, e1 = _energy(F, m, keys), _energy(G, m, keys)
    assert (e1 <= e0).all() and e1.sum() < 0.9 * e0.sum()
    # only the free digits move; the offsets inside the 1D strata stay with their points
    free = np.uint64(((1 << nets.free_depth(m)) - 1) << (32 - nets.free_depth(m)))
    assert np.array_equal(G.astype(np.uint64) & ~free & np.uint64(0xFFFFFFFF), F.astype(np.uint64) & ~free)


@pytest.mark.parametrize("m", [4, 6])
def test_a_move_inside_the_squares_is_scored_on_its_pairs(table4, m):
    """The search scores a flip below the uniform level on the pairs of the points it
    moves: that change equals the change of the whole set's energy."""
    from art_core.analysis import hexagonal_spacing
    F = prefix_np(table4, 1 << m, "nets", spaced=False)[:48].astype(np.uint64)
    keys = nets._keys(np.random.default_rng(m), 3, m // 2)
    r0 = np.float32(nets.R0[m] * hexagonal_spacing(1 << m))
    rng = np.random.default_rng(5)
    for _ in range(6):
        a, d = int(rng.integers(2)), int(rng.integers(m // 2, nets.free_depth(m)))
        p = int(rng.integers(1 << d))
        delta, S = nets._deep_delta(nets._layout(F, keys, m // 2), F, a, d, p, r0)
        G = F.copy()
        G[np.arange(len(F))[:, None], S, a] ^= np.uint64(1 << (31 - d))
        assert ((G[..., a] >> np.uint64(32 - d)) == p).sum(1).tolist() == [S.shape[1]] * len(F)
        np.testing.assert_allclose(delta, _energy(G, m, keys) - _energy(F, m, keys), rtol=1e-3, atol=1e-7)


def test_reused_flips_are_the_full_builds_and_other_configurations_are_refused():
    t = load_table()
    nf, spec = nets.load_flips(nets.NETS_DIR / f"{t.name}.npz"), nets.SHIPPED_NETS[t.name]
    tiles = np.arange(0, t.size, 512)
    kept = nets.NetFlips(nf.table, nf.table_checksum, {2: nf.flips[2]}, nf.provenance)
    again = nets.build_flips(t, ms=(2, 4), tiles=tiles, reuse=kept, **spec)
    for m in (2, 4):
        assert np.array_equal(again.flips[m], nf.flips[m][tiles]), m
    with pytest.raises(ValueError, match="another table or configuration"):
        nets.build_flips(t, ms=(2,), tiles=tiles, reuse=kept, seed=spec["seed"] + 1, sweeps=spec["sweeps"])
    with pytest.raises(ValueError, match="m in"):
        nets.build_flips(t, ms=(3,), tiles=tiles, **spec)


def test_flips_between_and_apply_flips_round_trip(table4):
    for m in (2, 4):
        F = prefix_np(table4, 1 << m, "nets", spaced=False)
        G = nets.optimize(F, m, nets._keys(np.random.default_rng(2), 4, m // 2), sweeps=1)
        for a in (0, 1):
            fl = nets.flips_between(F[..., a], G[..., a], m, nets.free_depth(m))
            assert fl.shape == (table4.size, (1 << nets.free_depth(m)) - 1)
            assert np.array_equal(nets.apply_flips(F[..., a], fl, m), G[..., a])
    bad = F[..., 0].astype(np.uint64).copy()
    bad[:, [0, 1]] = bad[:, [1, 0]]                      # two points exchanged: no nested scramble
    with pytest.raises(ValueError, match="nested"):
        nets.flips_between(F[..., 0], bad, m, m)


@pytest.mark.parametrize("name", sorted(nets.SHIPPED_NETS))
def test_shipped_nets_belong_to_their_table_and_reproduce(name):
    """The shipped file names its table by checksum, and what the recorded seed builds
    for a sample of tiles (each tile's set is optimized on its own) is what it holds."""
    t = load_table(name)
    nf = nets.load_flips(nets.NETS_DIR / f"{t.name}.npz")
    assert nf.table == t.name and nf.table_checksum == t.checksum() and nets.net_flips(t) is not None
    assert sorted(nf.flips) == list(nets.SPACED_M)
    spec = nets.SHIPPED_NETS[t.name]
    assert nf.provenance["seed"] == spec["seed"] and nf.provenance["sweeps"] == spec["sweeps"]
    tiles = np.random.default_rng(0).choice(t.size, 24, replace=False)
    again = nets.build_flips(t, tiles=tiles, **spec)
    for m in nets.SPACED_M:
        assert np.array_equal(again.flips[m], nf.flips[m][tiles]), m


def test_corrupt_flips_file_is_refused(tmp_path):
    t = load_table()
    src = nets.NETS_DIR / f"{t.name}.npz"
    nf = nets.load_flips(src)
    nf.flips[2] = nf.flips[2].copy()
    nf.flips[2][0, 0, 0] ^= True
    entries = nf._arrays()
    import json
    meta = dict(nf._meta(), checksum=nets.load_flips(src).checksum())     # the old checksum, new content
    entries["meta"] = np.array(json.dumps(meta, sort_keys=True))
    from art_core.table import write_npz
    path = write_npz(tmp_path / "x.npz", entries)
    with pytest.raises(TableError, match="checksum mismatch"):
        nets.load_flips(path)
    (tmp_path / "y.npz").write_bytes(src.read_bytes()[:100])
    with pytest.raises(TableError, match="cannot read"):
        nets.load_flips(tmp_path / "y.npz")


@pytest.mark.parametrize("N", [4, 16, 64, 256, 1024])
def test_spaced_prefixes_are_nets_with_the_uniform_level_of_a_net(N):
    """What the sampler reads: with the shipped flips every tile's prefix is still a
    (0, m, 2)-net with ranked offsets, differs from the closest flips, and one sample
    (random tile, symmetry, index) stays uniform at level m / 2."""
    t, m = load_table(), N.bit_length() - 1
    S, C = prefix_np(t, N, "nets"), prefix_np(t, N, "nets", spaced=False)
    assert _is_net(S, m) and not np.array_equal(S, C)
    for axis in (0, 1):
        sub = (S[..., axis].astype(np.int64) >> max(0, 32 - 2 * m)) & (N - 1)
        assert (np.sort(sub, axis=1) == np.arange(N)).all()
    assert uniform_bits(t, N, projections="nets") >= m // 2


def test_tables_without_flips_keep_the_closest_flips(table4):
    assert nets.net_flips(table4) is None
    assert np.array_equal(prefix_np(table4, 16, "nets"), prefix_np(table4, 16, "nets", spaced=False))


@pytest.mark.parametrize("N", [16, 64, 256])
def test_the_net_guarantee_is_what_the_count_finds(N, monkeypatch):
    """Above the enumeration limit (1024 samples and more) a whole net prefix claims
    the net's level floor(m/2); where both can be had, the exact count reaches it."""
    from art_core import sequence
    t, m = load_table(), N.bit_length() - 1
    counted = uniform_bits(t, N, projections="nets")
    monkeypatch.setattr(sequence, "_uniform_cache", __import__("weakref").WeakKeyDictionary())
    monkeypatch.setattr(sequence, "UNIFORM_BITS_LIMIT", 1)
    assert uniform_bits(t, N, projections="nets") == m // 2 <= counted
    from art_core.device import stratified_bits
    assert uniform_bits(t, N, projections="table") == stratified_bits(N, t.ratio)       # no net: Algorithm 2's
    assert uniform_bits(t, N // 2, projections="nets", count=N) == stratified_bits(N // 2, t.ratio)  # part of a net

