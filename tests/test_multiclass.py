"""Multi-class tables (paper §4.1 "Multi-class blue noise", §5.1 Fig. 5): build, invariants,
optimizer quality, shipped tables and their lookup by the Fig. 5 / study scripts."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from art_core import load_table, tables
from art_core.build import MULTICLASS_DEFAULTS, SHIPPED, build, multiclass_min_distance
from art_core.optimize import HEX_SPACING, Environment, Optimizer
from art_core.table import TableError

FAST_MC = dict(n=5, ratio=2, rho=1, iterations=3, classes=3, refine_sigmas=(0.3,), refine_sweeps=1,
               hinge_sweeps=1, polish_threshold=0, cycles=1, final_passes=1, progress=False)


@pytest.fixture(scope="module")
def mc_built():
    return build("test_mc3_n5", seed=5, **FAST_MC)


def test_multiclass_build_is_valid_and_deterministic(mc_built):
    t = mc_built.table
    assert t.problems() == [] and t.classes == 3 and t.points.shape == (144, 3, 2)
    assert np.all((t.points >= 0) & (t.points < 1))
    d = np.linalg.norm(t.points[:, :, None] - t.points[:, None, :], axis=-1)
    assert d[:, [0, 0, 1], [1, 2, 2]].min() > 0          # classes of one tile are distinct
    par = t.provenance["parameters"]
    assert par["classes"] == 3 and par["union_step"] == MULTICLASS_DEFAULTS["union_step"]
    fin = t.provenance["history"]["final"]
    assert len(fin["class_min_distance"]) == 3 and fin["union_min_distance"] > 0
    assert build("test_mc3_n5", seed=5, **FAST_MC).table.checksum() == t.checksum()


def test_multiclass_table_with_shared_points_is_rejected(mc_built):
    t = mc_built.table
    bad = type(t)(name="bad", n=t.n, ratio=t.ratio, points=t.points.copy(), children=t.children,
                  order=t.order, periodic_ids=t.periodic_ids, provenance={})
    bad.points[7, 2] = bad.points[7, 1]
    with pytest.raises(TableError, match="classes"):
        bad.validate()


def _union_md(env, p):
    return multiclass_min_distance(env, p)


def test_multiclass_optimizer_deterministic_and_beats_white_noise():
    env, C = Environment(5, 1), 3
    opt = Optimizer(env, classes=C)

    def run(seed):
        rng = np.random.default_rng(seed)
        p = rng.random((env.M, C, 2))
        for _ in range(3):
            p, _ = opt.sweep(p, rng, group="class")
            p, _ = opt.sweep(p, rng, group="union", step_scale=0.5)
        return p

    p = run(2)
    assert np.array_equal(p, run(2))
    white = np.random.default_rng(2).random((env.M, C, 2))
    for c in range(C):
        assert env.min_distance(p[:, c]) > 2 * env.min_distance(white[:, c])
        assert env.min_distance(p[:, c]) > 0.3
    assert _union_md(env, p) > 2 * _union_md(env, white)
    # the union pass, on its own, improves the union's mean spacing
    pos = np.concatenate([env.positions(p[:, c]) for c in range(C)])
    q, _ = opt.sweep(p, np.random.default_rng(0), group="union")
    posq = np.concatenate([env.positions(q[:, c]) for c in range(C)])
    nn = lambda x: cKDTree(x, boxsize=env.P).query(x, k=2)[0][:, 1].mean() / HEX_SPACING  # noqa: E731
    assert nn(posq) >= nn(pos) - 1e-9


def test_multiclass_arguments_are_validated():
    env = Environment(5, 1)
    opt = Optimizer(env, classes=2)
    p = np.random.default_rng(0).random((env.M, 2, 2))
    for bad in (0.0, 1.5, True):
        with pytest.raises(ValueError, match="step_scale"):
            opt.sweep(p, np.random.default_rng(0), step_scale=bad)
    with pytest.raises(ValueError, match="frozen"):
        opt.sweep(p, np.random.default_rng(0), frozen=(2,))
    with pytest.raises(ValueError, match="classes > 1"):
        build("x", n=5, rho=1, union_step=0.5, progress=False)
    with pytest.raises(ValueError, match="union_step"):
        build("x", n=5, rho=1, classes=2, union_step=0.0, progress=False)
    with pytest.raises(ValueError, match="final_passes"):
        build("x", n=5, rho=1, classes=2, final_passes=-1, progress=False)


MC_SHIPPED = sorted(k for k, v in SHIPPED.items() if v.get("classes", 1) > 1)


def test_multiclass_tables_are_shipped_for_c4_and_more():
    assert "art_mc4_n15" in MC_SHIPPED and len(MC_SHIPPED) >= 2
    assert [t for t in tables() if t.startswith("art_mc4_")] == ["art_mc4_n15"]   # fig5_partition's lookup


@pytest.mark.parametrize("name", MC_SHIPPED)
def test_shipped_multiclass_table(name):
    t = load_table(name)  # verifies the checksum and every invariant
    spec = SHIPPED[name]
    assert t.classes == spec["classes"] and name.startswith(f"art_mc{t.classes}_n{t.n}")
    assert (t.m, t.period) == (44, 48)
    fin = t.provenance["history"]["final"]
    assert min(fin["class_min_distance"]) > 0.3 and fin["min_distance"] >= 0.6
    if t.classes > 4:  # no quadrant strata (one per class): the union polish alone
        assert not spec.get("stratify") and fin["union_min_distance"] > 0.2
        return
    assert spec.get("stratify") and fin["union_min_distance"] > 0.3     # union polish: no near-collisions
    q = np.floor(t.points * 2).astype(int) @ np.array([1, 2])           # one class per quadrant
    assert all(len(set(row)) == t.classes for row in q)


def test_union_polish_separates_classes_and_keeps_strata():
    from art_core.optimize import quadrant_strata, union_polish
    env, C = Environment(5, 1), 4
    p = np.random.default_rng(3).random((env.M, C, 2))
    lo = quadrant_strata(p)
    assert np.array_equal(lo[:, 0], np.floor(p[:, 0] * 2) / 2)
    assert all(len({tuple(x) for x in row}) == C for row in lo)
    q = union_polish(env, p, strata=lo, iterations=50)
    assert np.array_equal(q, union_polish(env, p, strata=lo, iterations=50))   # deterministic
    assert np.array_equal(q[:, 0], p[:, 0])                                     # class 0 frozen
    assert np.all((q >= lo) & (q < lo + 0.5))
    assert _union_md(env, q) > 2 * _union_md(env, p)
    two = quadrant_strata(p[:, :2])
    assert np.allclose(two[:, 0] + two[:, 1], 0.5)                              # diagonal quadrants


def test_study_lookup_finds_the_c4_table():
    pytest.importorskip("mitsuba")
    from softshadow import study
    assert study._multiclass_table(4) == "art_mc4_n15"
    assert study._multiclass_table(2) == "art_mc2_n15"


@pytest.mark.parametrize("c", [2, 4, 8, 16, 64])
def test_the_mode_takes_its_table_and_renders_at_every_shipped_class_count(c):
    """``art_multiclass`` with ``sample_count`` = c loads (Mitsuba's construction with that
    count: ``sample_count()`` unchanged), takes the c-class table, and renders a scene
    unbiased (against ``independent``), each seed its own image; another count names the
    shipped class counts."""
    mi = pytest.importorskip("mitsuba")
    mi.set_variant("llvm_ad_rgb")
    import mitsuba_art
    s = mi.load_dict({"type": "art_multiclass", "sample_count": c, "light_samples": 4})
    assert s.sample_count() == c and s.cfg.table.classes == c
    T = mi.ScalarTransform4f
    scene_desc = {"type": "scene", "integrator": {"type": "direct", "emitter_samples": 4, "bsdf_samples": 0},
                          "sensor": {"type": "perspective", "fov": 50,
                                     "film": {"type": "hdrfilm", "width": 8, "height": 6, "rfilter": {"type": "box"}},
                                     "sampler": {"type": "art_multiclass", "sample_count": c},
                                     "to_world": T().look_at(origin=[0, 3, 3], target=[0, 0, 0], up=[0, 1, 0])},
                          "floor": {"type": "rectangle", "to_world": T().scale(3).rotate([1, 0, 0], -90)},
                          "light": {"type": "rectangle", "to_world": T().translate([0, 2.5, 0]).rotate([1, 0, 0], 90),
                                    "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 8.0}}}}
    scene = mi.load_dict(scene_desc)
    mitsuba_art.check_scene(scene)

    def make(desc):
        d = {k: v for k, v in dict(scene_desc, sensor=dict(scene_desc["sensor"], sampler=desc)).items()}
        sc = mi.load_dict(d)
        mitsuba_art.check_scene(sc)
        return sc
    from helpers import check_unbiased
    check_unbiased(mi, make, {"type": "art_multiclass", "sample_count": c})
    with pytest.raises(RuntimeError, match="multi-class table has 32 classes"):
        mi.load_dict({"type": "art_multiclass", "sample_count": 32, "light_samples": 4})
