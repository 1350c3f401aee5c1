#!/usr/bin/env bash
# Fuzzes each target in turn for SECONDS (default 600) on fuzz/corpus/TARGET plus fuzz/seeds/TARGET, then
# minimises fuzz/corpus/TARGET to the inputs that add coverage beyond the seeds. Inputs are capped at 4 KiB; a
# crash or timeout does not stop the run (fork mode), its input lands in fuzz/artifacts/TARGET/.
# Usage: bash fuzz/run.sh [SECONDS [TARGET...]]   (needs cargo-fuzz and a nightly toolchain)
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(bvh asf_amc csv pack)
dir=()
[ -n "${CARGO_TARGET_DIR:-}" ] && dir=(--target-dir "$CARGO_TARGET_DIR/fuzz")
for t in "${targets[@]}"; do
  mkdir -p "fuzz/corpus/$t"
  echo "=== $t: fuzzing ${secs}s"
  cargo +nightly fuzz run "${dir[@]}" "$t" "fuzz/corpus/$t" "fuzz/seeds/$t" -- -max_len=4096 \
    -max_total_time="$secs" -timeout=10 -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 2>&1 |
    grep -E '^#[0-9]+: (cov|DONE)|crash|timeout|oom' | tail -n 3
  echo "=== $t: minimising"
  tmp=$(mktemp -d)
  cp "fuzz/seeds/$t"/* "$tmp/"
  cargo +nightly fuzz run "${dir[@]}" "$t" "$tmp" "fuzz/corpus/$t" -- -merge=1 -max_len=4096 2>&1 |
    grep -E '^MERGE-OUTER: [0-9]+ new files' || true
  for s in "fuzz/seeds/$t"/*; do rm -f "$tmp/$(basename "$s")"; done
  rm -rf "fuzz/corpus/$t"
  mkdir -p "fuzz/corpus/$t"
  cp "$tmp"/* "fuzz/corpus/$t/" 2>/dev/null || true
  rm -rf "$tmp"
  echo "=== $t: $(ls "fuzz/corpus/$t" | wc -l) corpus files, $(cat "fuzz/corpus/$t"/* 2>/dev/null | wc -c) bytes"
done
