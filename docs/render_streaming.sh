#!/usr/bin/env bash
# The streaming pictures of docs/multires.md: the embedded chest CT written as a
# zstd brick store, then streamed under a 1 MB GPU budget with its scene. The
# first frame shows every block's mean (nothing read yet); the second picture is
# the frame once every selected level has arrived.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=docs/images/multires
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
L="cargo run -q --release --"
$L convert --bricked assets/lidc_chest_ct_256x256x133_uint8.json "$DIR/chest.bricks" --compression zstd
# The default scene with the store as its volume.
sed "0,/{/s|{|{ \"volume\": \"$DIR/chest.bricks\",|" assets/default_scene.json > "$DIR/scene.json"
$L render "$DIR/scene.json" --budget 1MB --stream --size 384x384 --no-jitter --frames 1 \
    --stream-first "$OUT/chest_stream_first_1MB.png" --out "$OUT/chest_stream_complete_1MB.png" \
    | grep -E "^(multires|first frame|streamed)"
