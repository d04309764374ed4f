#!/usr/bin/env bash
# The whole test suite (the README's test command; CI runs exactly this through .ci/run):
#  1. install what is missing, build, run every test of the normal build through CTest, then
#     install the build and build the find_package consumer (tests/consumer/) against it;
#  2. build the library, apps, tests and fuzz targets again with AddressSanitizer and
#     UndefinedBehaviorSanitizer (build-asan/, no Python module) and run tests there: any
#     sanitizer report aborts its test, so a green run means zero findings.
#     TURBOJAV_SANITIZERS_RUN selects which:
#       inputs (default, CI) - the input surface: every fuzz target and every test of a reader,
#                              a CLI's error path or an interrupted write (ASAN_INPUTS below);
#       full                 - the whole CTest suite minus the three slowest statistical tests
#                              (ASAN_EXCLUDE; they run in step 1): 20+ min on 2 cores, so a
#                              release check rather than every CI run;
#       0                    - skip step 2 (quick local runs).
# TURBOJAV_CTEST_ARGS is passed to every ctest call, e.g. TURBOJAV_CTEST_ARGS="-R fuzz".
set -euo pipefail
cd "$(dirname "$0")/.."
# Wall time of each step on stderr, so that a slow CI run says where its time went.
T0=$SECONDS T_STEP=$SECONDS
took() {
  echo "test: $1 took $((SECONDS - T_STEP)) s (total $((SECONDS - T0)) s)" >&2
  T_STEP=$SECONDS
}
bash scripts/setup.sh
took "set-up and normal build"
BUILD=${TURBOJAV_BUILD_DIR:-build}
JOBS=$(nproc)
echo "test: normal build ($BUILD)" >&2
ctest --test-dir "$BUILD" --output-on-failure -j "$JOBS" -LE '^(slow|consumer)$' ${TURBOJAV_CTEST_ARGS:-}
took "normal test suite"
# The C++ package: install the build into a fresh prefix and build + run tests/consumer against it
# (find_package(turbojav), the Fig. 3 throw); also CTest's `consumer` test, run here once.
echo "test: installed package ($BUILD/consumer)" >&2
bash tests/consumer/check.sh "$BUILD" "$BUILD/consumer"
took "installed package"

SAN=${TURBOJAV_SANITIZERS_RUN:-inputs}
case "$SAN" in
  inputs | full | 0) ;;
  1) SAN=full ;;  # the former meaning of 1
  *) echo "test: TURBOJAV_SANITIZERS_RUN=$SAN: expected inputs, full or 0" >&2; exit 2 ;;
esac
if [ "$SAN" != "0" ]; then
  # full: -O1, the sanitizers' recommended level (readable reports, tolerable speed of the
  # numerical tests). inputs: -O0, which compiles in 0.45x the time (measured on the largest
  # unity batch: 98 s vs 218 s) and is fast enough for parsers and error paths.
  # inputs also builds the tracker library at -O1: at -O0 the video fuzz target alone took 147 s
  # of the 204 s the input tests took on a clean clone (2 idle cores).
  # inputs also leaves out UBSan's four per-dereference checks (vptr, alignment, null,
  # pointer-overflow): they cost a third of the build's compile time (measured on the largest
  # unity batch: 152 s with them, 99 s without, the same as ASan alone), and what they guard on
  # this surface ASan reports too (a null or out-of-bounds access is a SEGV or an ASan report).
  # full keeps every check.
  if [ "$SAN" = "inputs" ]; then
    ASAN_BUILD=${TURBOJAV_ASAN_BUILD_DIR:-build-asan-inputs} OPT=-O0 TRACKER_OPT=-O1
    SAN_OMIT="vptr;alignment;null;pointer-overflow"
  else
    ASAN_BUILD=${TURBOJAV_ASAN_BUILD_DIR:-build-asan} OPT=-O1 TRACKER_OPT= SAN_OMIT=
  fi
  echo "test: sanitizer build ($ASAN_BUILD, address;undefined${SAN_OMIT:+ without $SAN_OMIT}, $OPT; tests: $SAN)" >&2
  if [ ! -f "$ASAN_BUILD/build.ninja" ] ||
    ! grep -qxF "TURBOJAV_SANITIZERS_OMIT:STRING=$SAN_OMIT" "$ASAN_BUILD/CMakeCache.txt"; then
    cmake -S . -B "$ASAN_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="$OPT -g1" \
      -DCMAKE_C_FLAGS="$OPT -g1" -DTURBOJAV_SANITIZERS="address;undefined" \
      -DTURBOJAV_SANITIZERS_OMIT="$SAN_OMIT" \
      -DCMAKE_UNITY_BUILD="${TURBOJAV_UNITY:-ON}" -DTURBOJAV_BUILD_PYTHON=OFF \
      -DTURBOJAV_BUILD_BENCHMARKS=OFF -DTURBOJAV_TRACKER_OPT="$TRACKER_OPT" ${TURBOJAV_CMAKE_ARGS:-} >/dev/null
  fi
  cmake --build "$ASAN_BUILD" -j "$JOBS"
  took "sanitizer build"
  export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  if [ "$SAN" = "inputs" ]; then
    # Every test whose name says it feeds bad, malformed or interrupted input to a reader or a
    # program, every reader's round trip, and the fuzz targets.
    ASAN_INPUTS='^(fuzz:|unit:(campaign: |track: |javelin_readme: |data_dir: )|unit:.*(bad |malformed|rejected|refused|errors name|is an error|InvalidInput|exits non-zero|SIGINT|write_file_atomic|gap)|tracker:.*(bad |rejected|calibration JSON|CSV))'
    ctest --test-dir "$ASAN_BUILD" --output-on-failure -j "$JOBS" -LE '^(slow|consumer)$' -R "$ASAN_INPUTS" \
      ${TURBOJAV_CTEST_ARGS:-}
  else
    # The three slowest statistical tests (30 s each in the normal build); their code paths run
    # under the sanitizers through the other analyze/release tests.
    ASAN_EXCLUDE=${TURBOJAV_ASAN_EXCLUDE:-'^unit:(analyze: finds |release: targets met and uncertainties honest)'}
    ctest --test-dir "$ASAN_BUILD" --output-on-failure -j "$JOBS" -LE '^(slow|consumer)$' -E "$ASAN_EXCLUDE" \
      ${TURBOJAV_CTEST_ARGS:-}
  fi
  took "sanitizer tests"
fi
