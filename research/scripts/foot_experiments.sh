#!/usr/bin/env bash
# Foot-mounted figures of docs/foot.md (issue 11): every foot method on the tuning and the
# held-out part of training/foot_split.json (foot-gcp footprints, foot-vicon motion capture),
# and the x-io loops (used by neither part); with out/models/foot-velocity-speed.json
# (training/foot_model.sh), the learned foot-mounted method `dl-foot` too. JSON reports into out/foot/, the held-out CDFs into
# docs/figures/foot/. Usage: research/scripts/foot_experiments.sh [DATA_DIR (default ../shared/data)]
set -euo pipefail
cd "$(dirname "$0")/../.."
DATA=${1:-../shared/data}
# INAV=path: that CLI instead of a fresh `cargo build --release --bin inav`.
if [ -z "${INAV:-}" ]; then cargo build --release --quiet --bin inav; INAV=target/release/inav; fi
mkdir -p out/foot docs/figures/foot
# The learned foot-mounted method where its model has been trained (training/foot_model.sh).
MODEL=()
[ -f out/models/foot-velocity-speed.json ] && MODEL=(--foot-model out/models/foot-velocity-speed.json)
files() { # kind part
  node -e '
    const s = JSON.parse(require("fs").readFileSync("training/foot_split.json", "utf8"))[process.argv[1]];
    for (const n of s[process.argv[2]]) console.log(`${process.argv[3]}/${s.data}/${n}.csv.gz`);
  ' "$1" "$2" "$DATA"
}
for part in tune test; do
  for kind in footprints mocap; do
    svg=()
    [ "$part" = test ] && svg=(--svg "out/foot/svg_$kind")
    mapfile -t f < <(files "$kind" "$part")
    "$INAV" eval --json "${svg[@]}" "${MODEL[@]}" "${f[@]}" > "out/foot/${part}_${kind}.json"
    "$INAV" eval "${MODEL[@]}" "${f[@]}" | grep -E "^(footprints|mocap) " | sed "s/^/$part: /"
  done
done
cp out/foot/svg_footprints/cdf_foot_footprints_pct.svg out/foot/svg_footprints/cdf_foot_footprints_m.svg \
   out/foot/svg_mocap/cdf_foot_mocap_m.svg docs/figures/foot/
"$INAV" eval --json "$DATA"/xio-gait/*.csv > out/foot/xio.json
"$INAV" eval "$DATA"/xio-gait/*.csv
