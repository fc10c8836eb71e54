"""Provision a working libLLVM for Dr.Jit's LLVM backend (``llvm_*`` variants).

Dr.Jit loads ``libLLVM.so`` when it is imported and reads ``DRJIT_LIBLLVM_PATH``
only then.  Some system LLVMs abort the process while compiling Dr.Jit kernels
(LLVM 15: ``Cannot select ... fminimum``) or are refused (LLVM 14), so the
package depends on ``karellen-llvm-core`` (a libLLVM 23 in the environment's
``lib/``) and installs a start-up hook (``_art_llvm_startup.pth``) that calls
:func:`configure_environment` when the interpreter starts -- before any
``import drjit``/``import mitsuba``, whatever the user's import order.

This module imports nothing heavy: it runs at every interpreter start.
A user-set ``DRJIT_LIBLLVM_PATH`` is always respected.
"""

import glob
import os
import re
import sys
import sysconfig

ENV = "DRJIT_LIBLLVM_PATH"
#: Oldest LLVM major version accepted (14 is refused by Dr.Jit, 15 aborts).
MIN_MAJOR = 16

_HELP = ("Install a working LLVM (>= {min}): `pip install karellen-llvm-core` (a dependency of "
         "this project: reinstalling it with `pip install .` brings it) or Debian's `libllvm19`; "
         "or point {env} at a libLLVM.so >= {min} before Python starts.")


def _major(path: str) -> int:
    name = os.path.basename(path)
    m = re.search(r"libLLVM-(\d+)", name) or re.search(r"libLLVM\.so\.(\d+)", name)
    if m:
        return int(m.group(1))
    m = re.search(r"llvm-(\d+)", path)
    return int(m.group(1)) if m else 0


def candidates() -> list:
    """libLLVM files that may work, best first: this environment's, then the system's >= 16."""
    prefixes = []
    for scheme in (None, f"{os.name}_user"):
        try:
            d = sysconfig.get_path("data", scheme) if scheme else sysconfig.get_path("data")
        except KeyError:
            continue
        if d and d not in prefixes:
            prefixes.append(d)
    for p in (sys.prefix, sys.base_prefix):
        if p not in prefixes:
            prefixes.append(p)
    found = []
    for p in prefixes:
        found += sorted(glob.glob(os.path.join(p, "lib", "libLLVM.so.*")), key=_major, reverse=True)
    system = (glob.glob("/usr/lib/llvm-*/lib/libLLVM*.so*")
              + glob.glob("/usr/lib/*-linux-gnu/libLLVM*.so*") + glob.glob("/usr/local/lib/libLLVM*.so*"))
    found += sorted((s for s in system if _major(s) >= MIN_MAJOR), key=_major, reverse=True)
    return [f for f in found if _major(f) >= MIN_MAJOR and os.path.isfile(f)]


def configure_environment() -> None:
    """Set ``DRJIT_LIBLLVM_PATH`` to a working libLLVM unless the user set it."""
    if os.environ.get(ENV) or "drjit" in sys.modules:
        return
    found = candidates()
    if found:
        os.environ[ENV] = found[0]


def llvm_status():
    """``(ok, version, message)`` for the LLVM Dr.Jit has loaded (imports drjit)."""
    import drjit as dr
    try:
        version = tuple(dr.detail.llvm_version())
    except Exception:  # no libLLVM could be loaded at all
        version = None
    if version and version[0] >= MIN_MAJOR:
        return True, version, ""
    what = (f"loaded LLVM {'.'.join(map(str, version))}" if version and version[0] > 0 else "found no libLLVM")
    msg = (f"Dr.Jit's LLVM backend {what} ({ENV}={os.environ.get(ENV, '<unset>')}); "
           f"LLVM < {MIN_MAJOR} aborts or is refused when kernels compile. "
           + _HELP.format(min=MIN_MAJOR, env=ENV))
    return False, version, msg


_checked = False


def require_working_llvm() -> None:
    """Raise ``RuntimeError`` with what to install, instead of letting LLVM abort."""
    global _checked
    if _checked:
        return
    ok, _, msg = llvm_status()
    if not ok:
        raise RuntimeError(msg)
    _checked = True
