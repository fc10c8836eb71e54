"""Tests for art_core.analysis and art_core.plots (paper Fig. 10)."""

import math

import numpy as np
import pytest

from art_core import analysis as A


def grid(k, offset=0.5):
    """k x k regular grid of cell centres (x fastest)."""
    iy, ix = np.divmod(np.arange(k * k), k)
    return (np.stack([ix, iy], axis=1) + offset) / k


# ---------------------------------------------------------------------------- spectrum

def test_periodogram_matches_brute_force_dft():
    rng = np.random.default_rng(7)
    pts, fmax = rng.random((20, 2)), 4
    P = A.periodogram(pts, fmax)
    expected = np.empty((2 * fmax + 1, 2 * fmax + 1))
    for iy, fy in enumerate(range(-fmax, fmax + 1)):
        for ix, fx in enumerate(range(-fmax, fmax + 1)):
            s = sum(np.exp(-2j * np.pi * (fx * x + fy * y)) for x, y in pts)
            expected[iy, ix] = abs(s) ** 2 / len(pts)
    np.testing.assert_allclose(P, expected, rtol=0, atol=1e-9)
    assert P[fmax, fmax] == 20.0


def test_periodogram_index_convention_is_iy_ix():
    # Three points x = 0, 1/3, 2/3 on one row y = 1/4: the x factor vanishes unless
    # fx = 0 (mod 3) and the y factor has modulus 1, so P[iy, ix] depends on the column only.
    pts = np.stack([np.arange(3) / 3, np.full(3, 0.25)], axis=1)
    fmax = 4
    P = A.periodogram(pts, fmax)
    f = A.frequencies(fmax)
    # |sum_j e^{-2 pi i fx j/3}|^2 / 3 = 3 if fx % 3 == 0 else 0.
    expected_row = np.where(f % 3 == 0, 3.0, 0.0)
    np.testing.assert_allclose(P, np.broadcast_to(expected_row, P.shape), atol=1e-12)


def test_periodogram_of_grid_has_peaks_at_lattice_harmonics():
    k, fmax = 8, 20
    P = A.periodogram(grid(k), fmax)
    f = A.frequencies(fmax)
    FX, FY = np.meshgrid(f, f)
    peaks = (FX % k == 0) & (FY % k == 0)
    # A k x k grid of cell centres: |sum| = k^2 at harmonics (up to a sign), else 0.
    np.testing.assert_allclose(P[peaks], k * k, rtol=1e-9)
    np.testing.assert_allclose(P[~peaks], 0.0, atol=1e-9)


def test_periodogram_is_symmetric():
    P = A.periodogram(A.white_noise(100, rng=3), 10)
    np.testing.assert_allclose(P, P[::-1, ::-1], atol=1e-9)


def test_radial_average_of_white_noise_is_one():
    P = A.mean_periodogram(A.white_noise(1024, rng=11, n_sets=4), 32)
    radius, power = A.radial_average(P)
    np.testing.assert_array_equal(radius, np.arange(1, 33))
    assert abs(np.mean(power[4:]) - 1.0) < 0.05
    assert np.all(np.abs(power[8:] - 1.0) < 0.5)


def test_anisotropy_of_white_noise_matches_reference_level():
    one = A.periodogram(A.white_noise(1024, rng=5), 32)
    ten = A.mean_periodogram(A.white_noise(1024, rng=5, n_sets=10), 32)
    _, a1 = A.anisotropy(one)
    _, a10 = A.anisotropy(ten)
    assert abs(np.mean(a1[8:]) - A.white_noise_anisotropy_db(1)) < 1.0   # ~ 0 dB
    assert abs(np.mean(a10[8:]) - A.white_noise_anisotropy_db(10)) < 1.0  # ~ -10 dB
    assert A.white_noise_anisotropy_db(10) == -10.0


def test_anisotropy_formula_on_known_spectrum():
    fmax = 3
    f = A.frequencies(fmax)
    r = np.hypot(*np.meshgrid(f, f))
    rng = np.random.default_rng(0)
    P = rng.random(r.shape) + 0.5
    radius, a = A.anisotropy(P, fmax)
    ring = np.floor(r + 0.5)
    for k, ak in zip(radius, a):
        vals = P[ring == k]
        assert ak == pytest.approx(10 * np.log10(vals.var(ddof=1) / vals.mean() ** 2))
    _, mean = A.radial_average(P, fmax)
    np.testing.assert_allclose(mean, [P[ring == k].mean() for k in radius])


# ---------------------------------------------------------------------------- spacing

def test_normalized_min_distance_of_toroidal_grid():
    k = 16
    expected = (1 / k) / math.sqrt(2 / (math.sqrt(3) * k * k))  # = sqrt(sqrt(3)/2)
    assert expected == pytest.approx(math.sqrt(math.sqrt(3) / 2))
    assert A.normalized_min_distance(grid(k), toroidal=True) == pytest.approx(expected)


def test_normalized_min_distance_of_hexagonal_lattice_is_one():
    # m columns x r rows of a hexagonal lattice (spacing d, row height d sqrt(3)/2) occupy
    # m r cells of area sqrt(3)/2 d^2; choosing d so that this total is 1 gives exactly the
    # density of N = m r points in the unit square, hence normalized distance 1. With
    # m / r ~ sqrt(3)/2 the patch is (almost exactly) the unit square.
    m, r = 13, 15
    n = m * r
    d = math.sqrt(2 / (math.sqrt(3) * n))
    h = d * math.sqrt(3) / 2
    pts = np.array([((i + 0.5 * (j % 2)) * d, j * h) for j in range(r) for i in range(m)])
    assert abs(m * d - 1) < 1e-3 and abs(r * h - 1) < 1e-3
    assert A.normalized_min_distance(pts) == pytest.approx(1.0, rel=1e-12)


def test_toroidal_and_plain_distances_differ_near_edges():
    pts = np.array([[0.01, 0.5], [0.99, 0.5], [0.5, 0.1], [0.5, 0.9]])
    plain = A.normalized_min_distance(pts)
    torus = A.normalized_min_distance(pts, toroidal=True)
    hex_d = A.hexagonal_spacing(4)
    assert plain == pytest.approx(math.hypot(0.49, 0.4) / hex_d)  # corner-to-side pair
    assert torus == pytest.approx(0.02 / hex_d)


def test_mean_normalized_min_distance_accepts_arrays_and_lists():
    sets = A.jittered(64, rng=0, n_sets=5)
    values = [A.normalized_min_distance(s) for s in sets]
    assert A.mean_normalized_min_distance(sets) == pytest.approx(np.mean(values))
    assert A.mean_normalized_min_distance(list(sets)) == pytest.approx(np.mean(values))
    mixed = [A.white_noise(10, rng=1), A.white_noise(20, rng=2)]
    assert A.mean_normalized_min_distance(mixed) > 0


# ---------------------------------------------------------------------------- samplers

def test_reference_samplers_shapes_and_ranges():
    for make in (A.white_noise, A.jittered, A.sobol_owen):
        one, many = make(64, rng=1), make(64, rng=1, n_sets=3)
        assert one.shape == (64, 2) and many.shape == (3, 64, 2)
        assert many.min() >= 0 and many.max() < 1
        np.testing.assert_array_equal(make(64, rng=9), make(64, rng=np.random.default_rng(9)))
        assert not np.array_equal(many[0], many[1])
    j = A.jittered(16, rng=2)
    cells = np.floor(j * 4).astype(int)
    assert len({tuple(c) for c in cells}) == 16  # one point per stratum


def test_sobol_owen_non_power_of_two_is_silent(recwarn):
    pts = A.sobol_owen(100, rng=0)
    assert pts.shape == (100, 2)
    assert not [w for w in recwarn if "Sobol" in str(w.message)]


# ---------------------------------------------------------------------------- integrands

def _dense_grid(m=1000):
    return grid(m)  # m^2 midpoints of the unit square


def test_halfplane_area_special_cases():
    assert A.halfplane_area([1.0, 0.0], 0.3) == pytest.approx(0.3)     # x < 0.3
    assert A.halfplane_area([-1.0, 0.0], -0.3) == pytest.approx(0.7)   # x > 0.3
    assert A.halfplane_area([0.0, 1.0], 0.25) == pytest.approx(0.25)   # y < 0.25
    assert A.halfplane_area([1.0, 1.0], 1.0) == pytest.approx(0.5)     # below anti-diagonal
    assert A.halfplane_area([1.0, 1.0], 0.5) == pytest.approx(0.125)   # corner triangle
    assert A.halfplane_area([1.0, 0.0], -0.1) == 0.0                   # misses the square
    assert A.halfplane_area([1.0, 0.0], 1.5) == pytest.approx(1.0)     # contains it
    assert A.halfplane_area([1.0, 0.0], 0.0) == 0.0                    # touches an edge
    assert A.halfplane_area([1.0, 1.0], 0.0) == 0.0                    # touches a corner


def test_halfplane_area_matches_dense_grid_and_closed_form():
    fs = A.integrands("halfplane", 12, rng=4)
    est = fs.estimate(_dense_grid())[0]
    np.testing.assert_allclose(fs.exact, est, atol=2e-3)
    # Closed form: P(n.U < c) for U uniform = CDF of a sum of two uniforms (a, b >= 0).
    n, c = fs.params["normal"], fs.params["c"]
    a, b = np.abs(n[:, 0]), np.abs(n[:, 1])
    z = c + np.where(n[:, 0] < 0, a, 0) + np.where(n[:, 1] < 0, b, 0)
    r2 = lambda t: np.maximum(t, 0) ** 2  # noqa: E731
    cdf = (r2(z) - r2(z - a) - r2(z - b) + r2(z - a - b)) / (2 * a * b)
    np.testing.assert_allclose(fs.exact, cdf, atol=1e-12)


@pytest.mark.parametrize("kind, tol", [("disk", 2e-3), ("gaussian", 1e-6)])
def test_disk_and_gaussian_exact_integrals_match_dense_grid(kind, tol):
    fs = A.integrands(kind, 8, rng=2)
    est = fs.estimate(_dense_grid())[0]
    np.testing.assert_allclose(fs.exact, est, atol=tol)
    if kind == "disk":
        r, ctr = fs.params["radius"], fs.params["center"]
        assert np.all((ctr - r[:, None] >= 0) & (ctr + r[:, None] <= 1))


def test_integrands_are_reproducible_and_evaluate_batched():
    a, b = A.integrands("gaussian", 5, rng=3), A.integrands("gaussian", 5, rng=3)
    np.testing.assert_array_equal(a.exact, b.exact)
    assert a(np.zeros((2, 7, 2))).shape == (2, 7, 5)
    assert len(a) == 5


# ---------------------------------------------------------------------------- MSE

def test_integration_mse_matches_direct_computation():
    sets = A.white_noise(16, rng=8, n_sets=3)
    res = A.integration_mse(sets, "disk", n_functions=10, rng=1)
    fs = A.integrands("disk", 10, rng=1)
    direct = [[(fs(s).mean(axis=0)[i] - fs.exact[i]) ** 2 for i in range(10)] for s in sets]
    assert res.mse == pytest.approx(np.mean(direct))
    assert res.stderr == pytest.approx(np.std(np.mean(direct, axis=1), ddof=1) / math.sqrt(3))
    assert (res.n_sets, res.n_points, res.n_functions, res.kind) == (3, 16, 10, "disk")
    assert math.isnan(A.integration_mse(sets[0], "disk", 10).stderr)


def test_integration_mse_ordering_on_halfplanes():
    n, r = 64, 64
    white = A.integration_mse(A.white_noise(n, rng=1, n_sets=r))
    jit = A.integration_mse(A.jittered(n, rng=1, n_sets=r))
    sobol = A.integration_mse(A.sobol_owen(n, rng=1, n_sets=r))
    # White noise: MSE = Var(f)/N. Stratified sets: only strata cut by the edge contribute,
    # MSE ~ N^-1.5. At N = 64 the gap is about 9x (measured), so 4x is a safe margin.
    assert jit.mse * 4 < white.mse
    assert jit.mse + 3 * jit.stderr < white.mse - 3 * white.stderr
    assert sobol.mse * 4 < white.mse


@pytest.mark.parametrize("kind", A.INTEGRAND_KINDS)
def test_integration_mse_on_large_sets(kind):
    sets = A.jittered(1024, rng=0, n_sets=16)
    res = A.integration_mse(sets, kind, n_functions=256)
    assert 0 < res.mse < 1e-4 and res.rmse == pytest.approx(math.sqrt(res.mse))


# ---------------------------------------------------------------------------- arguments

@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: A.jittered(10, rng=0), "n must be a perfect square"),
        (lambda: A.jittered(0, rng=0), "'n' must be >= 1, got 0"),
        (lambda: A.white_noise(2.5, rng=0), "'n' must be an integer, got 2.5"),
        (lambda: A.integrands("square", 4, rng=0), "kind must be one of"),
        (lambda: A.integration_mse(A.white_noise(8, rng=0), kind="box"), "kind must be one of"),
        (lambda: A.integrands("disk", 0, rng=0), "count"),
        (lambda: A.normalized_min_distance([[0.2, 0.3], [1.0, 0.5]], toroidal=True),
         r"points must lie in \[0, 1\)"),
        (lambda: A.normalized_min_distance([[0.2, 0.3]]), "at least 2"),
        (lambda: A.normalized_min_distance(np.zeros((4, 3))), r"shape \(N, 2\)"),
        (lambda: A.periodogram(np.zeros((4, 2)), 0), "fmax"),
        (lambda: A.periodogram([[np.nan, 0.0]], 3), "finite"),
        (lambda: A.radial_average(np.zeros((5, 5)), 3), "does not match fmax"),
        (lambda: A.anisotropy(np.zeros((4, 4))), "square"),
        (lambda: A.integration_mse(np.full((2, 8, 2), 1.2)), r"point_sets must lie"),
        (lambda: A.white_noise(4, rng="seed"), "rng must be"),
    ],
)
def test_bad_arguments_raise_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# ---------------------------------------------------------------------------- plots

def test_plot_pointset_analysis_writes_png(tmp_path):
    from art_core import plots

    out = plots.plot_pointset_analysis(A.jittered(64, rng=0), tmp_path / "sub" / "a.png",
                                       title="jittered", fmax=12, tile_grid=4)
    assert out == tmp_path / "sub" / "a.png"
    data = out.read_bytes()
    assert len(data) > 1000 and data[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_pointset_comparison_writes_png(tmp_path):
    from art_core import plots

    rows = [(A.white_noise(64, rng=0), "before snapping"),
            (A.jittered(64, rng=0, n_sets=3), "after snapping")]
    out = plots.plot_pointset_comparison(rows, tmp_path / "c.png")
    assert out.stat().st_size > 1000
    with pytest.raises(ValueError, match="rows"):
        plots.plot_pointset_comparison([], tmp_path / "d.png")
    assert plots.default_fmax(96 * 96) == 192 and plots.default_fmax(4) == 8
