"""``screen_space='keys'`` (``art_keys``) and its yardstick ``sobol_keys``: the shipped key
textures are checksummed permutations that the optimizer rebuilds and that lower the
energy; the samplers deliver their NumPy references bit for bit; every sample is
uniform, a pixel's dimensions jointly so; the sets are ``art``'s nets; bad input is
refused at load."""
from pathlib import Path

import numpy as np
import pytest

from art_core import screen_keys
from art_core.screen_keys import KEY_COUNTS, KeyTexture, build_keys, energy, load_keys
from art_core.table import TableError

mi = pytest.importorskip("mitsuba")
from helpers import chi2_limit, nets  # noqa: E402

import mitsuba_art  # noqa: E402,F401
from mitsuba_art import reference  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def variant():
    mi.set_variant("llvm_ad_rgb")


def draws(plugin, w, h, spp, at, kinds=("2d",) * 4, **extra):
    """Per draw: (h, w, spp[, 2]) of a w x h film, seeded with ``at``."""
    s = mi.load_dict(dict(type=plugin, sample_count=spp, film_width=w, film_height=h, **extra))
    s.seed(at, w * h * spp)
    out = []
    for kind in kinds:
        v = s.next_2d() if kind == "2d" else s.next_1d()
        a = np.stack([v.x.numpy(), v.y.numpy()], -1) if kind == "2d" else v.numpy()
        out.append(a.reshape(h, w, spp, *a.shape[1:]))
    return s, out


# ---- the textures --------------------------------------------------------------------

@pytest.mark.parametrize("base", ["art", "sobol"])
def test_every_shipped_texture_is_a_checksummed_permutation(base):
    for n in KEY_COUNTS:
        kt = load_keys(base, n)
        spec = screen_keys.SHIPPED_KEYS[base]
        assert kt.problems() == [] and kt.count == n
        assert kt.texture.shape == (spec.get("textures", spec["pool"]), 128, 128)
        assert len(kt.shapes) == spec["pool"] and len(set(kt.shapes)) > spec["pool"] // 2   # drawn with replacement
        for texture in kt.texture:
            assert np.array_equal(np.sort(texture.ravel()), np.arange(1 << 14))
        assert kt.provenance["seed"] == screen_keys.SHIPPED_KEYS[base]["seed"]


def test_an_edited_texture_fails_its_checksum_and_a_non_permutation_is_refused(tmp_path):
    kt = load_keys("art", 4)
    t = kt.texture.copy()
    t[-1, 0, :2] = t[-1, 0, 1::-1]                                  # two texels swapped
    path = KeyTexture("art", 4, kt.shapes, kt.texture, kt.provenance).save(tmp_path / "k.npz")
    from art_core.table import read_npz, write_npz
    entries = read_npz(path)
    entries["texture"] = t
    write_npz(path, entries)
    with pytest.raises(TableError, match="checksum mismatch"):
        load_keys("art", 4, path)
    t[-1, 0, 0] = t[-1, 0, 1]                                       # a shift twice, one never
    bad = KeyTexture("art", 4, kt.shapes, t, kt.provenance)
    with pytest.raises(TableError, match=f"texture {len(kt.texture) - 1} is not a permutation"):
        load_keys("art", 4, bad.save(tmp_path / "bad.npz"))
    short = KeyTexture("art", 4, kt.shapes[:-1], kt.texture, kt.provenance)   # a texture short of a shape
    with pytest.raises(TableError, match="a whole number of shapes a texture"):
        load_keys("art", 4, short.save(tmp_path / "short.npz"))
    four = KeyTexture("art", 4, kt.shapes, kt.texture, kt.provenance).save(tmp_path / "four.npz")
    with pytest.raises(TableError, match="holds"):                  # another count's file
        load_keys("art", 16, four)


def test_a_file_of_an_older_format_is_refused_with_the_rebuild_command(tmp_path):
    import json

    from art_core.table import read_npz, write_npz
    path = load_keys("art", 4)
    path = KeyTexture("art", 4, path.shapes, path.texture, path.provenance).save(tmp_path / "old.npz")
    entries = read_npz(path)
    meta = json.loads(str(entries["meta"].ravel()[0]))
    entries["meta"] = np.array(json.dumps(dict(meta, format="art-keys-2")))
    write_npz(path, entries)
    with pytest.raises(TableError, match="holds format 'art-keys-2'.*build_tables.py --keys"):
        load_keys("art", 4, path)


def test_unknown_bases_and_counts_are_refused_with_the_accepted_values():
    with pytest.raises(ValueError, match="accepted values: 1, 2, 4, 8, 16, 32, 64"):
        load_keys("art", 128)
    with pytest.raises(ValueError, match="accepted values: art, sobol"):
        load_keys("owen", 4)
    with pytest.raises(ValueError, match="'rounds' must be >= 1"):
        build_keys("art", 4, rounds=0)
    with pytest.raises(ValueError, match="'pool' must be >= 1"):
        build_keys("art", 4, pool=0)
    with pytest.raises(ValueError, match=r"'textures' \(3\) must divide 'pool' \(4\)"):
        build_keys("art", 4, pool=4, textures=3)


def test_the_optimizer_is_deterministic_keeps_a_permutation_and_lowers_the_energy():
    small = dict(pool=4, textures=2, trials=1, integrands=4, rounds=30)
    a, b = build_keys("art", 4, **small), build_keys("art", 4, **small)
    assert a.checksum() == b.checksum() and a.problems() == [] and a.shapes == b.shapes
    assert len(a.shapes) == 4 and a.texture.shape == (2, 128, 128)
    assert build_keys("art", 4, seed=1, **small).checksum() != a.checksum()
    # on integrands it has not seen, a shipped texture's energy is below a random permutation's
    # for each shape it serves (shape j takes texture j mod T)
    kt = load_keys("art", 4)
    rand = np.random.default_rng(0).permutation(1 << 14).reshape(128, 128)
    T = len(kt.texture)
    for shape, texture in ((kt.shapes[0], kt.texture[0]), (kt.shapes[1], kt.texture[1]),
                           (kt.shapes[T + 1], kt.texture[1])):
        f = screen_keys.conditional_errors("art", 4, shape, 1, 8, np.random.default_rng(123))
        assert energy(texture, f) < energy(rand, f) - 0.2 * abs(energy(rand, f))


@pytest.mark.parametrize("base,plugin,ref", [("art", "art_keys", "keys_np"), ("sobol", "sobol_keys", "sobol_keys_np")])
@pytest.mark.parametrize("n", [1, 16])
def test_the_optimizer_models_the_samplers_sets(base, plugin, ref, n):
    """The sets the optimizer scores (``key_sets_np``) are the sampler's: a pixel's points in a
    light dimension, for its texel's shift, agree with the sampler's in their leading
    ``KEY_DIGITS`` digits per axis (below them each draws the pixel's own)."""
    from art_core.screen_keys import KEY_DIGITS
    kt = load_keys(base, n)
    s = mi.load_dict({"type": plugin, "sample_count": n, "film_width": 8, "film_height": 4})
    seen = set()
    for x, y, dim in ((0, 0, 1), (5, 3, 2), (7, 1, 1), (2, 2, 3), (1, 3, 4), (6, 0, 5)):
        shape, sym, (kx, ky) = reference._keys_shift(s.cfg, 4, x, y, dim, base)
        tx, ty = int(kx) >> (32 - KEY_DIGITS), int(ky) >> (32 - KEY_DIGITS)
        v = (ty | tx << KEY_DIGITS) if sym & 4 else (tx | ty << KEY_DIGITS)        # the texel, unswapped
        assert shape in kt.shapes
        seen.add(sym & 4)
        mx, my = screen_keys.key_sets_np(base, n, [v], shape, np.random.default_rng(0), sym)
        model = sorted(zip((mx[0] * 128).astype(int), (my[0] * 128).astype(int)))
        got = getattr(reference, ref)(s.cfg, 4, x, y, dim)
        assert model == sorted(zip((got[:, 0] * 128).astype(int), (got[:, 1] * 128).astype(int))), (x, y, dim)
    assert seen == {0, 4}                                           # swapped and unswapped symmetries both checked


@pytest.mark.parametrize("base", ["art", "sobol"])
def test_a_texture_serves_every_symmetry_of_its_shape(base):
    """``c(A xor s) = c(A) xor swap_c(s)``: the set of symmetry ``c`` at texel ``v`` is the
    symmetric image of the set at ``v`` in its leading digits, so the texture's arrangement
    carries over to every symmetry of the training integrands."""
    from art_core.sequence import apply_symmetry_digits_np
    kt = load_keys(base, 16)
    v = np.arange(0, 1 << 14, 997)
    top = lambda a: (a * 2**32).astype(np.uint64).astype(np.uint32) >> 25  # noqa: E731
    x0, y0 = screen_keys.key_sets_np(base, 16, v, kt.shapes[0], np.random.default_rng(1))
    for c in range(8):
        x, y = screen_keys.key_sets_np(base, 16, v, kt.shapes[0], np.random.default_rng(2), c)
        X, Y = apply_symmetry_digits_np(top(x0) << 25, top(y0) << 25, c)
        np.testing.assert_array_equal(top(x), X >> 25)
        np.testing.assert_array_equal(top(y), Y >> 25)


def test_each_dimension_draws_every_pool_entry_and_symmetry_uniformly():
    """Over render seeds, a dimension's (pool entry, symmetry) is uniform: the pixel's
    expected error is the pool's average over the shapes and their symmetries."""
    from art_core.samples import seed_hash
    from mitsuba_art.screen_keys import pool_draw
    with np.errstate(over="ignore"):
        base = seed_hash(np.arange(4096, dtype=np.uint32))
    _, _, j, c = (a.numpy() for a in pool_draw(mi.UInt32(base), mi.UInt32(3), 8))
    counts = np.bincount((j * 8 + c).astype(np.int64), minlength=64)
    e = len(base) / 64
    assert ((counts - e) ** 2 / e).sum() < chi2_limit(63)


# ---- the samplers against their references ---------------------------------------------

@pytest.mark.parametrize("n", [1, 4, 16, 64])
def test_art_keys_delivers_its_reference_bit_for_bit(n):
    """Dimensions 0 .. 3: the film, then (from 16 on) the orthogonal-array pairing with it."""
    w, h = 12, 5
    s, got = draws("art_keys", w, h, n, 3, seed=7)
    for dim in range(4):
        for x, y in ((0, 0), (11, 4), (5, 2)):
            np.testing.assert_array_equal(reference.keys_np(s.cfg, 3, x, y, dim), got[dim][y, x], err_msg=str(dim))


@pytest.mark.parametrize("n,k", [(16, 4), (64, 16), (4, 4)])
def test_art_keys_reference_with_a_light_group(n, k):
    """With k light samples the film pairs with every dimension of the group (16 and 64 spp)."""
    w, h = 6, 5
    s, got = draws("art_keys", w, h, n, 2, kinds=("2d",) * (k + 2), light_samples=k)
    for dim in range(k + 2):
        np.testing.assert_array_equal(reference.keys_np(s.cfg, 2, 4, 3, dim), got[dim][3, 4], err_msg=str(dim))


@pytest.mark.parametrize("plugin", ["art_keys", "sobol_keys", "art"])
def test_a_clone_draws_what_the_sampler_draws(plugin):
    """``clone()`` keeps the seed's hash: the texture offsets and the per-pixel keys."""
    s = mi.load_dict({"type": plugin, "sample_count": 16, "film_width": 5, "film_height": 3})
    s.seed(11, 5 * 3 * 16)
    s.next_2d()
    c = s.clone()
    a, b = s.next_2d(), c.next_2d()
    np.testing.assert_array_equal(a.x.numpy(), b.x.numpy())
    np.testing.assert_array_equal(a.y.numpy(), b.y.numpy())


def test_a_cached_texture_is_checked_for_its_base_and_count():
    from art_core.screen_keys import keys_path
    load_keys("art", 4)
    with pytest.raises(TableError, match="holds"):
        load_keys("sobol", 16, keys_path("art", 4))


@pytest.mark.parametrize("n", [1, 8, 64])
def test_sobol_keys_delivers_its_reference_bit_for_bit(n):
    w, h = 9, 7
    s, got = draws("sobol_keys", w, h, n, 2, seed=1)
    for dim in range(4):
        for x, y in ((0, 0), (8, 6), (3, 4)):
            np.testing.assert_array_equal(reference.sobol_keys_np(s.cfg, 2, x, y, dim), got[dim][y, x])


@pytest.mark.parametrize("plugin,n", [("art_keys", 16), ("art_keys", 32), ("sobol_keys", 16)])
def test_each_pixel_set_is_a_net(plugin, n):
    """A pixel's set of a dimension is a (0, m, 2)-net: the shift keeps every elementary interval."""
    _, got = draws(plugin, 8, 4, n, 0)
    m = n.bit_length() - 1
    for v in got:
        assert nets(v.reshape(-1, n, 2).astype(np.float64), m)


def test_neighbouring_pixels_take_different_shifts():
    """One dimension: every pixel of a 16 x 16 block a shift of its own (the texture is a
    permutation), so each leading-digit cell once."""
    _, (film, light, *_) = draws("art_keys", 16, 16, 1, 5)
    top = (light[..., 0, :] * 128).astype(int)                     # (16, 16, 2): the texel digits
    codes = top[..., 0] * 128 + top[..., 1]
    assert len(np.unique(codes)) == 256                             # 256 pixels, 256 shifts


# ---- uniformity ------------------------------------------------------------------------

def _chi2(pts, b):
    cells = np.minimum((pts * 2 ** b).astype(int), 2 ** b - 1)
    flat = np.zeros(len(pts), dtype=int)
    for a in range(pts.shape[1]):
        flat = flat * 2 ** b + cells[:, a]
    k = 2 ** (b * pts.shape[1])
    counts = np.bincount(flat, minlength=k)
    e = len(pts) / k
    return ((counts - e) ** 2 / e).sum(), k - 1


@pytest.mark.parametrize("plugin,n", [("art_keys", 1), ("art_keys", 16), ("sobol_keys", 4)])
def test_each_sample_is_uniform_and_a_pixels_dimensions_jointly(plugin, n):
    """Over seeds, one sample of one pixel: 8 x 8 cells of each dimension, and the 4D cells
    (2 per axis) of dimensions 0 and 1 together, pass a chi-square."""
    w = h = 4
    seeds = 2048
    picks = [(0, 0, 0), (3, 3, n - 1), (1, 2, n // 2)]
    got = []
    for seed in range(seeds):
        _, d = draws(plugin, w, h, n, seed, kinds=("2d", "2d", "2d"))
        got.append([[v[y, x, j] for v in d] for (x, y, j) in picks])
    v = np.asarray(got)                                             # (seeds, picks, dims, 2)
    for i in range(len(picks)):
        for d in range(3):
            c, dof = _chi2(v[:, i, d], 3)
            assert c < chi2_limit(dof), (i, d, c)
        c, dof = _chi2(v[:, i, :2].reshape(seeds, 4), 1)
        assert c < chi2_limit(dof), (i, "joint", c)


def test_a_texture_that_is_no_permutation_is_biased_and_the_test_sees_it(monkeypatch):
    """The permutation is what makes a sample uniform: one shift for every texel leaves the
    shape's point in its cell."""
    import mitsuba_art.screen_keys as plugin_keys
    kt = load_keys("art", 1)
    monkeypatch.setattr(plugin_keys, "load_keys", lambda base, n: KeyTexture(base, n, kt.shapes, kt.texture * 0,
                                                                            kt.provenance))
    v = np.asarray([draws("art_keys", 4, 4, 1, seed, kinds=("2d", "2d"))[1][1][1, 2, 0] for seed in range(256)])
    c, dof = _chi2(v, 3)
    assert c > chi2_limit(dof)


# ---- guards ----------------------------------------------------------------------------

@pytest.mark.parametrize("desc,match", [
    ({"type": "art_keys", "sample_count": 3}, "sample_count' in 1, 2, 4, 8, 16, 32, 64"),
    ({"type": "art_keys", "sample_count": 128}, "sample_count' in 1, 2, 4, 8, 16, 32, 64"),
    ({"type": "art_keys", "sample_count": 4, "randomize": "none"}, "randomize 'owen' or 'digits'"),
    ({"type": "art", "mode": "tiled", "screen_space": "keys", "sample_count": 4, "light_samples": 4},
     "needs mode 'progressive'"),
    ({"type": "art_keys", "sample_count": 4, "screen_space": "morton"}, "'_keys' plugins have screen_space 'keys'"),
    ({"type": "sobol_keys", "sample_count": 128}, "must be one of 1, 2, 4, 8, 16, 32, 64"),
    ({"type": "sobol_keys", "sample_count": 0}, r"'sample_count' must be in \[1, "),
])
def test_bad_configurations_are_refused_at_load(desc, match):
    with pytest.raises(RuntimeError, match=match):
        mi.load_dict(desc)


@pytest.mark.parametrize("plugin", ["art_keys", "sobol_keys"])
def test_the_extreme_counts_load(plugin):
    for n in (1, 64):
        assert mi.load_dict({"type": plugin, "sample_count": n}).sample_count() == n


@pytest.mark.parametrize("plugin", ["art_keys", "sobol_keys"])
def test_an_unknown_film_size_is_a_clear_error(plugin):
    s = mi.load_dict({"type": plugin, "sample_count": 4})
    with pytest.raises(RuntimeError, match="film size is unknown"):
        s.seed(0, 64 * 4)
        s.next_2d()


def test_renders_are_deterministic_and_unbiased_against_an_independent_reference():
    """A whole render: the same seed, the same image; the mean over seeds agrees with
    ``independent``'s to within its noise."""
    file = Path(__file__).resolve().parents[1] / "scenes" / "small_light.xml"
    scene = lambda name, spp: mitsuba_art.load_file(file, sampler=name, spp=spp, light_samples=1, res=16)  # noqa: E731
    s = scene("art_keys", 4)
    a, b = np.asarray(mi.render(s, seed=3)), np.asarray(mi.render(s, seed=3))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, np.asarray(mi.render(s, seed=4)))
    keys = [np.asarray(mi.render(s, seed=i)).mean() for i in range(16)]
    ind = [np.asarray(mi.render(scene("independent", 64), seed=100 + i)).mean() for i in range(8)]
    assert abs(np.mean(keys) - np.mean(ind)) < 5 * np.sqrt(np.var(keys) / 16 + np.var(ind) / 8)
