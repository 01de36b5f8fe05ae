#!/usr/bin/env bash
# Checks that every C++ file under cpp/ is formatted as .clang-format says
# (clang-format --dry-run -Werror); exits non-zero on any difference.  Installs Debian's
# clang-format when it is missing and this runs as root (as scripts/setup.sh does for
# doctest-dev).  Reformat in place with:  clang-format -i $(git ls-files 'cpp/*.[ch]pp')
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v clang-format >/dev/null; then
  if [ "$(id -u)" = 0 ]; then
    echo "lint-cpp: installing Debian package clang-format"
    apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq clang-format >/dev/null
  else
    echo "lint-cpp: clang-format not found; install Debian's clang-format" >&2
    exit 2
  fi
fi

mapfile -t files < <(find cpp -type f \( -name '*.hpp' -o -name '*.cpp' \) | sort)
if [ ${#files[@]} -eq 0 ]; then
  echo "lint-cpp: no C++ files under cpp/" >&2
  exit 2
fi
if clang-format --dry-run -Werror "${files[@]}"; then
  echo "lint-cpp: ${#files[@]} files clean ($(clang-format --version))"
else
  echo "lint-cpp: files above differ from .clang-format; run clang-format -i on them" >&2
  exit 1
fi
