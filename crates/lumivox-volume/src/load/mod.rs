//! Loaders. Each one checks the sizes its header claims against what the file can
//! hold *before* allocating, and names the file in every error.
//!
//! | format | extensions | notes |
//! |---|---|---|
//! | raw + JSON sidecar | `.raw`, `.raw.gz`, `.json` | dims, dtype, spacing, endianness, optional origin/direction |
//! | NIfTI-1, NIfTI-2 | `.nii`, `.nii.gz` | sform, then qform, then pixdim; scl_slope/inter; a chosen frame of 4D |
//! | NRRD | `.nrrd`, `.nhdr` | raw/gzip/ascii, attached or detached, space directions and origin |
//! | MetaImage | `.mhd`, `.mha` | raw or zlib, `TransformMatrix`, `Offset` |
//! | VTK XML ImageData | `.vti` | ascii, base64, appended raw; zlib blocks; origin, spacing, direction |
//!
//! World space is RAS+ for every format: LPS headers (NRRD, MetaImage) are converted.

pub mod metaimage;
pub mod nifti;
pub mod nrrd;
mod payload;
pub mod raw;
mod text_header;
pub mod vti;

use std::path::Path;

pub use raw::RawSidecar;

use crate::{Volume, VolumeError};

/// The formats [`load`] knows, by file name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    RawSidecar,
    Raw,
    Nifti,
    Nrrd,
    MetaImage,
    Vti,
}

impl Format {
    pub fn from_name(name: &str) -> Option<Self> {
        let n = name.to_ascii_lowercase();
        Some(if n.ends_with(".nii") || n.ends_with(".nii.gz") {
            Self::Nifti
        } else if n.ends_with(".nrrd") || n.ends_with(".nhdr") {
            Self::Nrrd
        } else if n.ends_with(".mhd") || n.ends_with(".mha") {
            Self::MetaImage
        } else if n.ends_with(".vti") {
            Self::Vti
        } else if n.ends_with(".json") {
            Self::RawSidecar
        } else if n.ends_with(".raw") || n.ends_with(".raw.gz") {
            Self::Raw
        } else {
            return None;
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::RawSidecar | Self::Raw => "raw + JSON sidecar",
            Self::Nifti => "NIfTI",
            Self::Nrrd => "NRRD",
            Self::MetaImage => "MetaImage",
            Self::Vti => "VTK XML ImageData",
        }
    }
}

/// Choices a file may need: which frame of a 4D image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LoadOptions {
    /// Frame of a 4D (or higher) image, 0-based; other formats must leave it 0.
    pub frame: u64,
}

/// Loads a volume, choosing the format from the file name.
pub fn load(path: impl AsRef<Path>) -> Result<Volume, VolumeError> {
    load_with(path, &LoadOptions::default())
}

/// [`load`] with options.
pub fn load_with(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Volume, VolumeError> {
    let path = path.as_ref();
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let format = Format::from_name(&name);
    if options.frame != 0 && format != Some(Format::Nifti) {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: "frame selection (only 4D NIfTI has frames)".into(),
        });
    }
    match format {
        Some(Format::Nifti) => nifti::load_with(
            path,
            nifti::NiftiOptions {
                frame: options.frame,
            },
        ),
        Some(Format::Nrrd) => nrrd::load(path),
        Some(Format::MetaImage) => metaimage::load(path),
        Some(Format::Vti) => vti::load(path),
        Some(Format::RawSidecar) => raw::load_sidecar(path),
        Some(Format::Raw) => raw::load(path),
        None => Err(VolumeError::UnknownFormat {
            path: path.to_owned(),
        }),
    }
}

/// Decodes a single-file volume held in memory (NIfTI, attached NRRD, `.mha`).
/// `name` picks the format as in [`load`] and labels errors; raw data needs its
/// sidecar, so use [`RawSidecar::decode`] for it.
pub fn load_bytes(name: &str, bytes: &[u8]) -> Result<Volume, VolumeError> {
    let path = Path::new(name);
    match Format::from_name(name) {
        Some(Format::Nifti) => nifti::parse(path, bytes),
        Some(Format::Nrrd) => nrrd::parse(path, bytes),
        Some(Format::MetaImage) => metaimage::parse(path, bytes),
        Some(Format::Vti) => vti::parse(path, bytes),
        _ => Err(VolumeError::UnknownFormat { path: name.into() }),
    }
}
