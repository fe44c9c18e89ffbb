#!/usr/bin/env bash
# Renders the global-light pictures of docs/global_light.md: the chest CT (embedded)
# and the T1 MR from ../shared/data, each with gradient Phong and the light from the
# upper left (no shadows), global light alone, and global light with LAO as the
# ambient term (the tutorial's "global + LAO vs diffuse surface"); then the MR's
# translucency with a small and a large in-scattering radius, with and without I_bias.
set -euo pipefail
cd "$(dirname "$0")/.."
D=${1:-../shared/data}
OUT=docs/images/global_light
mkdir -p "$OUT"
R="cargo run -q --release -- render --size 320x320 --shadows none --light dir:-1,-0.6,-1"
GL="--global-light on --global-directions 16 --global-samples 8 --global-radius 8"
LAO="--ambient lao --lao-radius 16 --lao-samples 16 --lao-directions 8 --lao-bias 0.1"
MR="$D/stroke_t1_124x160x140_uint8.nii.gz --tf mr-brain --range auto"
for v in chest mr; do
    if [ $v = chest ]; then IN="--tf ct-skin-bone"; else IN=$MR; fi
    $R $IN --shading phong --out "$OUT/${v}_phong.png" >/dev/null
    $R $IN --shading none $GL --out "$OUT/${v}_global.png" >/dev/null
    $R $IN --shading none $GL $LAO --out "$OUT/${v}_global_lao.png" >/dev/null
done
# Translucency on the MR: R_Ω and I_bias (the tutorial's 16 / 48 voxels, I_bias 0 / 0.2).
for r in 16 48; do
    for b in 0 0.2; do
        $R $MR --shading none --global-light on --global-directions 16 --global-samples 16 \
            --global-radius $r --global-bias $b --out "$OUT/mr_r${r}_bias${b}.png" >/dev/null
    done
done
echo "wrote $OUT"
