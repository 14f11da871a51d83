#!/usr/bin/env bash
# Runs the cargo-fuzz targets (every parser) for SECONDS each (default 600) and prints, per target,
# the executions, coverage and crashes found. Not part of `make test`: fuzzing is a campaign, not a test.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]
# cargo-fuzz needs nightly-only rustc flags; RUSTC_BOOTSTRAP=1 lets the stable toolchain accept them.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs=${1:-600}; shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(ltl_parse pomdp_parse json_model prism_parse drn_parse)
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz
mkdir -p ../target/fuzz-logs
for t in "${targets[@]}"; do
  log=../target/fuzz-logs/$t.log
  RUSTC_BOOTSTRAP=1 cargo fuzz run "$t" -- -max_total_time="$secs" -rss_limit_mb=2048 -max_len=4096 >"$log" 2>&1 \
    && verdict="no crash" || verdict="FAILED (see $log)"
  stats=$(grep -E '^#[0-9]+.*(DONE|pulse)' "$log" | tail -1 | sed -E 's/^#([0-9]+)\s+\w+\s+cov: ([0-9]+) ft: ([0-9]+).*exec\/s: ([0-9]+).*/runs \1, cov \2, ft \3, \4 exec\/s/')
  printf '%-12s %4ss  %s  %s\n' "$t" "$secs" "$verdict" "$stats"
done
