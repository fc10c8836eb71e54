"""Bit-exact NumPy references of the samplers the package registers, and the structure
their documentation promises, each checked where a plausible slip would show."""
import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")
from helpers import chi2, chi2_limit  # noqa: E402

import art_core  # noqa: E402
from mitsuba_art import ld  # noqa: E402
from mitsuba_art.capture import light_samples  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def variant():
    mi.set_variant("llvm_ad_rgb")


def _capture(desc, count, draws, pixels, seed):
    s = mi.load_dict(dict(desc, sample_count=count))
    s.seed(seed, count * pixels)
    out = []
    for kind in draws:
        v = s.next_1d() if kind == "1d" else s.next_2d()
        out.append(v.numpy().reshape(pixels, count) if kind == "1d" else
                   np.stack([v.x.numpy(), v.y.numpy()], -1).reshape(pixels, count, 2))
    return out


@pytest.mark.parametrize("scramble", ["owen", "xor"])
@pytest.mark.parametrize("count,k", [(4, 4), (16, 1), (9, 4), (1, 16), (8, 2)])
@pytest.mark.parametrize("after", [["1d", "2d"], ["2d", "1d", "2d"]])
def test_ld_grouped_equals_its_reference(scramble, count, k, after):
    """Film, the k light samples, then a BSDF-like 1D and 2D in either order (a 2D right
    after the group is not part of it): every float32 of ``ld_grouped`` (and
    ``ld_grouped_xor``) is :func:`mitsuba_art.ld.grouped_np`'s."""
    pixels, seed = 6, 13
    draws = ["2d"] * (1 + k) + after
    got = _capture({"type": "ld_grouped", "scramble": scramble, "light_samples": k}, count, draws, pixels, seed)
    for p in range(pixels):
        want = ld.grouped_np(seed, p, count, k, 1, draws, scramble)
        for d, (g, w) in enumerate(zip(got, want)):
            np.testing.assert_array_equal(g[p], w, err_msg=f"pixel {p}, draw {d}")


def test_ld_grouped_float_conversion_stays_below_one():
    """The top 24 digits, truncated: 0xFFFFFFFF is the largest float32 below 1, and every
    value keeps its stratum (a conversion of all 32 digits would round up across it)."""
    bits = np.array([0xFFFFFFFF, 0x7FFFFFFF, 0x80000000, 0xBFFFFFFF], dtype=np.uint32)
    from art_core.device import bits_to_float, bits_to_float_np
    got = bits_to_float(mi.UInt32(bits), mi.Float).numpy()
    np.testing.assert_array_equal(got, bits_to_float_np(bits))
    assert got[0] < 1.0 and got[1] < 0.5 and got[2] == 0.5 and got[3] < 0.75


def test_ld_grouped_light_count_guard_at_its_limit():
    mi.load_dict({"type": "ld_grouped", "sample_count": 1 << 12, "light_samples": 1 << 12})   # 2^24: accepted
    with pytest.raises(RuntimeError, match=r"sample_count x light_samples must be <= 2\^24"):
        mi.load_dict({"type": "ld_grouped", "sample_count": 1 << 12, "light_samples": (1 << 12) + 1})


def test_multiclass_count_guard_on_both_sides():
    """A 4-class table takes exactly 4 pixel samples (or 1 per block of 2 x 2 pixels in
    screen space): 1, 2, 3, 5 and 8 are refused, naming the table's classes."""
    mi.load_dict({"type": "art_multiclass", "table": "art_mc4_n15", "sample_count": 4})
    for bad in (1, 2, 3, 5, 8):
        with pytest.raises(RuntimeError, match=r"'sample_count' must be 4 for table 'art_mc4_n15', got " + str(bad)):
            mi.load_dict({"type": "art_multiclass", "table": "art_mc4_n15", "sample_count": bad})


def _cells(v, s):
    return np.minimum((v * s).astype(int), s - 1)


@pytest.mark.parametrize("N", [16, 64, 256, 1024])
def test_film_and_later_dimensions_are_paired_as_an_orthogonal_array(N):
    """N = 4^m: the film's s x s cells (s = 2^m) and each paired later dimension's cells (1 ..
    (s - 1) / 2, at least the first) are columns of an orthogonal array: every (film x-cell,
    later x-cell) and (film y-cell, later y-cell) pair occurs exactly once per pixel, 1024
    spp included."""
    s, pixels = int(np.sqrt(N)), 4
    paired = mi.load_dict({"type": "art", "sample_count": N}).cfg.paired_dimensions
    assert paired == (s - 1) // 2 or (N == 16 and paired == 1)
    draws = _capture({"type": "art"}, N, ["2d"] * (1 + paired), pixels, 5)
    film = draws[0]
    for p in range(pixels):
        for later in draws[1:]:
            for a in (0, 1):
                pairs = set(zip(_cells(film[p, :, a], s), _cells(later[p, :, a], s)))
                assert len(pairs) == N, (N, p, a, len(pairs))


@pytest.mark.parametrize("desc", [{"type": "art"}, {"type": "art_tiled"}])
@pytest.mark.parametrize("N", [4, 25])
def test_the_emitter_lattice_stays_inside_the_light_group(desc, N):
    """With several emitters the light group's x offsets form a lattice; the dimension after
    the group and the film are the same as with one emitter, digit for digit."""
    k = 4 if desc["type"] == "art_tiled" else 1
    draws = ["2d"] * (1 + k) + ["2d", "1d", "2d"]   # direct's BSDF sample (2D, then 1D) after the group
    base = _capture(dict(desc, light_samples=k), N, draws, 8, 3)
    lattice = _capture(dict(desc, light_samples=k, emitter_count=3), N, draws, 8, 3)
    np.testing.assert_array_equal(base[0], lattice[0])
    for d in range(1 + k, len(draws)):
        np.testing.assert_array_equal(base[d], lattice[d], err_msg=f"dimension {d} after the group")
    split = mi.load_dict(dict(desc, sample_count=N, light_samples=k, emitter_count=3)).cfg.split_strata
    assert split or desc["type"] == "art_tiled"           # (the tiled multi-jittered windows keep theirs)
    assert np.array_equal(base[1], lattice[1]) == (not split)    # where there is a lattice, the group changes


@pytest.mark.parametrize("desc,p,k", [({"type": "art_tiled"}, 4, 16), ({"type": "art_tiled"}, 16, 4),
                                      ({"type": "art_multiclass"}, 4, 4), ({"type": "art_tiled"}, 9, 4),
                                      ({"type": "art"}, 16, 1), ({"type": "art"}, 9, 1), ({"type": "art"}, 64, 1),
                                      ({"type": "ld_grouped"}, 4, 4), ({"type": "art", "emitter_count": 3}, 16, 1)])
def test_every_index_and_rotation_of_the_group_is_uniform(desc, p, k):
    """Each pixel sample j and emitter sample q on its own, over 4096 pixels: a chi-square
    over 8 x 8 cells of the square (the moments alone miss a rotation keyed wrongly).  (The
    screen-space modes share one randomization per block of pixels: their pixels are not
    independent draws, and tests/test_screen.py checks them per block.)"""
    pixels = 1 << 12
    pts = light_samples(desc, p, k, pixels=pixels, seed=3)
    for j in sorted({0, 1, p // 2, p - 1}):
        for q in sorted({0, k // 2, k - 1}):
            c = _cells(pts[:, j, q, 0], 8) * 8 + _cells(pts[:, j, q, 1], 8)
            stat, dof = chi2(np.bincount(c, minlength=64))
            assert stat < chi2_limit(dof), (j, q, stat)


def test_nets_reuse_takes_only_flips_of_this_table():
    """``--nets --reuse``: flips built for another table (or a table edited since) are
    neither offered by ``reusable`` nor taken by ``build_flips``; this table's are taken
    as they are, without a search."""
    import dataclasses

    from art_core import nets
    from art_core.flips import NETS_DIR, load_flips
    table = art_core.load_table("art64_2x2")
    shipped = load_flips(NETS_DIR / "art64_2x2.npz")
    spec = nets.SHIPPED_NETS["art64_2x2"]
    ms = tuple(shipped.flips)[:1]
    kept = nets.reusable(shipped, table, spec["seed"], spec.get("sweeps", 2), ms)
    assert kept is not None and set(kept.flips) == set(ms)
    built = nets.build_flips(table, spec["seed"], spec.get("sweeps", 2), ms, reuse=kept)
    np.testing.assert_array_equal(built.flips[ms[0]], shipped.flips[ms[0]])
    stale = dataclasses.replace(kept, table_checksum="0" * len(kept.table_checksum))
    assert nets.reusable(stale, table, spec["seed"], spec.get("sweeps", 2), ms) is None
    with pytest.raises(ValueError, match="built for another table or configuration"):
        nets.build_flips(table, spec["seed"], spec.get("sweeps", 2), ms, reuse=stale)


def test_window_entries_come_from_the_tiles_of_their_cells(table2):
    """Every window's precomputed sequence holds the first p samples of the tiles at its
    cells (ox + wx, oy + wy): rebuilt here cell by cell from the lattice's IDs."""
    from art_core.lattice import cell_ids_np
    from art_core.sequence import prefix_np, sequence_projections, window_sequences_np
    p, i = 4, 2
    W = window_sequences_np(table2, p, i)
    pre = prefix_np(table2, p).astype(np.uint64)
    for v, u in ((0, 0), (3, 7), (11, 5)):
        F = np.empty((p, i * i, 2), dtype=np.uint64)
        for wy in range(i):
            for wx in range(i):
                tile = int(cell_ids_np(table2, u + wx, v + wy, periodic=True))
                F[:, wy * i + wx, 0] = (np.uint64(wx) << np.uint64(31)) | (pre[tile, :, 0] >> np.uint64(1))
                F[:, wy * i + wx, 1] = (np.uint64(wy) << np.uint64(31)) | (pre[tile, :, 1] >> np.uint64(1))
        F = sequence_projections(F.astype(np.uint32).reshape(1, p * i * i, 2), p).reshape(p, i * i, 2)
        cell = (F[..., 1] >> np.uint32(31)).astype(np.int64) * i + (F[..., 0] >> np.uint32(31))
        F = np.take_along_axis(F, np.argsort(cell, axis=-1)[..., None], axis=1)
        np.testing.assert_array_equal(W[v, u], F, err_msg=f"window at ({u}, {v})")


@pytest.mark.parametrize("p,k,options", [(4, 4, {}), (4, 16, {}), (16, 4, {}), (1, 16, {}), (2, 4, {}),
                                          (16, 16, {}), (4, 4, {"index_scramble": "xor"}),
                                          (4, 4, {"index_scramble": "none"}), (16, 4, {"randomize": "digits"}),
                                          (8, 4, {"randomize": "none"}),
                                          (4, 4, {"type": "art_multiclass"}), (8, 4, {"type": "art_multiclass"}),
                                          (16, 4, {"type": "art_multiclass"}), (2, 16, {"type": "art_multiclass"}),
                                          # the window-tile path: counts that are not powers of two, windows of
                                          # 3 x 3, groups too large for the precomputed sequences
                                          (9, 4, {}), (3, 16, {}), (12, 4, {}), (4, 9, {}), (25, 9, {}),
                                          (64, 16, {}), (9, 4, {"randomize": "digits"}),
                                          (4, 9, {"type": "art_multiclass"}), (8, 9, {"type": "art_multiclass"}),
                                          (4, 4, {"type": "art_multiclass", "projections": "table"})])
def test_grouped_light_group_equals_its_reference(p, k, options):
    """``art_tiled``'s and ``art_multiclass``'s light samples are
    :func:`mitsuba_art.reference.tiled_group_np`'s, float32 for float32: windows, cell shifts,
    chunks (the film cell's hashed Morton code at 16 spp), the symmetry, shift and nested
    scramble."""
    from mitsuba_art.reference import tiled_group_np
    pixels, seed = 6, 21
    desc = {"type": "art_tiled", "light_samples": k, **options}
    s = mi.load_dict(dict(desc, sample_count=p))
    got = light_samples(desc, p, k, pixels=pixels, seed=seed)           # (pixels, p, k, 2)
    for px in range(pixels):
        np.testing.assert_array_equal(got[px].astype(np.float32), tiled_group_np(s.cfg, seed, px),
                                      err_msg=f"pixel {px}")


@pytest.mark.parametrize("p,k,options", [(4, 4, {}), (16, 4, {}), (1, 16, {}), (64, 16, {}), (2, 4, {}),
                                          (4, 4, {"index_scramble": "xor"}), (4, 4, {"randomize": "digits"}),
                                          (4, 4, {"type": "art_multiclass_screen"}),
                                          (2, 4, {"type": "art_multiclass_screen"}),
                                          (16, 4, {"type": "art_multiclass_screen"})])
def test_grouped_screen_light_group_equals_its_reference(p, k, options):
    """``art_tiled_screen``'s and ``art_multiclass_screen``'s light samples are
    :func:`mitsuba_art.reference.tiled_group_np`'s, float32 for float32, pixel by pixel of a
    8 x 4 film: blocks of pixels sharing one window sequence (each pixel its chunk), or
    each pixel its own window."""
    from mitsuba_art.reference import tiled_group_np
    w, h, seed = 8, 4, 17
    desc = {"type": "art_tiled_screen", "light_samples": k, "film_width": w, "film_height": h, **options}
    s = mi.load_dict(dict(desc, sample_count=p))
    got = light_samples(desc, p, k, pixels=w * h, seed=seed)
    for px in range(w * h):
        np.testing.assert_array_equal(got[px].astype(np.float32), tiled_group_np(s.cfg, seed, px),
                                      err_msg=f"pixel {px} (K_g = {s.cfg.group_levels})")


@pytest.mark.parametrize("N,options", [(1, {}), (2, {}), (4, {}), (8, {}), (16, {}), (32, {}), (64, {}),
                                       (4, {"index_scramble": "xor"}), (4, {"randomize": "digits"}),
                                       (8, {"index_scramble": "none"}), (16, {"randomize": "digits"}),
                                       (16, {"_ablate": "oa_permutation"}), (256, {}),
                                       (4, {"type": "art_tiled_screen", "light_samples": 4}),
                                       (16, {"type": "art_multiclass_screen", "light_samples": 4})])
def test_screen_space_samples_equal_their_reference(N, options):
    """The screen-space samplers' progressive dimensions -- the film, the dimensions paired
    with it as an orthogonal array at 4^m >= 16 spp, and those after -- are
    :func:`mitsuba_art.reference.screen_np`'s, float32 for float32, pixel by pixel of a
    16 x 8 film (the grouped modes: their film)."""
    from mitsuba_art.reference import screen_np
    w, h, seed = 16, 8, 9
    desc = {"type": "art_screen", "film_width": w, "film_height": h, **options}
    s = mi.load_dict(dict(desc, sample_count=N))
    dims = range(3) if s.cfg.mode == "progressive" else range(1)
    if s.cfg.net_orthogonal:
        assert s.cfg.paired_dimensions >= 1, "the test must reach the paired dimensions"
    got = _capture(desc, N, ["2d"] * 3, w * h, seed)
    for px in range(w * h):
        for d in dims:
            np.testing.assert_array_equal(got[d][px], screen_np(s.cfg, seed, px % w, px // w, d),
                                          err_msg=f"pixel {px}, dimension {d}")
