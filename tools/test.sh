#!/usr/bin/env bash
# The README's test command: installs what the tests need on a Debian/Ubuntu machine with
# Rust (Debian packages when missing, the Khronos glTF validator from npm once), checks
# formatting and lints, then runs every test and prints how long the suite took. `.ci/run`
# calls exactly this. Installing packages needs root (or sudo); extra arguments go to
# `cargo test` (e.g. `tools/test.sh -p kiln-bake`).
set -euo pipefail
cd "$(dirname "$0")/.."

# EGL + Mesa's llvmpipe for headless GLES2, glslangValidator for the shader checks, Xvfb for
# the window test of `kiln view`, assimp-testmodels (real glTF 2.0 samples the importer
# test reads), Chromium (headless, SwiftShader's WebGL1) for the page of
# `kiln web`, DejaVu Sans for the text of `kiln bench --plot`'s charts, Embree 3 (the bake's
# ray caster where installed; the tests compare it with kiln's own BVH), a C++ compiler for
# the meshopt crate, Python's venv for Ray (tools/ray: the sharded bake's test on a local cluster).
packages=(libegl1 libgles2 libegl-mesa0 libgl1-mesa-dri glslang-tools xvfb xauth chromium fonts-dejavu-core libembree3-3 g++ assimp-testmodels)
missing=()
command -v python3 >/dev/null && python3 -c "import venv, ensurepip" 2>/dev/null || missing+=(python3 python3-venv)
# Node for the Khronos glTF validator the baked-file tests run (tools/validate-gltf.mjs).
command -v node >/dev/null && command -v npm >/dev/null || missing+=(nodejs npm)
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    sudo=()
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    echo "installing: ${missing[*]}"
    "${sudo[@]}" apt-get update
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
fi

# The Khronos glTF validator (npm package gltf-validator) into tools/node_modules, once.
if [ ! -f tools/node_modules/gltf-validator/package.json ]; then
    echo "installing: gltf-validator (npm)"
    npm install --no-save --no-audit --no-fund --prefix tools gltf-validator@2.0.0-dev.3.10
fi

# Ray (PyPI, pinned in tools/ray/requirements.txt) into tools/ray/.venv, once.
tools/ray/setup.sh

# The engine plugins' pinned npm packages (three.js, Babylon.js) for the pages the engines
# test opens (crates/kiln-cli/tests/cli/engines.rs), from their lock files, once; then the
# plugins' own unit tests (node --test).
for pkg in js/kiln-three js/kiln-babylon; do
    if [ ! -d "$pkg/node_modules" ] || [ "$pkg/package-lock.json" -nt "$pkg/node_modules/.package-lock.json" ]; then
        echo "installing: $pkg (npm ci)"
        (cd "$pkg" && npm ci --no-audit --no-fund)
    fi
done
node --test js/

# House rules: formatting and lints are part of the build (rustfmt.toml, clippy with warnings
# as errors, clippy.toml's disallowed methods).
command -v rustup >/dev/null && rustup component add rustfmt clippy >/dev/null 2>&1 || true
# The page's volume module (crates/kiln-web-wasm) is built for wasm32 by tools/build-wasm.sh;
# a test checks that the committed .wasm is what the source builds.
command -v rustup >/dev/null && rustup target add wasm32-unknown-unknown >/dev/null 2>&1 || true
started=$(date +%s)
cargo fmt --all --check
cargo clippy --workspace --all-targets -- -D warnings

# --no-fail-fast: one failing test binary must not hide the others' results.
cargo test --workspace --no-fail-fast "$@"
echo "test suite: $(($(date +%s) - started)) s (build included)"
