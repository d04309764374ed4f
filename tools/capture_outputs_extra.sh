#!/usr/bin/env bash
# capture_outputs_extra.sh BUILD OUTDIR: the jav_sim outputs /work/tools/capture_outputs.sh leaves out (dispersion, robust optimum, discrepancy, the analyze report folder), for the byte-identity guard; run from the repository root. The discrepancy's "seconds" and report.md's folder path differ run to run.
set -u
B=$1; O=$2; mkdir -p "$O"; D=data/campaign; J=$B/apps/jav_sim
$J dispersion --samples 512 --mark 20,22 --json > $O/disp.json 2>/dev/null
$J dispersion --samples 256 --wind-sd 1 --scatter-from $D --json > $O/disp_scatter.json 2>/dev/null
$J optimize --V0 16 --y0 2.0 --robust p10 --robust-samples 64 --check-samples 256 --json > $O/robust.json 2>/dev/null
$J discrepancy $D --quiet --cv-folds 3 --json > $O/disc.json 2>/dev/null; echo "disc rc $?"
$J analyze $D --report $O/rep --quiet > /dev/null 2>&1; (cd $O/rep && md5sum *) > $O/rep.md5
echo extra
