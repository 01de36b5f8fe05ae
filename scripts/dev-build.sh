#!/usr/bin/env bash
# Incremental rebuild of the native core for development (after scripts/setup.sh ran
# once): rebuilds the CMake tree and copies the extension into the virtual environment.
# Serialised with a lock so that parallel callers never build the same tree at once.
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"  # as scripts/setup.sh
B=$(ls -d build/cp3*/ | head -1)
SITE=$(.venv/bin/python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
exec 9>/tmp/flexjoint-build.lock
flock 9
cmake --build "$B" -j2 "$@"
# only the extension (component "python"), as a wheel has it: the C++ package (component
# "dev": headers, static libraries, CMake config) is for cmake --install --prefix P
cmake --install "$B" --prefix "$SITE" --component python >/dev/null
