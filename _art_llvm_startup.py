"""Interpreter start-up hook of the ART project (run by ``_art_llvm_startup.pth``).

Points Dr.Jit at a working libLLVM before anything imports it; see
``art_core/_llvm.py``.  Loads that one file directly, without importing the
``art_core`` package, and never raises: a start-up hook must not break Python.
"""

try:
    import importlib.util as _util
    import os as _os

    _path = _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "art_core", "_llvm.py")
    _spec = _util.spec_from_file_location("_art_llvm_configure", _path)
    _mod = _util.module_from_spec(_spec)
    _spec.loader.exec_module(_mod)
    _mod.configure_environment()
except Exception:  # pragma: no cover - never break interpreter start-up
    pass
