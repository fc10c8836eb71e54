"""What ``pip install .`` ships: the sampler (``mitsuba_art``), ``art_core``, the tables and
the scenes -- no study code (the soft-shadow study is checkout code, scripts/softshadow/)."""
import ast
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The study's modules, which live in the checkout only.
STUDY = ("study", "exr", "softshadow")


def _pyproject():
    tomllib = pytest.importorskip("tomllib")
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_the_wheel_configuration_ships_no_study_code():
    wheel = _pyproject()["tool"]["hatch"]["build"]["targets"]["wheel"]
    assert wheel["packages"] == ["art_core", "plugin"] and wheel["sources"] == {"plugin": "mitsuba_art"}
    assert sorted(wheel["force-include"].values()) == ["_art_llvm_startup.pth", "_art_llvm_startup.py",
                                                       "mitsuba_art/scenes"]
    for package in ("art_core", "plugin"):
        for f in (ROOT / package).rglob("*.py"):
            assert f.stem not in STUDY, f
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                    assert not {n.split(".")[0] for n in names} & {"OpenEXR", *STUDY}, (f, names)
    assert (ROOT / "scripts" / "softshadow" / "study" / "__init__.py").is_file()


def test_the_study_extra_keeps_its_dependencies():
    extras = _pyproject()["project"]["optional-dependencies"]
    names = {d.split(">")[0].split("=")[0].split("[")[0] for d in extras["study"]}
    assert {"scipy", "OpenEXR", "OpenImageIO", "matplotlib", "tqdm"} <= names
    assert "art-sampler[study]" in extras["test"]


def test_the_built_wheel_holds_no_study_module(tmp_path):
    """``pip wheel .`` (hatchling from the registry or pip's cache, as ``pip install .`` before
    the suite needed): a wheel that cannot be built fails the test."""
    out = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-input", "-q", "-w",
                          str(tmp_path), str(ROOT)], capture_output=True, text=True, timeout=600)
    wheels = list(tmp_path.glob("*.whl"))
    assert out.returncode == 0 and wheels, f"the wheel could not be built: {out.stderr.strip()[-500:]}"
    names = zipfile.ZipFile(wheels[0]).namelist()
    modules = {n for n in names if n.endswith(".py")}
    assert "mitsuba_art/sampler.py" in modules and "art_core/sequence.py" in modules
    assert "mitsuba_art/capture.py" in modules and "mitsuba_art/scenes/bars.xml" in names
    assert [n for n in modules if Path(n).stem in STUDY or n.split("/")[0] in ("scripts", "tests")] == []
    assert {n.split("/")[0] for n in names} == {"art_core", "mitsuba_art", "_art_llvm_startup.py",
                                                "_art_llvm_startup.pth", "art_sampler-0.1.0.dist-info"}


def test_the_version_has_one_source():
    """``pyproject.toml`` reads the version from ``art_core/_version.py`` (hatch), which the
    tables' provenance records: nowhere else holds a version number."""
    tomllib = pytest.importorskip("tomllib")
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in meta["project"] and "version" in meta["project"]["dynamic"]
    assert meta["tool"]["hatch"]["version"]["path"] == "art_core/_version.py"
    from importlib.metadata import version

    import art_core
    assert version("art-sampler") == art_core.__version__
