#!/usr/bin/env bash
# The test command of the README: a virtual environment, the project installed from
# this checkout (which also provisions the LLVM that Dr.Jit needs), then the suite.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${ART_VENV:-.venv}
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --upgrade pip
"$VENV/bin/python" -m pip install -q ".[test]"
exec "$VENV/bin/python" -m pytest -q tests "$@"
