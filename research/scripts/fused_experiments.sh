#!/usr/bin/env bash
# The fused estimator's figures of docs/fused.md (issue 10): the held-out routes 03, 04, 24, 25, 26
# (settings tuned on 01, 02, 21, 22, 23), both protocols, `pdr`, `pdr-imu`, `dl-velocity`, `fused`
# and `fused-dl` (each walk with the dl-velocity model of the fold that tests its route), then the
# ablation (`inav eval --ablation`), then ms-indoor (start-pose; never tuned on), also fed the raw
# gyroscope, with the filter's bias against Android's (`research/src/bin/gyro_bias.rs`).
# Writes out/fused/*.json (the inav eval schema) and prints the tables' numbers.
#   research/scripts/fused_experiments.sh [tune]      tune: the tuning routes instead of the held-out ones
# Needs: cargo build --release --bin inav (or INAV=path); the fold models in out/models (training/folds.sh; with
# TARGETS=velocity-speed-var also the `-var` rows: the model's variance head).
set -euo pipefail
cd "$(dirname "$0")/../.."
INAV=${INAV:-target/release/inav}
D=${DATA:-../shared/data}
mkdir -p out/fused
if [ "${1:-}" = tune ]; then W=Trial01,Trial02,Trial21,Trial22,Trial23; R='0[12]|2[123]'; name=tune; else W=Trial03,Trial04,Trial24,Trial25,Trial26; R='0[34]|2[456]'; name=held; fi
FILES=$(ls $D/ipin2023/*.txt.gz | grep -E "Trial($R)_")
summary() { python3 research/scripts/summary.py "$1"; }
# The building's axis, always from the tuning routes (01, 02, 21-23), never from the routes scored:
# from their surveyed landmarks (a floor plan's axis; true north − 4° declination = the filter's
# magnetic frame), and from their walks' own dominant directions (sensors only, no truth).
TUNE_FILES=$(ls $D/ipin2023/*.txt.gz | grep -E "Trial(0[12]|2[123])_")
axis_of() { $INAV building-axis $TUNE_FILES "$@" --json | python3 -c 'import json,sys; print(round(json.load(sys.stdin)["axis"]["azimuth_deg"], 1))'; }
AXIS_PLAN=$(axis_of --from landmarks --declination 4)
AXIS_WALKS=$(axis_of --from walks)
AXIS_WALKS_BROWSER=$(axis_of --from walks --sensors browser)
echo "== the building's axis from the tuning routes: landmarks $AXIS_PLAN°, walks $AXIS_WALKS° (browser $AXIS_WALKS_BROWSER°)"
for proto in start-pose start-position; do
  extra=(); [ $proto = start-position ] && extra=(--declination 4)
  for sens in all browser; do
    for view in path smoothed live; do
      v=(); [ $view != path ] && v=(--$view)
      walks=$AXIS_WALKS; [ $sens = browser ] && walks=$AXIS_WALKS_BROWSER
      echo "== $name routes, $proto, $sens sensors, $view: with the plan's axis ($AXIS_PLAN°, 1σ 3°)"
      $INAV experiment --split training/split.json --folds b1,b2,b3,b4,b5 --models out/models --protocol $proto "${extra[@]}" \
        --walks $W --sensors $sens "${v[@]}" --building-axis $AXIS_PLAN --json 2>/dev/null > out/fused/$name-$proto-$sens-$view-axis-plan.json
      summary out/fused/$name-$proto-$sens-$view-axis-plan.json
      echo "== $name routes, $proto, $sens sensors, $view: with the walks' axis ($walks°, 1σ 6°)"
      $INAV experiment --split training/split.json --folds b1,b2,b3,b4,b5 --models out/models --protocol $proto "${extra[@]}" \
        --walks $W --sensors $sens "${v[@]}" --building-axis $walks --building-axis-sd 6 --json 2>/dev/null > out/fused/$name-$proto-$sens-$view-axis-walks.json
      summary out/fused/$name-$proto-$sens-$view-axis-walks.json
    done
  done
done
for proto in start-pose start-position; do
  extra=(); [ $proto = start-position ] && extra=(--declination 4)
  echo "== $name routes, $proto: experiment (fold models)"
  $INAV experiment --split training/split.json --folds b1,b2,b3,b4,b5 --models out/models --protocol $proto "${extra[@]}" \
    --walks $W --json 2>/dev/null > out/fused/$name-$proto-experiment.json
  summary out/fused/$name-$proto-experiment.json
  echo "== $name routes, $proto: ablation"
  $INAV eval $FILES --protocol $proto "${extra[@]}" --only pdr,fused,fused-no-mag,fused-no-zaru,fused-no-hde,fused-no-bias --ablation --json > out/fused/$name-$proto-ablation.json
  summary out/fused/$name-$proto-ablation.json
  echo "== $name routes, $proto: what a browser gives (--sensors browser)"
  $INAV eval $FILES --protocol $proto "${extra[@]}" --sensors browser --only pdr,pdr-phone-ahrs,fused --json > out/fused/$name-$proto-browser.json
  summary out/fused/$name-$proto-browser.json
  echo "== $name routes, $proto: what a browser gives, with the fold models (experiment --sensors browser)"
  $INAV experiment --split training/split.json --folds b1,b2,b3,b4,b5 --models out/models --protocol $proto "${extra[@]}" \
    --walks $W --sensors browser --json 2>/dev/null > out/fused/$name-$proto-browser-experiment.json
  summary out/fused/$name-$proto-browser-experiment.json
  for sens in all browser; do
    echo "== $name routes, $proto: the smoothed walk, $sens sensors (experiment --smoothed)"
    $INAV experiment --split training/split.json --folds b1,b2,b3,b4,b5 --models out/models --protocol $proto "${extra[@]}" \
      --walks $W --sensors $sens --smoothed --json 2>/dev/null > out/fused/$name-$proto-$sens-smoothed-experiment.json
    summary out/fused/$name-$proto-$sens-smoothed-experiment.json
  done
  echo "== $name routes, $proto: scored on what was shown live (experiment --live)"
  $INAV experiment --split training/split.json --folds b1,b2,b3,b4,b5 --models out/models --protocol $proto "${extra[@]}" \
    --walks $W --live --json 2>/dev/null > out/fused/$name-$proto-live-experiment.json
  summary out/fused/$name-$proto-live-experiment.json
  echo "== $name routes, $proto: ablation, smoothed"
  $INAV eval $FILES --protocol $proto "${extra[@]}" --only pdr,fused,fused-no-mag,fused-no-zaru,fused-no-hde,fused-no-bias --ablation --smoothed --json > out/fused/$name-$proto-ablation-smoothed.json
  summary out/fused/$name-$proto-ablation-smoothed.json
done
if [ "$name" = held ]; then
  echo "== ms-indoor, start-pose (all 571 walks)"
  $INAV eval $(find $D/ms-indoor -name '*.txt.gz' | sort) --only pdr,pdr-imu,fused,fused-no-mag --ablation --json > out/fused/ms-indoor-start-pose.json
  summary out/fused/ms-indoor-start-pose.json
  echo "== ms-indoor F1-F4, start-pose, the shipped model's experiment c (fused-dl-speed-var: its variance head)"
  $INAV experiment --split training/split.json --folds c --models out/models --json 2>/dev/null > out/fused/ms-indoor-experiment-c.json
  summary out/fused/ms-indoor-experiment-c.json
  $INAV experiment --split training/split.json --folds c --models out/models --smoothed --json 2>/dev/null > out/fused/ms-indoor-experiment-c-smoothed.json
  summary out/fused/ms-indoor-experiment-c-smoothed.json
  echo "== ms-indoor, start-pose, the raw gyroscope (TYPE_GYROSCOPE_UNCALIBRATED): with and without the bias state"
  $INAV eval $(find $D/ms-indoor -name '*.txt.gz' | sort) --raw-gyro --only pdr,fused,fused-no-bias --ablation --json > out/fused/ms-indoor-raw-gyro.json
  summary out/fused/ms-indoor-raw-gyro.json
  echo "== ms-indoor: the filter's vertical bias against Android's (raw rates)"
  cargo run --release -p inertial-nav-research --bin gyro_bias -- $(find $D/ms-indoor -name '*.txt.gz' | sort)
fi
