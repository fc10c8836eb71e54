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
                 | {f"softshadow.{m.name}" for m in pkgutil.iter_modules(softshadow.__path__)})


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
