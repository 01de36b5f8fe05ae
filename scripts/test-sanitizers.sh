#!/usr/bin/env bash
# The memory-safety part of the test command (scripts/test.sh runs it last; docs/reliability.md):
#  1. build/asan: the core, the Python extension, the C++ tests and the examples compiled
#     with AddressSanitizer + UBSan (gcc, -O1, assertions on; ccache).  The Pinocchio unit
#     (cpp/src/pinocchio_link.cpp, minutes to compile under ASan) is linked from the main
#     build, not instrumented; FLEXJOINT_ASAN_PINOCCHIO=1 compiles it with the sanitizers too;
#  2. ctest in build/asan;
#  3. the engine tests of tests/core/ in Python against that extension (libasan preloaded
#     into the interpreter, the module imported by scripts/asan_core.py);
#  4. build/fuzz: the libFuzzer targets of cpp/fuzz (clang), each run for
#     $FLEXJOINT_FUZZ_SECONDS seconds (default 60) from its seed corpus in cpp/fuzz/corpus.
# Any sanitizer report, crash or fuzzer finding fails the command (the fuzzer's input is
# kept in build/fuzz/artifacts/).  Needs scripts/setup.sh first (the .venv, clang).
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
PY="$PWD/.venv/bin/python"
FUZZ_SECONDS=${FLEXJOINT_FUZZ_SECONDS:-60}
if ! [[ "$FUZZ_SECONDS" =~ ^[1-9][0-9]*$ ]]; then
  echo "test-sanitizers: FLEXJOINT_FUZZ_SECONDS: got '$FUZZ_SECONDS', expected a positive integer [s]" >&2
  exit 2
fi
command -v clang++ >/dev/null || {
  echo "test-sanitizers: clang++ not found (libFuzzer); scripts/setup.sh installs Debian's clang" >&2
  exit 1
}
GEN=()
command -v ninja >/dev/null && GEN=(-G Ninja)
stamp() { date +%s; }

t0=$(stamp)
echo "== sanitizers: build (build/asan: ASan + UBSan) =="
PIN_LIB=""
if [ "${FLEXJOINT_ASAN_PINOCCHIO:-0}" != 1 ]; then
  PIN_LIB=$(ls "$PWD"/build/cp3*/libflexjoint_pinocchio.a | head -1)
fi
configure() {  # configure <build dir> <cmake args...>; the output only when it fails
  mkdir -p "$1"
  cmake -S . -B "$@" >"$1/configure.log" 2>&1 || { cat "$1/configure.log"; exit 1; }
}
configure build/asan "${GEN[@]}" -DCMAKE_BUILD_TYPE=Asan -DFLEXJOINT_SANITIZE=ON \
  -DCMAKE_CXX_COMPILER=g++ -DPython_EXECUTABLE="$PY" -DFLEXJOINT_PINOCCHIO_LIBRARY="$PIN_LIB"
cmake --build build/asan
t1=$(stamp)

# the sanitizers stop at the first report; leaks are not checked (CPython keeps its
# interpreter state until exit, nanobind its type registry)
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
echo "== sanitizers: C++ tests (ctest in build/asan) =="
ctest --test-dir build/asan --output-on-failure
t2=$(stamp)

echo "== sanitizers: Python engine tests (tests/core) against the ASan build of _core =="
CORE_SO=$(ls build/asan/_core*.so)
# libasan first; libstdc++ too, or ASan's __cxa_throw interceptor finds no real function
# (CPython does not link libstdc++) and the first C++ exception aborts the interpreter
PRELOAD="$(g++ -print-file-name=libasan.so) $(g++ -print-file-name=libstdc++.so)"
ENGINE_TESTS=(tests/core/test_engine_*.py tests/core/test_bus_contract.py
              tests/core/test_bindings_sizes.py tests/core/test_core_memsafe.py)
# --capture=sys: a sanitizer report goes to the real stderr (an fd-captured one is lost
# when the sanitizer ends the process)
LD_PRELOAD="$PRELOAD" FLEXJOINT_CORE_SO="$PWD/$CORE_SO" PYTHONPATH="$PWD/scripts" \
  "$PY" -m pytest -q --capture=sys -p no:cacheprovider -p asan_core "${ENGINE_TESTS[@]}"
t3=$(stamp)

echo "== sanitizers: libFuzzer (build/fuzz, clang), ${FUZZ_SECONDS} s per target =="
configure build/fuzz "${GEN[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFLEXJOINT_FUZZ=ON \
  -DCMAKE_CXX_COMPILER=clang++ -DPython_EXECUTABLE="$PY"
cmake --build build/fuzz
mkdir -p build/fuzz/artifacts
for target in fuzz_design_json fuzz_signal; do
  # new inputs go to a scratch corpus; the seed corpus in the repository is only read
  work=build/fuzz/corpus/$target
  rm -rf "$work" && mkdir -p "$work"
  "build/fuzz/cpp/fuzz/$target" -max_total_time="$FUZZ_SECONDS" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="build/fuzz/artifacts/$target-" \
    "$work" "cpp/fuzz/corpus/$target" 2>build/fuzz/$target.log ||
    { tail -60 "build/fuzz/$target.log"; echo "fuzz: $target failed (input in build/fuzz/artifacts/)" >&2; exit 1; }
  grep -E "^(Done|stat::number_of_executed_units)" "build/fuzz/$target.log" | sed "s/^/  $target: /"
done
t4=$(stamp)
echo "sanitizers: build $((t1 - t0)) s, ctest $((t2 - t1)) s, pytest $((t3 - t2)) s, fuzz $((t4 - t3)) s"
