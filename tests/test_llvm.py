"""LLVM provisioning: `llvm_*` variants work in either import order.

Each case runs in a fresh interpreter, since Dr.Jit reads DRJIT_LIBLLVM_PATH once, at import.
"""
import os
import subprocess
import sys
import textwrap

import pytest

RENDER = """
mi.set_variant('llvm_ad_rgb')
scene = mi.load_dict({'type': 'scene', 'integrator': {'type': 'direct'},
    'sensor': {'type': 'perspective', 'film': {'type': 'hdrfilm', 'width': 16, 'height': 16}},
    'light': {'type': 'constant'}, 'shape': {'type': 'sphere'}})
img = mi.render(scene, spp=2)
import drjit as dr
print('LLVM', dr.detail.llvm_version()[0], dr.mean(img.array).numpy())
"""


def run(code, **env):
    e = {k: v for k, v in os.environ.items() if k != "DRJIT_LIBLLVM_PATH"}
    e.update(env)
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=e, cwd="/",
                          capture_output=True, text=True, timeout=300)


def test_startup_hook_is_installed():
    import importlib.util
    assert importlib.util.find_spec("_art_llvm_startup") is not None, \
        "the package is not installed (`pip install .`): the start-up hook is missing"


@pytest.mark.parametrize("imports", ["import mitsuba as mi\nimport mitsuba_art",
                                     "import mitsuba_art\nimport mitsuba as mi",
                                     "import mitsuba as mi"])
def test_llvm_variant_renders_in_any_import_order(imports):
    r = run(imports + "\n" + RENDER)
    assert r.returncode == 0, r.stderr[-2000:]
    line = [s for s in r.stdout.splitlines() if s.startswith("LLVM")][0]
    assert int(line.split()[1]) >= 16


def test_user_path_is_respected_and_a_bad_one_gives_a_clear_error(tmp_path):
    bogus = str(tmp_path / "libLLVM.so")
    r = run("""
        import os, mitsuba_art
        assert os.environ['DRJIT_LIBLLVM_PATH'] == %r
        try:
            mitsuba_art.require_working_llvm()
        except RuntimeError as e:
            print('ERR', e)
        """ % bogus, DRJIT_LIBLLVM_PATH=bogus)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "ERR" in r.stdout and "karellen-llvm-core" in r.stdout and "found no libLLVM" in r.stdout


@pytest.mark.parametrize("lib", ["/usr/lib/x86_64-linux-gnu/libLLVM-15.so.1",
                                 "/usr/lib/x86_64-linux-gnu/libLLVM-14.so.1"])
def test_broken_system_llvm_is_refused_not_aborted(lib):
    if not os.path.exists(lib):
        pytest.skip(f"{lib} not on this machine")
    r = run("""
        import mitsuba as mi, mitsuba_art
        try:
            mitsuba_art.check_variant('llvm_ad_rgb')
        except RuntimeError as e:
            print('ERR', e)
        """, DRJIT_LIBLLVM_PATH=lib)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "ERR" in r.stdout and "LLVM < 16" in r.stdout
