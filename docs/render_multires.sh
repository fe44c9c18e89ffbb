#!/usr/bin/env bash
# Renders the multiresolution pictures of docs/multires.md from the embedded chest
# CT with its scene (Blinn–Phong, shadow volume): the full-resolution volume, and
# budgets of 2 MB, 512 KB and 128 KB (5.9:1, 31.6:1 and 1170:1 of the visible
# blocks' 9.1 MB) with interblock interpolation (maximum distance) and with
# intrablock sampling; at 512 KB also the minimum-distance and boundary-split
# edge weights; and sample replication at 2 MB and 512 KB.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=docs/images/multires
mkdir -p "$OUT"
R="cargo run -q --release -- render --size 384x384 --frames 1 --no-jitter"
$R --precomputed-gradients off --out "$OUT/chest_full.png" >/dev/null
for budget in 2MB 512KB 128KB; do
    for mode in maximum-distance intrablock; do
        $R --budget $budget --block-interpolation $mode \
            --out "$OUT/chest_${budget}_${mode}.png" | grep "^multires:"
    done
done
for mode in minimum-distance boundary-split; do
    $R --budget 512KB --block-interpolation $mode --out "$OUT/chest_512KB_${mode}.png" >/dev/null
done
# Sample replication at the same budgets: fewer fine blocks fit.
for budget in 2MB 512KB; do
    $R --budget $budget --sample-replication \
        --out "$OUT/chest_${budget}_sample-replication.png" | grep "^multires:"
done
# Precomputed gradients in the blocks (their gradient atlas in the same budget):
# at 2 MB, and at 10 MB, where the reduction is about that of 2 MB without them.
for budget in 2MB 10MB; do
    $R --budget $budget --multires-gradients \
        --out "$OUT/chest_${budget}_stored-gradients.png" | grep "^multires:"
done
