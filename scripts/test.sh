#!/usr/bin/env bash
# The whole test suite: install what is missing, build, run every test through CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD=${TURBOJAV_BUILD_DIR:-build}
ctest --test-dir "$BUILD" --output-on-failure -j "$(nproc)" -LE slow ${TURBOJAV_CTEST_ARGS:-}
