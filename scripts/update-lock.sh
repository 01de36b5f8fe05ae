#!/usr/bin/env bash
# Regenerates requirements-lock.txt, the exact versions that scripts/setup.sh installs
# (as pip constraints) for the test suite and the main job: every package of .venv except
# flexjoint itself.  Run it after changing a dependency range in pyproject.toml, on a
# machine of the project's kind (CPython 3.11, x86_64), then run the test suite.
# pyproject.toml keeps its ranges for users who install flexjoint into their own
# environment; the lock only pins what the project's own set-up installs.
set -euo pipefail
cd "$(dirname "$0")/.."
{
  echo "# Exact versions for scripts/setup.sh (pip constraints); made by scripts/update-lock.sh"
  echo "# with $(.venv/bin/python -V) on $(uname -m).  FLEXJOINT_NO_LOCK=1 installs without it."
  .venv/bin/python -m pip freeze --disable-pip-version-check --exclude-editable \
    | grep -v -i '^flexjoint' | LC_ALL=C sort -f
} > requirements-lock.txt
echo "wrote requirements-lock.txt ($(grep -vc '^#' requirements-lock.txt) packages)"
