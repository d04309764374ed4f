#!/usr/bin/env bash
# The main job on the bundled data.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD=${TURBOJAV_BUILD_DIR:-build}
echo "== The paper's Fig. 3 throw, simulation A (k = 0) =="
"$BUILD"/apps/jav_sim simulate --k 0
echo "== The same throw, simulation B (k = 0.9) =="
"$BUILD"/apps/jav_sim simulate --k 0.9
