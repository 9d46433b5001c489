#!/usr/bin/env bash
# Builds the kiln web page's WebAssembly (crates/kiln-web-wasm: kiln-shadow's volume rules and
# silhouettes) into crates/kiln-web/page/kiln_web.wasm, which kiln-web embeds in every page.
# Run it after changing kiln-shadow or kiln-web-wasm; a kiln-web test fails while the
# committed file is not what the source builds. Needs the wasm32-unknown-unknown target
# (`rustup target add wasm32-unknown-unknown`). Paths are remapped so the bytes do not depend
# on where the checkout or the cargo home lie.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-crates/kiln-web/page/kiln_web.wasm}
target_dir=${KILN_WASM_TARGET_DIR:-target/wasm}
root=$(pwd)
cargo_home=${CARGO_HOME:-$HOME/.cargo}
RUSTFLAGS="--remap-path-prefix=$root=kiln --remap-path-prefix=$cargo_home=cargo -C panic=abort" \
    cargo build --quiet --release --locked --target wasm32-unknown-unknown -p kiln-web-wasm --target-dir "$target_dir" \
    --config profile.release.debug=0 --config profile.release.strip=true --config profile.release.lto=true \
    --config profile.release.codegen-units=1 --config "profile.release.opt-level=\"s\""
cp "$target_dir/wasm32-unknown-unknown/release/kiln_web_wasm.wasm" "$out.tmp"
mv "$out.tmp" "$out"
