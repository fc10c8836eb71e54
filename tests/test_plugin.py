"""The `art` Mitsuba sampler: loading, validation, captured sample structure, renders."""
import numpy as np
import pytest

import art_core
from art_core.sequence import apply_symmetry_np, sample_np

mi = pytest.importorskip("mitsuba")
import drjit as dr  # noqa: E402

import mitsuba_art  # noqa: E402,F401
from mitsuba_art.capture import light_samples  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def variant():
    mi.set_variant("llvm_ad_rgb")
    yield


@pytest.fixture(scope="module")
def tpath(tmp_path_factory):
    """A small valid table (12x12 IDs, 2x2) as a file, so that searches over all tiles are cheap."""
    p = tmp_path_factory.mktemp("tables") / "small.npz"
    art_core.random_table(5, 2, seed=11).save(p)
    return str(p)


def load(**params):
    return mi.load_dict({"type": "art", **params})


def capture(sampler, wavefront, calls):
    """Draw `calls` ('1d'/'2d') in order; returns a list of (W,) or (W,2) arrays."""
    sampler.seed(0, wavefront)
    out = []
    for c in calls:
        if c == "2d":
            p = sampler.next_2d()
            out.append(np.stack([p.x.numpy(), p.y.numpy()], -1))
        else:
            out.append(sampler.next_1d().numpy())
    return out


def _lexsort(a):
    a = np.round(a, 5)
    return a[np.lexsort((a[..., 1], a[..., 0]))]


def find_sequence(table, pts, ordered=False):
    """(tile, symmetry) whose ART sequence starts with pts -- in this order, or as a set
    (the sampler's default index permutation) -- to float32 precision; None if none does."""
    n = len(pts)
    ref = np.stack([sample_np(table, t, np.arange(n), s) for t in range(table.size) for s in range(8)])
    if not ordered:
        ref = np.stack([_lexsort(r) for r in ref])
        pts = _lexsort(pts)
    err = np.abs(ref - pts[None]).max(axis=(1, 2))
    k = int(np.argmin(err))
    return divmod(k, 8) if err[k] < 2e-5 else None


# ---- loading and parameters --------------------------------------------------------

def test_load_from_xml_and_dict(tpath):
    s = mi.load_string(f"""<sampler type="art" version="3.0.0">
        <integer name="sample_count" value="8"/>
        <integer name="seed" value="3"/>
        <string name="table" value="{tpath}"/>
        <string name="mode" value="tiled"/>
        <integer name="light_samples" value="16"/>
        <integer name="light_dimension" value="2"/>
        <integer name="samples_per_pass" value="4"/>
    </sampler>""")
    assert s.sample_count() == 8
    assert s.cfg.mode == "tiled" and s.cfg.light_samples == 16 and s.cfg.window_side == 4
    assert s.cfg.light_dimension == 2 and s.cfg.samples_per_pass == 4 and s.cfg.seed == 3
    # the XML's seed is the one drawn with: the dict's seed 3 draws the same samples, seed 0 others
    same = dict(type="art", sample_count=8, table=tpath, mode="tiled", light_samples=16, light_dimension=2,
                samples_per_pass=4)
    draws = lambda smp: np.stack(capture(smp, 4 * 3, ["2d", "2d", "2d"]))  # noqa: E731
    assert np.array_equal(draws(s), draws(mi.load_dict(dict(same, seed=3))))
    assert not np.array_equal(draws(s), draws(mi.load_dict(same)))
    d = load(sample_count=4, table=tpath)
    assert d.sample_count() == 4 and d.cfg.mode == "progressive" and d.cfg.light_dimension == 1
    assert "ARTSampler" in str(d)


@pytest.mark.parametrize("params,message", [
    (dict(mode="sobol"), "unknown 'mode' 'sobol'; accepted values: progressive, tiled, multiclass"),
    (dict(mode="tiled", light_samples=8), "needs a square 'light_samples'"),
    (dict(mode="tiled", light_samples=-1), "'light_samples' must be in [0, 65536]"),
    (dict(light_dimension=0), "'light_dimension' must be in [1, 4]"),
    (dict(light_dimension=100), "'light_dimension' must be in [1, 4]"),
    (dict(randomize="cp"), "unknown 'randomize' 'cp'; accepted values: owen, digits, none"),
    (dict(seed=2.7), "'seed' must be an integer"),
    (dict(table="no_such_table"), "parameter 'table'"),
    (dict(sample_count=0), "'sample_count' must be in"),
    (dict(samples_per_pass=3, sample_count=4), "multiple of 'samples_per_pass'"),
    (dict(mode="multiclass", sample_count=3), "mode 'multiclass' needs a multi-class table"),
    (dict(colour="red"), "unknown parameter(s) ['colour']"),
    (dict(index_scramble="owen"), "unknown 'index_scramble' 'owen'; accepted values: permute, xor, none"),
    (dict(emitter_count=-2), "'emitter_count' must be in [0, 1048576]"),
])
def test_bad_values_raise_at_load_time(tpath, params, message):
    params = {"table": tpath, **params}
    with pytest.raises(RuntimeError) as e:  # Mitsuba's loader wraps the plugin's ValueError
        load(**params)
    assert message in str(e.value), str(e.value)


def test_unreadable_table_file(tmp_path):
    bad = tmp_path / "broken.npz"
    bad.write_bytes(b"PK\x03\x04 definitely not a table")
    with pytest.raises(RuntimeError, match="parameter 'table'.*cannot read table file"):
        load(table=str(bad))


def test_scalar_variant_refuses_clearly(tpath):
    mi.set_variant("scalar_rgb")
    try:
        with pytest.raises(RuntimeError, match="supports the llvm_\\* and cuda_\\* variants"):
            load(table=tpath)
    finally:
        mi.set_variant("llvm_ad_rgb")


# ---- captured structure -------------------------------------------------------------

@pytest.mark.parametrize("scramble", ["none", "permute", "xor"])
def test_progressive_pixels_get_prefixes_of_art_sequences(tpath, scramble):
    """Each (pixel, dimension) receives the first spp samples of one ART sequence: in order
    with index_scramble='none', as a set otherwise (the pairing across dimensions is permuted)."""
    table = art_core.load_table(tpath)
    spp, pixels = 8, 6
    s = load(sample_count=spp, table=tpath, index_scramble=scramble, randomize="none", projections="table")
    dims = capture(s, pixels * spp, ["2d", "2d", "1d", "2d"])
    found, in_order = set(), 0
    for d in (0, 1, 3):
        v = dims[d].reshape(pixels, spp, 2)
        for p in range(pixels):
            hit = find_sequence(table, v[p], ordered=scramble == "none")
            assert hit is not None, f"pixel {p}, dimension {d}: not an ART sequence prefix"
            found.add(hit)
            in_order += find_sequence(table, v[p], ordered=True) is not None
    assert len(found) >= 15  # (pixel, dimension) pairs get their own random sequences
    if scramble == "permute":
        assert in_order < 6  # the order really is permuted
    if scramble == "none":
        assert in_order == 18


@pytest.mark.parametrize("scramble", ["none", "permute"])
def test_1d_dimensions_are_stratified(tpath, scramble):
    """A pixel's spp values of a 1D dimension fill the spp strata; without index scrambling
    every power-of-two prefix does."""
    spp, pixels = 16, 10
    s = load(sample_count=spp, table=tpath, index_scramble=scramble)
    v1, v2 = capture(s, pixels * spp, ["2d", "1d", "1d"])[1:]
    for v in (v1.reshape(pixels, spp), v2.reshape(pixels, spp)):
        for k in ((2, 4, 8, 16) if scramble == "none" else (16,)):
            strata = np.floor(v[:, :k] * k).astype(int)
            assert all(len(set(row)) == k for row in strata)
    # nested scrambling: two 1D dimensions are not a digital shift of one another, with or
    # without the index permutation
    d = np.round((v1 - v2).reshape(pixels, spp) % 1.0, 6)
    assert np.mean([len(np.unique(row)) for row in d]) > 15


def test_passes_continue_the_sequence(tpath):
    spp, pixels = 8, 5
    one = capture(load(sample_count=spp, table=tpath), pixels * spp, ["2d", "2d"])
    s = load(sample_count=spp, samples_per_pass=2, table=tpath)
    assert s.cfg.randomize == "owen"  # passes continue the randomized sequence too
    s.seed(0, pixels * 2)
    passes = []
    for k in range(4):
        if k:
            s.advance()
        s.next_2d()
        b = s.next_2d()
        passes.append(np.stack([b.x.numpy(), b.y.numpy()], -1).reshape(pixels, 2, 2))
    got = np.concatenate(passes, axis=1)
    np.testing.assert_array_equal(got, one[1].reshape(pixels, spp, 2))
    s.advance()
    with pytest.raises(RuntimeError, match="runs past sample_count"):
        s.next_2d()


@pytest.mark.parametrize("k", [4, 9])
def test_tiled_light_group_is_window_times_sequences(tpath, k):
    table = art_core.load_table(tpath)
    i, p, pixels = int(np.sqrt(k)), 4, 3
    s = load(sample_count=p, table=tpath, mode="tiled", light_samples=k, randomize="none", projections="table")
    dims = capture(s, pixels * p, ["2d"] * (1 + k) + ["1d", "2d"])
    light = np.stack(dims[1:1 + k], axis=1).reshape(pixels, p, k, 2)  # pixel, pixel sample, q
    for px in range(pixels):
        cells = np.floor(light[px] * i).astype(int)
        for j in range(p):  # each pixel sample: one point per window tile
            assert len({tuple(c) for c in cells[j]}) == k
        for q in range(k):  # each window tile: p samples of one ART sequence (window symmetry)
            c = cells[:, q]
            assert (c == c[0]).all()
            local = light[px, :, q] * i - c
            assert find_sequence(table, local) is not None
    # dimensions outside the group stay progressive
    outside = dims[-1].reshape(pixels, p, 2)
    assert all(find_sequence(table, outside[px]) is not None for px in range(pixels))
    # windows differ between pixels
    assert len({light[px, 0].tobytes() for px in range(pixels)}) == pixels


def _set_keys(X, Y):
    """One key per set of points (last axis) given by 32-bit digits: their sampler
    positions (the 24 leading digits), sorted."""
    v = np.sort((X.astype(np.int64) >> 8) << 24 | (Y.astype(np.int64) >> 8), axis=-1)
    return [r.tobytes() for r in v.reshape(-1, v.shape[-1])]


@pytest.mark.parametrize("projections", ["nets", "table"])
def test_tiled_window_origins_cover_the_periodic_lattice(tpath, projections):
    """Tiled mode, unrandomized: each pixel's p * k light samples are one i x i window of
    the periodic environment as a set, under one of the 8 symmetries -- identified here
    among every window origin -- and over the pixels the windows start in every row and
    every column of the lattice, with every symmetry (a uniform tile per cell needs all).
    ``nets``: the precomputed window sequences (every ``stride``-th origin, default
    table); ``table``: the windows cut from the periodic environment (a small table)."""
    from art_core.lattice import cell_ids_np
    from art_core.sequence import apply_symmetry_digits_np, prefix_np, window_sequences_np, window_stride
    p, k, i, pixels = 4, 4, 2, 1024
    if projections == "nets":
        t = art_core.load_table(None)
        stride = window_stride(t, p, i)
        W = window_sequences_np(t, p, i, stride).reshape(-1, p * k, 2)       # origin (v, u) -> its p*k points
        rows = -(-t.period // stride)
        desc = {"type": "art_tiled", "randomize": "none"}
    else:
        t = art_core.load_table(tpath)
        rows = t.period
        oy, ox = np.divmod(np.arange(rows * rows), rows)
        wy, wx = np.divmod(np.arange(k), i)
        tile = cell_ids_np(t, ox[:, None] + wx, oy[:, None] + wy, periodic=True)      # (origins, k)
        pts = prefix_np(t, p).astype(np.uint64)[tile]                                 # (origins, k, p, 2)
        cell = np.stack([np.broadcast_to(wx[:, None], (k, p)), np.broadcast_to(wy[:, None], (k, p))], -1)
        W = ((cell.astype(np.uint64) << np.uint64(31)) | (pts >> np.uint64(1))).reshape(-1, p * k, 2)
        desc = {"type": "art_tiled", "randomize": "none", "table": tpath, "projections": "table"}
    where = {}
    for sym in range(8):
        X, Y = apply_symmetry_digits_np(W[..., 0].astype(np.uint32), W[..., 1].astype(np.uint32), sym)
        for origin, key in enumerate(_set_keys(X, Y)):
            where.setdefault(key, set()).add((origin // rows, origin % rows, sym))
    got = light_samples(desc, p, k, pixels=pixels, seed=2).reshape(pixels, p * k, 2)
    digits = np.round(got * 2.0**24).astype(np.uint32) << np.uint32(8)
    found = [where.get(key) for key in _set_keys(digits[..., 0], digits[..., 1])]
    assert all(found), f"{sum(f is None for f in found)} pixels read no window"
    seen = [set().union(*[{o[a] for o in f} for f in found]) for a in (0, 1, 2)]
    assert rows >= 12 and seen == [set(range(rows)), set(range(rows)), set(range(8))], [len(v) for v in seen]


# ---- renders --------------------------------------------------------------------------

def shadow_scene(sampler, integrator="direct", res=24):
    T = mi.ScalarTransform4f
    integ = {"type": integrator}
    if integrator == "direct":
        integ.update(emitter_samples=4, bsdf_samples=0)
    elif integrator in ("path", "prb"):
        integ.update(max_depth=3)
    return mi.load_dict({
        "type": "scene", "integrator": integ,
        "sensor": {"type": "perspective", "fov": 50,
                   "to_world": T().look_at(origin=[0, 3, 3], target=[0, 0, 0], up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": res, "height": res, "rfilter": {"type": "box"}},
                   "sampler": sampler},
        "floor": {"type": "rectangle", "to_world": T().scale(3).rotate([1, 0, 0], -90),
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.5}}},
        "occluder": {"type": "sphere", "radius": 0.4, "center": [0, 0.6, 0]},
        "light": {"type": "rectangle", "to_world": T().translate([0, 2.5, 0]).rotate([1, 0, 0], 90).scale(0.7),
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 8.0}}}})


@pytest.mark.parametrize("desc", [{"type": "art", "mode": "progressive"}, {"type": "art", "mode": "tiled"},
                                  {"type": "art", "mode": "tiled", "projections": "table"},
                                  {"type": "ld_grouped"}])
def test_sampler_seed_and_render_seed_change_the_image_and_repeat_it(tpath, desc):
    """The sampler's 'seed' parameter and the render seed each give another image; the
    same seeds the same image, bit for bit."""
    desc = dict(desc, sample_count=4, light_samples=4, **({"table": tpath} if desc["type"] == "art" else {}))

    def image(sampler_seed, render_seed):
        return mi.render(shadow_scene(dict(desc, seed=sampler_seed)), seed=render_seed).numpy()
    a = image(0, 5)
    assert np.array_equal(a, image(0, 5))
    assert not np.array_equal(a, image(1, 5)) and not np.array_equal(a, image(0, 6))
    assert np.array_equal(image(7, 5), image(7, 5)) and not np.array_equal(image(7, 5), image(8, 5))


def camera_scene(sampler, variant_spectral=False, thinlens=False, shutter=None, k=4):
    """A lit floor under a sphere, seen by a pinhole or thin-lens camera, with an optional
    (open, close) shutter: the camera draws its dimensions before the k emitter samples."""
    T = mi.ScalarTransform4f
    sensor = {"type": "thinlens" if thinlens else "perspective", "fov": 50,
              "to_world": T().look_at(origin=[0, 3, 3], target=[0, 0, 0], up=[0, 1, 0]),
              "film": {"type": "hdrfilm", "width": 12, "height": 12, "rfilter": {"type": "box"}},
              "sampler": sampler}
    if thinlens:
        sensor.update(aperture_radius=0.05, focus_distance=4.2)
    if shutter is not None:
        sensor.update(shutter_open=shutter[0], shutter_close=shutter[1])
    return mi.load_dict({
        "type": "scene", "integrator": {"type": "direct", "emitter_samples": k, "bsdf_samples": 0},
        "sensor": sensor,
        "floor": {"type": "rectangle", "to_world": T().scale(3).rotate([1, 0, 0], -90)},
        "occluder": {"type": "sphere", "radius": 0.4, "center": [0, 0.6, 0]},
        "light": {"type": "rectangle", "to_world": T().translate([0, 2.5, 0]).rotate([1, 0, 0], 90).scale(0.7),
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 8.0}}}})


@pytest.mark.parametrize("variant", ["llvm_ad_rgb", "llvm_ad_spectral"])
@pytest.mark.parametrize("thinlens,shutter,camera_dims", [
    (False, None, 1), (True, None, 2), (False, (0.0, 0.5), 2), (False, (0.3, 0.8), 2),
    (False, (0.5, 0.5), 1), (True, (0.0, 1.0), 3)])
def test_light_dimension_counts_every_camera_sample(tpath, variant, thinlens, shutter, camera_dims):
    """The light group starts after the camera's own draws: the film position, the aperture
    (thin lens), the time (a shutter that stays open), the wavelength (spectral).  A tiled
    sampler resolved to it renders -- its light group sees k consecutive 2D draws, which a
    camera draw inside or before it would break -- and one dimension earlier raises."""
    mi.set_variant(variant)
    try:
        want = camera_dims + (variant == "llvm_ad_spectral")
        desc = {"type": "art_tiled", "table": tpath, "sample_count": 2}
        sc = camera_scene(desc, thinlens=thinlens, shutter=shutter)
        assert mitsuba_art.light_dimension(sc.sensors()[0]) == want
        assert mitsuba_art.check_scene(sc).cfg.light_dimension == want
        assert np.isfinite(mi.render(sc, seed=1).numpy()).all()
        if want > 1:
            early = camera_scene(dict(desc, light_dimension=want - 1, light_samples=4), thinlens=thinlens,
                                 shutter=shutter)
            with pytest.raises(RuntimeError) as e:
                mi.render(early, seed=1)
            chain = [e.value]
            while chain[-1].__cause__ or chain[-1].__context__:
                chain.append(chain[-1].__cause__ or chain[-1].__context__)
            assert any("light group" in str(x) or "more consecutive 2D" in str(x) for x in chain), chain
    finally:
        mi.set_variant("llvm_ad_rgb")


@pytest.mark.parametrize("integrator,mode,k", [("direct", "progressive", 4), ("direct", "tiled", 4),
                                               ("path", "progressive", 1), ("path", "tiled", 1)])
def test_renders_agree_with_independent(tpath, integrator, mode, k):
    """(Under `path` a light group of k > 1 would correlate dimensions of one path: the
    tiled modes are for `direct`, whose k emitter samples are averaged; see check_scene.)"""
    ref = np.mean([mi.render(shadow_scene({"type": "independent", "sample_count": 256}, integrator),
                             seed=100 + i).numpy() for i in range(4)], 0)
    sc = shadow_scene({"type": "art", "sample_count": 16, "table": tpath, "mode": mode,
                       "light_samples": k}, integrator)
    _unbiased_and_better_than_independent(sc, shadow_scene({"type": "independent", "sample_count": 16}, integrator),
                                          ref)


def _unbiased_and_better_than_independent(sc, ind, ref, seeds=8):
    """Renders of ``sc`` over ``seeds`` seeds: finite, their mean image's mean within the
    noise of the reference's (unbiased), and a lower MSE than ``ind``'s at the same budget."""
    means, err, err_ind = [], [], []
    for seed in range(seeds):
        img = mi.render(sc, seed=seed).numpy()
        assert np.all(np.isfinite(img))
        means.append(img.mean())
        err.append(np.mean((img - ref) ** 2))
        err_ind.append(np.mean((mi.render(ind, seed=seed).numpy() - ref) ** 2))
    se = np.std(means, ddof=1) / np.sqrt(len(means))
    assert abs(np.mean(means) - ref.mean()) < 4 * se + 2e-3 * ref.mean(), (np.mean(means), ref.mean(), se)
    assert np.mean(err) < np.mean(err_ind)


def test_multipass_render_equals_single_pass(tpath):
    def scene(spp_pass):
        sc = shadow_scene({"type": "art", "sample_count": 8, "table": tpath, "samples_per_pass": spp_pass})
        return sc
    one = mi.render(scene(8), seed=3).numpy()
    d = {"type": "direct", "emitter_samples": 4, "bsdf_samples": 0, "samples_per_pass": 2}
    sc = scene(2)
    two = mi.render(sc, integrator=mi.load_dict(d), seed=3).numpy()
    np.testing.assert_allclose(two, one, rtol=1e-4, atol=1e-5)


def test_prb_gradients(tpath):
    sc = shadow_scene({"type": "art", "sample_count": 4, "table": tpath}, "prb", res=16)
    params = mi.traverse(sc)
    key = "floor.bsdf.reflectance.value"
    dr.enable_grad(params[key])
    params.update()
    img = mi.render(sc, params, seed=0, spp=4)
    dr.backward(dr.mean(img))
    g = dr.grad(params[key]).numpy()
    assert np.all(np.isfinite(g)) and np.all(g > 0)


def test_spectral_variant(tpath):
    mi.set_variant("llvm_ad_spectral")
    try:
        s = load(table=tpath, mode="tiled", light_samples=4)
        assert s.cfg.light_dimension == 2  # wavelength 1D before the emitter samples
        from helpers import check_unbiased
        check_unbiased(mi, shadow_scene, {"type": "art", "sample_count": 4, "table": tpath, "mode": "tiled",
                                          "light_samples": 4})
    finally:
        mi.set_variant("llvm_ad_rgb")


def test_check_scene(tpath):
    def scene(integ, sensor="perspective", k=4, **kw):
        return mi.load_dict({"type": "scene", "integrator": integ,
                             "sensor": {"type": sensor, **({"aperture_radius": 0.1, "focus_distance": 3}
                                                           if sensor == "thinlens" else {}),
                                        "sampler": {"type": "art", "table": tpath, "mode": "tiled",
                                                    "light_samples": k, **kw}}})
    direct = {"type": "direct", "emitter_samples": 4, "bsdf_samples": 0}
    assert mitsuba_art.check_scene(scene(direct)) is not None
    with pytest.raises(ValueError, match="must equal the direct integrator's emitter_samples"):
        mitsuba_art.check_scene(scene(direct, k=9))
    with pytest.raises(ValueError, match="set light_dimension=2"):
        mitsuba_art.check_scene(scene(direct, sensor="thinlens", light_dimension=1))
    assert mitsuba_art.check_scene(scene(direct, sensor="thinlens")).cfg.light_dimension == 2
    with pytest.raises(ValueError, match="use mode 'progressive'"):
        mitsuba_art.check_scene(scene({"type": "path"}))


def _three_lights(sampler, weights=(1, 1, 1)):
    """A floor under a slab lit by three small area lights (``sampling_weight``s given)."""
    d = {"type": "scene", "integrator": {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0},
         "sensor": {"type": "perspective", "fov": 50,
                    "to_world": mi.ScalarTransform4f().look_at([0, 3, 3], [0, 0, 0], [0, 1, 0]),
                    "film": {"type": "hdrfilm", "width": 24, "height": 24, "rfilter": {"type": "box"}},
                    "sampler": sampler},
         "floor": {"type": "rectangle", "to_world": mi.ScalarTransform4f().rotate([1, 0, 0], -90).scale(3)},
         "slab": {"type": "cube", "to_world": mi.ScalarTransform4f().translate([0, 0.6, 0]).scale([0.4, 0.03, 0.4])}}
    for i, (x, w) in enumerate(zip((-1.0, 0.3, 1.2), weights)):
        d[f"light{i}"] = {"type": "rectangle", "to_world": mi.ScalarTransform4f().translate([x, 2, 0])
                          .rotate([1, 0, 0], 90).scale(0.3 + 0.2 * i),
                          "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 4.0},
                                      "sampling_weight": float(w)}}
    return mi.load_dict(d)


def test_check_scene_counts_the_emitters_picked_uniformly():
    """``emitter_count`` auto: the scene's emitters when Mitsuba picks them uniformly, 1
    with unequal sampling weights (the pick is then not periodic in x); a value given stays."""
    art = {"type": "art", "sample_count": 16}
    assert mitsuba_art.check_scene(_three_lights(art)).cfg.emitter_count == 3
    assert mitsuba_art.check_scene(_three_lights(art)).cfg.split_strata == 16
    assert mitsuba_art.check_scene(_three_lights(art, (1, 2, 1))).cfg.emitter_count == 1
    assert mitsuba_art.check_scene(_three_lights(dict(art, emitter_count=1))).cfg.emitter_count == 1
    assert mitsuba_art.check_scene(_three_lights(dict(art, sample_count=9))).cfg.split_strata == 0   # 3 | 9


def test_three_lights_render_unbiased_and_better_than_independent():
    ref = np.mean([mi.render(_three_lights({"type": "independent", "sample_count": 512}), seed=50 + i).numpy()
                   for i in range(4)], 0)
    sc = _three_lights({"type": "art", "sample_count": 16})
    assert mitsuba_art.check_scene(sc).cfg.split_strata == 16
    _unbiased_and_better_than_independent(sc, _three_lights({"type": "independent", "sample_count": 16}), ref)


def test_mode_aliases_and_auto_light_samples(tpath):
    s = mi.load_dict({"type": "art_tiled", "table": tpath})
    assert s.cfg.mode == "tiled" and s.cfg.light_samples == 0
    s.seed(0, 8)
    with pytest.raises(RuntimeError, match="'light_samples' is auto"):
        s.next_2d()
    sc = shadow_scene({"type": "art_tiled", "sample_count": 4, "table": tpath})
    smp = mitsuba_art.check_scene(sc)
    assert smp.cfg.light_samples == 4 and smp.cfg.window_side == 2 and smp.cfg.light_dimension == 1
    assert np.isfinite(mi.render(sc).numpy()).all()
    with pytest.raises(RuntimeError, match="plugin 'art_tiled' has mode 'tiled'"):
        mi.load_dict({"type": "art_tiled", "table": tpath, "mode": "progressive"})


@pytest.fixture(scope="module")
def mcpath(tmp_path_factory):
    p = tmp_path_factory.mktemp("tables") / "mc4.npz"
    art_core.random_table(5, 2, seed=12, classes=4).save(p)
    return str(p)


def test_multiclass_light_group_is_window_times_classes(mcpath):
    """Pixel sample j takes class j's point in each tile of an i x i window (Fig. 5e)."""
    from mitsuba_art.capture import light_samples
    table = art_core.load_table(mcpath)
    k, p, pixels = 9, 4, 3
    pts = light_samples({"type": "art_multiclass", "table": mcpath, "randomize": "none", "projections": "table"},
                        p, k, pixels=pixels)
    i = 3
    sym_pts = {s: np.stack(apply_symmetry_np(table.points[..., 0], table.points[..., 1], s), -1)
               for s in range(8)}  # (M, C, 2) per symmetry
    for px in range(pixels):
        cells = np.floor(pts[px] * i).astype(int)            # (p, k, 2)
        local = pts[px] * i - cells
        for j in range(p):
            assert len({tuple(c) for c in cells[j]}) == k    # one point per window tile
        for q in range(k):
            assert (cells[:, q] == cells[0, q]).all()        # the same tile for every class
            # the p points are the p classes of one tile, under the window's symmetry
            ok = any(np.abs(sym_pts[s][t] - local[:, q]).max() < 1e-6
                     for s in range(8) for t in range(table.size))
            assert ok, (px, q)


def test_multiclass_rejects_mismatched_counts(mcpath):
    with pytest.raises(RuntimeError, match="'sample_count' must be 4"):
        mi.load_dict({"type": "art_multiclass", "table": mcpath, "sample_count": 2})
    with pytest.raises(RuntimeError, match="needs a square 'light_samples'"):
        mi.load_dict({"type": "art_multiclass", "table": mcpath, "sample_count": 4, "light_samples": 5})
    s = mi.load_dict({"type": "art_multiclass", "table": mcpath, "sample_count": 4})
    with pytest.raises(ValueError, match="'sample_count' must be 4"):
        s.set_sample_count(8)


def test_render_spp_override_keeps_one_pass_per_pixel(tpath):
    """mi.render(scene, spp=N) sets the sample count: the sampler follows with one pass of N,
    so each pixel still gets N samples of its own sequences (not two half-sets)."""
    sc = shadow_scene({"type": "art", "sample_count": 4, "table": tpath})
    for spp in (2, 6, 8):
        img = mi.render(sc, spp=spp, seed=1).numpy()
        s = sc.sensors()[0].sampler()
        assert s.sample_count() == spp and s.cfg.samples_per_pass == spp
        assert np.all(np.isfinite(img))
    s = load(sample_count=4, table=tpath, randomize="none", projections="table")
    s.set_sample_count(8)
    v = capture(s, 3 * 8, ["2d"])[0].reshape(3, 8, 2)
    table = art_core.load_table(tpath)
    assert all(find_sequence(table, v[p]) is not None for p in range(3))
    fixed = load(sample_count=8, samples_per_pass=4, table=tpath)
    with pytest.raises(ValueError, match="multiple of 'samples_per_pass'"):
        fixed.set_sample_count(6)


def test_zsobol_takes_the_film_from_the_scene_and_is_unbiased():
    """``check_scene`` gives ``zsobol`` the film's crop size (a crop window, a non-square film);
    without it a render raises; renders repeat per seed and agree with independent's mean."""
    def scene(sampler, crop=True, res=24):
        if not crop:
            return shadow_scene(sampler, res=res)
        d = {"type": "hdrfilm", "width": 20, "height": 14, "crop_offset_x": 3, "crop_offset_y": 2,
             "crop_width": 13, "crop_height": 9, "rfilter": {"type": "box"}}
        T = mi.ScalarTransform4f
        return mi.load_dict({"type": "scene", "integrator": {"type": "direct", "emitter_samples": 4,
                                                             "bsdf_samples": 0},
                             "sensor": {"type": "perspective", "fov": 50, "film": d, "sampler": sampler,
                                        "to_world": T().look_at(origin=[0, 3, 3], target=[0, 0, 0], up=[0, 1, 0])},
                             "floor": {"type": "rectangle", "to_world": T().scale(3).rotate([1, 0, 0], -90)},
                             "light": {"type": "rectangle", "to_world": T().translate([0, 2.5, 0]).rotate(
                                 [1, 0, 0], 90).scale(0.7), "emitter": {"type": "area",
                                                                        "radiance": {"type": "rgb", "value": 8.0}}}})
    z = {"type": "zsobol", "sample_count": 4}
    sc = scene(z)
    with pytest.raises(RuntimeError):
        mi.render(sc, seed=0)
    assert mitsuba_art.check_scene(sc).cfg.film_width == 13 and sc.sensors()[0].sampler().cfg.film_height == 9
    a = mi.render(sc, seed=0).numpy()
    assert a.shape == (9, 13, 3) and np.array_equal(a, mi.render(sc, seed=0).numpy())
    assert not np.array_equal(a, mi.render(sc, seed=1).numpy())
    full, ind = scene(z, crop=False), scene({"type": "independent", "sample_count": 64}, crop=False)
    mitsuba_art.check_scene(full)
    ref = np.mean([mi.render(ind, seed=100 + i).numpy() for i in range(4)], 0)
    means = [mi.render(full, seed=s).numpy().mean() for s in range(8)]
    se = np.std(means, ddof=1) / np.sqrt(len(means))
    assert abs(np.mean(means) - ref.mean()) < 4 * se + 2e-3 * ref.mean()


@pytest.mark.parametrize("spp,per_pass", [(16, 4), (9, 3)])
def test_paired_counts_work_in_passes_path_prb_and_spectral(tpath, spp, per_pass):
    """The orthogonal-array pairing of later dimensions with the film (N = 4^m over GF(2^m),
    N = s^2 over GF(s)) under passes (the film's cell is re-read in each pass's trace), the
    recorded loops of `path` and `prb`, and a spectral variant."""
    desc = {"type": "art", "sample_count": spp, "table": tpath}
    s = mi.load_dict(desc)
    assert s.cfg.net_orthogonal or s.cfg.orthogonal
    one = mi.render(shadow_scene(desc, res=16), seed=3).numpy()
    d = {"type": "direct", "emitter_samples": 4, "bsdf_samples": 0, "samples_per_pass": per_pass}
    two = mi.render(shadow_scene(dict(desc, samples_per_pass=per_pass), res=16),
                    integrator=mi.load_dict(d), seed=3).numpy()
    np.testing.assert_allclose(two, one, rtol=1e-4, atol=1e-5)
    # path: unbiased against independent sampling at equal spp, over a few seeds
    path = [mi.render(shadow_scene(desc, "path", res=16), seed=i).numpy().mean() for i in range(6)]
    ind = [mi.render(shadow_scene({"type": "independent", "sample_count": 64}, "path", res=16),
                     seed=50 + i).numpy().mean() for i in range(6)]
    assert abs(np.mean(path) - np.mean(ind)) < 4 * np.std(ind, ddof=1) / np.sqrt(6) + 2e-3 * np.mean(ind)
    sc = shadow_scene(desc, "prb", res=16)
    params = mi.traverse(sc)
    key = "floor.bsdf.reflectance.value"
    dr.enable_grad(params[key])
    params.update()
    dr.backward(dr.mean(mi.render(sc, params, seed=0, spp=spp)))
    assert np.all(np.isfinite(dr.grad(params[key]).numpy()))
    mi.set_variant("llvm_ad_spectral")
    try:
        img = mi.render(shadow_scene(desc, res=16), seed=0).numpy()
        assert np.all(np.isfinite(img)) and img.mean() > 0
    finally:
        mi.set_variant("llvm_ad_rgb")


@pytest.mark.parametrize("desc,attr,value", [
    ({"type": "art", "sample_count": 16, "light_samples": 1}, "emitter_count", 3),
    ({"type": "art", "sample_count": 9, "light_samples": 1}, "emitter_count", 2),
    ({"type": "art_tiled", "sample_count": 4, "light_samples": 4}, "emitter_count", 3),
    ({"type": "art_tiled", "sample_count": 4, "light_samples": 4}, "light_samples", 16)])
def test_a_configuration_changed_after_loading_draws_as_if_loaded_so(desc, attr, value):
    """check_scene resolves the emitters and the light group after the sampler is made (and
    may have drawn): the next seed draws what a sampler loaded with that value draws."""
    s = mi.load_dict(desc)
    s.seed(3, 16 * 4)
    s.next_2d()
    if attr == "light_samples":
        s.cfg.set_light_samples(value)
    else:
        setattr(s.cfg, attr, value)
    fresh = mi.load_dict(dict(desc, **{attr: value}))
    if attr == "emitter_count":
        assert s.cfg.split_strata > 0
    draws = []
    for sampler in (s, fresh):
        sampler.seed(3, 16 * 4)
        draws.append([np.array(sampler.next_2d()) for _ in range(3)])
    for a, b in zip(*draws):
        np.testing.assert_array_equal(a, b)
