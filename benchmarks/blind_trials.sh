#!/usr/bin/env bash
# The README's table of blind trials: synthetic campaigns with an undeclared effect (or none),
# each analysed by `jav_sim analyze` without being told what is in it.
#
#   bash benchmarks/blind_trials.sh [FILTER]     (FILTER: only rows whose truth contains it)
#
# Environment: BUILD_DIR (default build), JAV_SIM (default $BUILD_DIR/apps/jav_sim).
# Prints one markdown row per campaign: truth | selected (recovered +- std) | median distance
# error before -> after [%] | trajectory RMSE before -> after [m] | normalised RMS residual of the
# nominal -> final fit | wall time [s]. Seeds are fixed, so a rerun gives the same campaigns.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
JAV_SIM="${JAV_SIM:-$BUILD_DIR/apps/jav_sim}"
FILTER="${1:-}"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

# label;seed;synth arguments
TRIALS=(
  "none;101;"
  "none, field noise 1 cm / 0.5 deg;102;--noise-field-pos-m 0.01 --noise-field-phi-deg 0.5"
  "none, 15 throws;103;--throws 15"
  "pitch_damping_quadratic=0.9;104;--effect pitch_damping_quadratic=0.9"
  "pitch_damping_quadratic=0.4;105;--effect pitch_damping_quadratic=0.4"
  "pitch_damping_quadratic=0.7, field noise 4 cm / 2 deg;106;--effect pitch_damping_quadratic=0.7 --noise-field-pos-m 0.04 --noise-field-phi-deg 2"
  "pitch_damping_linear=-5;107;--effect pitch_damping_linear=-5"
  "pitch_damping_linear=-15;108;--effect pitch_damping_linear=-15"
  "wind=-2;109;--effect wind=-2"
  "wind=3;110;--effect wind=3"
  "wind_vertical=1;111;--effect wind_vertical=1"
  "drag_scale=1.1;112;--effect drag_scale=1.1"
  "lift_scale=0.8;113;--effect lift_scale=0.8"
  "lift_scale=0.9;114;--effect lift_scale=0.9"
  "moment_scale=1.15;115;--effect moment_scale=1.15"
  "drag_offset=0.1;116;--effect drag_offset=0.1"
  "lift_offset=0.15;117;--effect lift_offset=0.15"
  "moment_offset=0.1;118;--effect moment_offset=0.1"
  "aero_scale=0.85;119;--effect aero_scale=0.85"
  "drag_incidence=1.5;120;--effect drag_incidence=1.5"
  "pitch_damping_quadratic=0.9 wind=-2;121;--effect pitch_damping_quadratic=0.9 --effect wind=-2"
  "pitch_damping_linear=-10 drag_scale=1.08;122;--effect pitch_damping_linear=-10 --effect drag_scale=1.08"
  "pitch_damping_quadratic=0.9 aero_scale=0.92;123;--effect pitch_damping_quadratic=0.9 --effect aero_scale=0.92"
  "drag_scale=1.1 lift_scale=0.9 moment_scale=1.1;124;--effect drag_scale=1.1 --effect lift_scale=0.9 --effect moment_scale=1.1"
)

echo "| truth | selected (recovered) | dist. err. [%] | RMSE [m] | norm. RMS | time [s] |"
echo "| --- | --- | --- | --- | --- | --- |"
for t in "${TRIALS[@]}"; do
  IFS=';' read -r label seed args <<<"$t"
  [[ -n "$FILTER" && "$label" != *"$FILTER"* ]] && continue
  dir="$TMP/c$seed"
  # shellcheck disable=SC2086
  "$JAV_SIM" synth "$dir" --throws 35 --seed "$seed" $args >/dev/null 2>&1
  start=$(date +%s.%N)
  "$JAV_SIM" analyze "$dir" --json >"$TMP/r.json" 2>"$TMP/err.txt" || { echo "| $label | analyze failed: $(tail -1 "$TMP/err.txt") | | | | |"; continue; }
  end=$(date +%s.%N)
  python3 - "$label" "$TMP/r.json" "$start" "$end" <<'EOF'
import json, sys
label, path, t0, t1 = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
d = json.load(open(path))
sel = []
for s in d["selected"]:
    ps = " ".join(f"{k}={v:.4g}+-{s['params_std'][k]:.2g}" for k, v in s["params"].items())
    sel.append(f"{s['effect']} {ps}")
b, f = d["baseline"], d["final"]
print(f"| {label} | {' + '.join(sel) or 'nothing'} | "
      f"{b['distance_error_pct']['median']:.2f} -> {f['distance_error_pct']['median']:.2f} | "
      f"{b['trajectory_rmse_m']:.3f} -> {f['trajectory_rmse_m']:.3f} | "
      f"{d['nominal_fit']['rms_normalised']:.2f} -> {d['final_fit']['rms_normalised']:.2f} | {t1 - t0:.1f} |")
EOF
done
