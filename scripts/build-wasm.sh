#!/usr/bin/env bash
# Builds the release wasm, generates the JS glue (wasm-bindgen --target web), optimises it with
# binaryen's wasm-opt from npm (not Debian's: it breaks wasm-bindgen output), copies the front-end
# libraries into www/vendor and the classic and peer benchmarks from ../shared into www/models, and prints
# the module's size. Output: www/pkg/, www/vendor/, www/models/*.{pomdp,prism,props} (all ignored by git).
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --release --lib --target wasm32-unknown-unknown
rm -rf www/pkg
wasm-bindgen --target web --no-typescript --out-dir www/pkg \
  "${CARGO_TARGET_DIR:-target}/wasm32-unknown-unknown/release/pomcheck.wasm"
raw=$(stat -c %s www/pkg/pomcheck_bg.wasm)
node_modules/.bin/wasm-opt -O3 --enable-bulk-memory --enable-nontrapping-float-to-int \
  --enable-sign-ext --enable-mutable-globals --enable-reference-types --enable-multivalue \
  www/pkg/pomcheck_bg.wasm -o www/pkg/pomcheck_bg.opt.wasm
mv www/pkg/pomcheck_bg.opt.wasm www/pkg/pomcheck_bg.wasm
opt=$(stat -c %s www/pkg/pomcheck_bg.wasm)
printf '[build] wasm: %d KiB after wasm-bindgen, %d KiB after wasm-opt -O3 (www/pkg/pomcheck_bg.wasm)\n' \
  $((raw / 1024)) $((opt / 1024))

mkdir -p www/vendor
cp node_modules/@viz-js/viz/dist/viz.js www/vendor/viz.js
cp node_modules/uplot/dist/uPlot.esm.js www/vendor/uPlot.esm.js
cp node_modules/uplot/dist/uPlot.min.css www/vendor/uPlot.min.css

# The page's classic benchmarks come from the workplace's shared folder, not from copies in the
# repository (their labels, www/models/*.labels.json, are ours).
for m in Tiger Hallway; do
  src=../shared/benchmarks/$m.pomdp
  [ -f "$src" ] || src=/work/shared/benchmarks/$m.pomdp
  if [ -f "$src" ]; then
    cp "$src" "www/models/$(echo "$m" | tr '[:upper:]' '[:lower:]').pomdp"
  else
    echo "[build] note: $src not found; the page's $m entry will be missing"
  fi
done

# Peer benchmarks (explicit PRISM POMDPs with their properties), copied the same way.
for m in refuel-06 grid-10 nrp-8; do
  for ext in prism props; do
    src=../shared/benchmarks/peer/$m.$ext
    [ -f "$src" ] || src=/work/shared/benchmarks/peer/$m.$ext
    if [ -f "$src" ]; then
      cp "$src" "www/models/$m.$ext"
    else
      echo "[build] note: $src not found; the page's peer:$m entry will be missing"
    fi
  done
done
