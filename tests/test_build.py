"""Table construction (paper §4.1-4.3): optimize, snap, refine, rank, shipped tables."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from art_core import analysis, load_table, random_table, tables
from art_core.build import SHIPPED, build, build_table
from art_core.lattice import environment_points
from art_core.optimize import (
    Environment,
    NominationRefiner,
    Optimizer,
    largest_empty_circles,
    latinize,
    polygon_centroids,
    snapped_points,
    voronoi_cells,
    voronoi_ring,
)
from art_core.rank import level1_environment, rank
from art_core.sequence import sample_np
from art_core.snap import nominate, snap
from art_core.table import TABLE_DIR, Table

# a small, fast configuration: n=5 (12x12 IDs), 24x24 environment, 2x2
FAST = dict(n=5, ratio=2, rho=1, iterations=3, refine_sigmas=(0.3, 0.2), refine_sweeps=1,
            hinge_sweeps=1, polish_threshold=0, cycles=1, progress=False)


@pytest.fixture(scope="module")
def built():
    return build("test_n5", seed=11, **FAST)


def test_pipeline_builds_a_valid_deterministic_table(built):
    t = built.table
    assert t.problems() == []
    assert (t.n, t.ratio, t.size, t.period) == (5, 2, 144, 24)
    again = build_table("test_n5", seed=11, **FAST)
    assert again.checksum() == t.checksum()
    assert build_table("test_n5", seed=12, **FAST).checksum() != t.checksum()


def test_provenance_records_seed_parameters_and_jitter(built):
    prov = built.table.provenance
    assert prov["builder"] == "art_core.build.build_table" and prov["seed"] == 11
    assert prov["parameters"]["n"] == 5 and prov["parameters"]["iterations"] == 3
    its = prov["history"]["iterations"]
    assert len(its) == 3
    for rec in its:  # snapping is a bounded jitter of about one child tile
        assert 0 < rec["jitter_mean"] <= rec["jitter_max"] <= np.sqrt(2) / 2 + 1e-9


def test_environment_spacing_beats_white_noise(built):
    ours = analysis.normalized_min_distance(environment_points(built.table), toroidal=True)
    white = analysis.normalized_min_distance(environment_points(random_table(5, 2, seed=11)), toroidal=True)
    assert ours > 0.45 and ours > 2 * white


def test_mean_offset_is_centred(built):
    """The usage-weighted mean of the points in their tiles stays at the centre."""
    env = Environment(5, 1)
    w = env.multiplicity[:, None]
    mean = (built.table.points[:, 0] * w).sum(0) / w.sum()
    np.testing.assert_allclose(mean, 0.5, atol=0.01)


def test_optimizer_moves_never_leave_the_tile():
    env = Environment(5, 1)
    rng = np.random.default_rng(0)
    pts = rng.random((env.M, 2))
    pts[:20] = 0.999  # points at the tile border: moves outward must be rejected
    pts[20:40] = 0.0
    opt = Optimizer(env)
    rejected = 0
    for _ in range(4):
        pts, stats = opt.sweep(pts, rng)
        assert np.all((pts >= 0) & (pts < 1))
        rejected += sum(stats.rejected_outside.values())
    assert rejected > 0
    lat = latinize(pts, env.multiplicity)
    assert np.all((lat >= 0) & (lat < 1))


def test_optimizer_is_deterministic_and_spreads_points():
    env = Environment(5, 1)
    runs = []
    for _ in range(2):
        rng = np.random.default_rng(5)
        pts = rng.random((env.M, 2))
        before = env.min_distance(pts)
        for _ in range(3):
            prev = env.min_distance(pts)
            pts, _ = Optimizer(env).sweep(pts, rng)
            assert env.min_distance(pts) > prev          # every pass spreads the points further
        runs.append(pts)
    np.testing.assert_array_equal(runs[0], runs[1])
    assert env.min_distance(runs[0]) > max(0.3, 3 * before)


def test_multiclass_build_validates():
    t = build_table("test_mc", seed=3, classes=2, **dict(FAST, iterations=1, cycles=0))
    assert t.classes == 2 and t.problems() == []


def test_local_voronoi_and_fpo_on_a_square_grid():
    g = np.stack(np.meshgrid(np.arange(-2, 3), np.arange(-2, 3)), -1).reshape(-1, 2).astype(float)
    g = g[np.abs(g).sum(1) > 0]
    g = g[np.argsort((g ** 2).sum(1), kind="stable")][None, :16]
    poly, count = voronoi_cells(g)
    assert count[0] == 4
    np.testing.assert_allclose(polygon_centroids(poly, count), 0, atol=1e-12)
    ring = voronoi_ring(g, poly, count)
    assert ring.sum() == 8  # the 8 neighbours bound the cell (4 by edges, 4 at corners)
    centre, radius = largest_empty_circles(g, ring)
    np.testing.assert_allclose(centre, 0, atol=1e-9)
    np.testing.assert_allclose(radius, 1.0)


def test_snapped_points_match_snap():
    ids = Environment(5, 1).ids
    rng = np.random.default_rng(2)
    for r in (2, 4):
        ch = ids.children_2d(r)
        pts = rng.random((ids.m ** 2, 2))
        s, nom, _ = snap(pts, ch, r)
        np.testing.assert_allclose(snapped_points(nom, ch, r), s, atol=1e-15)


def test_refiner_improves_snapped_spacing():
    env = Environment(5, 1)
    ch = env.ids.children_2d(2)
    rng = np.random.default_rng(4)
    _, nom, _ = snap(rng.random((env.M, 2)), ch, 2)
    ref = NominationRefiner(env, ch, 2, sigma=0.3)
    e0 = ref.energy(nom)
    nom2, changed = ref.sweep(nom, rng)
    assert changed > 0 and ref.energy(nom2) < e0


def test_polish_reduces_the_spacing_deficit():
    """One polish round on snapped white noise strictly lowers the deficit of the pairs
    closer than the threshold (a polish that does nothing fails)."""
    from art_core.optimize import _Spacing
    env = Environment(5, 1)
    ch = env.ids.children_2d(2).astype(np.int64)
    pts, nom, _ = snap(np.random.default_rng(6).random((env.M, 2)), ch, 2)
    th = env.min_distance(pts) + 0.1
    ref = NominationRefiner(env, ch, 2)
    new, _ = ref.polish(nom, threshold=th, rounds=1)
    before = _Spacing(env, ref.children, 2, nom, th)
    after = _Spacing(env, ref.children, 2, new, th)
    assert after.deficit < before.deficit


@pytest.mark.parametrize("ratio", [2, 4])
def test_rank_keeps_nominated_child_first(ratio):
    t = random_table(5, ratio, seed=8)
    order = rank(t.points[:, 0], t.children, ratio, t.periodic_ids, seed=1)
    assert order.dtype == np.uint8 and order.shape == (t.size, ratio * ratio)
    np.testing.assert_array_equal(order[:, 0], nominate(t.points[:, 0], ratio))
    assert np.all(np.sort(order, axis=1) == np.arange(ratio * ratio))
    again = rank(t.points[:, 0], t.children, ratio, t.periodic_ids, seed=1)
    np.testing.assert_array_equal(order, again)


def test_rank_stratifies_the_first_ranks():
    """Hard net constraint: 2x2 rank 1 diagonal to rank 0; 4x4 ranks 0-3 in distinct
    quadrants, rows and columns."""
    t2 = random_table(5, 2, seed=8)
    o2 = rank(t2.points[:, 0], t2.children, 2, t2.periodic_ids, seed=1, net_weight=np.inf).astype(int)
    assert np.all(o2[:, 1] == (o2[:, 0] ^ 3))
    t4 = random_table(5, 4, seed=8)
    o4 = rank(t4.points[:, 0], t4.children, 4, t4.periodic_ids, seed=1, net_weight=np.inf)[:, :4].astype(int)
    for key in (o4 % 4, o4 // 4, (o4 % 4) // 2 + 2 * ((o4 // 4) // 2)):
        assert np.all(np.sort(key, 1) == np.arange(4))
    # every aligned run of 8 ranks: one child in each 1/4 x 1/2 and 1/2 x 1/4 interval
    o8 = rank(t4.points[:, 0], t4.children, 4, t4.periodic_ids, seed=1, net_weight=np.inf).astype(int)
    cx, cy = o8 % 4, o8 // 4
    for run in (slice(0, 8), slice(8, 16)):
        for key in (cx[:, run] * 2 + cy[:, run] // 2, cx[:, run] // 2 * 4 + cy[:, run]):
            assert np.all(np.sort(key, 1) == np.arange(8))


def _prefix_spacing(points, children, ratio, pid, order, L):
    """Mean normalized nearest-neighbour distance of the ranks < L of the level-1 environment."""
    slots, cid = level1_environment(points, children, ratio, pid)
    P = len(pid)
    sel = slots[np.arange(len(cid))[:, None], order[cid, :L].astype(int)].reshape(-1, 2) % P
    d, _ = cKDTree(sel, boxsize=P).query(sel, k=2)
    return d[:, 1].mean() / np.sqrt(2 / np.sqrt(3) / L)


def test_rank_prefixes_are_better_spread_than_random_order(built):
    t = built.table
    p, ch, pid = t.points[:, 0], t.children, t.periodic_ids
    rng = np.random.default_rng(0)
    for L in (2, 3):
        ours = _prefix_spacing(p, ch, 2, pid, t.order, L)
        for _ in range(3):
            rnd = t.order.copy()
            for row in rnd:
                row[1:] = rng.permutation(row[1:])
            assert ours > _prefix_spacing(p, ch, 2, pid, rnd, L) + 0.03


def test_arguments_are_validated():
    with pytest.raises(ValueError, match="name"):
        build_table("", **FAST)
    with pytest.raises(ValueError, match="ratio"):
        build_table("x", **dict(FAST, ratio=3))
    with pytest.raises(ValueError, match="unknown option"):
        build_table("x", bogus=1, **FAST)
    with pytest.raises(ValueError, match="iterations"):
        build_table("x", **dict(FAST, iterations=0))
    with pytest.raises(ValueError, match="steps"):
        Optimizer(Environment(5, 1), steps=("lloyd", "ppo?"))
    t = random_table(5, 2, seed=1)
    with pytest.raises(ValueError, match="order"):
        rank(t.points[:, 0], t.children, 2, t.periodic_ids, order="bogus")
    with pytest.raises(ValueError, match="strength"):
        latinize(t.points[:, 0], strength=2.0)


# -- the shipped tables ------------------------------------------------------------------------

def test_exactly_the_recorded_tables_are_shipped():
    assert sorted(tables()) == sorted(SHIPPED)


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_table(name):
    path = TABLE_DIR / f"{name}.npz"
    t = load_table(name)  # verifies the checksum and every invariant
    assert path.is_file() and path.stat().st_size < max(1 << 20, t.classes << 15)   # 1 MiB, 32 KiB a class
    spec = SHIPPED[name]
    assert t.name == name and (t.n, t.ratio) == (spec["n"], spec["ratio"])
    prov = t.provenance
    assert prov["builder"] == "art_core.build.build_table" and prov["seed"] == spec["seed"]
    for key, value in spec.items():
        if key != "seed":
            assert prov["parameters"][key] == value
    assert len(prov["history"]["iterations"]) == prov["parameters"]["iterations"]
    if spec.get("rooks"):
        # every tile's first r^2 and first r samples are N-rooks (rook nominations, hard rank strata)
        for N in (t.ratio, t.ratio ** 2):
            pts = sample_np(t, np.arange(t.size)[:, None], np.arange(N)[None, :])
            strata = np.floor(pts * N).astype(int)
            for axis in (0, 1):
                assert all(len(set(row)) == N for row in strata[..., axis]), (N, axis)
    else:
        assert analysis.normalized_min_distance(environment_points(t), toroidal=True) >= 0.6


def test_rook_nominations_fill_the_strata_and_change_little_where_they_can():
    """On a random table: N-rooks at N = r^2 for every tile after the projection, and
    nominations that already satisfy it are kept."""
    from art_core.snap import rook_nominations, self_similar_points
    for n, r in ((15, 2), (21, 4)):
        t = random_table(n, r, seed=8)
        new = rook_nominations(t.order[:, 0], t.points[:, 0], t.ids, r)
        pts = self_similar_points(new, t.children, r)
        order = np.array([[n] + [c for c in row if c != n] for n, row in zip(new, t.order)])
        t2 = Table(t.name, t.n, r, pts, t.children, order, t.periodic_ids).validate()
        seq = sample_np(t2, np.arange(t2.size)[:, None], np.arange(r * r)[None, :])
        strata = np.floor(seq * r * r).astype(int)
        for axis in (0, 1):
            assert all(len(set(row)) == r * r for row in strata[..., axis])
        again = rook_nominations(new, pts, t.ids, r)
        assert np.array_equal(again, new)            # a fixed point: already rook nominations
    with pytest.raises(ValueError, match="sibling groups of n=15, ratio 4 overlap"):
        t = random_table(15, 4, seed=8)
        rook_nominations(t.order[:, 0], t.points[:, 0], t.ids, 4)
