import sys
from pathlib import Path

import numpy as np
import pytest

# Test the checkout, not an installed copy: art_core, the plugin package (``plugin/``,
# installed as ``mitsuba_art``) and the soft-shadow study (``softshadow``) from this
# repository, as the scripts run them (scripts/checkout.py).
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import checkout  # noqa: E402

checkout.use(study=True)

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
