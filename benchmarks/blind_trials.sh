#!/usr/bin/env bash
# The README's tables of blind trials: synthetic campaigns with an undeclared effect, instrument
# fault or model-form mismatch (or none), each analysed by `jav_sim analyze` without being told
# what is in it.
#
#   bash benchmarks/blind_trials.sh [--list] [PATTERN...]
#
# A row runs when a PATTERN is a prefix of its name or a part of its truth label (no PATTERN:
# every row). Names: lib-1NN (the library table, the analysis' own table, spline and
# integrator as truth), mf-* (model-form mismatch on, below), e.g. `mf` (all of them),
# `mf-ts` (the field time scales), `mf-null lib-104` (two rows). --list prints the rows.
#
# Model-form mismatch ("mf" rows): the truth's coefficients come from the analytic slender-body
# model (`--truth-aero analytic`, evaluated exactly, no spline), scale with (Re/8e5)^-0.03
# (`--truth-re power:-0.03`, not the table's ln Re form), the tunnel is sampled at angles that
# are not the 5-deg knots and reach 72 deg (0,4,8,13,18,24,30,36,42,48,54,60,66,72: flights that
# pass 50 deg would otherwise test only the table's continuation), and the truth flights by
# Dopri5 at 1e-11 instead of CVODE Adams at 1e-9. The analysis sees only the campaign folder.
#
# Environment: BUILD_DIR (default build), JAV_SIM (default $BUILD_DIR/apps/jav_sim).
# Prints one markdown row per campaign: name | truth | selected (recovered +- std; [kind] when
# analyze reports it, and a discrepancy when it reports one) | median distance error before ->
# after [%] | trajectory RMSE before -> after [m] | normalised RMS residual of the nominal ->
# final fit | data checks not ok (when analyze reports them) | wall time of analyze [s]. Seeds
# are fixed, so a rerun gives the same campaigns.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
JAV_SIM="${JAV_SIM:-$BUILD_DIR/apps/jav_sim}"
LIST=0
PATTERNS=()
for a in "$@"; do
  case "$a" in
    --list) LIST=1 ;;
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) PATTERNS+=("$a") ;;
  esac
done
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

MF="--truth-aero analytic --truth-re power:-0.03 --tunnel-alphas-deg 0,4,8,13,18,24,30,36,42,48,54,60,66,72 --truth-method dopri5 --truth-rtol 1e-11"

# name;label;seed;synth arguments
TRIALS=(
  "lib-101;none;101;"
  "lib-102;none, field noise 1 cm / 0.5 deg;102;--noise-field-pos-m 0.01 --noise-field-phi-deg 0.5"
  "lib-103;none, 15 throws;103;--throws 15"
  "lib-104;pitch_damping_quadratic=0.9;104;--effect pitch_damping_quadratic=0.9"
  "lib-105;pitch_damping_quadratic=0.4;105;--effect pitch_damping_quadratic=0.4"
  "lib-106;pitch_damping_quadratic=0.7, field noise 4 cm / 2 deg;106;--effect pitch_damping_quadratic=0.7 --noise-field-pos-m 0.04 --noise-field-phi-deg 2"
  "lib-107;pitch_damping_linear=-5;107;--effect pitch_damping_linear=-5"
  "lib-108;pitch_damping_linear=-15;108;--effect pitch_damping_linear=-15"
  "lib-109;wind=-2;109;--effect wind=-2"
  "lib-110;wind=3;110;--effect wind=3"
  "lib-111;wind_vertical=1;111;--effect wind_vertical=1"
  "lib-112;drag_scale=1.1;112;--effect drag_scale=1.1"
  "lib-113;lift_scale=0.8;113;--effect lift_scale=0.8"
  "lib-114;lift_scale=0.9;114;--effect lift_scale=0.9"
  "lib-115;moment_scale=1.15;115;--effect moment_scale=1.15"
  "lib-116;drag_offset=0.1;116;--effect drag_offset=0.1"
  "lib-117;lift_offset=0.15;117;--effect lift_offset=0.15"
  "lib-118;moment_offset=0.1;118;--effect moment_offset=0.1"
  "lib-119;aero_scale=0.85;119;--effect aero_scale=0.85"
  "lib-120;drag_incidence=1.5;120;--effect drag_incidence=1.5"
  "lib-121;pitch_damping_quadratic=0.9 wind=-2;121;--effect pitch_damping_quadratic=0.9 --effect wind=-2"
  "lib-122;pitch_damping_linear=-10 drag_scale=1.08;122;--effect pitch_damping_linear=-10 --effect drag_scale=1.08"
  "lib-123;pitch_damping_quadratic=0.9 aero_scale=0.92;123;--effect pitch_damping_quadratic=0.9 --effect aero_scale=0.92"
  "lib-124;drag_scale=1.1 lift_scale=0.9 moment_scale=1.1;124;--effect drag_scale=1.1 --effect lift_scale=0.9 --effect moment_scale=1.1"
  "mf-null;none (model form only);201;$MF"
  "mf-null2;none (model form only), seed 2;202;$MF"
  "mf-k;pitch_damping_quadratic=0.9;203;$MF --effect pitch_damping_quadratic=0.9"
  "mf-ts1.005;field_time_scale=1.005;204;$MF --field-time-scale 1.005"
  "mf-ts1.01;field_time_scale=1.01;205;$MF --field-time-scale 1.01"
  "mf-ts1.03;field_time_scale=1.03;206;$MF --field-time-scale 1.03"
  "mf-ps1.005;field_pos_scale=1.005;207;$MF --field-pos-scale 1.005"
  "mf-ps1.012;field_pos_scale=1.012;208;$MF --field-pos-scale 1.012"
  "mf-ps1.03;field_pos_scale=1.03;209;$MF --field-pos-scale 1.03"
  "mf-to5;field_time_offset=5 ms;210;$MF --field-time-offset 0.005"
  "mf-to10;field_time_offset=10 ms;211;$MF --field-time-offset 0.010"
  "mf-to20;field_time_offset=20 ms;212;$MF --field-time-offset 0.020"
  "mf-cmband;cm_band dCm=0.15 at 12 deg, half width 12 deg (0..24 deg);213;$MF --effect cm_band=0.15,12,12"
  "mf-cmband-small;cm_band dCm=0.08 at 12 deg, half width 12 deg;214;$MF --effect cm_band=0.08,12,12"
  "mf-clband;cl_band dCl=-0.4 at 15 deg, half width 10 deg;215;$MF --effect cl_band=-0.4,15,10"
  "mf-windprofile;wind_profile -2 m/s at 2 m, exponent 0.3 + pitch_damping_quadratic=0.9;216;$MF --effect wind_profile=-2,2,0.3 --effect pitch_damping_quadratic=0.9"
  "mf-ts-k;field_time_scale=1.03 + pitch_damping_quadratic=0.9;217;$MF --field-time-scale 1.03 --effect pitch_damping_quadratic=0.9"
)

selected_row() {  # name label
  local name="$1" label="$2"
  ((${#PATTERNS[@]} == 0)) && return 0
  for p in "${PATTERNS[@]}"; do
    [[ "$name" == "$p"* || "$label" == *"$p"* ]] && return 0
  done
  return 1
}

if ((LIST)); then
  for t in "${TRIALS[@]}"; do
    IFS=';' read -r name label seed args <<<"$t"
    selected_row "$name" "$label" && echo "$name  seed $seed  $label  |  synth $args"
  done
  exit 0
fi

echo "| name | truth | selected (recovered) | dist. err. [%] | RMSE [m] | norm. RMS | checks not ok | time [s] |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
for t in "${TRIALS[@]}"; do
  IFS=';' read -r name label seed args <<<"$t"
  selected_row "$name" "$label" || continue
  dir="$TMP/c$seed"
  # shellcheck disable=SC2086
  if ! "$JAV_SIM" synth "$dir" --throws 35 --seed "$seed" $args >/dev/null 2>"$TMP/err.txt"; then
    echo "| $name | $label | synth failed: $(tail -1 "$TMP/err.txt") | | | | | |"
    continue
  fi
  start=$(date +%s.%N)
  "$JAV_SIM" analyze "$dir" --json >"$TMP/r.json" 2>"$TMP/err.txt" || { echo "| $name | $label | analyze failed: $(tail -1 "$TMP/err.txt") | | | | | |"; continue; }
  end=$(date +%s.%N)
  python3 - "$name" "$label" "$TMP/r.json" "$start" "$end" <<'EOF'
import json, sys
name, label, path, t0, t1 = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4]), float(sys.argv[5])
d = json.load(open(path))
sel = []
for s in d.get("selected", []):
    std = s.get("params_std", {})
    ps = " ".join(f"{k}={v:.4g}+-{std.get(k, float('nan')):.2g}" for k, v in s["params"].items())
    kind = f" [{s['kind']}]" if s.get("kind") else ""
    sel.append(f"{s['effect']} {ps}{kind}")
disc = d.get("discrepancy")
if isinstance(disc, dict) and disc:
    sel.append(f"discrepancy d{disc.get('coefficient', '?')}(alpha) peak {disc.get('peak_delta', float('nan')):.3g} "
               f"at {disc.get('peak_alpha_deg', float('nan')):.1f} deg")
checks = d.get("data_checks")
if isinstance(checks, list):
    bad = [f"{c.get('name')}: {c.get('verdict')}" for c in checks if c.get("verdict") not in (None, "ok")]
    checks_txt = ", ".join(bad) or "all ok"
else:
    checks_txt = "-"
b, f = d["baseline"], d["final"]
print(f"| {name} | {label} | {' + '.join(sel) or 'nothing'} | "
      f"{b['distance_error_pct']['median']:.2f} -> {f['distance_error_pct']['median']:.2f} | "
      f"{b['trajectory_rmse_m']:.3f} -> {f['trajectory_rmse_m']:.3f} | "
      f"{d['nominal_fit']['rms_normalised']:.2f} -> {d['final_fit']['rms_normalised']:.2f} | {checks_txt} | {t1 - t0:.1f} |")
EOF
done
