//! Loaders. Each one checks the sizes its header claims against what the file can
//! hold *before* allocating, and names the file in every error.
//!
//! | format | extensions | notes |
//! |---|---|---|
//! | raw + JSON sidecar | `.raw`, `.raw.gz`, `.json` | dims, dtype, spacing, endianness, optional origin/direction |
//! | NIfTI-1, NIfTI-2 | `.nii`, `.nii.gz` | sform, then qform, then pixdim; scl_slope/inter; a chosen frame of 4D |
//! | NRRD | `.nrrd`, `.nhdr` | raw/gzip/ascii, attached or detached, space directions and origin |
//! | MetaImage | `.mhd`, `.mha` | raw or zlib, `TransformMatrix`, `Offset` |
//! | DICOM (feature `dicom`) | a folder, `.dcm` | series ordered by position on the normal, rescale to HU, tilt, several series, enhanced multi-frame |
//! | NanoVDB | `.nvdb` | one float grid, uncompressed or Blosc/LZ4, densified over its active voxels |
//! | Zarr v2/v3, OME-Zarr (feature `zarr`) | a folder (`.zarr`) | one level, a sub-region, scale/translation |
//! | VTK XML ImageData | `.vti` | ascii, base64, appended raw; zlib blocks; origin, spacing, direction |
//!
//! World space is RAS+ for every format: LPS headers (NRRD, MetaImage) are converted.

mod blosc;
#[cfg(feature = "dicom")]
pub mod dicom;
#[cfg(feature = "dicom")]
mod dicom_lengths;
pub mod metaimage;
pub mod nanovdb;
pub mod nifti;
pub mod nrrd;
mod payload;
pub mod raw;
mod text_header;
pub mod vti;
#[cfg(feature = "zarr")]
pub mod zarr;
#[cfg(feature = "zarr-remote")]
pub mod zarr_remote;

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
    Dicom,
    NanoVdb,
    Zarr,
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
        } else if n.ends_with(".dcm") || n.ends_with(".dicom") {
            Self::Dicom
        } else if n.ends_with(".zarr") || n.ends_with(".ome.zarr") {
            Self::Zarr
        } else if n.ends_with(".nvdb") {
            Self::NanoVdb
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
            Self::Dicom => "DICOM",
            Self::NanoVdb => "NanoVDB",
            Self::Zarr => "Zarr / OME-Zarr",
        }
    }
}

/// Choices a file may need: which frame of a 4D image.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LoadOptions {
    /// Frame of a 4D (or higher) image, 0-based; other formats must leave it 0.
    pub frame: u64,
    /// Which DICOM series of a folder: UID, `#N` (1-based) or a description substring.
    pub series: Option<String>,
    /// Resolution level of a multiscale (OME-Zarr) image; 0 is the finest.
    pub level: usize,
    /// Voxel ranges `[x, y, z]` to read of a chunked (Zarr) image; `None`: all.
    pub region: Option<[std::ops::Range<u64>; 3]>,
    /// What the values mean, when the file cannot say (e.g. labels in a MetaImage).
    pub kind: Option<crate::VolumeKind>,
}

/// Loads a volume, choosing the format from the file name.
pub fn load(path: impl AsRef<Path>) -> Result<Volume, VolumeError> {
    load_with(path, &LoadOptions::default())
}

/// [`load`] with options.
pub fn load_with(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Volume, VolumeError> {
    let volume = load_format(path.as_ref(), options)?;
    match options.kind {
        Some(kind) => volume.with_kind(kind),
        None => Ok(volume),
    }
}

fn load_format(path: &Path, options: &LoadOptions) -> Result<Volume, VolumeError> {
    if let Some(url) = path.to_str().filter(|p| is_url(p)) {
        return load_url(url, options);
    }
    #[cfg(feature = "zarr")]
    if zarr::is_zarr(path) {
        return zarr::load(path, &zarr_options(options));
    }
    if options.level != 0 || options.region.is_some() {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: "levels and regions (Zarr only)".into(),
        });
    }
    if path.is_dir() {
        return load_dicom_dir(path, options);
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let format = Format::from_name(&name).or_else(|| sniff(path));
    if options.frame != 0 && format != Some(Format::Nifti) && format != Some(Format::Zarr) {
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
        Some(Format::NanoVdb) => nanovdb::load(path),
        Some(Format::Dicom) => load_dicom_file(path),
        Some(Format::Zarr) => Err(VolumeError::header(
            path,
            "no zarr.json, .zarray or .zgroup: not a Zarr hierarchy (or built without the `zarr` feature)",
        )),
        Some(Format::RawSidecar) => raw::load_sidecar(path),
        Some(Format::Raw) => raw::load(path),
        None => Err(VolumeError::UnknownFormat {
            path: path.to_owned(),
        }),
    }
}

/// Whether `name` is a URL (`scheme://…`) rather than a local path.
pub fn is_url(name: &str) -> bool {
    name.split_once("://").is_some_and(|(scheme, _)| {
        !scheme.is_empty()
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
    })
}

#[cfg(feature = "zarr-remote")]
fn load_url(url: &str, options: &LoadOptions) -> Result<Volume, VolumeError> {
    zarr_remote::load_url(url, &zarr_options(options))
}

#[cfg(feature = "zarr")]
fn zarr_options(options: &LoadOptions) -> zarr::ZarrOptions {
    options.into()
}

/// The Zarr reader's share of the load options: the frame is the time index.
#[cfg(feature = "zarr")]
impl From<&LoadOptions> for zarr::ZarrOptions {
    fn from(options: &LoadOptions) -> Self {
        Self {
            level: options.level,
            region: options.region.clone(),
            time: options.frame,
            channel: 0,
        }
    }
}

#[cfg(not(feature = "zarr-remote"))]
fn load_url(url: &str, _: &LoadOptions) -> Result<Volume, VolumeError> {
    Err(VolumeError::Unsupported {
        path: url.into(),
        what: "URLs (only Zarr hierarchies can be read from a URL, with the `zarr-remote` feature)"
            .into(),
    })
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
        Some(Format::NanoVdb) => nanovdb::parse(path, bytes),
        _ => Err(VolumeError::UnknownFormat { path: name.into() }),
    }
}

/// Recognises formats by content when the name does not tell (DICOM files often
/// have no extension).
fn sniff(path: &Path) -> Option<Format> {
    #[cfg(feature = "dicom")]
    if dicom::is_dicom_file(path) {
        return Some(Format::Dicom);
    }
    let _ = path;
    None
}

#[cfg(feature = "dicom")]
fn load_dicom_dir(path: &Path, options: &LoadOptions) -> Result<Volume, VolumeError> {
    dicom::load_dir(
        path,
        &dicom::DicomOptions {
            series: options.series.clone(),
        },
    )
}

#[cfg(feature = "dicom")]
fn load_dicom_file(path: &Path) -> Result<Volume, VolumeError> {
    dicom::load_file(path)
}

#[cfg(not(feature = "dicom"))]
fn load_dicom_dir(path: &Path, _: &LoadOptions) -> Result<Volume, VolumeError> {
    Err(VolumeError::Unsupported {
        path: path.to_owned(),
        what: "DICOM folders (build with the `dicom` feature)".into(),
    })
}

#[cfg(not(feature = "dicom"))]
fn load_dicom_file(path: &Path) -> Result<Volume, VolumeError> {
    Err(VolumeError::Unsupported {
        path: path.to_owned(),
        what: "DICOM (build with the `dicom` feature)".into(),
    })
}

#[cfg(test)]
mod url_tests {
    use super::is_url;

    #[test]
    fn urls_are_told_from_paths() {
        assert!(is_url("s3://bucket/image.zarr"));
        assert!(is_url("https://host/data/image.ome.zarr"));
        assert!(is_url("gs://b/x"));
        assert!(!is_url("/data/image.zarr"));
        assert!(!is_url("relative/dir.zarr"));
        assert!(!is_url("C:\\data\\x.zarr"));
        assert!(!is_url("://nothing"));
    }
}
