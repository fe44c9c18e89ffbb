#!/usr/bin/env bash
# Renders the lighting pictures of the README and docs/lighting.md.
set -euo pipefail
cd "$(dirname "$0")/.."
D=${1:-../shared/data}
OUT=docs/images/shadows
mkdir -p "$OUT"
# Every shadow mode on the shadow test scene and on the chest CT (256² each).
cargo run -q --release -p lumivox-examples --bin shadows -- "$OUT" 256 | sed 's/^/  /'
# The README's first command (the default scene: Phong, a key light's shadow volume).
cargo run -q --release -- render --out docs/images/chest_dvr.png >/dev/null
# The same without shading, for comparison.
cargo run -q --release -- render --shadows none --shading none --out "$OUT/chest_unshaded.png" >/dev/null
# Bonsai: two coloured lights, deep shadow map; engine: soft shadow rays.
cargo run -q --release -- render "$D/bonsai_256x256x256_uint8.nii.gz" --tf generic --size 384x384 \
    --shadows deep --light dir:0.5,-0.4,-1:1,0.9,0.75 --light headlight:0.6,0.7,1:0.35 \
    --out "$OUT/bonsai_deep.png" >/dev/null
cargo run -q --release -- render "$D/engine_256x256x128_uint8.nii.gz" --tf generic --size 384x384 \
    --shadows rays --light dir:-0.6,-0.5,-1:1,1,1:1:3 --soft-samples 8 \
    --out "$OUT/engine_soft_rays.png" >/dev/null
echo "wrote $OUT and docs/images/chest_dvr.png"
