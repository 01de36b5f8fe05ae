#!/usr/bin/env bash
# Sets everything up (scripts/setup.sh) and runs the whole test suite: the linters and the
# type check (ruff lint + format, clang-format, mypy; configured in pyproject.toml and
# .clang-format), the C++ unit tests and examples (ctest, doctest framework), then the
# Python tests (pytest), including the doctests of every module, and beside them the
# memory-safety tests (scripts/test-sanitizers.sh: ctest and the engine tests against an
# ASan + UBSan build, then the libFuzzer targets for $FLEXJOINT_FUZZ_SECONDS s each,
# default 60; FLEXJOINT_SANITIZERS=0 skips them).  Extra arguments go to pytest.
#
# pytest runs in one process, which leaves the second core of a 2-core machine mostly
# idle: the memory-safety tests run at the same time, at a lower priority (nice), with
# their output in build/sanitizers.log, printed after pytest.  The command fails if either
# fails, and waits for both.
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
SAN_PID=""
if [ "${FLEXJOINT_SANITIZERS:-1}" != 0 ]; then
  echo "== memory-safety tests (scripts/test-sanitizers.sh) started beside pytest; output: build/sanitizers.log =="
  # a process group of its own (job control on for this one job), so that a run that
  # ends early stops all of it
  set -m
  nice -n 10 bash scripts/test-sanitizers.sh >build/sanitizers.log 2>&1 </dev/null &
  SAN_PID=$!
  set +m
  trap 'if [ -n "$SAN_PID" ]; then kill -- "-$SAN_PID" 2>/dev/null; fi' EXIT
  trap 'exit 130' INT TERM
fi
echo "== Python tests (pytest) =="
PYTEST_STATUS=0
.venv/bin/python -m pytest -q -p no:cacheprovider tests src/flexjoint --doctest-modules "$@" ||
  PYTEST_STATUS=$?
SAN_STATUS=0
if [ -n "$SAN_PID" ]; then
  echo "== memory-safety tests (scripts/test-sanitizers.sh; waiting for them if still running) =="
  wait "$SAN_PID" || SAN_STATUS=$?
  SAN_PID=""
  cat build/sanitizers.log
  [ "$SAN_STATUS" = 0 ] || echo "test: the memory-safety tests failed (status $SAN_STATUS, above)" >&2
fi
[ "$PYTEST_STATUS" = 0 ] || echo "test: pytest failed (status $PYTEST_STATUS)" >&2
[ "$PYTEST_STATUS" = 0 ] && [ "$SAN_STATUS" = 0 ]
