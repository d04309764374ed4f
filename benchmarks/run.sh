#!/usr/bin/env bash
# Every benchmark of issue 9 in one command; prints the README performance tables (markdown).
#
#   bash benchmarks/run.sh [--quick]
#
# Environment: BUILD_DIR (default build-bench, configured here if missing), PYTHON (default
# .venv/bin/python, needs numpy and scipy), REPEATS (runs of each pipeline command, default 3).
# Wall times are medians of REPEATS runs; peak memory is the largest "Maximum resident set size"
# of /usr/bin/time -v. The machine load (uptime) is printed before and after: on a shared
# machine, compare instruction counts (valgrind --tool=callgrind) rather than wall times.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
BUILD_DIR="${BUILD_DIR:-build-bench}"
PYTHON="${PYTHON:-$ROOT/.venv/bin/python}"
REPEATS="${REPEATS:-3}"
QUICK=""
[[ "${1:-}" == "--quick" ]] && QUICK="--quick" && REPEATS=1
[[ -x "$PYTHON" ]] || PYTHON="$(command -v python3)"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

if [[ ! -f "$BUILD_DIR/build.ninja" && ! -f "$BUILD_DIR/Makefile" ]]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DTURBOJAV_BUILD_PYTHON=OFF \
    -DPython_EXECUTABLE="$PYTHON" >&2
fi
targets="jav_sim turbojav_bench_table turbojav_bench"
grep -q 'jav_track' "$BUILD_DIR/build.ninja" 2>/dev/null && targets+=" jav_track turbojav_decode_fps"
cmake --build "$BUILD_DIR" -j2 --target $targets >&2
SIM="$BUILD_DIR/apps/jav_sim"
TRACK="$BUILD_DIR/apps/jav_track/jav_track"
DECODE="$BUILD_DIR/benchmarks/turbojav_decode_fps"

echo "load before: $(uptime)" >&2
echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); load at start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo

# 1. One trajectory and the map (engine), then scipy on the same release in the same run.
"$BUILD_DIR/benchmarks/turbojav_bench_table" $QUICK > "$TMP/engine.json"
"$PYTHON" - "$TMP/engine.json" <<'EOF'
import json, sys
e = json.load(open(sys.argv[1]))
print(f"One trajectory (Fig. 3 release, k = 0.9), reference CVODE rtol = atol = 1e-12: "
      f"{e['reference']['distance_m']:.9f} m (Dopri5 at 1e-12: {e['reference_check']['diff_m']:+.1e} m). "
      f"One RHS evaluation: {e['rhs_cost_s'] * 1e9:.0f} ns (median).\n")
print("| integrator | rtol = atol | median time | min time | steps | RHS evals | distance error | time / (RHS evals x RHS cost) |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for r in e["trajectory"]:
    print(f"| {r['method']} | {r['rtol']:g} | {r['median_s'] * 1e6:.1f} us | {r['min_s'] * 1e6:.1f} us | {r['n_steps']} | "
          f"{r['n_rhs']} | {r['distance_error_m']:+.1e} m | {r['min_s'] / (r['n_rhs'] * e['rhs_cost_min_s']):.1f} |")
if "map" in e:
    print("\nDistance map (jav_sim map --V0 16 --y0 2.0 --theta0 40, k = 0.9), median of repeats:\n")
    print("| integrator | rtol | threads | grid | wall time | trajectories / s / core | RHS evals / trajectory | RHS-bound trajectories / s / core | fraction of the RHS bound |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in e["map"]:
        bound = 1.0 / (r["rhs_per_trajectory"] * e["rhs_cost_min_s"])
        print(f"| {r['method']} | {r['rtol']:g} | {r['threads']} | {r['grid']}x{r['grid']} | {r['median_s']:.2f} s | "
              f"{r['trajectories_per_s_per_core']:.0f} | {r['rhs_per_trajectory']:.0f} | {bound:.0f} | "
              f"{r['trajectories_per_s_per_core'] / bound:.2f} |")
print()
EOF
"$PYTHON" benchmarks/compare_scipy.py --engine-json "$TMP/engine.json" --repeats "$([[ -n $QUICK ]] && echo 3 || echo 7)" 2>/dev/null
echo

# 2. Whole commands: median wall time and peak memory.
measure() {  # [N=runs] measure NAME CMD...; exit 3 of jav_track (partial result) counts as run
  local name="$1"; shift
  local times=() peak=0 rc n="${N:-$REPEATS}"
  for ((i = 0; i < n; ++i)); do
    rc=0
    /usr/bin/time -v "$@" > "$TMP/out" 2> "$TMP/time" || rc=$?
    if (( rc != 0 && rc != 3 )); then echo "| $name | failed (exit $rc) | | |"; return; fi
    times+=("$(grep 'Elapsed (wall clock)' "$TMP/time" | awk -F': ' '{print $2}' | awk -F: '{ if (NF == 3) print $1 * 3600 + $2 * 60 + $3; else print $1 * 60 + $2 }')")
    local kb; kb="$(grep 'Maximum resident set size' "$TMP/time" | awk -F': ' '{print $2}')"
    (( kb > peak )) && peak=$kb
  done
  local med; med="$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}')"
  printf '| %s | %.2f s | %.1f MB | %s |\n' "$name" "$med" "$(echo "$peak / 1024" | bc -l)" "$(tr '\n' ' ' <<< "${times[*]}")"
}
echo "Commands (median of $REPEATS runs unless noted; peak resident memory from /usr/bin/time -v):"
echo
echo "| command | median wall time | peak memory | all runs [s] |"
echo "| --- | --- | --- | --- |"
measure "jav_sim simulate (Fig. 3)" "$SIM" simulate --V0 14.4 --theta0 37.2 --alpha0 13.8 --phidot0 -5.35 --y0 2.21
measure "jav_sim map 81x81, 1 thread" "$SIM" map --V0 16 --y0 2.0 --theta0 40 --grid 81 --threads 1 --out "$TMP/map1.csv"
measure "jav_sim map 81x81, 2 threads" "$SIM" map --V0 16 --y0 2.0 --theta0 40 --grid 81 --threads 2 --out "$TMP/map2.csv"
measure "jav_sim optimize --V0 16 --y0 2.0" "$SIM" optimize --V0 16 --y0 2.0
measure "jav_sim fit data/campaign" "$SIM" fit data/campaign
measure "jav_sim analyze data/campaign (full library)" "$SIM" analyze data/campaign --quiet
if [[ -x "$TRACK" && -f data/footage/sample_field.mp4 ]]; then
  N=1 measure "jav_track data/footage/sample_field.mp4 (1 run)" "$TRACK" data/footage/sample_field.mp4
  measure "OpenCV decode loop, same file" "$DECODE" data/footage/sample_field.mp4
  frames="$("$DECODE" data/footage/sample_field.mp4 | sed 's/.*"frames": \([0-9]*\).*/\1/')"
  echo
  echo "Footage: $frames frames; frames per second = $frames / wall time of each row above."
fi
echo
echo "load after: $(uptime)" >&2
echo "Load at end: $(cut -d' ' -f1-3 /proc/loadavg)"
