#!/usr/bin/env bash
# Sets up everything flexjoint needs on a fresh machine (Debian + CPython 3.11+):
# system packages (doctest for the C++ tests, Chromium and chromium-driver for the browser
# tests of the report and the app, ccache, the
# C and ARM cross compilers and qemu-arm for the generated code's tests),
# a virtual environment in .venv, the build dependencies and flexjoint itself.
# Idempotent: a second run only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
[ -f /usr/include/doctest/doctest.h ] || need_apt+=(doctest-dev)
command -v ccache >/dev/null || need_apt+=(ccache)
# the test suite's tools (FLEXJOINT_TEST_TOOLS=0, as scripts/reproduce.sh sets it, skips
# them): clang-format for the C++ lint; for the generated C code (docs/export.md) clang,
# the Cortex-M4F cross compiler with newlib's headers, the 32-bit ARM Linux cross
# compiler with its static libc, qemu-arm
if [ "${FLEXJOINT_TEST_TOOLS:-1}" != 0 ]; then
  command -v clang-format >/dev/null || need_apt+=(clang-format)
  command -v clang >/dev/null || need_apt+=(clang)
  command -v arm-none-eabi-gcc >/dev/null || need_apt+=(gcc-arm-none-eabi)
  [ -f /usr/lib/arm-none-eabi/include/math.h ] || need_apt+=(libnewlib-arm-none-eabi)
  command -v arm-linux-gnueabihf-gcc >/dev/null || need_apt+=(gcc-arm-linux-gnueabihf)
  [ -f /usr/arm-linux-gnueabihf/lib/libc.a ] || need_apt+=(libc6-dev-armhf-cross)
  command -v qemu-arm >/dev/null || need_apt+=(qemu-user)
fi
if [ "${FLEXJOINT_NO_BROWSER:-0}" != 1 ]; then
  command -v chromium >/dev/null || need_apt+=(chromium)
  command -v chromedriver >/dev/null || need_apt+=(chromium-driver)
fi
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    echo "setup: installing Debian packages: ${need_apt[*]}"
    apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}" >/dev/null
  else
    echo "setup: please install these Debian packages first: ${need_apt[*]}" >&2
    exit 1
  fi
fi

# ccache keys on the compiler's command line: with the repository as base directory its
# absolute paths become relative, so a fresh clone in another folder reuses the cache.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"

PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
PIP=".venv/bin/python -m pip --disable-pip-version-check -q"
# The set-up is locked: requirements-lock.txt (made by scripts/update-lock.sh) pins every
# package to the versions the test suite last passed with, so a fresh clone does not
# resolve whatever is newest that day.  pyproject.toml keeps its ranges for users.
if [ "${FLEXJOINT_NO_LOCK:-0}" != 1 ] && [ -f requirements-lock.txt ]; then
  export PIP_CONSTRAINT="$PWD/requirements-lock.txt"
fi
# Build dependencies first (same versions at build and run time: the extension links
# the libpinocchio of this environment's cmeel prefix).
# pip's own status decides (grep only drops a noisy warning): a failed build must stop
# here, not leave the previous build's extension in place behind an "ok".
pip_quiet() {
  local rc
  set +e
  $PIP install "$@" 2>&1 | grep -v "^WARNING: Location"
  rc=${PIPESTATUS[0]}
  set -e
  return "$rc"
}
pip_quiet "scikit-build-core>=0.10" "nanobind>=2.4,<3" "pin==4.1.0" cmeel-eigen \
  cmeel-urdfdom-headers example-robot-data || { echo "setup: installing the build dependencies failed" >&2; exit 1; }
pip_quiet --no-build-isolation -e ".[test]" || { echo "setup: building flexjoint failed (the compiler's messages are above)" >&2; exit 1; }
.venv/bin/python -c "import flexjoint._core" || { echo "setup: the native core failed to build or import" >&2; exit 1; }
echo "setup: ok ($(.venv/bin/python -c 'import flexjoint; print(flexjoint.__version__)'))"
