"""The soft-shadow study end to end on a tiny configuration; the reference cache; EXR I/O."""
import csv

import numpy as np
import pytest

import art_core

mi = pytest.importorskip("mitsuba")
from mitsuba_art import study  # noqa: E402
from mitsuba_art.exr import read_exr, write_exr  # noqa: E402


@pytest.fixture(scope="module")
def tpath(tmp_path_factory):
    p = tmp_path_factory.mktemp("tables") / "t.npz"
    art_core.random_table(5, 2, seed=2).save(p)
    return str(p)


def tiny(tmp_path, tpath, **kw):
    args = dict(scene=str(study.SCENES_DIR / "bars.xml"), samplers=("art", "independent"),
                budgets=tuple(study.parse_budgets("4x1,4x4")), res=32, seeds=2, out=str(tmp_path / "out"),
                cache=str(tmp_path / "cache"), ref_spp=16, ref_light_samples=4, ref_passes=2,
                table=tpath, progress=False)
    args.update(kw)
    return study.StudyConfig(**args)


def test_tiny_comparison_writes_every_output(tmp_path, tpath):
    rows, files = study.run(tiny(tmp_path, tpath))
    assert len(rows) == 4
    for key in ("csv", "json", "md", "plot", "fig9", "error_maps", "reference"):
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
    assert len(list((tmp_path / "out" / "renders").glob("*.exr"))) == 4
    # more light samples per pixel sample reduce the error
    mse = {(r["sampler"], r["budget"]): float(r["mse"]) for r in table}
    assert mse[("independent", "4x4")] < mse[("independent", "4x1")]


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
