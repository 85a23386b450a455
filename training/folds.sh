#!/usr/bin/env bash
# Trains every experiment of training/split.json for both models (issue 9), skipping those whose
# model file exists, so the folds can run across sessions. Writes $MODELS/<exp>-<target>.*
# (ONNX, weight file, metadata) and logs to $MODELS/<exp>-<target>.log.
#   training/folds.sh [experiments...]      default: c b1 b2 b3 b4 b5 a
# Environment (defaults in brackets):
#   PYTHON [python3]  MODELS [out/models]  DS [out/ds]  TARGETS [velocity-speed velocity heading]
#     (also velocity-speed-var: the velocity-speed data set, a model that predicts its speed's variance)
#   TRAIN_STRIDE [the data set's stride]: training windows every N samples (validation and test
#     keep the 1 s stride), e.g. 25 for four times the training windows
#   EPOCHS_VELOCITY [40]  EPOCHS_THESIS [20]  INAV [target/release/inav]
#   PACING [time]: the truth between landmarks (inav dataset --truth-pacing: time or steps); give
#     steps its own DS folder, e.g. PACING=steps DS=out/ds-steps
#   AUGMENT [none]: train.py --augment, e.g. AUGMENT=tilt=45,gyro-bias=0.01 (velocity models only)
#   SEED [1]: the training seed (initialisation, batch order, dropout); one MODELS folder per seed,
#     e.g. SEED=2 MODELS=out/models/seed2 (the data sets do not depend on it)
# Needs: cargo build --release --bin inav; a Python with training/requirements.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
INAV=${INAV:-target/release/inav}
EXPS=${*:-c b1 b2 b3 b4 b5 a}
MODELS=${MODELS:-out/models}
DS=${DS:-out/ds}
TARGETS=${TARGETS:-velocity-speed velocity heading}
EPOCHS_VELOCITY=${EPOCHS_VELOCITY:-40}
EPOCHS_THESIS=${EPOCHS_THESIS:-20}
STRIDE_ARGS=()
[ -n "${TRAIN_STRIDE:-}" ] && STRIDE_ARGS=(--train-stride "$TRAIN_STRIDE")
mkdir -p "$MODELS" "$DS"
for target in $TARGETS; do
  for e in $EXPS; do
    stem=$MODELS/$e-$target
    [ -f "$stem.safetensors" ] && { echo "$stem: done"; continue; }
    ch=9; model=thesis; epochs=$EPOCHS_THESIS
    [ $target != heading ] && { ch=6; model=$target; epochs=$EPOCHS_VELOCITY; }
    data=${target%-var}
    [ -f "$DS/$e-$data/manifest.json" ] || \
      $INAV dataset --split training/split.json --experiment $e --target $data --channels $ch \
        "${STRIDE_ARGS[@]}" --truth-pacing "${PACING:-time}" --out "$DS/$e-$data"
    echo "training $stem ($model, $epochs epochs)"
    $PY training/train.py --data "$DS/$e-$data" --model $model --epochs $epochs --seed "${SEED:-1}" ${AUGMENT:+--augment "$AUGMENT"} --out "$stem" > "$stem.log" 2>&1
    tr "\r" "\n" < "$stem.log" | grep -E "^epoch [0-9]+:" | tail -1 || true
  done
done
