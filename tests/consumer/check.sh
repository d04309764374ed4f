#!/usr/bin/env bash
# The C++ package end to end: install BUILD into a fresh prefix, build tests/consumer against
# it with find_package(turbojav CONFIG REQUIRED), run it (Fig. 3 throw, k = 0.9, README's
# 20.960 m), and run the installed jav_sim, which must find the installed data next to itself.
# Usage: tests/consumer/check.sh BUILD_DIR WORK_DIR   (WORK_DIR is emptied first)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=$(cd "$1" && pwd)
WORK=$2
rm -rf "$WORK"
mkdir -p "$WORK"
WORK=$(cd "$WORK" && pwd)
cmake --install "$BUILD" --prefix "$WORK/install" >/dev/null
# Same compiler and launcher (ccache) as the build being installed.
CXX_COMPILER=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$BUILD/CMakeCache.txt")
LAUNCHER=$(sed -n 's/^CMAKE_CXX_COMPILER_LAUNCHER:[A-Z]*=//p' "$BUILD/CMakeCache.txt")
GEN=()
command -v ninja >/dev/null && GEN=(-G Ninja)
cmake -S "$ROOT/tests/consumer" -B "$WORK/build" "${GEN[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$WORK/install" ${CXX_COMPILER:+-DCMAKE_CXX_COMPILER="$CXX_COMPILER"} \
  ${LAUNCHER:+-DCMAKE_CXX_COMPILER_LAUNCHER="$LAUNCHER"} >/dev/null
cmake --build "$WORK/build" >/dev/null
"$WORK/build/fig3_throw"
# The installed program with no data folder chosen: the search finds <prefix>/share/turbojav/data.
out=$(cd "$WORK" && env -u TURBOJAV_DATA_DIR "$WORK/install/bin/jav_sim" simulate --k 0.9 --json)
python3 - "$out" <<'PY'
import json, sys
d = json.loads(sys.argv[1])["distance_m"]
assert abs(d - 20.960) <= 5e-4, f"installed jav_sim: distance {d} m, README 20.960 m"
print(f"installed jav_sim: {d:.3f} m")
PY
echo "consumer: ok ($WORK)"
