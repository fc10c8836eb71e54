"""Inputs a demanding user tries: the default `direct` integrator, mismatched counts, huge
light groups, damaged files and caches, bad study arguments.  Each gets a render or a clear
error, never a hang, a silent quality loss or a stale result."""
import importlib.util
import signal
import warnings
from pathlib import Path

import numpy as np
import pytest

import art_core
from art_core.sequence import window_stride

mi = pytest.importorskip("mitsuba")
import mitsuba_art  # noqa: E402
from softshadow import study  # noqa: E402
from softshadow.exr import read_exr, write_exr  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module", autouse=True)
def variant():
    mi.set_variant("llvm_ad_rgb")


def scene(sampler, emitter_samples=4, bsdf_samples=0, res=8, **integ):
    T = mi.ScalarTransform4f
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "direct", "emitter_samples": emitter_samples, "bsdf_samples": bsdf_samples, **integ},
        "sensor": {"type": "perspective", "fov": 50,
                   "to_world": T().look_at(origin=[0, 3, 3], target=[0, 0, 0], up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": res, "height": res}, "sampler": sampler},
        "floor": {"type": "rectangle", "to_world": T().scale(3).rotate([1, 0, 0], -90)},
        "occluder": {"type": "sphere", "radius": 0.4, "center": [0, 0.6, 0]},
        "light": {"type": "rectangle", "to_world": T().translate([0, 2.5, 0]).rotate([1, 0, 0], 90).scale(0.7),
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 8.0}}}})


def render_error(sc):
    """The sampler's message when ``mi.render`` fails (Mitsuba wraps it in its custom op)."""
    with pytest.raises(Exception) as e:
        mi.render(sc)
    err = e.value
    while err.__cause__ is not None:
        err = err.__cause__
    return str(err)


GROUPED = [{"type": "art_tiled"}, {"type": "art_multiclass"}, {"type": "ld_grouped"}]


@pytest.mark.parametrize("desc", GROUPED, ids=lambda d: d["type"])
@pytest.mark.parametrize("bsdf_samples", [1, 2])
def test_direct_with_bsdf_samples_renders_in_grouped_modes(desc, bsdf_samples):
    """Mitsuba's default `direct` (MIS with BSDF samples after the emitter samples)."""
    sc = scene(dict(desc, sample_count=4), bsdf_samples=bsdf_samples)
    assert mitsuba_art.check_scene(sc).cfg.light_samples == 4
    img = mi.render(sc).numpy()
    assert np.isfinite(img).all() and img.mean() > 0


@pytest.mark.parametrize("desc", GROUPED, ids=lambda d: d["type"])
@pytest.mark.parametrize("light_samples,emitter_samples,bsdf_samples,message", [
    (16, 4, 0, "drew 4 of the light group's light_samples=16"),
    (16, 1, 0, "drew 1 of the light group's light_samples=16"),
    (16, 4, 1, "fewer emitter_samples than light_samples=16"),
    (4, 5, 0, "more consecutive 2D samples than light_samples=4"),
    (4, 16, 0, "more consecutive 2D samples than light_samples=4"),
    (4, 5, 1, "more consecutive 2D samples than light_samples=4"),
])
def test_light_samples_must_match_emitter_samples(desc, light_samples, emitter_samples, bsdf_samples, message):
    """Without check_scene the sampler still refuses a group the integrator does not draw whole."""
    sc = scene(dict(desc, sample_count=4, light_samples=light_samples), emitter_samples, bsdf_samples)
    assert message in render_error(sc)


def test_sampler_samples_per_pass_needs_integrator_passes():
    assert "rendered all sample_count=8 samples in one pass" in render_error(
        scene({"type": "art", "sample_count": 8, "samples_per_pass": 4}))
    # with the integrator's passes it renders
    sc = scene({"type": "art", "sample_count": 8, "samples_per_pass": 4}, samples_per_pass=4)
    assert np.isfinite(mi.render(sc).numpy()).all()


def test_huge_light_groups_take_each_tiles_net_instead_of_hanging():
    t = art_core.load_table()

    def alarm(*_):
        raise TimeoutError("window_stride did not return")
    old = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(20)
    try:
        assert window_stride(t, 512, 16) is None            # 512 x 256 shadow samples per pixel
        assert window_stride(t, 8, 128) is None             # 8 x 16384
        assert window_stride(t, 4, 4) is not None
        s = mi.load_dict({"type": "art_tiled", "sample_count": 512, "light_samples": 256})
        assert s._windowed() is None
        s.seed(0, 512)
        s.next_2d()
        g = np.array(s.next_2d())                           # first light sample of one pixel
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert g.shape == (2, 512) and ((g >= 0) & (g < 1)).all()


@pytest.mark.parametrize("params,message", [
    (dict(table="art_mc4_n15"), "'art_mc4_n15' is a multi-class table (4 classes), which mode 'progressive'"),
    (dict(table="art_mc4_n15", mode="tiled", light_samples=4), "which mode 'tiled' cannot use"),
    (dict(projections="nets", sample_count=1025), "projections='nets' allows sample_count <= 1024"),
    (dict(projections="rooks", sample_count=5000), "projections='rooks' allows sample_count <= 1024"),
])
def test_load_time_errors(params, message):
    with pytest.raises(RuntimeError) as e:
        mi.load_dict({"type": "art", **params})
    assert message in str(e.value)


def test_text_file_as_table(tmp_path):
    p = tmp_path / "notes.npz"
    p.write_text("a text file with the wrong name\n")
    with pytest.raises(RuntimeError, match="notes.npz is not a table file"):
        mi.load_dict({"type": "art", "table": str(p)})


def test_corrupt_spaced_nets_file_caught_at_load(tmp_path, monkeypatch):
    from art_core import flips
    name = art_core.table.DEFAULT_TABLE
    data = (flips.NETS_DIR / f"{name}.npz").read_bytes()
    (tmp_path / f"{name}.npz").write_bytes(data[:len(data) // 3])
    monkeypatch.setattr(flips, "NETS_DIR", tmp_path)
    monkeypatch.setattr(flips, "_flips_cache", type(flips._flips_cache)())
    with pytest.raises(RuntimeError) as e:
        mi.load_dict({"type": "art", "sample_count": 16})
    assert f"{name}.npz" in str(e.value) and "spaced nets file" in str(e.value)


def test_ld_grouped_errors_name_ld_grouped():
    mi.set_variant("scalar_rgb")
    try:
        with pytest.raises(RuntimeError, match="the ld_grouped sampler is vectorized"):
            mi.load_dict({"type": "ld_grouped"})
    finally:
        mi.set_variant("llvm_ad_rgb")


# ---- the study's cache and arguments ---------------------------------------------------

def test_cache_key_covers_every_file_the_scene_loads(tmp_path):
    """Includes (recursively, with $-parameters), meshes and textures are part of the key."""
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "rod.ply").write_bytes(b"ply v1")
    (tmp_path / "tex.png").write_bytes(b"png v1")
    (tmp_path / "inner.xml").write_text('<scene version="3.0.0"><texture type="bitmap">'
                                        '<string name="filename" value="tex.png"/></texture></scene>')
    (tmp_path / "part.xml").write_text('<scene version="3.0.0"><include filename="inner.xml"/>'
                                       '<shape type="ply"><string name="filename" value="$mesh"/></shape></scene>')
    top = tmp_path / "scene.xml"
    top.write_text('<scene version="3.0.0"><default name="mesh" value="meshes/rod.ply"/>'
                   '<include filename="part.xml"/></scene>')
    files = study.scene_files(top)
    assert set(files) == {str(p.resolve()) for p in (top, tmp_path / "part.xml", tmp_path / "inner.xml",
                                                     tmp_path / "meshes" / "rod.ply", tmp_path / "tex.png")}
    cfg = study.StudyConfig(scene=str(top))
    key = study._scene_meta(cfg)["scene_sha256"]
    for f in ("meshes/rod.ply", "tex.png", "inner.xml"):
        (tmp_path / f).write_bytes((tmp_path / f).read_bytes() + b" ")
        new = study._scene_meta(cfg)["scene_sha256"]
        assert new != key, f
        key = new


def test_damaged_cache_file_is_rendered_again(tmp_path, monkeypatch):
    good = np.ones((4, 4, 3), np.float32)
    path = write_exr(tmp_path / "ref.exr", good, {"spp": 1})
    assert list(tmp_path.iterdir()) == [path]           # written in place, no temporary left
    for damage in (b"", b"garbage", path.read_bytes()[:40]):
        path.write_bytes(damage)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            assert study._cached(path, {"spp": 1}) is None
        assert "unreadable" in str(w[0].message)
    # a write that fails midway leaves the previous file intact
    write_exr(path, good, {"spp": 1})
    import OpenEXR

    class Killed(OpenEXR.File):
        def write(self, name):
            Path(name).write_bytes(b"half a file")
            raise OSError("killed")
    monkeypatch.setattr(OpenEXR, "File", Killed)
    with pytest.raises(OSError, match="killed"):
        write_exr(path, 2 * good, {"spp": 2})
    monkeypatch.undo()
    assert np.array_equal(read_exr(path)[0], good) and list(tmp_path.iterdir()) == [path]


def _compare():
    spec = importlib.util.spec_from_file_location("compare_script", ROOT / "scripts" / "compare.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("args,message", [
    (["--figure-res", "0"], "figure_res must be >= 16"),
    (["--out", "{file}/out"], "out folder"),
    (["--cache", "{file}/cache"], "cache folder"),
    (["--scene", "{dir}"], "is a directory"),
    (["--scene", "{notxml}"], "is not a Mitsuba XML scene file"),
    (["--scene", "{nosampler}"], 'has no <sampler type="$sampler">'),
    (["--variant", "scalar_rgb"], "use an llvm_* or cuda_* variant"),
    (["--samplers", "zsobol", "--budgets", "16x4"], "the screen-space samplers render the perceptual budgets"),
])
def test_study_arguments_checked_before_rendering(tmp_path, capsys, args, message):
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "notes.xml").write_text("not xml")
    (tmp_path / "fixed.xml").write_text((ROOT / "scenes" / "bars.xml").read_text().replace("$sampler", "independent"))
    fill = {"file": tmp_path / "a_file", "dir": tmp_path, "notxml": tmp_path / "notes.xml",
            "nosampler": tmp_path / "fixed.xml"}
    argv = ["--scene", str(ROOT / "scenes" / "bars.xml"), "--out", str(tmp_path / "o"),
            "--cache", str(tmp_path / "c")] + [a.format(**fill) for a in args]
    with pytest.raises(SystemExit) as e:
        _compare().main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "error:" in err and message in err, err
    assert not (tmp_path / "c").exists() and not (tmp_path / "o").exists()  # nothing rendered
    mi.set_variant("llvm_ad_rgb")


def test_duplicate_samplers_and_budgets_render_once():
    cfg = study.StudyConfig(samplers=("art", "independent", "art"),
                            budgets=tuple(study.parse_budgets("4x1,4x4,4x1")))
    assert cfg.samplers == ("art", "independent") and [str(b) for b in cfg.budgets] == ["4x1", "4x4"]
    assert len(study.plan(cfg)) == 4


def test_screen_samplers_render_the_perceptual_budgets_and_say_what_they_leave_out(tmp_path):
    """The default study leaves the screen-space samplers out at 16 x k with a note (and
    keeps them with ``screen_budgets=None``); unknown figure scenes fail before rendering."""
    budgets = tuple(study.parse_budgets("4x4,16x4"))
    cells = study.plan(study.StudyConfig(samplers=("zsobol", "art_screen", "art_tiled"), budgets=budgets))
    rendered = {(s, str(b)) for s, b, actual, _ in cells if actual == b.p}
    assert rendered == {("zsobol", "4x4"), ("art_screen", "4x4"), ("art_tiled", "4x4"), ("art_tiled", "16x4")}
    assert all("--screen-budgets" in note for s, b, actual, note in cells if actual != b.p)
    every = study.plan(study.StudyConfig(samplers=("zsobol",), budgets=budgets, screen_budgets=None))
    assert all(actual == b.p for _, b, actual, _ in every) and len(every) == 2
    with pytest.raises(ValueError, match="figure_scenes"):
        study.run_all(study.StudyConfig(figure_scenes=("nope",), out=str(tmp_path / "o")))
    assert not (tmp_path / "o").exists()
