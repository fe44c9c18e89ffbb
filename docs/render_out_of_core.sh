#!/usr/bin/env bash
# Writes the procedural test volume at 4608×512×512 (2.6 GB of levels) as a brick
# store in a temporary directory, renders it under a 256 MB GPU budget with a
# camera close to its middle, and removes the store. The picture is
# docs/images/multires/fine_detail_4608x512x512_256MB.png of docs/multires.md.
set -euo pipefail
cd "$(dirname "$0")/.."
STORE=$(mktemp -d)/fine_detail.bricks
trap 'rm -rf "$(dirname "$STORE")"' EXIT
L="cargo run -q --release --"
$L generate "$STORE" --dims 4608,512,512
cat > "$(dirname "$STORE")/scene.json" <<JSON
{
  "volume": "$STORE",
  "transfer_function": "$PWD/docs/tf/fine_detail.json",
  "camera": { "projection": { "kind": "perspective", "vfov_deg": 30 },
              "eye": [-0.05, -0.26, 0.1], "target": [0.06, 0, 0], "up": [0, 0, 1] },
  "settings": { "mode": "dvr", "step_len_voxels": 0.5, "background": [0.02, 0.02, 0.03, 1] },
  "size": [640, 360]
}
JSON
$L render "$(dirname "$STORE")/scene.json" --budget 256MB --frames 3 \
    --out docs/images/multires/fine_detail_4608x512x512_256MB.png
