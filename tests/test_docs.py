"""Every docstring example in art_core, mitsuba_art and the study (softshadow) runs and prints what it says."""
import doctest
import importlib
import pkgutil

import pytest

import art_core
import mitsuba_art
import softshadow

MODULES = sorted({f"art_core.{m.name}" for m in pkgutil.iter_modules(art_core.__path__)} | {"art_core"}
                 | {f"mitsuba_art.{m.name}" for m in pkgutil.iter_modules(mitsuba_art.__path__)} | {"mitsuba_art"}
                 | {m.name for m in pkgutil.walk_packages(softshadow.__path__, "softshadow.")})


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


def test_examples_exist():
    """The generators and checks a user starts from carry runnable examples."""
    finder = doctest.DocTestFinder()
    counts = {n: sum(len(t.examples) for t in finder.find(importlib.import_module(n)))
              for n in ("art_core.sequence", "art_core.analysis", "art_core.device", "art_core.validate")}
    assert all(c > 0 for c in counts.values()), counts


def test_tests_use_the_checkout():
    """conftest.py maps mitsuba_art to plugin/, softshadow to scripts/softshadow/ and art_core to this checkout."""
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    assert Path(mitsuba_art.__file__).resolve().parent == root / "plugin"
    assert Path(softshadow.__file__).resolve().parent == root / "scripts" / "softshadow"
    assert Path(art_core.__file__).resolve().parent == root / "art_core"


ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def test_the_parameter_table_has_one_source():
    """The README's table and the class docstring's are generated from
    mitsuba_art.parameters; every option the sampler reads is documented, in at most
    about 30 words, and every one documented is read."""
    import mitsuba as mi

    from mitsuba_art import parameters
    readme = (ROOT / "README.md").read_text()
    begin, end = parameters.README_MARKERS
    assert readme.split(begin, 1)[1].split(end, 1)[0].strip() == parameters.markdown_table()
    from mitsuba_art.sampler import ARTSampler
    assert parameters.rst_table() in ARTSampler.__doc__
    names = {n.strip() for p in parameters.PARAMETERS for n in p.name.split(",")}
    for p in parameters.PARAMETERS:
        assert len(p.text.split()) <= 32, p.name
    mi.set_variant("llvm_ad_rgb")
    values = {"table": "art64_4x4", "mode": "tiled", "index_scramble": "xor", "randomize": "digits",
              "projections": "nets", "screen_space": "none", "light_dimension": 1, "film_width": 8,
              "film_height": 8, "samples_per_pass": 4, "emitter_count": 2, "seed": 3}
    for name in names:   # each documented name is a property the sampler reads (an unread one raises)
        extra = {"film_width": 8, "film_height": 8} if name.startswith("film_") else {}
        mi.load_dict({"type": "art", "sample_count": 4, "light_samples": 4, **extra, name: values.get(name, 4)})
    with pytest.raises(RuntimeError, match="unknown parameter") as info:
        mi.load_dict({"type": "art", "undocumented_option": 1})
    accepted = str(info.value).split("accepted: ", 1)[1].splitlines()[0]
    assert sorted(names) == __import__("ast").literal_eval(accepted)


def test_readme_render_example_runs(tmp_path, monkeypatch):
    """The README's first Python block renders and writes its image."""
    readme = (ROOT / "README.md").read_text()
    block = readme.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    code = block.replace('"scenes/', f'"{ROOT / "scenes"}/')
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "bars.exr").stat().st_size > 0
