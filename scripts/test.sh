#!/usr/bin/env bash
# Sets everything up (scripts/setup.sh) and runs the whole test suite: the C++ unit
# tests and examples (ctest, doctest framework), then the Python tests (pytest),
# including the doctests of every module.  Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD=$(ls -d build/cp3*/ | head -1)
echo "== C++ tests (ctest) =="
ctest --test-dir "$BUILD" --output-on-failure
echo "== Python tests (pytest) =="
.venv/bin/python -m pytest -q -p no:cacheprovider tests src/flexjoint --doctest-modules "$@"
