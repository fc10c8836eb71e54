"""Adaptive ART (paper §5.2, Figs. 6-8): density-driven sets, nesting, the Dr.Jit path,
localized subdivision, importance sampling, image densities and bad input."""
import numpy as np
import pytest

from art_core.adaptive import (
    Density,
    adaptive_sample,
    adaptive_sample_np,
    benchmark_adaptive,
    importance_sample,
    max_depth,
    read_density_image,
    synthetic_image,
)
from art_core.sequence import sample_np


def ramp(x, y):
    """Quadratic ramp (Fig. 6); works on NumPy and Dr.Jit arrays."""
    return 0.1 + x * x


def ramp_mass(a, b):
    """Integral of the ramp over x in [a, b] (times the unit height)."""
    return 0.1 * (b - a) + (b ** 3 - a ** 3) / 3


def keyset(s):
    return set(s.keys.tolist())


def write_png(path, arr):
    import OpenImageIO as oiio
    arr = np.ascontiguousarray(arr)
    spec = oiio.ImageSpec(arr.shape[1], arr.shape[0], arr.shape[2] if arr.ndim == 3 else 1, "uint8")
    out = oiio.ImageOutput.create(str(path))
    assert out is not None, oiio.geterror()
    assert out.open(str(path), spec), out.geterror()
    assert out.write_image(arr), out.geterror()
    out.close()


# -- density fidelity -----------------------------------------------------------------

@pytest.mark.parametrize("n", [2000, 20000])
def test_counts_per_region_follow_the_density(small_table, n):
    s = adaptive_sample_np(ramp, n, table=small_table)
    Z = ramp_mass(0, 1)
    assert abs(len(s) - n) < 4 * np.sqrt(n)
    e = np.linspace(0, 1, 9)
    cnt = np.histogram(s.points[:, 0], e)[0]
    exp = n * ramp_mass(e[:-1], e[1:]) / Z
    assert np.all(np.abs(cnt - exp) < 4 * np.sqrt(exp) + 2), (cnt, exp)
    # 2D regions: 4x4 blocks
    e4 = e[::2]
    H = np.histogram2d(s.points[:, 0], s.points[:, 1], [e4, e4])[0]
    exp2 = np.outer(n * ramp_mass(e4[:-1], e4[1:]) / Z, np.diff(e4))
    assert np.all(np.abs(H - exp2) < 4 * np.sqrt(exp2) + 2)
    assert np.all((s.points >= 0) & (s.points < 1))


def test_a_density_that_grows_with_y_gets_its_share_in_y(small_table):
    """The pruning pyramid of a callable is oriented as the rectangle (rows top to bottom):
    a density of y alone puts its counts in its y bands, the dense top included."""
    n = 4000
    s = adaptive_sample_np(lambda x, y: 0.01 + y ** 4, n, table=small_table)
    assert abs(len(s) - n) < 4 * np.sqrt(n)
    e = np.linspace(0, 1, 6)
    mass = lambda a, b: 0.01 * (b - a) + (b ** 5 - a ** 5) / 5  # noqa: E731
    exp = n * mass(e[:-1], e[1:]) / mass(0.0, 1.0)
    cnt = np.histogram(s.points[:, 1], e)[0]
    assert np.all(np.abs(cnt - exp) < 4 * np.sqrt(exp) + 2), (cnt, exp)


def test_four_orders_of_magnitude(small_table):
    """Fig. 7: a density spanning 10^4 -- even the sparsest decile gets its share."""
    n = 40000
    s = adaptive_sample_np(lambda x, y: 10.0 ** (4 * x), n, table=small_table)
    e = np.linspace(0, 1, 11)
    exp = n * np.diff(10.0 ** (4 * e)) / (10.0 ** 4 - 1)
    cnt = np.histogram(s.points[:, 0], e)[0]
    assert cnt[0] > 0
    assert np.all(np.abs(cnt - exp) < 4 * np.sqrt(exp) + 2), (cnt, exp)


def test_image_density_counts(table2):
    img = np.ones((4, 8))
    img[:, 4:] = 3.0  # right half three times as dense; row 0 is the top
    img[0, :] = 0.0   # top quarter empty
    s = adaptive_sample_np(img, 8000, table=table2)
    x, y = s.points.T
    assert tuple(s.grid.rect) == (0.0, 0.0, 1.0, 0.5)
    assert not np.any(y >= 0.375)
    left, right = np.sum(x < 0.5), np.sum(x >= 0.5)
    assert abs(left - 2000) < 4 * np.sqrt(2000) and abs(right - 6000) < 4 * np.sqrt(6000)


# -- progressive structure ------------------------------------------------------------

def test_larger_target_contains_smaller(small_table):
    d = Density(ramp)
    sets = [adaptive_sample_np(d, n, table=small_table) for n in (100, 350, 1000, 5000)]
    for a, b in zip(sets, sets[1:]):
        assert keyset(a) <= keyset(b)
    # birth: the set for n is exactly the samples of a larger set born below n
    big = sets[-1]
    for small in sets[:-1]:
        assert keyset(small) == set(big.keys[big.birth < small.n].tolist())


@pytest.mark.parametrize("m", [1, 5, 16, 37])
def test_uniform_density_is_the_progressive_sequence(small_table, m):
    """Density 1 on two unit tiles, n = 2m: each tile gives its first m ART samples."""
    s = adaptive_sample_np(lambda x, y: 1.0 + 0 * x, 2 * m, table=small_table, rect=(0, 0, 2, 1), tile_size=1)
    assert s.grid.count == 2 and len(s) == 2 * m
    for tile in range(2):
        sel = s.tile == tile
        order = np.argsort(s.index[sel])
        assert s.index[sel][order].tolist() == list(range(m))
        ref = sample_np(small_table, s.grid.ids[tile], np.arange(m))
        got = s.points[sel][order] - [tile, 0]
        np.testing.assert_allclose(got, ref, atol=1e-7)


def test_level_of_uniform_sets_is_a_full_octave(table2):
    s = adaptive_sample_np(lambda x, y: 1.0 + 0 * x, 256, table=table2)
    cells = np.floor(s.points * 16).astype(int)
    assert len({tuple(c) for c in cells}) == 256  # one point per level-4 sub-tile


# -- Dr.Jit path ----------------------------------------------------------------------

CONFIGS = [dict(), dict(tile_size=0.25), dict(shift=(0.3, 0.7), origin=(1234, 99)),
           dict(periodic=True, tile_size=0.3), dict(region=(0.2, 0.1, 0.6, 0.45)),
           dict(rect=(-1.0, 2.0, 2.0, 3.5), dither=0.0)]


def spiky(x, y):
    return 1e-4 + (x > 0.5) * 1.0 + 1e3 * (((x - 0.3) ** 2 + (y - 0.6) ** 2) < 0.001)


@pytest.mark.parametrize("cfg", range(len(CONFIGS)))
@pytest.mark.parametrize("kind", ["ramp", "image", "spiky"])
def test_drjit_equals_numpy_reference(llvm, small_table, cfg, kind):
    c = dict(CONFIGS[cfg])
    dens = {"ramp": ramp, "image": synthetic_image(48), "spiky": spiky}[kind]
    for n in (300, 5000):
        a = adaptive_sample_np(dens, n, table=small_table, **c)
        b = adaptive_sample(dens, n, table=small_table, **c)
        assert len(a) > 0
        assert keyset(a) == keyset(b)
        # same order, same float32 points, same density values
        np.testing.assert_array_equal(a.keys, b.keys)
        np.testing.assert_array_equal(a.points.astype(np.float32), b.points.astype(np.float32))
        np.testing.assert_allclose(a.value, b.value, rtol=1e-6)


def test_drjit_device_arrays(llvm, table2):
    import drjit as dr
    b = adaptive_sample(ramp, 500, table=table2, numpy=False)
    assert isinstance(b.index, llvm.UInt32) and dr.width(b.points[0]) == len(b)
    assert b.stats["peak_bytes_estimate"] > 0
    np.testing.assert_array_equal(b.numpy().keys, adaptive_sample_np(ramp, 500, table=table2).keys)


# -- localized subdivision (Fig. 8) ---------------------------------------------------

@pytest.mark.parametrize("method", ["numpy", "drjit"])
def test_localized_subdivision_matches_global(small_table, method, request):
    fn = adaptive_sample_np if method == "numpy" else adaptive_sample
    if method == "drjit":
        request.getfixturevalue("llvm")
    d = Density(ramp)
    region = (0.55, 0.3, 0.8, 0.62)
    glob = fn(d, 16000, table=small_table)
    loc = fn(d, 16000, table=small_table, region=region)
    x, y = glob.points.T
    inside = (x >= region[0]) & (x < region[2]) & (y >= region[1]) & (y < region[3])
    assert keyset(loc) == set(glob.keys[inside].tolist()) and len(loc) > 100
    assert loc.stats["visited"] < glob.stats["visited"] / 4  # the rest is not generated
    # refining a region keeps every coarse sample there (nested, nothing moves)
    coarse = fn(d, 1000, table=small_table, region=region)
    assert keyset(coarse) <= keyset(loc)


# -- importance sampling --------------------------------------------------------------

def test_importance_estimate_is_unbiased(small_table):
    d = Density(lambda x, y: 0.2 + x * x)

    def g(x, y):
        return np.exp(x) * y + (x > 0.7)

    exact = (np.e - 1) / 2 + 0.3
    est = np.array([importance_sample(d, 64, table=small_table, seed=s).estimate(g) for s in range(300)])
    se = est.std(ddof=1) / np.sqrt(len(est))
    assert abs(est.mean() - exact) < 4 * se + 1e-3, (est.mean(), exact, se)
    # the weights also estimate the area (g = 1) without bias
    area = np.array([importance_sample(d, 64, table=small_table, seed=s).weights.sum() for s in range(300)])
    assert abs(area.mean() - 1) < 4 * area.std(ddof=1) / np.sqrt(300) + 1e-3


def test_importance_pdf_and_drjit(llvm, table2):
    d = Density(lambda x, y: 0.2 + x * x)
    s = importance_sample(d, 500, table=table2, seed=7)
    np.testing.assert_allclose(s.pdf, d.pdf(s.points[:, 0], s.points[:, 1]))
    np.testing.assert_allclose(s.weights, 1 / (500 * s.pdf))
    t = importance_sample(d, 500, table=table2, seed=7, method="drjit")
    assert len(t) == len(s)
    np.testing.assert_allclose(np.sort(t.points, 0), np.sort(s.points, 0), atol=1e-6)


# -- image files -----------------------------------------------------------------------

def test_image_reader_reads_a_png(tmp_path, table2):
    h, w = 16, 24
    rgb = np.zeros((h, w, 3), np.uint8)
    rgb[..., 0] = np.linspace(0, 255, w).astype(np.uint8)[None, :]
    rgb[..., 1] = 128
    rgb[h // 2:, :, 2] = 255
    path = tmp_path / "density.png"
    write_png(path, rgb)
    lum = read_density_image(path)
    f = rgb / 255.0
    expect = 0.2126 * f[..., 0] + 0.7152 * f[..., 1] + 0.0722 * f[..., 2]
    assert lum.shape == (h, w)
    np.testing.assert_allclose(lum, expect, atol=1e-6)
    np.testing.assert_allclose(read_density_image(path, invert=True, gamma=2), (1 - expect) ** 2, atol=1e-6)
    d = Density(str(path), invert=True)
    assert d.rect == (0.0, 0.0, 1.0, h / w)
    s = adaptive_sample_np(d, 500, table=table2)
    assert len(s) > 400 and np.all(s.points[:, 1] < h / w)
    gray = tmp_path / "gray.png"
    write_png(gray, np.full((8, 8, 1), 200, np.uint8))
    np.testing.assert_allclose(read_density_image(gray), 200 / 255, atol=1e-6)


def test_image_reader_rejects_bad_files(tmp_path):
    bad = tmp_path / "broken.png"
    bad.write_bytes(b"this is not an image")
    with pytest.raises(ValueError, match="cannot read density image"):
        read_density_image(bad)
    with pytest.raises(ValueError, match="does not exist"):
        read_density_image(tmp_path / "missing.png")
    with pytest.raises(ValueError, match="cannot read density image"):
        Density(str(bad))
    black = tmp_path / "white.png"
    write_png(black, np.full((4, 4, 3), 255, np.uint8))
    with pytest.raises(ValueError, match="zero everywhere"):
        Density(str(black), invert=True)


# -- bad input ---------------------------------------------------------------------------

BAD_DENSITIES = [
    (np.array([[1.0, -0.5]]), "negative"),
    (np.array([[1.0, np.nan]]), "NaN"),
    (np.array([[1.0, np.inf]]), "NaN or infinite"),
    (np.zeros((3, 3)), "zero everywhere"),
    (np.zeros((0, 4)), "empty|non-empty"),
    (np.ones(5), r"\(H, W\)"),
    (lambda x, y: x - 0.5, "negative"),
    (lambda x, y: np.sqrt(x - 0.5), "NaN"),
    (lambda x, y: 0 * x, "zero everywhere"),
    (lambda x, y: np.ones(3), "shape"),
    (lambda x, y: undefined_name, "failed"),  # noqa: F821
    ("not an image path.png", "does not exist"),
    (object(), "callable, an array or an image path"),
]


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
@pytest.mark.parametrize("density,msg", BAD_DENSITIES)
def test_bad_densities_raise(table2, density, msg):
    with pytest.raises(ValueError, match=msg):
        adaptive_sample_np(density, 100, table=table2)


@pytest.mark.parametrize("n,msg", [(0, "positive"), (-5, "positive"), (float("nan"), "finite"),
                                   (float("inf"), "finite"), (1e12, "max_points"), ("100", "finite"),
                                   (True, "finite")])
def test_bad_counts_raise(table2, n, msg):
    with pytest.raises(ValueError, match=msg):
        adaptive_sample_np(ramp, n, table=table2)


@pytest.mark.parametrize("kw,msg", [
    (dict(rect=(0, 0, 0, 1)), "x0 < x1"), (dict(rect=(0, 0, np.nan, 1)), "finite"),
    (dict(tile_size=0), "tile_size"), (dict(tile_size=1e-5), "top-level tiles"),
    (dict(shift=(1.0, 0)), "shift"), (dict(origin=(-1, 0)), "origin"), (dict(dither=1.0), "dither"),
    (dict(region=(2, 2, 3, 3)), "does not intersect"), (dict(region=(0.5, 0.5, 0.4, 0.6)), "region"),
    (dict(max_points=0), "max_points"),
])
def test_bad_arguments_raise(table2, kw, msg):
    with pytest.raises(ValueError, match=msg):
        adaptive_sample_np(ramp, 100, table=table2, **kw)


def test_index_cap_names_a_tile_size(table2):
    """A sharp peak needs more than 2^32 sequence numbers per tile: refuse, suggest a tile size."""
    assert max_depth(2) == 16 and max_depth(4) == 8
    peak = np.full((256, 256), 1e-9)
    peak[10, 10] = 1.0
    with pytest.raises(ValueError, match=r"use tile_size <= ([0-9.e-]+)") as e:
        adaptive_sample_np(peak, 1e5, table=table2, max_points=10**6)
    ts = float(e.value.args[0].rsplit("<= ", 1)[1])
    s = adaptive_sample_np(peak, 1e5, table=table2, max_points=10**6, tile_size=ts * 0.99)
    assert abs(len(s) - 1e5) < 2000


def test_output_cap_stops_the_descent(table2):
    with pytest.raises(ValueError, match="max_points"):
        adaptive_sample_np(ramp, 5000, table=table2, max_points=4000)


def test_callable_nan_at_samples_is_caught(llvm, table2):
    """Fine-scale NaNs between grid nodes are caught at the samples, in both paths."""
    import drjit as dr
    d = Density(lambda x, y: 1.0 + 0 * x, resolution=16)  # prepared on a valid grid ...
    d.fn = lambda x, y: np.where(np.abs(x * 1000 - np.round(x * 1000)) < 0.05, np.nan, 1.0)
    d.drjit_fn = lambda x, y: dr.select(x > 0.5, -1.0 + 0 * x, 1.0 + 0 * x)  # ... then broken
    with pytest.raises(ValueError, match="negative or NaN"):
        adaptive_sample_np(d, 2000, table=table2)
    with pytest.raises(ValueError, match="negative or NaN"):
        adaptive_sample(d, 2000, table=table2)


def test_benchmark_measures_what_it_names(llvm, table2):
    """The benchmark's figure: both densities sampled to about the requested count (an
    adaptive set's size is its density's mass, within a few percent), through several
    levels, with finite positive rates; the memory estimate where asked for."""
    n = 1 << 12
    fig = benchmark_adaptive(table2, n=n, repeats=1, image_size=64, peak_n=1 << 12)
    assert fig["adaptive_n"] == n and fig["adaptive_table"] == table2.name
    for key in ("adaptive", "adaptive_image"):
        assert 0.8 * n <= fig[f"{key}_count"] <= 1.2 * n, (key, fig[f"{key}_count"])
        assert fig[f"{key}_levels"] >= 1 and 0 < fig[f"{key}_Msps"] < 1e5
    assert fig["adaptive_peak_MB_1e7"] > 0 and fig["adaptive_bytes_per_sample"] > 8


def test_drjit_outputs_grow_and_cap(llvm, table2):
    d = Density(ramp)
    d.mass_upper = lambda box: 0.0  # force the smallest preallocation: the outputs must grow
    np.testing.assert_array_equal(adaptive_sample(d, 20000, table=table2).keys,
                                  adaptive_sample_np(d, 20000, table=table2).keys)
    with pytest.raises(ValueError, match="max_points"):
        adaptive_sample(ramp, 5000, table=table2, max_points=4000)


@pytest.mark.parametrize("kind", ["image", "ramp"])
def test_pruned_descent_equals_brute_force(small_table, kind):
    """The set is exactly {(tile, i) : i + delta < K f(x_i), x_i in rect}: pruning loses nothing."""
    dens = Density(synthetic_image(40) if kind == "image" else ramp)
    s = adaptive_sample_np(dens, 1500, table=small_table, tile_size=0.5, shift=(0.25, 0.6), dither=0.3)
    g = s.grid
    M = int(np.ceil(s.K * dens.peak))
    i = np.arange(M)
    want = set()
    for t in range(g.count):
        p = sample_np(small_table, g.ids[t], i)
        x = g.ox + (t % g.tx + p[:, 0]) * g.tile_size
        y = g.oy + (t // g.tx + p[:, 1]) * g.tile_size
        keep = (i + 0.3 < s.K * dens(x, y)) & (x >= 0) & (x < 1) & (y >= 0) & (y < 1)
        want |= {(t << 32) | int(k) for k in i[keep]}
    assert keyset(s) == want


@pytest.mark.parametrize("scale", [1e-60, 1e60])
def test_density_scale_does_not_matter(table2, scale):
    """Densities are relative: any float64 scale gives the same set (no float32 under/overflow)."""
    ref = adaptive_sample_np(ramp, 3000, table=table2)
    got = adaptive_sample_np(lambda x, y: scale * (0.1 + x * x), 3000, table=table2)
    assert abs(len(got) - len(ref)) <= 2 and len(keyset(got) ^ keyset(ref)) <= 4
    img = synthetic_image(32)
    np.testing.assert_array_equal(adaptive_sample_np(img * scale, 3000, table=table2).keys,
                                  adaptive_sample_np(img, 3000, table=table2).keys)
