#!/usr/bin/env bash
# Issue 10's comparison at one step length (docs/fused.md): on the held-out routes 03, 04, 24, 25,
# 26, every step method (`pdr`, `pdr-phone-ahrs`, `pdr-imu`, `fused`, `fused-dl-speed`) walks with
# the step length K calibrated on the tuning routes 01, 02, 21, 22, 23 (`pdr-fixed`'s K), so that
# the heading sources are compared at equal distance; the learned model (`dl-velocity-speed`, each
# walk with its own fold's model) brings its own speed. Both protocols; the pooled landmark-error
# CDFs go to docs/figures/cdf_same_step_<protocol>.svg, the reports to out/same-step/.
#   research/scripts/same_step_length.sh
# Needs: cargo build --release --bin inav (or INAV=path); the fold speed models out/models/b*-velocity-speed.json
# (training/folds.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
INAV=${INAV:-target/release/inav}
D=${DATA:-../shared/data}
mkdir -p out/same-step docs/figures
TUNE=$(ls $D/ipin2023/*.txt.gz | grep -E "Trial(0[12]|2[123])_")
summary() { python3 research/scripts/summary.py "$1"; }
K=$($INAV eval $TUNE --stride fixed --calibrate-on $TUNE --only pdr-fixed 2>&1 >/dev/null | sed -n 's/^pdr-fixed: K = //p')
echo "K calibrated on the tuning routes: $K m"
for proto in start-pose start-position; do
  extra=(); [ $proto = start-position ] && extra=(--declination 4)
  echo "== held-out routes, $proto, step length $K m"
  $INAV experiment --split training/split.json --folds b1,b2,b3,b4,b5 --models out/models --protocol $proto "${extra[@]}" \
    --walks Trial03,Trial04,Trial24,Trial25,Trial26 --step-length "$K" --svg docs/figures/cdf_same_step_$proto.svg --json \
    2>/dev/null > out/same-step/$proto.json
  summary out/same-step/$proto.json
  echo "== held-out routes, $proto, step length $K m, what a browser gives (--sensors browser)"
  $INAV eval $(ls $D/ipin2023/*.txt.gz | grep -E "Trial(0[34]|2[456])_") --protocol $proto "${extra[@]}" --sensors browser \
    --step-length "$K" --only pdr,pdr-phone-ahrs,fused --json > out/same-step/$proto-browser.json
  summary out/same-step/$proto-browser.json
  echo "== held-out routes, $proto, step length $K m, the fused methods' smoothed walk (--smoothed)"
  $INAV experiment --split training/split.json --folds b1,b2,b3,b4,b5 --models out/models --protocol $proto "${extra[@]}" \
    --walks Trial03,Trial04,Trial24,Trial25,Trial26 --step-length "$K" --smoothed --svg docs/figures/cdf_same_step_smoothed_$proto.svg \
    --json 2>/dev/null > out/same-step/$proto-smoothed.json
  summary out/same-step/$proto-smoothed.json
done
