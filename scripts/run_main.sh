#!/usr/bin/env bash
# The main command of the README: set up (as run_tests.sh) and run the default study.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${ART_VENV:-.venv}
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --upgrade pip
"$VENV/bin/python" -m pip install -q ".[study]"
exec "$VENV/bin/python" scripts/main.py "$@"
