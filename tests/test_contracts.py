"""Contracts users rely on: Mitsuba's sampler contracts (clone/fork, re-seeding without
recompilation, uniform wavefront samples), the Dr.Jit descent inside the renderer,
gradients, importance sampling, table validation, lattices at large coordinates."""
import numpy as np
import pytest

import art_core
from art_core.sequence import sample_np

mi = pytest.importorskip("mitsuba")
import drjit as dr  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def variant():
    mi.set_variant("llvm_ad_rgb")


@pytest.fixture(scope="module")
def tpath(tmp_path_factory):
    p = tmp_path_factory.mktemp("tables") / "small.npz"
    art_core.random_table(5, 2, seed=11).save(p)
    return str(p)


SAMPLERS = [{"type": "art"}, {"type": "art", "index_scramble": "xor"}, {"type": "art_tiled", "light_samples": 4},
            {"type": "art_multiclass", "light_samples": 4}, {"type": "ld_grouped", "light_samples": 4},
            {"type": "zsobol"}, {"type": "art_screen"}, {"type": "art_tiled_screen", "light_samples": 4}]


def _film(desc, pixels):
    """``desc`` with the square film of ``pixels`` pixels that ``zsobol`` and the screen-space
    ``art`` samplers need to number their lanes."""
    side = int(np.sqrt(pixels))
    screen = desc["type"] == "zsobol" or desc["type"].endswith("_screen")
    return dict(desc, film_width=side, film_height=side) if screen else desc


def draws(s, kinds):
    out = []
    for k in kinds:
        v = s.next_2d() if k == "2d" else s.next_1d()
        out.append(np.array(v))
    return out


@pytest.mark.parametrize("desc", SAMPLERS, ids=lambda d: "-".join(map(str, d.values())))
def test_clone_and_fork_after_seed_and_advance(desc):
    """A clone continues exactly where the original is (same pass, same dimension); a
    fork is a fresh sampler of the same configuration."""
    s = mi.load_dict(dict(_film(desc, 16), sample_count=4, samples_per_pass=2))
    s.seed(3, 2 * 16)
    draws(s, ["2d", "2d"])
    s.advance()
    draws(s, ["2d"])
    c = s.clone()
    assert c.sample_count() == 4 and c.cfg.samples_per_pass == 2
    rest = ["2d"] * 4 + ["1d", "2d"]        # the light group (dimensions 1-4), then a 1D and a 2D
    for a, b in zip(draws(s, rest), draws(c, rest)):
        np.testing.assert_array_equal(a, b)
    f = s.fork()
    assert f.sample_count() == 4
    f.seed(3, 2 * 16)
    s.seed(3, 2 * 16)
    np.testing.assert_array_equal(draws(f, ["2d"])[0], draws(s, ["2d"])[0])
    # the clone is independent of the original afterwards
    s.seed(4, 2 * 16)
    assert c._pass == 1


@pytest.mark.parametrize("desc", SAMPLERS, ids=lambda d: "-".join(map(str, d.values())))
def test_reseeding_does_not_recompile(desc):
    """Like Mitsuba's own samplers, a new seed reuses the kernel (the seed is a JIT value)."""
    s = mi.load_dict(dict(_film(desc, 64), sample_count=4))

    def run(seed):
        s.seed(seed, 4 * 64)
        p = s.next_2d() + s.next_2d()
        dr.eval(p)
        return p

    run(0)
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()  # clear
        run(1)
        hist = [h for h in dr.kernel_history() if h["type"] == dr.KernelType.JIT]
        assert hist and all(h["cache_hit"] for h in hist), hist
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)


@pytest.mark.parametrize("desc", [{"type": "art"}, {"type": "art", "index_scramble": "xor"},
                                  {"type": "zsobol", "film_width": 8, "film_height": 8}])
def test_every_dimension_runs_the_same_kernel(desc):
    """Outside the light group, the dimension is a kernel parameter: drawing dimension
    after dimension (each evaluated on its own) runs the same kernels -- the draw, and for
    ``art`` the per-pixel keys -- not new ones per call."""
    s = mi.load_dict(dict(desc, sample_count=4))
    s.seed(0, 4 * 64)
    for _ in range(3):
        dr.eval(s.next_2d())
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()  # clear
        for _ in range(4):
            dr.eval(s.next_2d())
        hist = [h["hash"] for h in dr.kernel_history() if h["type"] == dr.KernelType.JIT]
        per_call = len(hist) // 4
        assert len(hist) == 4 * per_call and per_call == (2 if desc["type"] == "art" else 1), hist
        assert all(hist[i * per_call:(i + 1) * per_call] == hist[:per_call] for i in range(4)), hist
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)


@pytest.mark.parametrize("desc", SAMPLERS, ids=lambda d: "-".join(map(str, d.values())))
def test_wavefront_samples_are_uniform(desc):
    """Mitsuba's check on wavefront samples: over many pixels every dimension's samples
    fill a histogram evenly (chi-square over 10 x 10 bins)."""
    s = mi.load_dict(dict(_film(desc, 4096), sample_count=4))
    s.seed(0, 4 * 4096)
    for _ in range(1 + 4):
        p = np.array(s.next_2d())
        h, _, _ = np.histogram2d(p[0], p[1], bins=10, range=[[0, 1], [0, 1]])
        e = p.shape[1] / 100
        chi2 = ((h - e) ** 2 / e).sum()
        assert chi2 < 99 + 5 * np.sqrt(2 * 99), chi2


def test_descent_inside_the_renderer_equals_the_reference(tpath, monkeypatch):
    """With the precomputed prefix disabled the renderer runs Algorithm 2's Dr.Jit
    descent; its samples equal the NumPy reference (in every dimension, both paths)."""
    from art_core.device import DeviceTable
    table = art_core.load_table(tpath)
    monkeypatch.setattr(DeviceTable, "PREFIX_LIMIT", 0)
    # device copies made anew, without the prefix
    monkeypatch.setattr(art_core.table, "_DERIVED", __import__("weakref").WeakKeyDictionary())
    spp, pixels = 16, 4
    s = mi.load_dict({"type": "art", "sample_count": spp, "table": tpath, "randomize": "none",
                      "index_scramble": "none"})
    s.seed(0, spp * pixels)
    v = np.array(s.next_2d()).T.reshape(pixels, spp, 2)
    ref = np.stack([sample_np(table, t, np.arange(spp), sy) for t in range(table.size) for sy in range(8)])
    for px in range(pixels):
        assert np.abs(ref - v[px][None]).max(axis=(1, 2)).min() < 2e-6


def test_symbolic_descent_while_loop_equals_reference(tpath):
    """sample() without a depth runs the recorded while_loop over indices of any size."""
    t = art_core.load_table(tpath)
    rng = np.random.default_rng(1)
    tile, idx = rng.integers(0, t.size, 2000), rng.integers(0, 2**32, 2000, dtype=np.int64)
    got = art_core.sample(t, mi.UInt32(tile.astype(np.uint32)), mi.UInt32(idx.astype(np.uint32)))
    np.testing.assert_allclose(np.array(got).T, sample_np(t, tile, idx), atol=2e-7)


def test_sample_refuses_tiles_and_classes_past_the_table(tpath):
    t = art_core.load_table(tpath)
    with pytest.raises(ValueError, match=r"tile .* must be in \[0, 144\)"):
        art_core.sample(t, mi.UInt32([0, 144]), mi.UInt32([0, 1]))
    with pytest.raises(ValueError, match=r"cls must be in \[0, 1\)"):
        art_core.sample(t, mi.UInt32([0]), mi.UInt32([0]), cls=1)
    with pytest.raises(ValueError, match="symmetry must be in"):
        art_core.sample(t, mi.UInt32([0]), mi.UInt32([0]), mi.UInt32([8]))
    with pytest.raises(ValueError, match=r"cls must be in \[0, 1\)"):
        art_core.lattice(t, mi.UInt32([0]), mi.UInt32([0]), cls=2)


def test_errors_that_say_what_to_do(tpath):
    s = mi.load_dict({"type": "art", "table": tpath})
    with pytest.raises(ValueError, match="'sample_count' must be >= 1"):
        s.set_sample_count(0)
    with pytest.raises(ValueError, match="'wavefront_size' must be >= 1"):
        s.seed(0, 0)
    with pytest.raises(RuntimeError, match="mode 'multiclass' takes one pixel sample per class.*art_mc2_n15"):
        mi.load_dict({"type": "art_multiclass", "sample_count": 1})
    m = mi.load_dict({"type": "art", "mode": "multiclass", "sample_count": 2, "light_samples": 4})
    assert m.cfg.table.classes == 2                          # the matching shipped table
    m.set_sample_count(4)
    assert m.cfg.table.classes == 4                          # and it follows the sample count


def test_tampered_table_file_is_named_by_its_path(tmp_path, tpath):
    t = art_core.load_table(tpath)
    bad = art_core.Table(t.name, t.n, t.ratio, t.points.copy(), t.children, t.order, t.periodic_ids,
                         t.provenance)
    path = tmp_path / "tampered.npz"
    t.save(path)
    import zipfile
    with zipfile.ZipFile(path) as z:
        entries = {n: z.read(n) for n in z.namelist()}
    buf = __import__("io").BytesIO()
    p = bad.points
    p[3, 0, 0] = -0.25
    np.lib.format.write_array(buf, p)
    entries["points.npy"] = buf.getvalue()
    with zipfile.ZipFile(path, "w") as z:
        for n, b in entries.items():
            z.writestr(n, b)
    with pytest.raises(art_core.TableError, match=str(path)):
        art_core.load_table(path)


def test_validate_rejects_negative_coordinates(tpath):
    t = art_core.load_table(tpath)
    p = t.points.copy()
    p[5, 0, 1] = -0.25
    bad = art_core.Table(t.name, t.n, t.ratio, p, t.children, t.order, t.periodic_ids)
    assert any("outside [0,1)^2" in m for m in bad.problems())


def test_shipped_tables_load_once_and_are_read_only():
    a, b = art_core.load_table(), art_core.load_table(art_core.tables()[0])
    assert a is b and not a.points.flags.writeable
    with pytest.raises(ValueError):
        a.points[0, 0, 0] = 0.5


def test_two_hundred_samplers_do_not_leak():
    """Fresh samplers (construct, seed, next_2d) free their device tables: RSS stays flat."""
    import gc

    def rss_mb():
        with open("/proc/self/status") as f:
            return next(int(line.split()[1]) for line in f if line.startswith("VmRSS")) / 1024

    def one():
        s = mi.load_dict({"type": "art_tiled", "sample_count": 4, "light_samples": 4})
        s.seed(0, 256)
        dr.eval(s.next_2d())

    for _ in range(20):
        one()
    gc.collect()
    before = rss_mb()
    for _ in range(200):
        one()
    gc.collect()
    assert rss_mb() - before < 25


def test_lattice_ids_at_large_coordinates(small_table, llvm):
    """Dr.Jit lattice IDs equal the reference above 2^24 and up to 2^32 - 1."""
    from art_core.lattice import cell_ids, cell_ids_np
    for lo in (2**24 - 50, 2**31 - 50, 2**32 - 200):
        X = np.arange(lo, min(lo + 200, 2**32), dtype=np.int64)
        Y = X[::-1].copy()
        got = cell_ids(small_table, llvm.UInt32(X.astype(np.uint32)), llvm.UInt32(Y.astype(np.uint32)))
        np.testing.assert_array_equal(np.array(got), cell_ids_np(small_table, X, Y))


def test_prb_gradient_matches_finite_differences(tpath):
    """d(mean image)/d(floor albedo) under `prb` with the art sampler, against a central
    difference of two renders with the same seed (the image is linear in the albedo)."""
    from test_plugin import shadow_scene
    sc = shadow_scene({"type": "art", "sample_count": 16, "table": tpath}, "prb", res=16)
    params = mi.traverse(sc)
    key = "floor.bsdf.reflectance.value"
    base = mi.Color3f(params[key])
    dr.enable_grad(params[key])
    params.update()
    img = mi.render(sc, params, seed=0, spp=16)
    dr.backward(dr.mean(img, axis=None))
    g = np.array(dr.grad(params[key])).ravel()
    h, vals = 0.05, []
    for sgn in (1, -1):
        params[key] = base + sgn * h
        params.update()
        vals.append(np.array(mi.render(sc, params, seed=0, spp=16), dtype=np.float64))
    fd = np.array([(vals[0][..., c] - vals[1][..., c]).mean() / (2 * h) for c in range(3)]) / 3
    np.testing.assert_allclose(g, fd, rtol=0.05, atol=1e-4)


@pytest.mark.parametrize("n", [0.6, 1.5, 2.5])
@pytest.mark.parametrize("kind", ["constant", "steep"])
def test_importance_sampling_unbiased_at_small_non_integer_budgets(table2, n, kind):
    """The random threshold offset makes the expected count exact even when K f is about
    one sample per tile: mean area estimate 1 (a fixed offset of 1/2 gives 1.68 / 0.67 /
    0.79 at n = 0.6 / 1.5 / 2.5 on the constant density)."""
    from art_core.adaptive import Density, importance_sample
    f = (lambda x, y: 1.0 + 0 * x) if kind == "constant" else (lambda x, y: np.exp(4 * x))
    d = Density(f)
    area = np.array([importance_sample(d, n, table=table2, seed=s).weights.sum() for s in range(400)])
    se = area.std(ddof=1) / np.sqrt(len(area))
    assert abs(area.mean() - 1) < 4 * se + 0.01, (area.mean(), se)


def test_multiclass_build_union_polish_improves_the_union():
    """The build's union polish is not a no-op: with it the union of the classes is better
    spread than without, every class kept in its quadrant."""
    from art_core.build import build, multiclass_min_distance
    from art_core.optimize import Environment
    common = dict(n=5, ratio=2, rho=1, seed=2, classes=4, iterations=2, refine_sigmas=(0.3,), refine_sweeps=1,
                  hinge_sweeps=1, polish_threshold=0, cycles=1, final_passes=1, stratify=True, progress=False)
    off = build("mc_off", **common, union_polish_iterations=0)
    on = build("mc_on", **common, union_polish_iterations=100)
    env = Environment(5, 1)
    assert multiclass_min_distance(env, on.table.points) > multiclass_min_distance(env, off.table.points)
