"""This checkout's code ahead of any installed copy, for the scripts and the tests.

``pip install .`` copies ``art_core`` and the sampler (``plugin/``, installed as
``mitsuba_art``) into the environment; a script run from the checkout after an edit
would otherwise import the copy and answer for the old code.  Importing this module
puts the repository root first on ``sys.path``, drops an ``art_core`` imported
earlier (the interpreter's start-up hook may have), and loads ``mitsuba_art`` from
``plugin/``; :func:`use` with ``study=True`` also loads the soft-shadow study
(``softshadow``, checkout code only) from ``scripts/softshadow/``.
"""
import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _load(name, folder):
    spec = importlib.util.spec_from_file_location(name, folder / "__init__.py",
                                                  submodule_search_locations=[str(folder)])
    sys.modules[name] = module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)


def _ours(name, folder):
    """Whether ``sys.modules[name]`` is already loaded from ``folder``."""
    module = sys.modules.get(name)
    return module is not None and Path(getattr(module, "__file__", "") or "").resolve().parent == folder


def use(study=False):
    """Make ``art_core``, ``mitsuba_art`` (and with ``study``, ``softshadow``) this checkout's."""
    if sys.path[:1] != [str(ROOT)]:
        sys.path.insert(0, str(ROOT))
    if not _ours("art_core", ROOT / "art_core"):
        for name in [m for m in sys.modules if m == "art_core" or m.startswith("art_core.")]:
            del sys.modules[name]
    folders = {"mitsuba_art": ROOT / "plugin"}
    if study:
        folders["softshadow"] = ROOT / "scripts" / "softshadow"
    for name, folder in folders.items():
        if not _ours(name, folder):
            _load(name, folder)


def run(main, argv=None) -> int:
    """Run a script's ``main(argv)``: input it cannot use ends with one line on stderr,
    ``<script>: error: <message>``, and exit status 2 -- no traceback (set ``ART_TRACEBACK=1``
    to see one)."""
    import os
    try:
        return main(argv) or 0
    except (ValueError, TypeError, OSError, MemoryError, RuntimeError, ImportError) as e:
        if os.environ.get("ART_TRACEBACK"):
            raise
        what = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        if isinstance(e, MemoryError):
            what = f"out of memory ({what}): ask for fewer samples, sets or lanes"
        elif isinstance(e, OSError) and e.filename:
            what = f"{e.strerror}: {e.filename}"
        print(f"{Path(sys.argv[0]).name}: error: {what}", file=sys.stderr)
        return 2


use()
