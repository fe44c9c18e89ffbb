#!/usr/bin/env bash
# The README's explorer screenshot: the real window under Xvfb on lavapipe, saved by
# the explorer itself (`--screenshot`) once its first view has refined.
#   sudo apt-get install xvfb mesa-vulkan-drivers
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p lumivox-explorer
LUMIVOX_ADAPTER="${LUMIVOX_ADAPTER:-cpu}" xvfb-run -a -s "-screen 0 1400x900x24" \
    target/release/lumivox-explorer --window 1280x800 --screenshot docs/images/explorer.png "$@"
