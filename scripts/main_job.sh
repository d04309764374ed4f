#!/usr/bin/env bash
# The main job on the bundled data: install what is missing, build, then run the whole study on
# the bundled campaign (python -m turbojav.report) and write the report folder.
#   TURBOJAV_REPORT_DIR  output folder (default: report/)
#   TURBOJAV_BUILD_DIR   build folder (default: build/)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD=${TURBOJAV_BUILD_DIR:-build}
OUT=${TURBOJAV_REPORT_DIR:-report}
echo "== The paper's Fig. 3 throw, simulation A (k = 0) and simulation B (k = 0.9) =="
"$BUILD"/apps/jav_sim simulate --k 0
"$BUILD"/apps/jav_sim simulate --k 0.9
echo "== The whole study on data/campaign -> $OUT/report.md =="
PYTHONPATH="$PWD/$BUILD/bindings:$PWD/python${PYTHONPATH:+:$PYTHONPATH}" TURBOJAV_JAV_SIM="$PWD/$BUILD/apps/jav_sim" \
  MPLBACKEND=Agg .venv/bin/python -m turbojav.report "$OUT"
