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
  .venv/bin/python -m pip install -q --upgrade pip >/dev/null
  .venv/bin/python -m pip install -q -r "$REQ"
  cp "$REQ" .venv/.req-installed
fi

BUILD=${TURBOJAV_BUILD_DIR:-build}
JOBS=$(nproc)
# Configure once; again only if a build folder predates the Python module (bindings/).
if [ ! -f "$BUILD/build.ninja" ] || { [ -f bindings/CMakeLists.txt ] && [ ! -d "$BUILD/bindings" ]; }; then
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DPython_EXECUTABLE="$ROOT/.venv/bin/python" ${TURBOJAV_CMAKE_ARGS:-} >/dev/null
fi
cmake --build "$BUILD" -j "$JOBS"
