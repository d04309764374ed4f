#!/usr/bin/env bash
# The whole test suite (the README's test command; CI runs exactly this through .ci/run):
#  1. install what is missing, build, run every test of the normal build through CTest, then
#     install the build and build the find_package consumer (tests/consumer/) against it;
#  2. build the library, apps, tests and fuzz targets again with AddressSanitizer and
#     UndefinedBehaviorSanitizer (build-asan/, no Python module) and run the same CTest suite
#     there, minus the few slowest numerical tests named in ASAN_EXCLUDE (never a parser or fuzz
#     test; they run in step 1): any sanitizer report aborts its test, so a green run means zero
#     findings.
# TURBOJAV_SANITIZERS_RUN=0 skips step 2 (quick local runs); TURBOJAV_CTEST_ARGS is passed to both
# ctest calls, e.g. TURBOJAV_CTEST_ARGS="-R fuzz".
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD=${TURBOJAV_BUILD_DIR:-build}
JOBS=$(nproc)
echo "test: normal build ($BUILD)" >&2
ctest --test-dir "$BUILD" --output-on-failure -j "$JOBS" -LE '^(slow|consumer)$' ${TURBOJAV_CTEST_ARGS:-}
# The C++ package: install the build into a fresh prefix and build + run tests/consumer against it
# (find_package(turbojav), the Fig. 3 throw); also CTest's `consumer` test, run here once.
echo "test: installed package ($BUILD/consumer)" >&2
bash tests/consumer/check.sh "$BUILD" "$BUILD/consumer"

if [ "${TURBOJAV_SANITIZERS_RUN:-1}" != "0" ]; then
  ASAN_BUILD=${TURBOJAV_ASAN_BUILD_DIR:-build-asan}
  echo "test: sanitizer build ($ASAN_BUILD, address;undefined)" >&2
  if [ ! -f "$ASAN_BUILD/build.ninja" ]; then
    # -O1: the sanitizers' recommended level (readable reports, fast to compile).
    cmake -S . -B "$ASAN_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="-O1 -g1" \
      -DCMAKE_C_FLAGS="-O1 -g1" -DTURBOJAV_SANITIZERS="address;undefined" \
      -DTURBOJAV_BUILD_PYTHON=OFF -DTURBOJAV_BUILD_BENCHMARKS=OFF >/dev/null
  fi
  cmake --build "$ASAN_BUILD" -j "$JOBS"
  export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  # The three slowest statistical tests (30 s each in the normal build); their code paths run
  # under the sanitizers through the other analyze/release tests.
  ASAN_EXCLUDE=${TURBOJAV_ASAN_EXCLUDE:-'^unit:(analyze: finds |release: targets met and uncertainties honest)'}
  ctest --test-dir "$ASAN_BUILD" --output-on-failure -j "$JOBS" -LE '^(slow|consumer)$' -E "$ASAN_EXCLUDE" \
    ${TURBOJAV_CTEST_ARGS:-}
fi
