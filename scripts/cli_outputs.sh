#!/usr/bin/env bash
# Prints every user-visible CLI output that must not change across a refactor into one folder,
# one file per command, so that two builds can be compared with `diff -r`:
#   scripts/cli_outputs.sh target/release/inav out/before   # on the old tree
#   scripts/cli_outputs.sh target/release/inav out/after    # on the new tree
#   diff -r out/before out/after
# Needs ../shared/data beside the repository. Stderr is captured too (K values, warnings).
# Covers: the 40 IPIN walks under both protocols, path, --live and --smoothed, with the shipped
# learned methods; the ms-indoor walks; the foot-gcp and foot-vicon sets; replay, foot, steps,
# attitude, calibrate and stride-eval. Runs two commands at a time (about 6 min on 2 cores).
set -uo pipefail
INAV=${1:?usage: cli_outputs.sh INAV OUTDIR}
OUT=${2:?usage: cli_outputs.sh INAV OUTDIR}
D=${D:-$(cd "$(dirname "$0")/../.." && pwd)/shared/data}
mkdir -p "$OUT"
IPIN=("$D"/ipin2023/*.txt.gz)
TRAIN=("$D"/ipin2023/IPIN2023_T3_TrainingTrial{01,02,21,22,23}_*)
HELD=("$D"/ipin2023/IPIN2023_T3_TrainingTrial{03,04,24,25,26}_*)
X="$D/xio-gait"
T01="$D/ipin2023/IPIN2023_T3_TrainingTrial01_repetition01.txt.gz"
MS=($(find "$D/ms-indoor" -name '*.txt.gz' | sort))
DL=(--method dl-heading --method dl-velocity --method fused-dl)
run() { local name=$1; shift; "$INAV" "$@" >"$OUT/$name.out" 2>"$OUT/$name.err"; echo "$?" >"$OUT/$name.rc"; }
run eval_pose        eval "${IPIN[@]}" --json --protocol start-pose --stride fixed,pendulum,weinberg --calibrate-on "${TRAIN[@]}" &
run eval_position    eval "${IPIN[@]}" --json --protocol start-position --declination 4 --stride fixed,pendulum,weinberg --calibrate-on "${TRAIN[@]}" &
wait
run eval_default     eval "${IPIN[@]}" --json &
run eval_foot_oxford eval "$X/short_walk.csv" "$X/long_walk.csv" "$D/oxford-steps" --json &
wait
run eval_dl_pose     eval "${IPIN[@]}" --json --protocol start-pose "${DL[@]}" &
run eval_dl_position eval "${IPIN[@]}" --json --protocol start-position --declination 4 "${DL[@]}" &
wait
run eval_live_pose   eval "${IPIN[@]}" --json --protocol start-pose --live "${DL[@]}" &
run eval_live_position eval "${IPIN[@]}" --json --protocol start-position --declination 4 --live "${DL[@]}" &
wait
run eval_smooth_pose eval "${IPIN[@]}" --json --protocol start-pose --smoothed "${DL[@]}" &
run eval_smooth_position eval "${IPIN[@]}" --json --protocol start-position --declination 4 --smoothed "${DL[@]}" &
wait
run eval_browser_live eval "${IPIN[@]}" --json --sensors browser --live --method fused-dl &
run eval_ablation    eval "${IPIN[@]}" --json --ablation &
wait
run eval_msindoor    eval "${MS[@]}" --json --method fused-dl &
run eval_msindoor_live eval "${MS[@]}" --json --live &
wait
run eval_foot_gcp    eval "$D"/foot-gcp/*.csv.gz --json &
run eval_foot_vicon  eval "$D"/foot-vicon/*.csv.gz --json &
wait
run eval_text        eval "$T01" "$X/short_walk.csv"
run replay_synth     replay --synthetic --json
run replay_synth_txt replay --synthetic
run replay_t01       replay "$T01" --json
run replay_t01_pend  replay "$T01" --json --stride pendulum --calibrate-distance 42.0
run replay_xio       replay "$X/short_walk.csv" --json
run steps_t01        steps "$T01" --json
run steps_t01_win    steps "$T01" --json --detector windowed
run steps_oxford     steps --oxford "$D/oxford-steps" --json
for f in short_walk long_walk; do
  for m in zupt eskf eskf-smooth; do run "foot_${f}_$m" foot "$X/$f.csv" --json --method "$m"; done
  run "foot_${f}_mag" foot "$X/$f.csv" --json --detector magnitude
  run "foot_${f}_nozaru" foot "$X/$f.csv" --json --no-zaru
done
run foot_text        foot "$X/short_walk.csv"
run attitude_t01     attitude "$T01"
run attitude_t01_csv attitude "$T01" --csv --variant imu
run attitude_xio_csv attitude "$X/short_walk.csv" --csv --variant imu
run attitude_xio     attitude "$X/short_walk.csv"
run calibrate        calibrate "${IPIN[@]}" --json
run stride_eval      stride-eval --train "${TRAIN[@]}" --held-out "${HELD[@]}" --json
run bad_step_length  replay --synthetic --json --step-length=-1
run bad_step_nan     replay --synthetic --json --step-length=NaN
for f in "$OUT"/*.out; do gzip -nf "$f"; done 2>/dev/null
echo "wrote $(ls "$OUT" | wc -l) files to $OUT"
