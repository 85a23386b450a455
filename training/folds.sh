#!/usr/bin/env bash
# Trains every experiment of training/split.json for both models (issue 9), skipping those whose
# model file exists, so the folds can run across sessions. Writes out/models/<exp>-<target>.*
# (ONNX, weight file, metadata) and logs to out/models/<exp>-<target>.log.
#   training/folds.sh [experiments...]      default: c b1 b2 b3 b4 b5 a
# Needs: cargo build --release --bin inav; a Python with training/requirements.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
INAV=target/release/inav
EXPS=${*:-c b1 b2 b3 b4 b5 a}
EPOCHS_VELOCITY=${EPOCHS_VELOCITY:-40}
EPOCHS_THESIS=${EPOCHS_THESIS:-20}
mkdir -p out/models out/ds
for target in velocity heading; do
  for e in $EXPS; do
    stem=out/models/$e-$target
    [ -f "$stem.safetensors" ] && { echo "$stem: done"; continue; }
    ch=9; model=thesis; epochs=$EPOCHS_THESIS
    [ $target = velocity ] && { ch=6; model=velocity; epochs=$EPOCHS_VELOCITY; }
    [ -f out/ds/$e-$target/manifest.json ] || \
      $INAV dataset --split training/split.json --experiment $e --target $target --channels $ch --out out/ds/$e-$target
    echo "training $stem ($model, $epochs epochs)"
    $PY training/train.py --data out/ds/$e-$target --model $model --epochs $epochs --out $stem > $stem.log 2>&1
    tr "\r" "\n" < $stem.log | grep -E "^epoch [0-9]+:" | tail -1 || true
  done
done
