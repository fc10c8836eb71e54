"""Spaced nets: the free flips of the net projections, their file and what the sampler reads."""
import numpy as np
import pytest
from test_sequence import _is_net  # every set a (0, m, 2)-net

from art_core import load_table, nets
from art_core.sequence import prefix_np, uniform_bits
from art_core.table import TableError


def _overlap_energy(F, m, keys):
    from art_core.analysis import hexagonal_spacing
    return nets._energy(np.asarray(F, np.uint64), keys, m, np.float32(nets.R0[m] * hexagonal_spacing(1 << m)))


def _energy(F, m, keys):
    """What the search lowers: the overlap energy plus the weighted bilinear moment."""
    F = np.asarray(F, np.uint64)
    return _overlap_energy(F, m, keys) + nets.MOMENT[m] * 4.0 ** m * (nets._shifted_moment(F, keys) ** 2).sum(0)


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
    np.testing.assert_allclose(_overlap_energy(F, m, keys), _brute_energy(F, m, keys, r0), rtol=2e-4, atol=1e-9)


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
    moves, and on the change of the moment they make: those equal the changes of the whole
    set's overlap energy and moment."""
    from art_core.analysis import hexagonal_spacing
    F = prefix_np(table4, 1 << m, "nets", spaced=False)[:48].astype(np.uint64)
    keys = nets._keys(np.random.default_rng(m), 3, m // 2)
    r0 = np.float32(nets.R0[m] * hexagonal_spacing(1 << m))
    rng = np.random.default_rng(5)
    for _ in range(6):
        a, d = int(rng.integers(2)), int(rng.integers(m // 2, nets.free_depth(m)))
        p = int(rng.integers(1 << d))
        delta, S, dc = nets._deep_delta(nets._layout(F, keys, m // 2), F, a, d, p, r0)
        G = F.copy()
        G[np.arange(len(F))[:, None], S, a] ^= np.uint64(1 << (31 - d))
        assert ((G[..., a] >> np.uint64(32 - d)) == p).sum(1).tolist() == [S.shape[1]] * len(F)
        np.testing.assert_allclose(delta, _overlap_energy(G, m, keys) - _overlap_energy(F, m, keys),
                                   rtol=1e-3, atol=1e-7)
        np.testing.assert_allclose(dc, nets._shifted_moment(G, keys) - nets._shifted_moment(F, keys), atol=1e-9)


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
    """The shipped file (a table's own, or its light variant's) names its table by checksum,
    and what the recorded seed builds for a sample of tiles (each tile's set is optimized
    on its own) is what it holds."""
    from art_core.flips import flips_path
    t = nets.shipped_table(name)
    nf = nets.load_flips(flips_path(t))
    assert flips_path(t).name == f"{name}.npz"
    assert nf.table == t.name and nf.table_checksum == t.checksum() and nets.net_flips(t) is not None
    spec = nets.SHIPPED_NETS[name]
    assert sorted(nf.flips) == list(spec.get("ms", nets.SPACED_M))
    assert nf.provenance["seed"] == spec["seed"] and nf.provenance["sweeps"] == spec["sweeps"]
    tiles = np.random.default_rng(0).choice(t.size, 24, replace=False)
    again = nets.build_flips(t, tiles=tiles, **spec)
    for m in nf.flips:
        assert np.array_equal(again.flips[m], nf.flips[m][tiles]), m


def test_the_light_variant_takes_its_flips_and_the_tables_own_elsewhere():
    """A table's light variant: the same table data (checksum), its file's flips at the
    sizes it holds -- other flips than the table's own, with a lower bilinear moment
    under fresh shifts --, the table's own at the others; a table without a light file is
    its own light table."""
    from art_core import random_table
    from art_core.flips import light_table
    t = load_table()
    light = light_table(t)
    assert light is not t and light.flips == "light" and light.checksum() == t.checksum()
    assert light_table(t) is light and light_table(light) is light
    own, var = nets.net_flips(t), nets.net_flips(light)
    assert sorted(var.flips) == list(nets.SPACED_M)
    fresh = nets._keys(np.random.default_rng(8), 16, 2)
    for m in nets.SPACED_M:
        same = np.array_equal(var.flips[m], own.flips[m])
        assert same == (m not in nets.LIGHT_MOMENT), m
        assert _is_net(prefix_np(light, 1 << m, "nets"), m)
    S, L = prefix_np(t, 16, "nets").astype(np.uint64), prefix_np(light, 16, "nets").astype(np.uint64)
    assert _brute_moment(L, fresh).sum() < 0.5 * _brute_moment(S, fresh).sum()
    r = random_table()
    assert light_table(r) is r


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


def _uniform_at(F, b):
    """Do the 32-bit points ``F`` ((n, 2)) under all 8 symmetries of the square put the same
    number of points into every 2^-b x 2^-b square?"""
    X, Y = F[:, 0].astype(np.uint64), F[:, 1].astype(np.uint64)
    ones, counts = np.uint64(0xFFFFFFFF), 0
    for swap in (False, True):
        for mx in (False, True):
            for my in (False, True):
                x, y = (Y, X) if swap else (X, Y)
                x, y = (x ^ ones if mx else x), (y ^ ones if my else y)
                cell = (x >> np.uint64(32 - b)).astype(np.int64) << b | (y >> np.uint64(32 - b)).astype(np.int64)
                counts = counts + np.bincount(cell, minlength=1 << (2 * b))
    return counts.min() == counts.max()


@pytest.mark.parametrize("N", [8, 16, 32, 64, 128])
def test_the_claimed_uniform_level_holds_exactly_at_odd_and_even_m(N, monkeypatch):
    """One sample (uniform tile, symmetry and index of a net prefix) puts the same number
    of draws into every square of the level the sampler claims -- counted here on all of
    them --, not into those one digit finer (the count's level is the largest); and the
    guarantee claimed above the enumeration limit, floor(m/2), holds too, odd m included."""
    from art_core import sequence
    t, m = load_table(), N.bit_length() - 1
    F = prefix_np(t, N, "nets").reshape(-1, 2)
    counted = uniform_bits(t, N, projections="nets")
    assert _uniform_at(F, counted) and not _uniform_at(F, counted + 1)
    import art_core.table
    monkeypatch.setattr(art_core.table, "_DERIVED", __import__("weakref").WeakKeyDictionary())
    monkeypatch.setattr(sequence, "UNIFORM_BITS_LIMIT", 1)
    guarantee = uniform_bits(t, N, projections="nets")
    assert guarantee == m // 2 <= counted and _uniform_at(F, guarantee)
    from art_core.device import stratified_bits
    assert uniform_bits(t, N, projections="table") == stratified_bits(N, t.ratio)       # no net: Algorithm 2's
    assert uniform_bits(t, N // 2, projections="nets", count=N) == stratified_bits(N // 2, t.ratio)  # part of a net


def _apply_from_scratch(V, flips, m):
    """Nested flips ``flips`` ((2^depth - 1,) bool, node 2^d - 1 + q flipping digit d of the
    points whose leading d digits are q) applied to the 32-bit values ``V`` one by one."""
    depth = (len(flips) + 1).bit_length() - 1
    out = []
    for v in (int(x) for x in V):
        w = v
        for d in range(depth):
            if flips[(1 << d) - 1 + (v >> (32 - d) if d else 0)]:
                w ^= 1 << (31 - d)
        out.append(w)
    return np.array(out, dtype=np.uint64)


@pytest.mark.parametrize("name,ms", [(None, nets.SPACED_M), ("art64_2x2_rooks", (2, 6))])
def test_spaced_sets_are_the_shipped_flips_of_each_axis(name, ms):
    """What the projection delivers is the closest-flip net with the file's flips of axis 0
    on x and of axis 1 on y, applied here point by point, on a sample of tiles (the
    default table at every N, which the other tests here build too)."""
    t = load_table(name)
    nf = nets.load_flips(nets.NETS_DIR / f"{t.name}.npz")
    tiles = np.random.default_rng(len(ms)).choice(t.size, 6, replace=False)
    for m in ms:
        S, C = prefix_np(t, 1 << m, "nets"), prefix_np(t, 1 << m, "nets", spaced=False)
        swapped = 0
        for tile in tiles:
            for a in (0, 1):
                want = _apply_from_scratch(C[tile, :, a], nf.flips[m][tile, a], m)
                assert np.array_equal(S[tile, :, a].astype(np.uint64), want), (m, tile, a)
                other = _apply_from_scratch(C[tile, :, a], nf.flips[m][tile, 1 - a], m)
                swapped += not np.array_equal(other, want)
        assert swapped, m                                           # the axes' flips differ: the test can tell


def _brute_moment(F, keys):
    """Sum over the shift keys of c^2, c = mean (x - 1/2)(y - 1/2): the set's error on x y."""
    c = [((np.stack([F[..., 0] ^ kx, F[..., 1] ^ ky], -1).astype(np.float64) * 2.0**-32 - 0.5).prod(-1)).mean(1)
         for kx, ky in keys]
    return (np.array(c) ** 2).sum(0)


@pytest.mark.parametrize("light", [False, True])
@pytest.mark.parametrize("m", [2, 4, 6])
def test_spaced_sets_beat_the_closest_flips_on_their_energy(m, light):
    """The energy the search lowers -- overlap (all pairs, float64) plus the weighted bilinear
    moment -- of the delivered spaced sets, under the build's shift keys, is at most the
    closest flips' in every sampled tile and lower on the whole; under fresh shift keys
    lower on the whole too."""
    from art_core.analysis import hexagonal_spacing
    from art_core.flips import light_table
    t = light_table(load_table()) if light else load_table()
    spec = nets.SHIPPED_NETS[f"{t.name}.light" if light and m in nets.LIGHT_MOMENT else t.name]
    tiles = np.random.default_rng(m).choice(t.size, 32, replace=False)
    S = prefix_np(t, 1 << m, "nets")[tiles].astype(np.uint64)
    C = prefix_np(t, 1 << m, "nets", spaced=False)[tiles].astype(np.uint64)
    weight = spec.get("moment", nets.MOMENT).get(m, nets.MOMENT[m])
    r0, mu = nets.R0[m] * hexagonal_spacing(1 << m), weight * 4.0 ** m
    built = nets._keys(np.random.default_rng([spec["seed"], m]), nets.KEYS[m], m // 2)
    fresh = nets._keys(np.random.default_rng(99), 16, m // 2)

    def energy(F, keys):
        return _brute_energy(F, m, keys, r0) + mu * _brute_moment(F, keys)
    eS, eC = energy(S, built), energy(C, built)
    assert (eS <= eC * (1 + 1e-4) + 1e-12).all() and eS.sum() < 0.95 * eC.sum()
    assert energy(S, fresh).sum() < 0.95 * energy(C, fresh).sum()


def test_the_moment_weight_lowers_the_bilinear_moment(table4, monkeypatch):
    """With ``MOMENT`` weighing it, the search still delivers nets and their bilinear
    moment under fresh shift keys falls below a quarter (in c^2) of spacing alone's."""
    F = prefix_np(table4, 16, "nets", spaced=False)[:64]
    keys = nets._keys(np.random.default_rng(3), 8, 2)
    fresh = nets._keys(np.random.default_rng(4), 16, 2)
    monkeypatch.setitem(nets.MOMENT, 4, 0.0)
    G0 = nets.optimize(F, 4, keys, sweeps=1)
    monkeypatch.setitem(nets.MOMENT, 4, 2.0)
    G2 = nets.optimize(F, 4, keys, sweeps=1)
    assert _is_net(G2, 4) and not np.array_equal(G0, G2)
    assert _brute_moment(G2.astype(np.uint64), fresh).sum() < 0.25 * _brute_moment(G0.astype(np.uint64), fresh).sum()


def test_a_table_with_a_shipped_name_but_other_content_gets_no_flips():
    import dataclasses
    t = load_table("art64_2x2")
    points = t.points.copy()
    points[5, 0] = (points[5, 0] + 0.25) % 1.0                     # one tile's point moved
    other = dataclasses.replace(t, points=points)
    assert other.name == t.name and other.checksum() != t.checksum()
    assert nets.net_flips(other) is None
    assert np.array_equal(prefix_np(other, 16, "nets"), prefix_np(other, 16, "nets", spaced=False))
    assert nets.net_flips(t) is not None


@pytest.mark.parametrize("change", ["R0", "keys", "sweeps", "moment"])
def test_reuse_refuses_flips_built_with_another_radius_keys_or_sweeps(change):
    """build_flips(reuse=...) takes recorded flips only when the recorded provenance matches
    this build's in every input of the search; one differing value of m = 2 alone is refused."""
    import copy
    t = load_table()
    nf, spec = nets.load_flips(nets.NETS_DIR / f"{t.name}.npz"), nets.SHIPPED_NETS[t.name]
    prov = copy.deepcopy(nf.provenance)
    if change == "sweeps":
        prov["sweeps"] += 1
    elif change == "moment":
        prov["moment"]["2"] += 1.0
    else:
        prov[change]["2"] = prov[change]["2"] * 2
    kept = nets.NetFlips(nf.table, nf.table_checksum, {2: nf.flips[2]}, prov)
    with pytest.raises(ValueError, match="another table or configuration"):
        nets.build_flips(t, ms=(2,), tiles=np.arange(4), reuse=kept, **spec)
    same = nets.NetFlips(nf.table, nf.table_checksum, {2: nf.flips[2]}, copy.deepcopy(nf.provenance))
    assert np.array_equal(nets.build_flips(t, ms=(2,), tiles=np.arange(4), reuse=same, **spec).flips[2],
                          nf.flips[2][:4])


def test_reusable_keeps_the_prefixes_built_as_today_and_drops_the_others():
    """``reusable`` (what ``build_tables.py --nets --reuse`` keeps): every prefix of the
    shipped flips, which match today's configuration; a prefix recorded with another moment
    weight is dropped (searched again), and another table's flips give nothing."""
    import copy
    t = load_table()
    nf, spec = nets.load_flips(nets.NETS_DIR / f"{t.name}.npz"), nets.SHIPPED_NETS[t.name]
    assert sorted(nets.reusable(nf, t, **spec).flips) == list(nets.SPACED_M)
    prov = copy.deepcopy(nf.provenance)
    prov["moment"]["4"] += 1.0
    other = nets.NetFlips(nf.table, nf.table_checksum, nf.flips, prov)
    assert sorted(nets.reusable(other, t, **spec).flips) == [m for m in nets.SPACED_M if m != 4]
    assert nets.reusable(nf, load_table("art64_2x2"), **spec) is None
