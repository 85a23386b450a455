#!/usr/bin/env bash
# The learned foot-mounted model (issue 11, docs/foot.md): the data set of the motion-capture
# trials of training/foot_model_split.json (200 Hz, 1 s windows, accelerometer and gyroscope;
# labels from the Vicon path: velocity in the IMU attitude's yaw frame and speed; training windows
# every 10 samples, validation and test every 50), then the `velocity-speed` network trained on
# it (seed 1). Writes out/ds/foot-velocity-speed and out/models/foot-velocity-speed.*; scored by
#   target/release/inav eval <foot logs> --foot-model out/models/foot-velocity-speed.json
# (research/scripts/foot_experiments.sh does it for the split). About 11 minutes here (30 epochs).
#   PYTHON=.venv-train/bin/python training/foot_model.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
cargo build --release --quiet --bin inav
target/release/inav dataset --split training/foot_model_split.json --experiment foot --target velocity-speed \
  --channels 6 --rate 200 --stride 50 --train-stride 10 --out out/ds/foot-velocity-speed
mkdir -p out/models
"$PYTHON" training/train.py --data out/ds/foot-velocity-speed --model velocity-speed --epochs 30 \
  --out out/models/foot-velocity-speed
