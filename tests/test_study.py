"""The soft-shadow study end to end on a tiny configuration; the reference cache; EXR I/O."""
import csv

import numpy as np
import pytest

import art_core

mi = pytest.importorskip("mitsuba")
from softshadow import study  # noqa: E402
from softshadow.exr import read_exr, write_exr  # noqa: E402


@pytest.fixture(scope="module")
def tpath(tmp_path_factory):
    p = tmp_path_factory.mktemp("tables") / "t.npz"
    art_core.random_table(5, 2, seed=2).save(p)
    return str(p)


def tiny(tmp_path, tpath, **kw):
    args = dict(scene=str(study.SCENES_DIR / "bars.xml"), samplers=("art", "independent"),
                budgets=tuple(study.parse_budgets("4x1,4x4")), res=32, seeds=2, out=str(tmp_path / "out"),
                cache=str(tmp_path / "cache"), ref_spp=16, ref_light_samples=4, ref_passes=2,
                table=tpath, progress=False, figures=False, visibility_spp=4)
    args.update(kw)
    return study.StudyConfig(**args)


def test_tiny_comparison_writes_every_output(tmp_path, tpath):
    rows, files = study.run(tiny(tmp_path, tpath, figures=True, figure_res=64))
    assert len(rows) == 4
    for key in ("csv", "json", "md", "plot", "fig9", "error_maps", "reference", "fig9_hires",
                "error_maps_hires"):
        assert files[key].is_file() and files[key].stat().st_size > 0, key
    with open(files["csv"]) as f:
        table = list(csv.DictReader(f))
    assert tuple(table[0].keys()) == study.COLUMNS and len(table) == 4
    for r in table:
        assert float(r["mse"]) > 0 and float(r["time_warm_s"]) > 0
        assert int(r["shadow_samples"]) == int(r["p"]) * int(r["k"])
    ind = [r for r in table if r["sampler"] == "independent"]
    assert all(abs(float(r["mse_vs_independent"]) - 1) < 1e-12 for r in ind)
    md = files["md"].read_text()
    assert "| art |" in md and "4x4 (16 spp)" in md
    assert len(list((tmp_path / "out" / "renders").glob("*.exr"))) == 3 * 4   # render, mean, variance
    for png in ("fig9_bars_64.png", "error_maps_bars_64.png"):
        assert (tmp_path / "out" / png).with_suffix(".exr").is_file()       # an EXR beside every figure
    # more light samples per pixel sample reduce the error
    mse = {(r["sampler"], r["budget"]): float(r["mse"]) for r in table}
    assert mse[("independent", "4x4")] < mse[("independent", "4x1")]


def test_study_numbers_recomputed_from_the_written_files(tmp_path, tpath):
    """Every error column equals its definition, recomputed from the EXR files the study
    wrote (reference, visibility, per-cell mean and variance over the seeds)."""
    cfg = tiny(tmp_path, tpath, samplers=("art_tiled", "ld_grouped", "independent"), seeds=3)
    rows, files = study.run(cfg)
    ref, ref_meta = read_exr(files["reference"])
    vis = read_exr(tmp_path / "out" / "visibility.exr")[0].astype(float)    # R: rays that reach, G: facing
    lit = vis[..., 0] / np.where(vis[..., 1] > 0, vis[..., 1], 1)
    mask = (vis[..., 1] > 0) & (lit > 0.02) & (lit < 0.98)                  # the light partly visible
    assert 0 < mask.mean() < 1
    assert ((vis[..., 1] > 0) & (lit > 0.02) & (lit < 0.2)).any()           # faint penumbrae count too
    noise = ref_meta["noise_mse"]
    assert noise > 0                                    # the reference passes use distinct seeds
    assert len(set(ref_meta["seeds"])) == cfg.ref_passes
    R = cfg.seeds
    for r in rows:
        M = read_exr(tmp_path / "out" / "renders" / f"{r['sampler']}_{r['budget']}_mean.exr")[0].astype(float)
        V = read_exr(tmp_path / "out" / "renders" / f"{r['sampler']}_{r['budget']}_var.exr")[0].astype(float)
        sq = V * (R - 1) / R + (M - ref) ** 2          # mean over seeds of (I_r - ref)^2, per pixel
        np.testing.assert_allclose(r["mse"], sq.mean(), rtol=1e-5)
        np.testing.assert_allclose(r["variance"], V.mean(), rtol=1e-5)
        np.testing.assert_allclose(r["bias2"], ((M - ref) ** 2 - V / R).mean() - noise, rtol=1e-4, atol=1e-9)
        np.testing.assert_allclose(r["mse_corrected"], r["mse"] - noise, rtol=1e-6)
        np.testing.assert_allclose(r["mse_penumbra"], sq[mask].mean(), rtol=1e-5)
        assert r["penumbra_fraction"] == pytest.approx(mask.mean())
        d = ((M - ref) ** 2 - V / R).mean(-1)                                  # bias² per pixel
        tiles = d.reshape(d.shape[0] // 8, 8, d.shape[1] // 8, 8).mean((1, 3))  # over 8 x 8 pixel tiles
        # at least the tiles' spread (the jackknife over the seeds needs every render)
        assert r["bias2_stderr"] >= tiles.std(ddof=1) / np.sqrt(tiles.size) * (1 - 1e-3)
    base = {r["budget"]: r["mse"] for r in rows if r["sampler"] == "ld_grouped"}
    for r in rows:
        assert r["mse_vs_ld_grouped"] == pytest.approx(r["mse"] / base[r["budget"]])


def test_error_stats_separate_bias_from_variance():
    """On synthetic renders with a known bias and variance the estimates recover both."""
    rng = np.random.default_rng(0)
    ref = rng.random((64, 64, 3))
    imgs = ref + 0.01 + rng.normal(0, 0.05, (16, 64, 64, 3))      # bias 0.01, variance 0.0025
    e = study.error_stats(imgs, ref, 0.0)
    assert e["bias2"] == pytest.approx(1e-4, rel=0.05) and e["variance"] == pytest.approx(2.5e-3, rel=0.02)
    assert e["mse"] == pytest.approx(np.mean((imgs - ref) ** 2))
    unbiased = study.error_stats(ref + rng.normal(0, 0.05, (16, 64, 64, 3)), ref, 0.0)
    assert abs(unbiased["bias2"]) < 3 * unbiased["bias2_stderr"]


def test_penumbra_mask_is_the_partly_lit_pixels():
    """A synthetic visibility image with known fractions: R / G strictly between 2 % and
    98 % is penumbra; unlit, fully lit and back-facing (G = 0) pixels are not."""
    frac = np.array([0, 0.01, 0.019, 0.021, 0.05, 0.15, 0.199, 0.5, 0.9, 0.979, 0.981, 1])
    want = np.array([0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 0, 0], bool)
    for facing in (1.0, 0.25):                                     # G: the share of samples facing the light
        vis = np.stack([frac * facing, np.full_like(frac, facing), np.zeros_like(frac)], -1)[None]
        assert np.array_equal(study.penumbra_mask(vis)[0], want), facing
    assert not study.penumbra_mask(np.zeros((2, 3, 3))).any()      # nothing faces the light


def _tile_field(rng, H, W, sd):
    """A field constant on each 8 x 8 pixel tile (the same for all channels)."""
    return np.kron(rng.normal(0, sd, (H // 8, W // 8)), np.ones((8, 8)))[..., None] * np.ones(3)


def test_bias2_and_its_stderr_on_images_of_known_bias():
    """bias² and its standard error over 8 x 8 pixel tiles, on synthetic renders whose
    errors are correlated within tiles.  Identical renders: the exact answer.  Noisy
    renders: bias² unbiased, and its standard error the spread of bias² over independent
    sets of renders (a standard error over single pixels would be about 14 times too small)."""
    rng = np.random.default_rng(1)
    H = W = 64
    ref = rng.random((H, W, 3))
    b = _tile_field(rng, H, W, 0.02)                                    # the bias, per tile
    e = study.error_stats(np.stack([ref + b] * 3), ref, 0.0)
    tiles = b[::8, ::8, 0] ** 2
    assert e["variance"] < 1e-30 and e["bias2"] == pytest.approx(tiles.mean(), rel=1e-9)
    assert e["bias2_stderr"] == pytest.approx(tiles.std(ddof=1) / 8, rel=1e-9)      # 64 tiles
    assert study.error_stats(np.stack([ref + b] * 3), ref, 1e-5)["bias2"] == pytest.approx(tiles.mean() - 1e-5)
    b = 0.02 * np.sign(_tile_field(rng, H, W, 1))                      # bias² 4e-4 in every pixel
    R, est, se = 4, [], []
    for _ in range(100):
        noise = np.stack([_tile_field(rng, H, W, 0.01) + rng.normal(0, 0.01, (H, W, 3)) for _ in range(R)])
        e = study.error_stats(ref + b + noise, ref, 0.0)
        est.append(e["bias2"])
        se.append(e["bias2_stderr"])
    assert abs(np.mean(est) - 4e-4) < 4 * np.std(est) / np.sqrt(len(est))
    assert 0.75 < np.mean(se) / np.std(est, ddof=1) < 1.33, (np.mean(se), np.std(est))


def test_reference_cache_reused_and_rebuilt(tmp_path, tpath):
    cfg = tiny(tmp_path, tpath, samplers=("independent",), budgets=(study.Budget(2, 1),), seeds=1)
    img1, meta1, path1, reused1 = study.reference(cfg)
    img2, meta2, path2, reused2 = study.reference(cfg)
    assert not reused1 and reused2 and path1 == path2 and np.array_equal(img1, img2)
    assert meta2["spp"] == 16 and meta2["noise_mse"] >= 0
    cfg2 = tiny(tmp_path, tpath, ref_spp=8)
    img3, meta3, path3, reused3 = study.reference(cfg2)
    assert not reused3 and path3 != path1 and meta3["spp"] == 8
    # a cached file whose header does not match is rendered again
    write_exr(path1, img1, dict(meta1, spp=999))
    assert study.reference(cfg)[3] is False
    assert study.reference(cfg)[3] is True
    # the scene's content, the light count, the variant and the resolution are in the key
    scene = tmp_path / "bars_copy.xml"
    scene.write_text((study.SCENES_DIR / "bars.xml").read_text())
    cfg_s = tiny(tmp_path, tpath, scene=str(scene))
    assert study.reference(cfg_s)[3] is False and study.reference(cfg_s)[3] is True
    scene.write_text(scene.read_text().replace('value="9, 9, 9"', 'value="8, 8, 8"'))
    assert study.reference(cfg_s)[3] is False                 # edited scene: rendered anew
    for change in (dict(ref_light_samples=2), dict(res=24), dict(ref_passes=4)):
        assert study.reference(tiny(tmp_path, tpath, **change))[3] is False, change
    other = "llvm_ad_mono" if cfg.variant != "llvm_ad_mono" else "llvm_ad_rgb"
    meta_v = study._scene_meta(tiny(tmp_path, tpath, variant=other))
    assert meta_v["variant"] == other and meta_v != study._scene_meta(cfg)


@pytest.mark.parametrize("change,message", [
    (dict(scene="no/such/scene.xml"), "does not exist"),
    (dict(samplers=("art", "sobolish")), "unknown sampler(s) ['sobolish']"),
    (dict(samplers=("art_tiled",), budgets=(study.Budget(4, 8),)), "needs a square light count"),
])
def test_bad_input_fails_before_rendering(tmp_path, tpath, change, message):
    with pytest.raises(ValueError) as e:
        study.run(tiny(tmp_path, tpath, **change))
    assert message in str(e.value)
    assert not (tmp_path / "cache").exists()  # nothing rendered


@pytest.mark.parametrize("text,message", [("4x0", "must be >= 1"), ("4by4", "form PxK"), ("1x1000", "<= 256")])
def test_budget_parsing(text, message):
    with pytest.raises(ValueError, match=message):
        study.parse_budgets(text)
    assert study.parse_budgets("4x16, 64x1") == [study.Budget(4, 16), study.Budget(64, 1)]


def test_exr_roundtrip_keeps_pixels_and_metadata(tmp_path):
    img = np.random.default_rng(0).random((7, 5, 3)).astype(np.float32) * 10
    meta = {"spp": 4, "scene": "bars", "nested": {"a": [1, 2]}}
    write_exr(tmp_path / "x.exr", img, meta)
    back, m = read_exr(tmp_path / "x.exr")
    assert np.array_equal(back, img) and m == meta
    with pytest.raises(ValueError, match="shape"):
        write_exr(tmp_path / "y.exr", img[..., 0])


def _gaussian_blur_reference(img, sigma):
    """The normalized Gaussian of ``sigma`` px (truncated at ceil(4 sigma)) as one 2D kernel,
    applied by explicit shifts over the mirrored image (d c b a | a b c d)."""
    r = int(np.ceil(4 * sigma))
    t = np.arange(-r, r + 1)
    k2 = np.exp(-(t[:, None] ** 2 + t[None, :] ** 2) / (2 * sigma ** 2))
    k2 /= k2.sum()
    pad = np.pad(img, ((r, r), (r, r), (0, 0)), mode="symmetric")
    H, W = img.shape[:2]
    out = np.zeros_like(img, dtype=np.float64)
    for i in range(2 * r + 1):
        for j in range(2 * r + 1):
            out += k2[i, j] * pad[i:i + H, j:j + W]
    return out


def test_perceptual_error_recomputed_from_the_written_files(tmp_path, tpath):
    """pmse1 / pmse2 of the first seed equal the filtered error recomputed from the written
    render and reference; the columns are the mean and standard error over the seeds; the
    ratios, the spectra CSV and the figure are written."""
    import json
    cfg = tiny(tmp_path, tpath, samplers=("zsobol", "ld_grouped", "independent"), seeds=3,
               budgets=tuple(study.parse_budgets("4x1")))
    rows, files = study.run(cfg)
    ref = read_exr(files["reference"])[0].astype(np.float64)
    saved = {(r["sampler"], r["budget"]): r for r in json.loads(files["json"].read_text())["rows"]}
    with open(files["csv"]) as f:
        table = {(r["sampler"], r["budget"]): r for r in csv.DictReader(f)}
    for key, r in saved.items():
        img = read_exr(tmp_path / "out" / "renders" / f"{key[0]}_{key[1]}.exr")[0].astype(np.float64)
        for sigma in (1, 2):
            per_seed = r[f"pmse{sigma}_per_seed"]
            assert len(per_seed) == cfg.seeds
            want = np.mean(_gaussian_blur_reference(img - ref, sigma) ** 2)
            np.testing.assert_allclose(per_seed[0], want, rtol=1e-5)
            np.testing.assert_allclose(r[f"pmse{sigma}"], np.mean(per_seed), rtol=1e-12)
            np.testing.assert_allclose(r[f"pmse{sigma}_stderr"], np.std(per_seed, ddof=1) / np.sqrt(3), rtol=1e-9)
            np.testing.assert_allclose(float(table[key][f"pmse{sigma}"]), r[f"pmse{sigma}"], rtol=1e-6)
            np.testing.assert_allclose(r[f"pmse{sigma}_vs_ld_grouped"],
                                       r[f"pmse{sigma}"] / saved[("ld_grouped", "4x1")][f"pmse{sigma}"])
        assert r["pmse2"] < r["pmse1"] < r["mse"]          # filtering averages the error down
    with open(files["spectra_csv"]) as f:
        spec = list(csv.DictReader(f))
    assert {(s["sampler"], s["budget"]) for s in spec} == set(saved)
    fr = np.array([float(s["frequency"]) for s in spec])
    assert fr.min() > 0 and fr.max() <= 0.5 and all(float(s["power"]) >= 0 for s in spec)
    assert files["spectra_png"].is_file() and files["spectra_png"].stat().st_size > 0
    summary = study.summarize(rows)
    assert all(np.isfinite(s["gmean_pmse1_vs_ld_grouped"]) for s in summary)
    assert "perceptual error" in study.summary_markdown(summary, {"direct": ["bars"]})
    assert "Perceptual error" in files["md"].read_text()


def test_gaussian_filter_is_normalized():
    for sigma in (1, 2):
        g = study.gaussian_kernel(sigma)
        assert g.sum() == pytest.approx(1) and len(g) == 2 * int(np.ceil(4 * sigma)) + 1
        const = np.full((20, 23, 3), 0.7)
        np.testing.assert_allclose(study.gaussian_filter(const, sigma), const, rtol=1e-12)
        imp = np.zeros((31, 31, 1))
        imp[15, 15] = 1
        out = study.gaussian_filter(imp, sigma)
        assert out.sum() == pytest.approx(1) and out[15, 15] == pytest.approx(g[len(g) // 2] ** 2)
        rng = np.random.default_rng(1)
        img = rng.normal(size=(24, 24, 2))
        np.testing.assert_allclose(study.gaussian_filter(img, sigma), _gaussian_blur_reference(img, sigma),
                                   rtol=1e-10, atol=1e-12)


def test_pmse_orders_white_and_blue_noise():
    """At equal MSE, a blue-noise-like error (white noise less its low frequencies) has far
    less perceptual error than white noise, and its spectrum has little low-frequency power."""
    rng = np.random.default_rng(7)
    ref = np.zeros((64, 64, 3))
    white = rng.normal(size=(8, 64, 64, 3)) * 0.1
    blue = np.stack([w - study.gaussian_filter(w, 1.5) for w in white])
    blue *= np.sqrt(np.mean(white ** 2) / np.mean(blue ** 2))           # the same MSE
    pw, pb = study.perceptual_stats(white, ref), study.perceptual_stats(blue, ref)
    for s in (1, 2):
        assert pb[f"pmse{s}"] < 0.5 * pw[f"pmse{s}"]
    assert pb["pmse2"] / pw["pmse2"] < pb["pmse1"] / pw["pmse1"]         # the wider filter sees it more
    fw, Pw = study.radial_power(study.error_power(white, ref))
    fb, Pb = study.radial_power(study.error_power(blue, ref))
    low = fw < 0.1
    assert Pb[low].mean() < 0.2 * Pw[low].mean()
    assert np.mean(Pw) == pytest.approx(np.mean(white.mean(-1) ** 2), rel=0.2)   # white: flat at its variance


def test_bias2_stderr_holds_when_every_pixel_shares_the_randomization():
    """Renders whose error is one random offset for the whole image (as a sampler that
    shares its randomization across the image): the tiles' spread of the per-pixel bias²
    is zero, the jackknife over the renders is not, and it matches the spread of the
    estimate over repeated experiments (within a factor of 2)."""
    rng = np.random.default_rng(5)
    ref = rng.random((16, 16, 3))
    est, se = [], []
    for _ in range(300):
        imgs = ref + rng.normal(0, 0.1, (8, 1, 1, 1))                  # one offset per render
        st = study.error_stats(imgs, ref, 0.0)
        est.append(st["bias2"])
        se.append(st["bias2_stderr"])
        assert study._block_stderr(((imgs.mean(0) - ref) ** 2 - imgs.var(0, ddof=1) / 8)) < 1e-12
    assert 0.5 < np.mean(se) / np.std(est) < 2.0
    assert abs(np.mean(est)) < 3 * np.std(est) / np.sqrt(len(est))      # unbiased: no bias, none seen


def test_the_readme_headline_states_the_ranges_of_the_summary():
    rows = [{"integrator": "direct", "sampler": "art", "budget": b, "gmean_mse_vs_best_builtin": v}
            for b, v in (("1x1", 1.01), ("4x1", 0.91), ("64x1", 0.69))]
    rows += [{"integrator": "direct", "sampler": "art_tiled", "budget": "4x4", "gmean_mse_vs_best_builtin": 0.5},
             {"integrator": "direct", "sampler": "art_tiled", "budget": "16x16", "gmean_mse_vs_best_builtin": 0.54},
             {"integrator": "path", "sampler": "art", "budget": "4x1", "gmean_mse_vs_best_builtin": 2.0}]
    h = study.study_headline(rows)
    assert "0.69–1.01 at p × 1" in h and "0.50–0.54 at p × k" in h
    assert study.study_headline(rows[:3]) == ""


def test_radial_power_reads_each_ring_at_its_frequency():
    """A spectrum equal to its radius comes back as power = frequency (ring k at k / n)."""
    H = W = 32
    fy, fx = np.meshgrid(np.fft.fftshift(np.fft.fftfreq(H)), np.fft.fftshift(np.fft.fftfreq(W)), indexing="ij")
    f, P = study.radial_power(np.hypot(fx, fy))
    assert f[0] == 1 / 32 and f[-1] == 0.5
    np.testing.assert_allclose(P, f, atol=0.5 / 32)  # (the inner rings hold corners a little farther out)
