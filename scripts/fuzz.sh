#!/usr/bin/env bash
# Fuzzing campaigns (issue 13): each cargo-fuzz target for SECONDS (default 600), its corpus
# in fuzz/corpus/<target>/ (not committed) seeded from fuzz/seeds/<target>/ and, for the readers,
# from the head of every real log in ../shared/data (read in place: the corpus stays outside git).
# A crash leaves its input in fuzz/artifacts/<target>/: fix it, then copy the input to
# fuzz/regressions/<target>/ (replayed by `cargo test --test native fuzz_corpus`).
# Needs `rustup toolchain install nightly` and `cargo install cargo-fuzz`.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]   (logs: out/fuzz/<target>.log)
set -euo pipefail
cd "$(dirname "$0")/.."
SECS=${1:-600}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=(readers model stream live plan)
DATA=../shared/data
mkdir -p out/fuzz
for t in "${TARGETS[@]}"; do
  mkdir -p "fuzz/corpus/$t"
  cp -n fuzz/seeds/"$t"/* "fuzz/corpus/$t/" 2>/dev/null || true
  if [ "$t" = readers ] && [ -d "$DATA" ]; then
    i=0
    for f in "$DATA"/ipin2023/*.txt.gz "$DATA"/ms-indoor/*/*.txt "$DATA"/xio-gait/*.csv "$DATA"/foot-vicon/*.csv* "$DATA"/foot-gcp/*.csv*; do
      [ -f "$f" ] || continue
      i=$((i + 1)); [ $i -gt 40 ] && break
      case "$f" in
        *.gz) zcat "$f" 2>/dev/null | head -c 4096 > "fuzz/corpus/$t/real_$i" || true ;;
        *) head -c 4096 "$f" > "fuzz/corpus/$t/real_$i" ;;
      esac
    done
  fi
  echo "== $t: $SECS s"
  (cd fuzz && cargo +nightly fuzz run "$t" "corpus/$t" -- -max_total_time="$SECS" -max_len=8192 -rss_limit_mb=2048) \
    2>&1 | tee "out/fuzz/$t.log" | grep -E "^(Done|#[0-9]+ +DONE)|SUMMARY|panicked|ERROR" || true
done
