# Pomcheck: two commands matter, `make serve` and `make test`. Both install what is missing first.
.PHONY: setup wasm serve test lint test-native test-wasm test-e2e bench table

PORT ?= 8000

setup:
	@bash scripts/setup.sh

wasm: setup
	@bash scripts/build-wasm.sh

# Build, then serve the repository root on 127.0.0.1:$(PORT): that is the whole deployment.
serve: wasm
	@node scripts/serve.mjs $(PORT)

# Every test: formatting, lints, rustdoc warnings, native tests, wasm-bindgen tests in headless Chromium (main thread
# and dedicated worker), browser end-to-end tests. Each step prints its wall time.
test: setup
	@bash scripts/test.sh

lint:
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings
	RUSTDOCFLAGS="-D warnings" cargo doc --no-deps

test-native:
	cargo test

test-wasm: setup
	cargo test --target wasm32-unknown-unknown --test wasm_browser --test wasm_worker

test-e2e: wasm
	node --test --test-concurrency=1 tests/e2e/

bench:
	cargo bench

table:
	cargo run --release -- table
