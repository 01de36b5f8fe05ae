#!/usr/bin/env bash
# Sets everything up (scripts/setup.sh) and runs the whole test suite: the linters and the
# type check (ruff lint + format, clang-format, mypy; configured in pyproject.toml and
# .clang-format), the C++ unit tests and examples (ctest, doctest framework), then the
# Python tests (pytest), including the doctests of every module, and last the memory-safety
# tests (scripts/test-sanitizers.sh: ctest and the engine tests against an ASan + UBSan
# build, then the libFuzzer targets for $FLEXJOINT_FUZZ_SECONDS s each, default 60;
# FLEXJOINT_SANITIZERS=0 skips them).  Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD=$(ls -d build/cp3*/ | head -1)
echo "== lint and types (ruff, clang-format, mypy) =="
.venv/bin/ruff check --no-cache src tests benchmarks scripts
.venv/bin/ruff format --check --no-cache src tests benchmarks scripts
bash scripts/lint-cpp.sh
.venv/bin/mypy
echo "== C++ tests (ctest) =="
ctest --test-dir "$BUILD" --output-on-failure
echo "== Python tests (pytest) =="
.venv/bin/python -m pytest -q -p no:cacheprovider tests src/flexjoint --doctest-modules "$@"
if [ "${FLEXJOINT_SANITIZERS:-1}" != 0 ]; then
  bash scripts/test-sanitizers.sh
fi
