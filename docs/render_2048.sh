#!/usr/bin/env bash
# The 2048³ picture and figures of docs/multires.md: writes the procedural test
# volume at 2048×2048×2048 as an lz4 brick store (9.9 GB of levels, about 12 GB
# with its summaries; 7 minutes on 2 cores) in a temporary directory, streams it
# under a 512 MB GPU budget, and removes the store. Needs about 13 GB of disk.
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
L="cargo run -q --release --"
$L generate "$DIR/big.bricks" --dims 2048,2048,2048 --compression lz4
cat > "$DIR/scene.json" <<JSON
{
  "volume": "$DIR/big.bricks",
  "transfer_function": "$PWD/docs/tf/fine_detail.json",
  "camera": { "projection": { "kind": "perspective", "vfov_deg": 30 },
              "eye": [-1.0, -2.0, 1.2], "target": [0, 0, 0], "up": [0, 0, 1] },
  "settings": { "mode": "dvr", "step_len_voxels": 0.5, "background": [0.02, 0.02, 0.03, 1] },
  "size": [512, 384]
}
JSON
$L render "$DIR/scene.json" --budget 512MB --stream --frames 2 \
    --out docs/images/multires/fine_detail_2048cubed_512MB.png
