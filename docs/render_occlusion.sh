#!/usr/bin/env bash
# Renders the ambient-occlusion pictures of docs/occlusion.md: the chest CT (embedded)
# and the T1 MR from ../shared/data, each with gradient Phong, LAO with 1 and with 8
# directions (LAO alone lights the samples), Phong with LAO as its ambient term, and
# dynamic ambient occlusion.
set -euo pipefail
cd "$(dirname "$0")/.."
D=${1:-../shared/data}
OUT=docs/images/occlusion
mkdir -p "$OUT"
R="cargo run -q --release -- render --size 320x320 --shadows none"
LAO="--ambient lao --lao-radius 16 --lao-samples 16 --lao-bias 0.1"
MR="$D/stroke_t1_124x160x140_uint8.nii.gz --tf mr-brain --range auto"
for v in chest mr; do
    if [ $v = chest ]; then IN="--tf ct-skin-bone"; else IN=$MR; fi
    $R $IN --shading phong --out "$OUT/${v}_phong.png" >/dev/null
    $R $IN --shading none $LAO --lao-directions 1 --out "$OUT/${v}_lao_k1.png" >/dev/null
    $R $IN --shading none $LAO --lao-directions 8 --out "$OUT/${v}_lao_k8.png" >/dev/null
    $R $IN --shading phong $LAO --lao-directions 8 --out "$OUT/${v}_phong_lao.png" >/dev/null
done
# Dynamic ambient occlusion (local histograms computed once per volume).
$R --tf ct-skin-bone --shading none --ambient dao --out "$OUT/chest_dao.png" >/dev/null
$R $MR --shading none --ambient dao --out "$OUT/mr_dao.png" >/dev/null
$R --tf ct-skin-bone --shading phong --ambient dao --dao-bleeding 0.5 --out "$OUT/chest_phong_dao.png" >/dev/null
# Emission: the skin of the chest lights its surroundings (c_E in the TF).
$R --tf docs/tf/ct_skin_bone_emissive.json --shading none $LAO --lao-directions 8 \
    --out "$OUT/chest_lao_emission.png" >/dev/null
echo "wrote $OUT"
