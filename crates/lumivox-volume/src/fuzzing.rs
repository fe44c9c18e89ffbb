//! Entry points for the fuzz targets in `fuzz/` and for the test that replays
//! their findings (`tests/fuzz_regressions.rs`). Each feeds arbitrary bytes to one
//! parser; any outcome but a panic (or an allocation beyond the input's reach) is
//! fine.

use std::path::Path;

use crate::RawSidecar;

/// A fuzz entry point: feeds bytes to one parser.
pub type Target = fn(&[u8]);

/// The parsers under fuzzing, by target name.
pub const TARGETS: &[(&str, Target)] = &[
    ("nifti", nifti),
    ("nrrd", nrrd),
    ("metaimage", metaimage),
    ("raw_sidecar", raw_sidecar),
    ("vti", vti),
    ("nanovdb", nanovdb),
    #[cfg(feature = "dicom")]
    ("dicom", dicom),
];

pub fn nifti(bytes: &[u8]) {
    let _ = crate::load::nifti::parse(Path::new("fuzz.nii"), bytes);
}

pub fn nrrd(bytes: &[u8]) {
    let _ = crate::load::nrrd::parse(Path::new("fuzz.nrrd"), bytes);
}

pub fn metaimage(bytes: &[u8]) {
    let _ = crate::load::metaimage::parse(Path::new("fuzz.mha"), bytes);
}

pub fn vti(bytes: &[u8]) {
    let _ = crate::load::vti::parse(Path::new("fuzz.vti"), bytes);
}

pub fn nanovdb(bytes: &[u8]) {
    let _ = crate::load::nanovdb::parse(Path::new("fuzz.nvdb"), bytes);
}

#[cfg(feature = "dicom")]
pub fn dicom(bytes: &[u8]) {
    let _ = crate::load::dicom::parse(Path::new("fuzz.dcm"), bytes);
}

/// A sidecar JSON, a NUL byte, then the data it describes.
pub fn raw_sidecar(bytes: &[u8]) {
    let split = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    let Ok(text) = std::str::from_utf8(&bytes[..split]) else {
        return;
    };
    let path = Path::new("fuzz.json");
    if let Ok(sidecar) = RawSidecar::from_json(path, text) {
        let _ = sidecar.decode(path, bytes.get(split + 1..).unwrap_or_default());
    }
}
