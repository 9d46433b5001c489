#!/usr/bin/env bash
# Bakes the calibration scene with Blender's Cycles, when Blender is installed, beside
# `kiln bench --suite bake`, so both are timed on the same machine in one run.
#   apt-get install -y blender python3-numpy   # once
#   tools/bench-blender.sh [SAMPLES]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
script="$here/tools/blender/bake_lightmap.py"
samples="${1:-256}"
if ! command -v blender >/dev/null; then
    echo "blender is not installed (apt-get install -y blender python3-numpy); skipping the Cycles bake"
    exit 0
fi
out="$(mktemp -d)"
start=$(date +%s.%N)
blender -b --python-exit-code 1 --python "$script" -- \
    --light point --passes DIRECT,INDIRECT --samples "$samples" --out cycles --outdir "$out" >"$out/blender.log" 2>&1
end=$(date +%s.%N)
echo "Cycles, $samples samples: $(echo "$end - $start" | bc) s including Blender's start-up (bake time in $out/blender.log)"
"$here/target/release/kiln" bench --suite bake
