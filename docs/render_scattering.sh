#!/usr/bin/env bash
# Renders the scattering pictures of docs/scattering.md from the bonsai in
# ../shared/data and the embedded chest CT: the path tracer with single and
# multiple scattering and at 1, 16 and 256 samples per pixel; Monte-Carlo
# isosurface ray casting with and without scattering inside and at the tutorial's
# budgets 1 × 64, 8 × 8 and 64 × 1; the light map's translucency against the
# direct light (the shadow volume) and against the path tracer.
set -euo pipefail
cd "$(dirname "$0")/.."
D=${1:-../shared/data}
OUT=docs/images/scattering
mkdir -p "$OUT"
BONSAI="$D/bonsai_256x256x256_uint8.nii.gz --tf generic"
R="cargo run -q --release -- render --size 320x320 --frames 1 --light dir:1,0.5,-1"
PT="--illumination pathtrace --env sky --env-intensity 0.25"
# Path tracing: single against multiple scattering, and the samples per pixel.
$R $BONSAI $PT --max-bounces 1 --spp 256 --out "$OUT/bonsai_single.png" >/dev/null
$R $BONSAI $PT --max-bounces 64 --spp 256 --out "$OUT/bonsai_multiple.png" >/dev/null
$R $BONSAI $PT --max-bounces 64 --phase-g 0.6 --spp 256 --out "$OUT/bonsai_forward.png" >/dev/null
for n in 1 16; do
    $R $BONSAI $PT --max-bounces 64 --spp $n --out "$OUT/bonsai_spp$n.png" >/dev/null
done
# The light map against the direct light, DVR without gradients.
$R $BONSAI --illumination lightmap --light-map-scattering 0 --out "$OUT/bonsai_direct.png" >/dev/null
$R $BONSAI --illumination lightmap --light-map-scattering 0.8 --light-map-blur 30 \
    --out "$OUT/bonsai_lightmap.png" >/dev/null
# Monte-Carlo isosurface ray casting on the chest CT at 60, lit by the sky.
MC="--mode iso --iso 60 --illumination mc-iso --env sky --env-intensity 0.5 --exposure -0.5"
$R $MC --mc-translucency 0 --mc-secondary 8 --spp 16 --out "$OUT/chest_mc_surface.png" >/dev/null
$R $MC --mc-translucency 0.8 --mc-absorption 0.05 --mc-secondary 8 --spp 16 \
    --out "$OUT/chest_mc_scattering.png" >/dev/null
$R $MC --mc-translucency 0.8 --mc-absorption 0.05 --mc-squared on --mc-secondary 8 --spp 16 \
    --out "$OUT/chest_mc_squared.png" >/dev/null
for budget in "1 64" "8 8" "64 1"; do
    set -- $budget
    $R $MC --mc-translucency 0.8 --mc-absorption 0.05 --spp $1 --mc-secondary $2 \
        --out "$OUT/chest_mc_${1}x$2.png" >/dev/null
done
echo "wrote $OUT"
