//! Loaders. Each one checks the sizes its header claims against what the file can
//! hold *before* allocating, and names the file in every error.
//!
//! | format | extensions | notes |
//! |---|---|---|
//! | raw + JSON sidecar | `.raw`, `.raw.gz`, `.json` | dims, dtype, spacing, endianness, optional origin/direction |
//! | NIfTI-1 | `.nii`, `.nii.gz` | sform, then qform, then pixdim; scl_slope/inter; first frame of 4D |

pub mod nifti;
mod payload;
pub mod raw;

use std::path::Path;

pub use raw::RawSidecar;

use crate::{Volume, VolumeError};

/// Loads a volume, choosing the format from the file name.
pub fn load(path: impl AsRef<Path>) -> Result<Volume, VolumeError> {
    let path = path.as_ref();
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if name.ends_with(".nii") || name.ends_with(".nii.gz") {
        nifti::load(path)
    } else if name.ends_with(".json") {
        raw::load_sidecar(path)
    } else if name.ends_with(".raw") || name.ends_with(".raw.gz") {
        raw::load(path)
    } else {
        Err(VolumeError::UnknownFormat {
            path: path.to_owned(),
        })
    }
}

/// Decodes a volume held in memory. `name` picks the format as in [`load`] and
/// labels errors; raw data needs its sidecar, so use [`RawSidecar::decode`] for it.
pub fn load_bytes(name: &str, bytes: &[u8]) -> Result<Volume, VolumeError> {
    let lower = name.to_ascii_lowercase();
    if lower.ends_with(".nii") || lower.ends_with(".nii.gz") {
        nifti::parse(Path::new(name), bytes)
    } else {
        Err(VolumeError::UnknownFormat { path: name.into() })
    }
}
