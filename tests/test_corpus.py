"""The scene corpus and the generalization study: the corpus is what its manifest says,
every scene renders, the statistics pick the right peer, and a small study runs end to end
and resumes from its stored cells."""
import json
from pathlib import Path

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")
import mitsuba_art  # noqa: E402,F401
from softshadow import corpus  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def test_the_corpus_has_two_fixed_halves_and_the_settings_it_promises():
    entries = corpus.load_corpus()
    scenes = {h: {e.scene for e in entries if e.half == h} for h in corpus.HALVES}
    assert not scenes["tuning"] & scenes["validation"]
    assert len(scenes["tuning"] | scenes["validation"]) >= 16
    every = scenes["tuning"] | scenes["validation"]
    with_path = {e.scene for e in entries if e.setting == "path"}
    assert 3 * len(with_path) >= len(every)
    assert len({e.scene for e in entries if e.setting == "spectral" and e.half == "validation"}) >= 2
    # the study's five scenes are tuning scenes: the validation half is new to every design
    assert {p.name for p in scenes["tuning"]} >= {"bars.xml", "box_room.xml", "several_lights.xml", "slanted.xml",
                                                  "small_light.xml"}


def test_a_bad_manifest_is_refused_by_name(tmp_path):
    bad = tmp_path / "corpus.json"
    bad.write_text(json.dumps({"tuning": {}, "validation": {"nope.xml": ["direct"]}}))
    with pytest.raises(ValueError, match="scene 'nope.xml' of the validation half does not exist"):
        corpus.load_corpus(bad)
    (tmp_path / "a.xml").write_text("<scene/>")
    bad.write_text(json.dumps({"tuning": {"a.xml": ["rgb"]}, "validation": {}}))
    with pytest.raises(ValueError, match="unknown setting 'rgb'; accepted: direct, path, spectral"):
        corpus.load_corpus(bad)
    bad.write_text(json.dumps({"tuning": {}}))
    with pytest.raises(ValueError, match="no 'validation' half"):
        corpus.load_corpus(bad)


def test_the_environment_map_is_what_its_script_writes(tmp_path):
    import importlib.util
    spec = importlib.util.spec_from_file_location("make_sky", ROOT / "scenes/corpus/assets/make_sky.py")
    make = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make)
    make.write_pfm(tmp_path / "sky.pfm", make.sky())
    assert (tmp_path / "sky.pfm").read_bytes() == (ROOT / "scenes/corpus/assets/sky.pfm").read_bytes()


@pytest.mark.parametrize("entry", corpus.load_corpus(), ids=lambda e: e.name)
def test_every_entry_renders_with_art_and_a_builtin(entry):
    mi.set_variant(corpus.VARIANT[entry.setting])
    for sampler in ("art", "independent"):
        scene = corpus.load(entry, sampler, 4, 8)
        img = np.array(corpus.render(scene, 0, corpus.integrator(entry, scene, 3))[0])
        assert img.shape == (8, 8, 3) and np.isfinite(img).all() and img.mean() > 0, (entry.name, sampler)


def _cell(sampler, count, mse, se=0.0, scene="s", half="validation"):
    return corpus.Cell(half, scene, "direct", sampler, count, mse, se, 0.0, 0.0, 0.0)


def test_ratios_take_the_best_builtin_that_renders_the_count():
    cells = [_cell("art", 16, 1.0, 0.01), _cell("independent", 16, 4.0), _cell("multijitter", 16, 1.25, 0.01),
             _cell("art_index_xor", 16, 2.0), _cell("ldsampler", 16, 0.5, scene="other")]
    (r,) = [x for x in corpus.ratios(cells) if x.scene == "s"]
    assert (r.against, r.ratio) == ("multijitter", 0.8)          # an ablation is no peer
    assert r.stderr == pytest.approx(0.8 * np.hypot(0.01, 0.008))
    assert not r.loses
    lose = corpus.ratios([_cell("art", 4, 1.2, 0.01), _cell("stratified", 4, 1.0, 0.01)])[0]
    assert lose.loses and lose.against == "stratified"
    tie = corpus.ratios([_cell("art", 4, 1.02, 0.02), _cell("stratified", 4, 1.0, 0.02)])[0]
    assert not tie.loses                                         # within two standard errors
    (ab,) = corpus.ratios(cells, "art_index_xor", "art")
    assert ab.ratio == 2.0
    s = corpus.summary(corpus.ratios(cells + [_cell("art", 4, 1.2, 0.01), _cell("stratified", 4, 1.0, 0.01)]))
    assert s["validation"]["geomean"] == pytest.approx(np.sqrt(0.8 * 1.2)) and len(s["validation"]["losses"]) == 1


def test_config_refuses_what_it_cannot_run(tmp_path):
    for kw, msg in (({"samplers": ("bogus",)}, "samplers: unknown"), ({"halves": ()}, "halves: unknown"),
                    ({"counts": (0,)}, "counts must be integers"), ({"seeds": 1}, "seeds must be an integer >= 2"),
                    ({"out": "/proc/art"}, "cannot be made")):
        with pytest.raises(ValueError, match=msg):
            corpus.CorpusConfig(**{"out": str(tmp_path / "o"), "cache": str(tmp_path / "c"), **kw})


def test_a_small_study_runs_writes_and_resumes(tmp_path, monkeypatch):
    cfg = corpus.CorpusConfig(scenes=("thin_rods",), settings=("direct",), counts=(4, 16), seeds=2, res=8,
                              ref_spp=16, ref_passes=2, samplers=("art", "independent", "orthogonal"),
                              out=str(tmp_path / "out"), cache=str(tmp_path / "cache"))
    cells = corpus.run(cfg)
    assert {(c.sampler, c.count) for c in cells} == {("art", 4), ("art", 16), ("independent", 4),
                                                     ("independent", 16), ("orthogonal", 4)}   # orthogonal rounds 16
    assert all(c.mse > 0 and c.half == "validation" for c in cells)
    md = corpus.write(cfg, cells)
    out = Path(cfg.out)
    assert {p.name for p in out.iterdir()} >= {"cells.csv", "ratios.csv", "summary.json", "summary.md", "summary.png"}
    assert "## Validation half" in md.read_text()
    monkeypatch.setattr(corpus, "render_cell", lambda *a: pytest.fail("rendered again"))
    again = corpus.run(cfg)                                    # the stored cells, same key
    assert [c.mse for c in again] == [c.mse for c in cells]
    readme = tmp_path / "README.md"
    readme.write_text("a\n<!-- corpus:begin -->\nold\n<!-- corpus:end -->\nb\n")
    (tmp_path / "docs").mkdir()
    corpus.update_readme(readme, cells, md)
    text = readme.read_text()
    assert "old" not in text and "validation half" in text and text.startswith("a\n") and text.endswith("b\n")
    assert (tmp_path / "docs" / "corpus_results.md").is_file() and (tmp_path / "docs" / "corpus_ratios.png").is_file()


def test_a_run_without_ablations_keeps_the_last_ablation_tables():
    """docs/corpus_results.md keeps each half's ablation table, marked as carried over,
    when a run has none; a run with its own replaces them."""
    def doc(tag, ablation):
        out = ["# Study", ""]
        for half in ("Validation", "Tuning"):
            out += [f"## {half} half", "", f"{tag} {half} table", ""]
            if ablation:
                out += [f"### Ablation ({half.lower()}): MSE", "", f"{tag} {half} ablation", ""]
        return "\n".join(out + ["## Screen-space error (validation half): `art_keys`", "", f"{tag} screen", ""])
    old, new = doc("old", True), doc("new", False)
    out = corpus.carry_ablations(new, old)
    assert out.count(corpus.CARRIED) == 2 and "old" not in out.replace("old Validation ablation", "").replace(
        "old Tuning ablation", "")
    v, t, sc = (out.index(x) for x in ("old Validation ablation", "old Tuning ablation", "new screen"))
    assert out.index("new Validation table") < v < out.index("## Tuning half") < t < sc   # each in its half
    again = corpus.carry_ablations(new, out)                      # carried twice: marked once
    assert again.count(corpus.CARRIED) == 2 and again.count("old Tuning ablation") == 1
    assert corpus.carry_ablations(doc("mine", True), old) == doc("mine", True)
    assert corpus.carry_ablations(new, "") == new


def test_stored_cells_are_keyed_by_the_shipped_tables_too(tmp_path, monkeypatch):
    """code_digest covers the sampler's code, its JSON and its tables (.npz): a table that
    changes makes the stored cells stale; other files do not."""
    import shutil
    for folder in ("art_core", "plugin"):
        shutil.copytree(ROOT / folder, tmp_path / folder, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(corpus, "ROOT", tmp_path)
    base = corpus.code_digest()
    table = next((tmp_path / "art_core" / "tables").glob("*.npz"))
    table.write_bytes(table.read_bytes() + b"\0")
    after = corpus.code_digest()
    assert after != base
    (tmp_path / "art_core" / "notes.txt").write_text("not code")
    assert corpus.code_digest() == after


def test_full_means_the_ablations_and_at_least_24_seeds(monkeypatch):
    """``generalize.py --full``: the ablations and max(--seeds, 24) seeds (the config it runs)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("generalize", ROOT / "scripts" / "generalize.py")
    generalize = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generalize)
    seen = []

    class Stop(Exception):
        pass

    def run(cfg, progress=None):
        seen.append(cfg)
        raise Stop
    monkeypatch.setattr(corpus, "run", run)
    for argv, seeds in ((["--full"], 24), (["--full", "--seeds", "32"], 32), (["--seeds", "4"], 4)):
        with pytest.raises(Stop):
            generalize.main(argv + ["--scenes", "thin_rods", "--counts", "4"])
        assert seen[-1].seeds == seeds and seen[-1].ablations == ("--full" in argv)


def test_each_reference_setting_has_its_own_cache_file(tmp_path):
    """A reference rendered at one resolution, budget or path depth is never reused at another."""
    import dataclasses
    cfg = corpus.CorpusConfig(scenes=("box_room",), out=str(tmp_path / "o"), cache=str(tmp_path / "c"))
    entry = next(e for e in cfg.entries() if e.setting == "path")
    base = corpus.reference_path(cfg, entry)
    for change in ({"res": cfg.res * 2}, {"ref_spp": cfg.ref_spp + 1}, {"ref_passes": cfg.ref_passes + 1},
                   {"max_depth": cfg.max_depth + 1}):
        assert corpus.reference_path(dataclasses.replace(cfg, **change), entry) != base, change
    other = next(e for e in cfg.entries() if e.setting != "path")
    assert corpus.reference_path(cfg, other) != base


def test_screen_samplers_are_left_out_at_counts_they_refuse():
    """The key and chunk modes refuse some counts at load; the corpus leaves those cells out
    (``rendered_count`` 0) instead of failing."""
    entry = next(e for e in corpus.load_corpus() if e.setting == "direct")
    mi.set_variant("llvm_ad_rgb")
    for sampler, count, ok in (("art_keys", 9, False), ("art_keys", 4, True), ("sobol_keys", 25, False),
                               ("art_screen", 9, False), ("art_screen", 16, True), ("art", 9, True)):
        assert corpus.serves(sampler, count) == ok
        assert (corpus.rendered_count(entry, sampler, count, 16) == count) == ok


def test_screen_rows_divide_pmse1_by_zsobol_and_mse_by_art():
    cell = lambda s, mse, p: corpus.Cell("validation", "a", "direct", s, 4, mse, 0.1 * mse, 0, 0, 1, p, 0.1 * p)  # noqa: E731
    rows = corpus.screen_rows([cell("art", 2.0, 8.0), cell("zsobol", 3.0, 4.0), cell("art_keys", 1.0, 2.0),
                               cell("sobol_keys", 1.0, 1.0)])
    r = next(r for r in rows if r["sampler"] == "art_keys")
    assert (r["pmse1_vs_zsobol"], r["pmse1_vs_sobol_keys"], r["mse_vs_art"]) == (0.5, 2.0, 0.5)
    assert r["pmse1_vs_zsobol_stderr"] == pytest.approx(0.5 * np.hypot(0.1, 0.1))
