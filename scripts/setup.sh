#!/usr/bin/env bash
# Install what is missing (Debian 12 packages, Python venv), configure and build. Idempotent:
# a second run only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

APT_PACKAGES=(build-essential cmake ninja-build pkg-config libeigen3-dev libsundials-dev libopencv-dev
  libnlopt-cxx-dev catch2 pybind11-dev nlohmann-json3-dev python3-venv python3-dev)
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${missing[@]}" >/dev/null
fi

# Python environment for the bindings, plots and pytest.
PY=${PYTHON:-$(command -v python3)}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
REQ=python/requirements.txt
if [ -f "$REQ" ] && ! cmp -s "$REQ" .venv/.req-installed 2>/dev/null; then
  # The venv's own pip (23.x from Debian 12's Python) installs every wheel listed: no upgrade of pip itself, and no bytecode
  # compilation of the whole of scipy/pandas/matplotlib (Python compiles what is imported):
  # 33 s instead of 74 s for a fresh venv.
  .venv/bin/python -m pip install -q --no-compile -r "$REQ"
  cp "$REQ" .venv/.req-installed
fi

BUILD=${TURBOJAV_BUILD_DIR:-build}
JOBS=$(nproc)
# Configure once; again only if a build folder predates the Python module (bindings/).
# A unity build (CMake merges each target's sources in batches of 8, so the heavy headers,
# Eigen, nlohmann/json, OpenCV, are parsed once per batch): 6.2 min instead of 10.6 min from
# clean on 2 idle cores. TURBOJAV_UNITY=OFF builds file by file (it checks that every source
# includes what it uses; ccache then pays off more for edit-compile cycles).
if [ ! -f "$BUILD/build.ninja" ] || { [ -f bindings/CMakeLists.txt ] && [ ! -d "$BUILD/bindings" ]; }; then
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_UNITY_BUILD="${TURBOJAV_UNITY:-ON}" \
    -DPython_EXECUTABLE="$ROOT/.venv/bin/python" ${TURBOJAV_CMAKE_ARGS:-} >/dev/null
fi
cmake --build "$BUILD" -j "$JOBS"
