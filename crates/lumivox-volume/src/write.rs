//! Writers: raw + JSON sidecar, NRRD, NIfTI-1. The format follows the extension:
//!
//! | extension | written |
//! |---|---|
//! | `.json`, `.raw`, `.raw.gz` | `NAME.raw` or `NAME.raw.gz` plus the sidecar `NAME.json` |
//! | `.nrrd` | attached header, gzip data, RAS space directions and origin |
//! | `.nii`, `.nii.gz` | NIfTI-1 with the sform set |
//! | `.zarr` | OME-Zarr (Zarr v3), one level, gzip 64³ chunks; axis-aligned volumes only |
//!
//! Every writer keeps the voxel type, the values and `world_from_voxel`, so a
//! volume read back is the volume written (property-tested).

use std::io::Write;
use std::path::{Path, PathBuf};

use glam::Mat3;

use crate::load::raw::Endianness;
use crate::{RawSidecar, Volume, VolumeError};

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), VolumeError> {
    std::fs::write(path, bytes).map_err(|e| VolumeError::io(path, e))
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(bytes).expect("writing to memory");
    gz.finish().expect("writing to memory")
}

/// Writes `volume` in the format its extension names; returns the files written.
pub fn save(volume: &Volume, path: impl AsRef<Path>) -> Result<Vec<PathBuf>, VolumeError> {
    let path = path.as_ref();
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    #[cfg(feature = "zarr")]
    if name.ends_with(".zarr") {
        crate::load::zarr::save(volume, path)?;
        return Ok(vec![path.to_owned()]);
    }
    if name.ends_with(".nrrd") {
        write_file(path, &crate::load::nrrd::encode(volume))?;
        Ok(vec![path.to_owned()])
    } else if (name.ends_with(".nii") || name.ends_with(".nii.gz"))
        && volume.components() > 1
        && !(volume.voxel_type() == crate::VoxelType::U8 && matches!(volume.components(), 3 | 4))
    {
        Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: "NIfTI output of this multi-component volume (RGB/RGBA u8 only); use .nrrd"
                .into(),
        })
    } else if name.ends_with(".nii") {
        write_file(path, &crate::load::nifti::encode(volume))?;
        Ok(vec![path.to_owned()])
    } else if name.ends_with(".nii.gz") {
        write_file(path, &gzip(&crate::load::nifti::encode(volume)))?;
        Ok(vec![path.to_owned()])
    } else if name.ends_with(".json") || name.ends_with(".raw") || name.ends_with(".raw.gz") {
        save_raw(volume, path)
    } else {
        Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: "output format (use .json/.raw/.raw.gz, .nrrd, .nii, .nii.gz or .zarr)".into(),
        })
    }
}

fn save_raw(volume: &Volume, path: &Path) -> Result<Vec<PathBuf>, VolumeError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = [".raw.gz", ".raw", ".json"]
        .iter()
        .find_map(|s| name.strip_suffix(s))
        .unwrap_or(&name);
    let compressed = !name.ends_with(".raw");
    let data_name = format!("{stem}.raw{}", if compressed { ".gz" } else { "" });
    let data_path = path.with_file_name(&data_name);
    let sidecar_path = path.with_file_name(format!("{stem}.json"));
    let bytes = volume.data().as_bytes();
    write_file(
        &data_path,
        &if compressed {
            gzip(bytes)
        } else {
            bytes.to_vec()
        },
    )?;
    let d = volume.direction();
    let rows = Mat3::transpose(&d).to_cols_array_2d();
    let sidecar = RawSidecar {
        file: Some(data_name.into()),
        dims: volume.dims().map(u64::from),
        dtype: volume.voxel_type().name().into(),
        spacing: volume.spacing().to_array(),
        endianness: Endianness::Little,
        origin: volume.origin().to_array(),
        direction: Some(rows),
        header_bytes: 0,
        components: volume.components(),
        kind: (volume.kind() != crate::VolumeKind::Scalar).then_some(volume.kind()),
    };
    let json = serde_json::to_string_pretty(&sidecar).expect("a sidecar serialises");
    write_file(&sidecar_path, json.as_bytes())?;
    Ok(vec![data_path, sidecar_path])
}
