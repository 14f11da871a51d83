#!/usr/bin/env bash
# The README's test command (`make test`) runs this: every check, in order, each timed.
set -euo pipefail
cd "$(dirname "$0")/.."

step() {
  local name=$1; shift
  local t0=$SECONDS
  printf '\n[test] %s: %s\n' "$name" "$*"
  "$@"
  printf '[test] %s: ok in %ds\n' "$name" $((SECONDS - t0))
}

# The whole run writes about 3 GB under target/ (debug test binaries, the wasm32 builds, the release CLI).
free_kb=$(df -Pk . | awk 'NR == 2 { print $4 }')
printf '[test] disk: %d MiB free here\n' $((free_kb / 1024))
if [ "$free_kb" -lt $((3 * 1024 * 1024)) ]; then
  printf '[test] warning: under 3 GiB free; the builds may fail with "No space left on device"\n' >&2
fi

step fmt cargo fmt --check
step clippy cargo clippy --all-targets -- -D warnings
step doc env RUSTDOCFLAGS="-D warnings" cargo doc --no-deps
step native cargo test
step wasm-bindgen-test cargo test --target wasm32-unknown-unknown --test wasm_browser --test wasm_worker
step build-wasm bash scripts/build-wasm.sh
step build-cli cargo build --release --bin pomcheck
step e2e node --test --test-concurrency=1 tests/e2e/
printf '\n[test] all passed in %ds\n' "$SECONDS"
