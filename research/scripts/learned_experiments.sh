#!/usr/bin/env bash
# The learned methods' experiments of docs/learned.md (issue 9): every experiment of
# training/split.json scored with its own folds' models (training/folds.sh), beside pdr and
# pdr-imu, under both landmark protocols where the data allow (ms-indoor has no true north:
# start-pose only). Writes out/exp/<name>-<protocol>.md (the table), .json (the inav eval
# schema) and docs/figures/cdf_<name>_<protocol>.svg.
#   research/scripts/learned_experiments.sh [a b c]      default: all three
set -euo pipefail
cd "$(dirname "$0")/../.."
INAV=${INAV:-target/release/inav}
mkdir -p out/exp docs/figures
run() { # name folds protocol [extra args]
  local name=$1 folds=$2 proto=$3; shift 3
  echo "experiment $name ($folds), $proto"
  $INAV experiment --split training/split.json --folds "$folds" --models out/models --protocol "$proto" "$@" \
    --svg docs/figures/cdf_${name}_${proto}.svg > out/exp/$name-$proto.md 2> out/exp/$name-$proto.log
  cat out/exp/$name-$proto.md
}
for e in ${*:-a b c}; do
  case $e in
    a) run a a start-pose; run a a start-position --declination 4 ;;
    b) run b b1,b2,b3,b4,b5 start-pose; run b b1,b2,b3,b4,b5 start-position --declination 4 ;;
    c) run c c start-pose ;;
  esac
done
