#!/usr/bin/env bash
# Builds the explorer into web/dist/: the engine compiled to WebAssembly (pulloff-web, this
# folder's crate), its JavaScript glue by wasm-bindgen, and the page (web/static/).
#
# Installs what it needs: the wasm32-unknown-unknown target (rustup) and wasm-bindgen's command
# line tool at exactly the version web/Cargo.lock pins, and binaryen's wasm-opt from npm (both
# into web/target/tools, once).
set -euo pipefail
web="$(cd "$(dirname "$0")" && pwd)"
cd "$web"
target="${CARGO_TARGET_DIR:-$web/target}"
rustup target add wasm32-unknown-unknown >/dev/null 2>&1 || rustup target add wasm32-unknown-unknown
version="$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)"
tools="$web/target/tools"
bindgen="$tools/bin/wasm-bindgen"
if ! { [ -x "$bindgen" ] && [ "$("$bindgen" --version)" = "wasm-bindgen $version" ]; }; then
  if command -v wasm-bindgen >/dev/null && [ "$(wasm-bindgen --version)" = "wasm-bindgen $version" ]; then
    bindgen="$(command -v wasm-bindgen)"
  else
    echo "installing wasm-bindgen-cli $version into $tools (once)" >&2
    cargo install --quiet wasm-bindgen-cli --version "$version" --root "$tools"
  fi
fi
cargo build --locked --release --target wasm32-unknown-unknown
rm -rf "$web/dist"
mkdir -p "$web/dist/pkg"
"$bindgen" --target web --no-typescript --remove-name-section --remove-producers-section \
  --out-dir "$web/dist/pkg" "$target/wasm32-unknown-unknown/release/pulloff_web.wasm"
# binaryen's wasm-opt (npm's build of it, pinned) shrinks the engine under 2 MB without the
# speed "z" costs. Without node and npm the unoptimised file is kept, with a warning.
binaryen_version=132.0.0
opt="$tools/binaryen/node_modules/binaryen/bin/wasm-opt"
if [ ! -f "$opt" ] && command -v npm >/dev/null; then
  echo "installing binaryen $binaryen_version (wasm-opt) into $tools/binaryen (once)" >&2
  npm install --silent --no-audit --no-fund --prefix "$tools/binaryen" "binaryen@$binaryen_version" >/dev/null
fi
if [ -f "$opt" ] && command -v node >/dev/null; then
  node "$opt" -Oz --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
    --enable-mutable-globals --enable-reference-types --enable-multivalue \
    "$web/dist/pkg/pulloff_web_bg.wasm" -o "$web/dist/pkg/pulloff_web_bg.wasm"
else
  echo "warning: no node/npm for binaryen's wasm-opt: the engine is left as rustc wrote it (larger)" >&2
fi
cp -R "$web/static/." "$web/dist/"
size=$(wc -c <"$web/dist/pkg/pulloff_web_bg.wasm")
echo "built $web/dist (engine: $size bytes of WebAssembly)"
