#!/usr/bin/env bash
# The test command of the README: a virtual environment, the project installed from
# this checkout (which also provisions the LLVM that Dr.Jit needs), the linter, then the
# suite (which imports art_core and mitsuba_art from this checkout, see tests/conftest.py).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${ART_VENV:-.venv}
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --upgrade pip
"$VENV/bin/python" -m pip install -q ".[test]"
"$VENV/bin/python" -m ruff check art_core plugin scripts tests
"$VENV/bin/python" -m mypy
exec "$VENV/bin/python" -m pytest -q tests "$@"
