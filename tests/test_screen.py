"""The screen-space option of the ``art`` sampler: neighbouring pixels take complementary,
consecutive chunks of one ART sequence per block, every sample stays uniform, and the
film it needs comes from the scene or gives a clear error."""
import numpy as np
import pytest

import art_core

mi = pytest.importorskip("mitsuba")
from helpers import check_film_errors, chi2_limit, nets  # noqa: E402

import mitsuba_art  # noqa: E402
from art_core.screen import screen_levels, screen_prefix_np, screen_uniform_bits  # noqa: E402
from art_core.sequence import _uniform_level  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def variant():
    mi.set_variant("llvm_ad_rgb")


def draws(desc, w, h, spp, seed, dims=3, kinds=None):
    """The 2D draws (and 1D ones where ``kinds`` says) of a w x h film: per draw (h, w, spp[, 2])."""
    s = mi.load_dict(dict(desc, sample_count=spp, film_width=w, film_height=h))
    s.seed(seed, w * h * spp)
    out = []
    for kind in kinds or ["2d"] * dims:
        v = s.next_2d() if kind == "2d" else s.next_1d()
        a = np.stack([v.x.numpy(), v.y.numpy()], -1) if kind == "2d" else v.numpy()
        out.append(a.reshape(h, w, spp, *a.shape[1:]))
    return out


def blocks(v, b):
    """The aligned b x b pixel blocks of (h, w, spp, ...) as sets (blocks, b*b*spp, ...)."""
    h, w = v.shape[:2]
    x = v[:h // b * b, :w // b * b].reshape(h // b, b, w // b, b, *v.shape[2:])
    return x.transpose(0, 2, 1, 3, *range(4, x.ndim)).reshape(-1, b * b * v.shape[2], *v.shape[3:])


def test_the_block_sequence_is_a_02_sequence_in_chunks():
    """The precomputed block sets: every aligned run of 4^k chunks of n points is a net."""
    t = art_core.load_table()
    n = 4
    F = screen_prefix_np(t, n)[:3].astype(np.float64) * 2.0**-32        # 3 tiles, 4096 points each
    K = screen_levels(n)
    assert F.shape[1] == n * 4 ** K
    for k in range(K + 1):
        run = n * 4 ** k
        assert nets(F.reshape(3, -1, run, 2), run.bit_length() - 1), k
    assert screen_uniform_bits(t, n) >= (F.shape[1].bit_length() - 1) // 2


@pytest.mark.parametrize("n", [4, 16, 64])
def test_cell_ordered_chunks_list_each_point_at_its_own_cell(n):
    """screen_cells_np: entry ``chunk n + cy 2^m + cx`` is the chunk's point in cell (cx, cy),
    x from X's leading m digits and y from Y's, and each chunk keeps its own points."""
    from art_core.screen import screen_cells_np
    t = art_core.load_table()
    m = (n.bit_length() - 1) // 2
    C = screen_cells_np(t, n)[:4].reshape(4, -1, n, 2)
    cells = np.arange(n)
    np.testing.assert_array_equal(C[..., 0] >> np.uint32(32 - m), np.broadcast_to(cells % (1 << m), C.shape[:-1]))
    np.testing.assert_array_equal(C[..., 1] >> np.uint32(32 - m), np.broadcast_to(cells >> m, C.shape[:-1]))
    F = screen_prefix_np(t, n)[:4].reshape(4, -1, n, 2)
    key = lambda A: np.sort(A[..., 0].astype(np.uint64) << np.uint64(32) | A[..., 1], axis=-1)  # noqa: E731
    np.testing.assert_array_equal(key(C), key(F))


def test_screen_uniform_bits_are_exact_and_the_test_sees_one_too_many():
    """The level counted over (tile, symmetry, entry): one level finer, some cell differs."""
    t = art_core.load_table()
    b = screen_uniform_bits(t, 16)
    F = screen_prefix_np(t, 16).reshape(-1, 2)
    assert _uniform_level(F, b) == b
    X, Y = F[:, 0] >> np.uint32(32 - b - 1), F[:, 1] >> np.uint32(32 - b - 1)
    counts = np.bincount((X.astype(np.int64) << (b + 1)) | Y, minlength=1 << (2 * b + 2))
    assert counts.min() != counts.max() or b == 16


@pytest.mark.parametrize("spp,w,h", [(1, 16, 16), (4, 12, 10), (16, 8, 8), (64, 8, 4)])
def test_pixel_blocks_are_nets_and_pixels_complementary(spp, w, h):
    """Every pixel's spp samples of a dimension are a (0, log2 spp, 2)-net, every aligned
    2^k x 2^k block of pixels a (0, 2k + log2 spp, 2)-net (within the sampler's blocks),
    for films of any size; 1D draws fill the 1D strata of each block the same way."""
    desc = {"type": "art_screen"}
    got = draws(desc, w, h, spp, seed=5, kinds=["2d", "2d", "1d", "2d"])
    m, K = spp.bit_length() - 1, screen_levels(spp)
    for k in range(0, min(K, 3) + 1):
        b = 1 << k
        if b > min(w, h):
            break
        for v in got:
            B = blocks(v, b)
            if v.ndim == 4:
                assert nets(B, 2 * k + m), (k, spp)
            else:
                strata = np.floor(B * 2 ** (2 * k + m)).astype(int)
                assert all(len(np.unique(s)) == s.size for s in strata), (k, spp)
    # independent pixels are not: the same test fails on the plain sampler's 2 x 2 blocks
    plain = draws({"type": "art"}, w, h, spp, seed=5, dims=2)
    assert not nets(blocks(plain[1], 2), 2 + m)


@pytest.mark.parametrize("plugin", ["art_tiled_screen", "art_multiclass_screen"])
def test_light_groups_of_neighbouring_pixels_are_one_net(plugin):
    """Modes ``tiled`` and ``multiclass``: the p k shadow samples of the pixels of an aligned
    2^Kg x 2^Kg block are one net (they share a window's (0, 2)-sequence: multi-class, a
    table of 4 p classes, p per pixel), each pixel sample's k points a net as before."""
    p, k, w = 4, 4, 8
    s = mi.load_dict({"type": plugin, "sample_count": p, "light_samples": k, "film_width": w,
                      "film_height": w})
    Kg = s.cfg.group_levels
    assert Kg >= 1
    s.seed(3, w * w * p)
    s.next_2d()
    pts = np.stack([np.stack([(v := s.next_2d()).x.numpy(), v.y.numpy()], -1) for _ in range(k)], 1)
    pts = pts.reshape(w, w, p, k, 2)                                   # (y, x, j, q, 2)
    assert nets(pts.reshape(-1, k, 2), 2)                              # each pixel sample's k points
    b = 1 << Kg
    B = blocks(pts.reshape(w, w, p * k, 2), b)
    assert nets(B, (b * b * p * k).bit_length() - 1)


@pytest.mark.parametrize("desc,spp,k", [({"type": "art_screen"}, 1, 1), ({"type": "art_screen"}, 4, 1),
                                        ({"type": "art_screen"}, 16, 1), ({"type": "art_screen"}, 64, 1),
                                        ({"type": "art_tiled_screen"}, 4, 4),
                                        ({"type": "art_tiled_screen"}, 4, 16),
                                        ({"type": "art_multiclass_screen"}, 4, 4)])
def test_every_sample_is_uniform(desc, spp, k):
    """One sample of one pixel, over seeds, in the film, light and a later dimension: the
    moments, the edge bands and a chi-square over 8 x 8 cells; pixels at a block's corner,
    its middle and the film's last."""
    from test_unbiased import chi2_fine_cells, moments_ok
    w, h, seeds = 8, 6, 1536
    picks = [(0, 0, 0), (3, 4, spp - 1), (h - 1, w - 1, spp // 2)]
    got = []
    for seed in range(seeds):
        s = mi.load_dict(dict(desc, sample_count=spp, light_samples=k, film_width=w, film_height=h))
        s.seed(seed, w * h * spp)
        row = []
        for _ in range(2 + k):
            v = s.next_2d()
            a = np.stack([v.x.numpy(), v.y.numpy()], -1).reshape(h, w, spp, 2)
            row.append([a[p] for p in picks])
        got.append(row)
    got = np.asarray(got)                                              # (seeds, dims, picks, 2)
    for d in {0, 1, 1 + k}:
        for i in range(len(picks)):
            pts = got[:, d, i]
            for axis in (0, 1):
                moments_ok(pts[:, axis], seeds)
            c, dof = chi2_fine_cells(pts, 3)
            assert c < chi2_limit(dof), (d, i, c)


def test_parameters_are_validated():
    with pytest.raises(RuntimeError, match="'screen_space'.*accepted values: none, morton"):
        mi.load_dict({"type": "art", "screen_space": "hilbert"})
    with pytest.raises(RuntimeError, match="screen_space='morton' needs a power-of-two 'sample_count'"):
        mi.load_dict({"type": "art_screen", "sample_count": 9})
    with pytest.raises(RuntimeError, match="the '_screen' plugins have screen_space 'morton'"):
        mi.load_dict({"type": "art_screen", "screen_space": "none"})
    check_film_errors(mi, "art_screen")
    assert "screen_space = morton" in str(mi.load_dict({"type": "art_screen"}))


def _scene(sampler, crop=False, res=16, integrator=None):
    T = mi.ScalarTransform4f
    film = {"type": "hdrfilm", "width": res, "height": res - 4, "rfilter": {"type": "box"}}
    if crop:
        film.update(width=20, height=14, crop_offset_x=3, crop_offset_y=2, crop_width=13, crop_height=9)
    return mi.load_dict({"type": "scene",
                         "integrator": integrator or {"type": "direct", "emitter_samples": 4, "bsdf_samples": 0},
                         "sensor": {"type": "perspective", "fov": 50, "film": film, "sampler": sampler,
                                    "to_world": T().look_at(origin=[0, 3, 3], target=[0, 0, 0], up=[0, 1, 0])},
                         "floor": {"type": "rectangle", "to_world": T().scale(3).rotate([1, 0, 0], -90)},
                         "occluder": {"type": "sphere", "center": [0.2, 0.6, 0], "radius": 0.4},
                         "light": {"type": "rectangle", "to_world": T().translate([0, 2.5, 0]).rotate(
                             [1, 0, 0], 90).scale(0.7), "emitter": {"type": "area",
                                                                    "radiance": {"type": "rgb", "value": 8.0}}}})


@pytest.mark.parametrize("plugin", ["art_screen", "art_tiled_screen", "art_multiclass_screen"])
def test_renders_with_the_scenes_film_and_is_unbiased(plugin):
    """``check_scene`` gives the sampler the film's crop size (a crop window, a non-square
    film); renders repeat per seed, and their mean agrees with ``independent``'s."""
    sc = _scene({"type": plugin, "sample_count": 4}, crop=True)
    with pytest.raises(RuntimeError):                                  # the film is unknown
        mi.render(sc, seed=0)
    s = mitsuba_art.check_scene(sc)
    assert (s.cfg.film_width, s.cfg.film_height) == (13, 9)
    a = mi.render(sc, seed=0).numpy()
    assert a.shape == (9, 13, 3) and np.array_equal(a, mi.render(sc, seed=0).numpy())
    assert not np.array_equal(a, mi.render(sc, seed=1).numpy())
    full, ind = _scene({"type": plugin, "sample_count": 4}), _scene({"type": "independent", "sample_count": 64})
    mitsuba_art.check_scene(full)
    ref = np.mean([mi.render(ind, seed=100 + i).numpy() for i in range(4)], 0)
    means = [mi.render(full, seed=s).numpy().mean() for s in range(8)]
    se = np.std(means, ddof=1) / np.sqrt(len(means))
    assert abs(np.mean(means) - ref.mean()) < 4 * se + 2e-3 * ref.mean()


def test_passes_path_and_spectral():
    """Passes (the sample index runs on), ``path`` (draws inside a recorded loop) and a
    spectral variant render unbiased images (against ``independent``), each seed's its own."""
    from helpers import check_unbiased

    def make(integrator):
        def scene(desc):
            sc = _scene(desc, integrator=integrator)
            mitsuba_art.check_scene(sc)
            return sc
        return scene
    passes = {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0, "samples_per_pass": 4}
    check_unbiased(mi, make(passes), {"type": "art_screen", "sample_count": 16, "samples_per_pass": 4})
    check_unbiased(mi, make({"type": "path", "max_depth": 4}), {"type": "art_screen", "sample_count": 16})
    mi.set_variant("llvm_ad_spectral")
    try:
        check_unbiased(mi, make(None), {"type": "art_screen", "sample_count": 4})
    finally:
        mi.set_variant("llvm_ad_rgb")


def test_the_pixel_order_is_a_bijection_and_every_window_holds_all_residues():
    """The chunk map (Morton code, digits permuted): a bijection of each block's chunks for
    every key; with the lowest two levels' permutations shared by the block, every 2 x 2
    and 4 x 4 window of pixels -- aligned or not -- holds every chunk residue mod 4 and
    mod 16, which the map with every level hashed (Ahmed & Wonka's) does not; the residue
    of pixel (x, y) is the tile's (``x0 + 2 y0 + 4 y1 + 8 x1`` for the light dimensions,
    ``(x0 ^ y0) + 2 y0 + 4 (x1 ^ y1) + 8 x1`` for the film at 1 spp) up to one XOR per
    block, and over the keys every pixel takes every residue."""
    import drjit as dr

    from mitsuba_art import zsobol
    from mitsuba_art.sampler import FILM_PERMUTATIONS, SHARED_PERMUTATIONS
    K = 4
    y, x = np.divmod(np.arange(16 * 16), 16)
    code = zsobol.morton(mi.UInt32(x), mi.UInt32(y))
    tiles = {SHARED_PERMUTATIONS: (x & 1) | (y & 1) << 1 | (y >> 1 & 1) << 2 | (x >> 1 & 1) << 3,
             FILM_PERMUTATIONS: (x ^ y) & 1 | (y & 1) << 1 | ((x ^ y) >> 1 & 1) << 2 | (x >> 1 & 1) << 3}
    for perms, tile in tiles.items():
        seen = set()
        for key in range(1, 65):
            key = mi.UInt32(key * 0x9E3779B1 & 0xFFFFFFFF)
            maps = {len(s): zsobol.index_code(code, K, 0, key, s).numpy() for s in ((), perms)}
            for c in maps.values():
                assert sorted(c) == list(range(256))
            shared = maps[2].reshape(16, 16)
            for w in (2, 4):
                windows = np.lib.stride_tricks.sliding_window_view(shared % (w * w), (w, w))
                assert all(len(set(v.ravel())) == w * w for v in windows.reshape(-1, w, w))
            assert len(set((maps[2] % 16) ^ tile)) == 1           # one XOR for the whole block
            seen.add(int(maps[2][0] % 16))
            hashed = np.lib.stride_tricks.sliding_window_view(maps[0].reshape(16, 16) % 4, (2, 2)).reshape(-1, 4)
            assert not all(len(set(v)) == 4 for v in hashed)
        assert seen == set(range(16))
    dr.eval()


def test_screen_uniform_levels_are_kept_per_count(monkeypatch):
    """The uniform level of each count's screen sets, whatever was asked before (a cache
    shared across counts would answer 2 spp with 1 spp's level)."""
    import weakref

    import art_core.table
    t = art_core.load_table()
    alone = {}
    for n in (1, 2, 4):
        monkeypatch.setattr(art_core.table, "_DERIVED", weakref.WeakKeyDictionary())
        alone[n] = screen_uniform_bits(t, n)
    monkeypatch.setattr(art_core.table, "_DERIVED", weakref.WeakKeyDictionary())
    assert [screen_uniform_bits(t, n) for n in (1, 2, 4)] == [alone[1], alone[2], alone[4]]
    assert alone[1] != alone[2]
