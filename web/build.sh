#!/usr/bin/env bash
# Builds the explorer into web/dist/: the engine compiled to WebAssembly (pulloff-web, this
# folder's crate), its JavaScript glue by wasm-bindgen, and the page (web/static/).
#
# Installs what it needs: the wasm32-unknown-unknown target (rustup) and wasm-bindgen's command
# line tool at exactly the version web/Cargo.lock pins (into web/target/tools, once).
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
cp -R "$web/static/." "$web/dist/"
size=$(wc -c <"$web/dist/pkg/pulloff_web_bg.wasm")
echo "built $web/dist (engine: $size bytes of WebAssembly)"
