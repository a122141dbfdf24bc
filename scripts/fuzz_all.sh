#!/usr/bin/env bash
# Runs every fuzz target in turn (default 600 s each) at the lowest priority, from the
# regression corpus, and copies what libFuzzer finds (crashes, timeouts, out-of-memory inputs)
# into tests/fuzz_corpus/<target>/ so that the CPU tests replay it. Needs cargo-fuzz
# (`cargo install cargo-fuzz`); runs on a stable toolchain (no sanitizer: see docs/fuzzing.md).
#   scripts/fuzz_all.sh [seconds per target] [targets...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-600}"
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(obj stl urdf tracker_config measurements mcap rosbag2 sqlite3)
work="${FUZZ_WORK:-/tmp/inhand_fuzz}"
for target in "${targets[@]}"; do
  mkdir -p "$work/corpus/$target" "$work/artifacts/$target"
  max_len=16384
  case "$target" in urdf|mcap|sqlite3) max_len=65536 ;; esac
  echo "== $target: $seconds s"
  nice -n 19 cargo fuzz run --sanitizer none "$target" "$work/corpus/$target" \
    "tests/fuzz_corpus/$target" -- -max_total_time="$seconds" -timeout=10 \
    -max_len="$max_len" -rss_limit_mb=4096 -artifact_prefix="$work/artifacts/$target/" \
    -print_final_stats=1 || echo "== $target stopped on a finding (exit $?)"
  for found in "$work/artifacts/$target"/*; do
    [ -e "$found" ] || continue
    cp "$found" "tests/fuzz_corpus/$target/found_$(basename "$found")"
    echo "kept $found as a regression input"
  done
done
