#!/usr/bin/env bash
# Renders every dataset in ../shared/data into docs/images/datasets/ (192² each).
set -euo pipefail
cd "$(dirname "$0")/.."
D=${1:-../shared/data}
OUT=docs/images/datasets
mkdir -p "$OUT" /tmp/lumivox-sidecars
sidecar() { echo "{\"file\":\"$(realpath "$D/$1")\",\"dims\":$2,\"dtype\":\"$3\",\"spacing\":$4}" > "/tmp/lumivox-sidecars/$5.json"; }
sidecar neghip_66x66x66_uint8.raw.gz "[66,66,66]" u8 "[1,1,1]" neghip
sidecar hydrogen_64x64x64_float32.raw.gz "[64,64,64]" f32 "[1,1,1]" hydrogen
r() { cargo run -q -- render "$1" --size 192x192 --out "$OUT/$2.png" "${@:3}" >/dev/null; echo "$2"; }
r "$D/bonsai_256x256x256_uint8.nii.gz" bonsai --tf generic
r "$D/engine_256x256x128_uint8.nii.gz" engine --tf generic
r assets/lidc_chest_ct_256x256x133_uint8.json lidc --tf ct-bone  # the same file as in ../shared/data
r /tmp/lumivox-sidecars/neghip.json neghip --tf generic
r /tmp/lumivox-sidecars/hydrogen.json hydrogen --tf generic
r "$D/stroke_flair_124x160x140_uint8.nrrd" stroke_flair --tf mr-brain --mode mip
r "$D/stroke_t1_124x160x140_uint8.nii.gz" stroke_t1 --tf mr-brain --mode mip
r "$D/ct_head_quarter_64x64x93_int16_dicom" ct_head_dicom --tf ct-skin-bone --range auto
r "$D/mr_phantom_enhanced_multiframe_64x64x6_uint16.dcm" mr_phantom --tf grey-ramp --mode mip --range auto
r "$D/frog_tissue_labels_500x470x136_uint8_mhd/frogtissue.mhd" frog_labels --tf generic --range 0,29 --kind labels
r "$D/smoke_sparse_float32_blosc.nvdb" smoke_nanovdb --tf generic --range auto
