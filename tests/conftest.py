import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

# Test the checkout, not an installed copy: art_core from the repository root, the
# plugin package (``plugin/``, installed as ``mitsuba_art``) from plugin/, and the
# soft-shadow study (``softshadow``, checkout code only) from scripts/softshadow/.
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
for name in [m for m in sys.modules if m == "art_core" or m.startswith("art_core.")]:
    del sys.modules[name]
for _name, _folder in (("mitsuba_art", ROOT / "plugin"), ("softshadow", ROOT / "scripts" / "softshadow")):
    _spec = importlib.util.spec_from_file_location(_name, _folder / "__init__.py",
                                                   submodule_search_locations=[str(_folder)])
    sys.modules[_name] = _module = importlib.util.module_from_spec(_spec)
    _spec.loader.exec_module(_module)

import art_core  # noqa: E402


@pytest.fixture(scope="session")
def table2():
    """Small valid table: n=5 (12x12 IDs), 2x2 subdivision, random snapped points and ranks."""
    return art_core.random_table(n=5, ratio=2, seed=3)


@pytest.fixture(scope="session")
def table4():
    return art_core.random_table(n=5, ratio=4, seed=4)


@pytest.fixture(scope="session", params=["r2", "r4"])
def small_table(request, table2, table4):
    return table2 if request.param == "r2" else table4


@pytest.fixture(scope="session")
def llvm():
    """drjit.llvm with a working LLVM (the installed start-up hook provides it)."""
    import drjit.llvm
    art_core._llvm.require_working_llvm()
    return drjit.llvm


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
