#!/usr/bin/env bash
# Sets everything up (scripts/setup.sh) and runs the main job: reproduces the papers'
# experiments and writes the report to results/ (or the directory given as argument).
set -euo pipefail
cd "$(dirname "$0")/.."
FLEXJOINT_NO_BROWSER=${FLEXJOINT_NO_BROWSER:-1} FLEXJOINT_TEST_TOOLS=${FLEXJOINT_TEST_TOOLS:-0} \
  bash scripts/setup.sh
OUT=${1:-results}
.venv/bin/flexjoint reproduce --out "$OUT"
echo "report: $OUT/report.html"
