#!/usr/bin/env bash
# Prepares the peer benchmark: a Python venv with VTK, numpy, Pillow and OpenEXR
# (pinned in requirements.txt) and, on Debian, the Mesa EGL/GL/Vulkan drivers that
# VTK (offscreen EGL on llvmpipe) and lumivox (lavapipe) render with.
#
#   bash benches/peers/setup.sh            # apt packages if missing (as root), then the venv
#   bash benches/peers/setup.sh --no-apt   # the venv only
#   LUMIVOX_PEERS_VENV=/opt/peers bash benches/peers/setup.sh   # another venv folder
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="${LUMIVOX_PEERS_VENV:-/tmp/lumivox-peers-venv}"

# 1. System libraries: EGL and the Mesa drivers (Debian/Ubuntu package names).
if [[ "${1:-}" != "--no-apt" ]] && command -v dpkg >/dev/null; then
  missing=()
  for pkg in libegl1 libegl-mesa0 libgl1-mesa-dri mesa-vulkan-drivers; do
    dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
  done
  if ((${#missing[@]})); then
    if [[ "$(id -u)" -eq 0 ]]; then
      apt-get update -qq
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
    else
      echo "missing packages: ${missing[*]} (run as root, or: sudo apt-get install ${missing[*]})" >&2
      exit 1
    fi
  fi
fi

# 2. The venv, outside the repository, with the pinned Python packages.
[[ -x "$venv/bin/python" ]] || python3 -m venv "$venv"
"$venv/bin/pip" install -q --disable-pip-version-check -r "$here/requirements.txt"

# 3. A check that everything imports, and which VTK it is.
"$venv/bin/python" -B -c "import vtk, numpy, PIL, OpenEXR; print('vtk', vtk.vtkVersion.GetVTKVersion())"
echo "ready: $venv/bin/python $here/sidebyside.py --help"
