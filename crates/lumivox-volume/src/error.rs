use std::path::PathBuf;

/// Everything that can go wrong while building or loading a volume.
///
/// Each loader variant names the file, so a message is useful on its own.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VolumeError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "{path}: unknown volume format (supported: .nii(.gz), .nrrd, .nhdr, .mhd, .mha, .vti, .dcm or a DICOM folder, .raw(.gz) with a .json sidecar)"
    )]
    UnknownFormat { path: PathBuf },
    #[error("{path}: invalid header: {reason}")]
    InvalidHeader { path: PathBuf, reason: String },
    #[error("{path}: unsupported {what}")]
    Unsupported { path: PathBuf, what: String },
    #[error("{path}: truncated data: expected {expected} bytes of voxels, found {found}")]
    Truncated {
        path: PathBuf,
        expected: u64,
        found: u64,
    },
    #[error(
        "{path}: the header claims {claimed} bytes of voxels, more than the file can hold ({limit} bytes at most)"
    )]
    ImplausibleSize {
        path: PathBuf,
        claimed: u64,
        limit: u64,
    },
    #[error("{path}: missing sidecar: looked for {tried}")]
    MissingSidecar { path: PathBuf, tried: String },
    #[error("invalid dimensions {dims:?}: {reason}")]
    InvalidDims { dims: [u64; 3], reason: String },
    #[error("voxel count mismatch: dims {dims:?} need {expected} voxels, the data has {found}")]
    DataLength {
        dims: [u32; 3],
        expected: usize,
        found: usize,
    },
    #[error(
        "{path}: slice spacing is not uniform (gaps from {min:.4} to {max:.4} mm); resample the series or load its parts separately"
    )]
    NonUniformSpacing { path: PathBuf, min: f64, max: f64 },
    #[error("{path}: several DICOM series; choose one with --series UID|#N|DESCRIPTION: {series}")]
    AmbiguousSeries { path: PathBuf, series: String },
    #[error("invalid geometry: {0}")]
    InvalidGeometry(String),
}

impl VolumeError {
    pub(crate) fn header(path: &std::path::Path, reason: impl Into<String>) -> Self {
        Self::InvalidHeader {
            path: path.to_owned(),
            reason: reason.into(),
        }
    }

    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_owned(),
            source,
        }
    }
}
