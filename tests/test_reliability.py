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


def scene(sampler, emitter_samples=4, bsdf_samples=0, res=8, rfilter="gaussian", **integ):
    """The test scene; ``rfilter="box"``: every sample splats into its own pixel, so the
    image does not depend on the order in which threads add overlapping splats (with
    the default Gaussian, renders of one seed differ in the last bit under load)."""
    T = mi.ScalarTransform4f
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "direct", "emitter_samples": emitter_samples, "bsdf_samples": bsdf_samples, **integ},
        "sensor": {"type": "perspective", "fov": 50,
                   "to_world": T().look_at(origin=[0, 3, 3], target=[0, 0, 0], up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": res, "height": res, "rfilter": {"type": rfilter}},
                   "sampler": sampler},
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
    """Mitsuba's default `direct` (MIS with BSDF samples after the emitter samples): the
    grouped modes resolve the group and render an unbiased image (against `independent`)."""
    from helpers import check_unbiased
    sc = scene(dict(desc, sample_count=4), bsdf_samples=bsdf_samples)
    assert mitsuba_art.check_scene(sc).cfg.light_samples == 4

    def make(d):
        s = scene(d, bsdf_samples=bsdf_samples)
        mitsuba_art.check_scene(s)
        return s
    check_unbiased(mi, make, dict(desc, sample_count=4))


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
        assert s._constructions.windows.stride is None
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
    monkeypatch.setattr(art_core.table, "_DERIVED", __import__("weakref").WeakKeyDictionary())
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


# ---- round 4: counts, sensors, films, freezing, the engine, the CLIs -------------------

@pytest.mark.parametrize("plugin", ["art", "art_multiclass", "ld_grouped", "zsobol"])
def test_set_sample_count_takes_ints_only(plugin):
    """As Mitsuba's own samplers: a float or a string is a TypeError; 0 a ValueError naming
    spp (no ZeroDivisionError from the multi-class table lookup); 8 works."""
    desc = {"type": plugin, "sample_count": 4, **({"film_width": 8, "film_height": 8} if plugin == "zsobol" else {})}
    s = mi.load_dict(desc)
    for bad in (2.5, "8", True):
        with pytest.raises(TypeError, match="'spp' must be an int"):
            s.set_sample_count(bad)
    with pytest.raises(ValueError, match="'sample_count' must be >= 1, got 0"):
        s.set_sample_count(0)
    s.set_sample_count(np.int64(2) if plugin == "art_multiclass" else 8)
    assert s.sample_count() == (2 if plugin == "art_multiclass" else 8)


def _two_sensor_scene(sampler, films, z0=4):
    T = mi.ScalarTransform4f
    sensors = {f"s{i}": {"type": "perspective", "to_world": T().look_at(origin=[0, 2, z0 + i], target=[0, 0, 0],
                                                                       up=[0, 1, 0]),
                         "sampler": dict(sampler), "film": {"type": "hdrfilm", "width": w, "height": h,
                                                            "rfilter": {"type": "box"}}}
               for i, (w, h) in enumerate(films)}
    return mi.load_dict({"type": "scene", "integrator": {"type": "direct"}, "floor": {"type": "rectangle"},
                         "sphere": {"type": "sphere", "radius": 0.3, "center": [0, 0.5, 0]},
                         "light": {"type": "constant"}, **sensors})


@pytest.mark.parametrize("plugin", ["art_screen", "zsobol"])
def test_a_sampler_shared_between_sensors_renders_each(plugin):
    """Mitsuba shares one sampler between sensors with equal sampler dicts: each sensor's
    render numbers its own film's pixels, whichever sensor check_scene was given, and equals
    the render of a scene with that sensor alone."""
    sampler = {"type": plugin, "sample_count": 4}
    sc = _two_sensor_scene(sampler, [(16, 16), (32, 16)])
    assert sc.sensors()[0].sampler() is sc.sensors()[1].sampler()
    alone = _two_sensor_scene(sampler, [(32, 16)], z0=5)   # sensor 1's camera and film, alone
    mitsuba_art.check_scene(alone)
    expect = np.array(mi.render(alone, seed=3))
    for selected in (0, 1):
        mitsuba_art.check_scene(sc, sensor=selected)
        assert np.array(mi.render(sc, sensor=0, seed=3)).shape == (16, 16, 3)
        np.testing.assert_array_equal(np.array(mi.render(sc, sensor=1, seed=3)), expect)


def test_shared_sampler_between_films_a_wavefront_cannot_tell_apart():
    sc = _two_sensor_scene({"type": "art_screen", "sample_count": 4}, [(16, 16), (32, 8)])
    with pytest.raises(ValueError, match="sensors 0 and 1 share one sampler but their films are 16 x 16 and 32 x 8"):
        mitsuba_art.check_scene(sc)


@pytest.mark.parametrize("plugin", ["art_screen", "zsobol"])
def test_explicit_film_size_must_be_the_sensors(plugin):
    """8 x 32 on a 16 x 16 film has the right pixel count and the wrong pixel numbering: refused."""
    sc = _two_sensor_scene({"type": plugin, "sample_count": 4, "film_width": 8, "film_height": 32}, [(16, 16)])
    with pytest.raises(ValueError, match=r"film_width x film_height is 8 x 32, but sensor 0's film is 16 x 16"):
        mitsuba_art.check_scene(sc)
    ok = _two_sensor_scene({"type": plugin, "sample_count": 4, "film_width": 16, "film_height": 16}, [(16, 16)])
    mitsuba_art.check_scene(ok)


def test_check_scene_sensor_index_and_sensorless_scenes(tmp_path):
    sc = _two_sensor_scene({"type": "art", "sample_count": 4}, [(8, 8), (8, 8)])
    for bad in (2, 5, -1, 1.0, True):
        with pytest.raises(ValueError, match=r"'sensor' must be an index in \[0, 1\]"):
            mitsuba_art.check_scene(sc, sensor=bad)
    mitsuba_art.check_scene(sc, sensor=1)
    f = tmp_path / "nosensor.xml"
    f.write_text('<scene version="3.0.0"><integrator type="direct"/><shape type="sphere"/></scene>')
    with pytest.raises(ValueError, match="the scene has no sensor"):
        mitsuba_art.load_file(f)


@pytest.mark.parametrize("plugin", ["art_screen", "zsobol"])
def test_samples_per_pass_mismatch_names_samples_per_pass(plugin):
    """The film is right and the integrator's pass is not the sampler's: the message says
    samples_per_pass, not the film size."""
    s = mi.load_dict({"type": plugin, "sample_count": 8, "samples_per_pass": 4, "film_width": 4, "film_height": 4})
    with pytest.raises(RuntimeError, match="renders 8 samples per pixel in a pass .* samples_per_pass is 4"):
        s.seed(0, 4 * 4 * 8)


def _frozen_and_plain(sc, seeds=(0, 1, 2)):
    @dr.freeze
    def frozen(scene, seed):
        return mi.render(scene, seed=seed)
    return ([np.array(frozen(sc, mi.UInt32(s))) for s in seeds], [np.array(mi.render(sc, seed=s)) for s in seeds])


dr = pytest.importorskip("drjit")

#: dr.freeze before Dr.Jit 1.5 (Mitsuba 3.8 ships 1.3): replays can differ from plain renders
#: in the last bit, and an exception raised inside a recording can abort the process
#: (measured with 1.3.1); the README says frozen renders need Dr.Jit >= 1.5.
needs_stable_freeze = pytest.mark.skipif(tuple(int(v) for v in dr.__version__.split(".")[:2]) < (1, 5),
                                         reason="dr.freeze needs Dr.Jit >= 1.5")


@needs_stable_freeze
@pytest.mark.parametrize("plugin", ["zsobol", "ld_grouped"])
def test_frozen_renders_equal_plain_renders(plugin):
    sc = scene({"type": plugin, "sample_count": 4}, emitter_samples=1, rfilter="box")
    mitsuba_art.check_scene(sc)
    frozen, plain = _frozen_and_plain(sc)
    for a, b in zip(frozen, plain):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(frozen[0], frozen[1])


@needs_stable_freeze
@pytest.mark.parametrize("plugin", ["art", "art_tiled", "art_multiclass", "art_screen", "art_keys", "sobol_keys"])
def test_frozen_renders_of_art_are_refused_by_name(plugin):
    sc = scene({"type": plugin, "sample_count": 4}, emitter_samples=1)
    mitsuba_art.check_scene(sc)

    @dr.freeze
    def frozen(scene, seed):
        return mi.render(scene, seed=seed)
    with pytest.raises(RuntimeError) as e:
        frozen(sc, mi.UInt32(0))
    chain, err = [], e.value
    while err is not None:
        chain.append(str(err))
        err = err.__cause__
    assert any("frozen functions (dr.freeze) are not supported" in m for m in chain), chain
    mi.render(sc)  # a plain render still works afterwards


def test_engine_draws_progressively_and_keeps_one_point_per_cell():
    """Without sample_count the engine is the progressive sequence: any number of calls,
    each 4^m prefix (2 x 2 table) and 16^m prefix (4 x 4) one point per cell, the same
    points however the draws are split, every sample uniform over seeds."""
    for name, r in (("art64_2x2", 2), ("art64_4x4", 4), ("art64_2x2_rooks", 2)):
        for seed in range(3):
            e = art_core.ART(name, seed=seed)
            x = np.concatenate([e.random(3), e.random(13), e.random(240)])
            np.testing.assert_array_equal(x, art_core.ART(name, seed=seed).random(256))
            m = 1
            while r ** (2 * m) <= 256:
                n = r ** (2 * m)
                cells = {(int(u * r ** m), int(v * r ** m)) for u, v in x[:n]}
                assert len(cells) == n, (name, seed, n)
                m += 1
    first = np.array([art_core.ART(seed=s).random(6)[5] for s in range(3000)])
    assert abs(first.mean() - 0.5) < 0.02 and abs((first ** 2).mean() - 1 / 3) < 0.02


def test_engine_refuses_draws_too_large_for_memory():
    with pytest.raises(ValueError, match=r"ART.random: 'n' must be in \[0, 16777216\]"):
        art_core.ART(seed=1).random(2**31)
    with pytest.raises(ValueError, match=r"'n' must be in \[0, 16777216\]"):
        art_core.ART(seed=1, sample_count=2**31).random(2**31)


SCRIPTS = ROOT / "scripts"


def _cli(script, *args):
    import subprocess
    import sys
    r = subprocess.run([sys.executable, str(SCRIPTS / script), *args], capture_output=True, text=True, timeout=300,
                       cwd=ROOT)
    return r.returncode, r.stderr


@pytest.mark.parametrize("script,args,message", [
    ("table_quality.py", ["--table", "nope"], "neither a shipped table"),
    ("table_quality.py", ["--N", "0"], "--N: each length must be a power of two"),
    ("table_quality.py", ["--N", "1048576"], "--N: each length must be a power of two in \\[4, 16384\\]"),
    ("table_quality.py", ["--out", "/proc/art"], "--out '/proc/art' cannot be made"),
    ("benchmark.py", ["--lanes", "40"], "--lanes must be in \\[10, 26\\]"),
    ("benchmark.py", ["--repeats", "0"], "--repeats must be >= 1"),
    ("benchmark.py", ["--variant", "scalar_rgb"], "--variant must be an llvm_\\* or cuda_\\* variant"),
    ("count_quality.py", ["--samplers", ","], "--samplers: none given"),
    ("count_quality.py", ["--samplers", "bogus"], "--samplers: unknown \\['bogus'\\]"),
    ("count_quality.py", ["--sets", "0"], "--sets must be >= 1"),
    ("count_quality.py", ["--render", "/nonexistent.xml"], "--render: scene '/nonexistent.xml' is not a file"),
    ("fig5_partition.py", ["--k", "3"], "--k must be a square"),
    ("fig5_partition.py", ["--p", "0"], "--p must be in \\[1, 64\\]"),
    ("screen_tile.py", ["--spp", ""], "--spp: comma-separated counts"),
    ("screen_tile.py", ["--trials", "0"], "--trials must be >= 1"),
    ("build_tables.py", ["--report", "/proc/art"], "--report '/proc/art' cannot be made"),
    ("stipple.py", ["--out", "/proc/art"], "--out '/proc/art' cannot be made"),
    ("stipple.py", ["--name", "a/b"], "--name must be a file stem"),
    ("plot_pointset.py", ["--progressive", "-4"], "--progressive must be in"),
    ("multiclass_quality.py", ["--window", "0"], "--window sizes must be in \\[1, 16\\]"),
    ("compare.py", ["--variant", "llvm_ad_mono"], "the study compares RGB images"),
    ("compare.py", ["--variant", "llvm_ad_spectral_polarized"], "mono and polarized variants are not supported"),
    ("compare.py", ["--table", "art_mc4_n15"], "need a single-class table"),
    ("compare.py", ["--cache", "/proc/art"], "cache folder '/proc/art' cannot be made"),
    ("compare.py", ["--readme", "/nonexistent/README.md"], "is not a file"),
    ("generalize.py", ["--counts", "0"], "counts must be integers in 1..1024"),
    ("generalize.py", ["--scenes", "nope"], "no corpus entry"),
])
def test_cli_bad_input_gets_one_line_and_no_traceback(script, args, message):
    import re
    rc, err = _cli(script, *args)
    assert rc == 2, err
    assert "Traceback" not in err, err
    assert re.search(message, err.strip().splitlines()[-1]), err


def test_compare_readme_without_markers_writes_nothing(tmp_path):
    """Checked before the study: the README and the docs beside it stay as they were."""
    readme = tmp_path / "README.md"
    readme.write_text("no markers here\n")
    rc, err = _cli("compare.py", "--readme", str(readme), "--out", str(tmp_path / "out"))
    assert rc == 2 and "has no <!-- study:begin -->" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["README.md"]


def test_scene_without_the_study_parameters_is_named(tmp_path):
    text = (ROOT / "scenes" / "slanted.xml").read_text().replace("$res", "32").replace("$light_samples", "4")
    f = tmp_path / "fixed.xml"
    f.write_text(text)
    with pytest.raises(ValueError, match=r"does not use the parameter\(s\) \$light_samples, \$res"):
        study.check_scene_file(f)


def test_includes_resolve_from_the_including_files_folder_at_every_depth(tmp_path):
    """top.xml -> sub/a.xml -> b.xml (beside a.xml) -> deeper/c.xml -> tex.png (beside c.xml):
    every file is found where Mitsuba finds it, and an edit at any depth changes the key."""
    (tmp_path / "sub" / "deeper").mkdir(parents=True)
    (tmp_path / "sub" / "deeper" / "tex.png").write_bytes(b"png v1")
    (tmp_path / "sub" / "deeper" / "c.xml").write_text(
        '<scene version="3.0.0"><texture type="bitmap"><string name="filename" value="tex.png"/></texture></scene>')
    (tmp_path / "sub" / "b.xml").write_text('<scene version="3.0.0"><include filename="deeper/c.xml"/></scene>')
    (tmp_path / "sub" / "a.xml").write_text('<scene version="3.0.0"><include filename="b.xml"/></scene>')
    top = tmp_path / "top.xml"
    top.write_text('<scene version="3.0.0"><include filename="sub/a.xml"/></scene>')
    files = study.scene_files(top)
    want = [top, tmp_path / "sub" / "a.xml", tmp_path / "sub" / "b.xml", tmp_path / "sub" / "deeper" / "c.xml",
            tmp_path / "sub" / "deeper" / "tex.png"]
    assert set(files) == {str(p.resolve()) for p in want}
    assert "missing" not in files.values()
    cfg = study.StudyConfig(scene=str(top))
    key = study._scene_meta(cfg)["scene_sha256"]
    for f in want[1:]:
        f.write_bytes(f.read_bytes() + b" ")
        new = study._scene_meta(cfg)["scene_sha256"]
        assert new != key, f
        key = new


def test_the_study_renders_in_a_spectral_variant(tmp_path):
    """``--variant llvm_ad_spectral`` passed validation and then crashed in the visibility
    pass (an RGB integrator in a spectral variant): the pass now runs in the RGB twin."""
    cfg = study.StudyConfig(scene=str(ROOT / "scenes" / "slanted.xml"), samplers=("art", "independent"),
                            budgets=tuple(study.parse_budgets("4x1")), res=8, seeds=2, ref_spp=16, ref_passes=2,
                            variant="llvm_ad_spectral", figures=False, out=str(tmp_path / "out"),
                            cache=str(tmp_path / "cache"), progress=False)
    try:
        rows, files = study.run(cfg)
    finally:
        mi.set_variant("llvm_ad_rgb")
    assert {r["sampler"] for r in rows} == {"art", "independent"}
    assert all(np.isfinite(r["mse"]) and r["mse"] > 0 for r in rows)


def test_the_unbiasedness_check_sees_a_biased_sampler():
    """`helpers.check_unbiased` passes on art and fails when the renders it checks are 5 %
    too bright (the size of a bias an estimator must not have), so the render tests that
    use it can fail."""
    from helpers import check_unbiased

    def make(d, gain=1.0):
        s = scene(d, emitter_samples=1)
        mitsuba_art.check_scene(s)
        if gain != 1.0:
            params = mi.traverse(s)
            key = next(k for k in params.keys() if k.endswith("emitter.radiance.value"))
            params[key] = params[key] * gain
            params.update()
        return s
    check_unbiased(mi, make, {"type": "art", "sample_count": 4})
    with pytest.raises(AssertionError):
        check_unbiased(mi, lambda d: make(d, 1.05 if d["type"] == "art" else 1.0), {"type": "art", "sample_count": 4})


@pytest.mark.parametrize("plugin", ["zsobol", "art_screen"])
def test_a_film_that_samples_its_border_renders(plugin):
    """With ``sample_border`` the integrator's wavefront covers the crop plus the filter's
    border on each side: check_scene registers that size, and the render runs."""
    T = mi.ScalarTransform4f
    sc = mi.load_dict({
        "type": "scene", "integrator": {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0},
        "sensor": {"type": "perspective", "fov": 50,
                   "to_world": T().look_at(origin=[0, 3, 3], target=[0, 0, 0], up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": 16, "height": 8, "sample_border": True,
                            "rfilter": {"type": "gaussian", "stddev": 1.0}},
                   "sampler": {"type": plugin, "sample_count": 4}},
        "floor": {"type": "rectangle", "to_world": T().scale(3).rotate([1, 0, 0], -90)},
        "light": {"type": "rectangle", "to_world": T().translate([0, 2.5, 0]).rotate([1, 0, 0], 90),
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 4.0}}}})
    b = int(sc.sensors()[0].film().rfilter().border_size())
    assert b >= 2
    s = mitsuba_art.check_scene(sc)
    assert (s.cfg.film_width, s.cfg.film_height) == (16 + 2 * b, 8 + 2 * b)
    img = np.asarray(mi.render(sc, seed=1))
    assert img.shape[:2] == (8, 16) and np.isfinite(img).all() and img.mean() > 0


def test_a_1d_draw_at_the_light_groups_first_dimension_is_refused():
    """The group's first dimension drawn as 1D (another integrator than direct) is refused
    by name, as any of its dimensions is."""
    s = mi.load_dict({"type": "art_tiled", "sample_count": 4, "light_samples": 4})
    s.seed(0, 16)
    s.next_2d()                                         # the film
    with pytest.raises(RuntimeError, match="inside the light group .* drawn as a 1D sample"):
        s.next_1d()


@pytest.mark.parametrize("emitters,lattice", [(1, 0), (2, 0), (4, 0), (3, 16), (5, 16)])
def test_the_grouped_lattice_is_kept_for_emitter_counts_that_do_not_divide_the_set(emitters, lattice):
    """p k = 16 light samples: n emitters dividing 16 share the strata evenly (no lattice),
    others get the lattice over the 16 strata."""
    s = mi.load_dict({"type": "art_tiled", "sample_count": 4, "light_samples": 4, "emitter_count": emitters})
    assert s.cfg.split_strata == lattice


@pytest.mark.parametrize("size", [{"film_width": 8}, {"film_height": 8}])
def test_half_a_film_size_is_refused(size):
    with pytest.raises(Exception, match="set both 'film_width' and 'film_height'"):
        mi.load_dict({"type": "art_screen", "sample_count": 4, **size})


def test_load_file_keeps_the_integrators_pass_size(tmp_path):
    """A scene file whose integrator renders in passes: load_file gives the sampler that
    pass size, and a render at another spp keeps it (no longer automatic)."""
    src = (ROOT / "scenes" / "bars.xml").read_text()
    assert '<integrator type="direct">' in src
    passes = '<integrator type="direct">\n        <integer name="samples_per_pass" value="2"/>'
    (tmp_path / "bars.xml").write_text(src.replace('<integrator type="direct">', passes))
    for inc in (ROOT / "scenes").glob("*"):
        if inc.is_dir() and not (tmp_path / inc.name).exists():
            (tmp_path / inc.name).symlink_to(inc)
    scene = mitsuba_art.load_file(tmp_path / "bars.xml", sampler="art", spp=4, res=8)
    cfg = scene.sensors()[0].sampler().cfg
    assert cfg.samples_per_pass == 2 and not cfg.samples_per_pass_auto
    img = np.asarray(mi.render(scene, spp=8))
    assert np.isfinite(img).all() and cfg.samples_per_pass == 2


#: Every integer parameter's documented range, both ends accepted and one past each refused
#: by name (the art sampler; ``bound`` values go in with what else they need).
INTEGER_RANGES = [
    ("seed", 0, 2**32 - 1, {}),
    ("light_dimension", 1, 4, {}),
    ("light_samples", 0, 1 << 16, {}),
    ("emitter_count", 0, 1 << 20, {}),
    ("film_width", 0, 1 << 16, {"film_height": 8}),
    ("film_height", 0, 1 << 16, {"film_width": 8}),
]


@pytest.mark.parametrize("name,lo,hi,extra", INTEGER_RANGES, ids=[r[0] for r in INTEGER_RANGES])
def test_every_integer_parameter_is_checked_at_both_ends(name, lo, hi, extra):
    base = {"type": "art", "sample_count": 4, **extra}
    for ok in (lo, hi):
        if name.startswith("film_") and ok == 0:
            continue  # (0 x 8 is half a film size: refused by its own check)
        mi.load_dict(dict(base, **{name: ok}))
    for bad in (lo - 1, hi + 1):
        with pytest.raises(Exception, match=rf"'{name}' must be in \[{lo}, {hi}\]"):
            mi.load_dict(dict(base, **{name: bad}))


def test_sample_count_is_checked_at_its_lower_end():
    mi.load_dict({"type": "art", "sample_count": 1})
    with pytest.raises(Exception, match="'sample_count' must be"):
        mi.load_dict({"type": "art", "sample_count": 0})
