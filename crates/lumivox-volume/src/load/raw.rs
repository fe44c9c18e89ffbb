//! Headerless raw voxels (optionally gzip-compressed) described by a JSON sidecar.
//!
//! ```json
//! { "file": "chest.raw.gz", "dims": [256, 256, 133], "dtype": "u8",
//!   "spacing": [1.40625, 1.40625, 2.5], "endianness": "little" }
//! ```
//! `file` is relative to the sidecar. When a `.raw`/`.raw.gz` is opened directly,
//! the sidecar is looked for at `NAME.raw.json`, `NAME.raw.gz.json` and `NAME.json`.

use std::path::{Path, PathBuf};

use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

use super::payload::{Encoding, Payload};
use crate::volume::check_dims;
use crate::{Volume, VolumeError, VoxelData, VoxelType};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Endianness {
    #[default]
    Little,
    Big,
}

/// The JSON sidecar of a raw volume.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSidecar {
    /// The data file, relative to the sidecar; not needed when opening the raw file itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    pub dims: [u64; 3],
    /// `u8`, `u16`, `i16`, `f32` (or `uint8`, `uint16`, `int16`, `float32`).
    pub dtype: String,
    #[serde(default = "unit_spacing")]
    pub spacing: [f32; 3],
    #[serde(default)]
    pub endianness: Endianness,
    /// World position of the first voxel's centre.
    #[serde(default)]
    pub origin: [f32; 3],
    /// Direction cosines, one row per world axis: `direction[r][c]`, column c is axis c.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[[f32; 3]; 3]>,
    /// Bytes to skip before the voxels (of the decompressed stream).
    #[serde(default)]
    pub header_bytes: u64,
    /// Interleaved values per voxel (3 or 4 for colour).
    #[serde(default = "one_component", skip_serializing_if = "is_one")]
    pub components: u8,
    /// `scalar`, `labels` or `color`; default: colour for 8-bit data with 3 or 4
    /// components, else scalar.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<crate::VolumeKind>,
}

fn one_component() -> u8 {
    1
}

fn is_one(c: &u8) -> bool {
    *c == 1
}

fn unit_spacing() -> [f32; 3] {
    [1.0; 3]
}

pub(crate) fn parse_dtype(name: &str) -> Option<VoxelType> {
    Some(match name.to_ascii_lowercase().as_str() {
        "u8" | "uint8" | "uchar" => VoxelType::U8,
        "u16" | "uint16" | "ushort" => VoxelType::U16,
        "i16" | "int16" | "short" => VoxelType::I16,
        "f32" | "float32" | "float" => VoxelType::F32,
        _ => return None,
    })
}

/// Converts bytes to voxels of `ty`, swapping from big-endian if asked.
pub(crate) fn decode_voxels(bytes: &[u8], ty: VoxelType, big_endian: bool) -> VoxelData {
    fn words<const N: usize>(bytes: &[u8], big: bool) -> impl Iterator<Item = [u8; N]> + '_ {
        bytes.chunks_exact(N).map(move |c| {
            let mut a: [u8; N] = c.try_into().expect("chunks_exact yields N bytes");
            if big {
                a.reverse();
            }
            a
        })
    }
    match ty {
        VoxelType::U8 => VoxelData::U8(bytes.to_vec()),
        VoxelType::U16 => VoxelData::U16(
            words::<2>(bytes, big_endian)
                .map(u16::from_le_bytes)
                .collect(),
        ),
        VoxelType::I16 => VoxelData::I16(
            words::<2>(bytes, big_endian)
                .map(i16::from_le_bytes)
                .collect(),
        ),
        VoxelType::F32 => VoxelData::F32(
            words::<4>(bytes, big_endian)
                .map(f32::from_le_bytes)
                .collect(),
        ),
    }
}

impl RawSidecar {
    pub fn from_json(path: &Path, text: &str) -> Result<Self, VolumeError> {
        serde_json::from_str(text)
            .map_err(|e| VolumeError::header(path, format!("sidecar JSON: {e}")))
    }

    fn voxel_type(&self, path: &Path) -> Result<VoxelType, VolumeError> {
        parse_dtype(&self.dtype).ok_or_else(|| VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!("dtype {:?} (use u8, u16, i16 or f32)", self.dtype),
        })
    }

    /// Decodes the voxels of `bytes` (plain or gzip) as this sidecar describes.
    pub fn decode(&self, path: &Path, bytes: &[u8]) -> Result<Volume, VolumeError> {
        self.read(Payload::from_bytes(path, bytes, Encoding::Auto))
    }

    fn read(&self, mut payload: Payload<'_>) -> Result<Volume, VolumeError> {
        let path = payload.path().to_owned();
        let ty = self.voxel_type(&path)?;
        let dims = check_dims(self.dims)?;
        if !(1..=4).contains(&self.components) {
            return Err(VolumeError::header(
                &path,
                format!("components {} (1 to 4)", self.components),
            ));
        }
        let count = dims.iter().map(|&d| d as u64).product::<u64>() * u64::from(self.components);
        let bytes = count * ty.size_bytes() as u64;
        payload.skip(self.header_bytes)?;
        let raw = payload.read_vec(bytes)?;
        let data = decode_voxels(&raw, ty, self.endianness == Endianness::Big);
        let direction = match self.direction {
            Some(rows) => Mat3::from_cols_array_2d(&rows).transpose(),
            None => Mat3::IDENTITY,
        };
        let volume = Volume::with_components(dims, self.components, data)?;
        let volume = match self.kind {
            Some(kind) => volume.with_kind(kind)?,
            None => volume,
        };
        volume.with_geometry(Vec3::from(self.spacing), Vec3::from(self.origin), direction)
    }
}

/// Loads a volume from its sidecar file.
pub fn load_sidecar(path: &Path) -> Result<Volume, VolumeError> {
    let text = std::fs::read_to_string(path).map_err(|e| VolumeError::io(path, e))?;
    let sidecar = RawSidecar::from_json(path, &text)?;
    let file = sidecar
        .file
        .clone()
        .ok_or_else(|| VolumeError::header(path, "sidecar has no \"file\" entry"))?;
    let data_path = path.parent().unwrap_or(Path::new(".")).join(file);
    sidecar.read(Payload::open(&data_path)?)
}

/// Loads a raw file, finding its sidecar next to it.
pub fn load(path: &Path) -> Result<Volume, VolumeError> {
    let candidates = sidecar_candidates(path);
    let found =
        candidates
            .iter()
            .find(|p| p.is_file())
            .ok_or_else(|| VolumeError::MissingSidecar {
                path: path.to_owned(),
                tried: candidates
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
    let text = std::fs::read_to_string(found).map_err(|e| VolumeError::io(found, e))?;
    RawSidecar::from_json(found, &text)?.read(Payload::open(path)?)
}

/// The sidecar [`load`] would read for the raw file `path`, if there is one.
pub fn find_sidecar(path: &Path) -> Option<PathBuf> {
    sidecar_candidates(path).into_iter().find(|p| p.is_file())
}

impl RawSidecar {
    /// A sidecar guessed from a file name that spells out its dims and type, as in
    /// `neghip_66x66x66_uint8.raw.gz` or `scan-512x512x300-int16.raw`: the first
    /// `XxYxZ` token and the first type token (`u8`/`uint8`, `u16`/`uint16`,
    /// `i16`/`int16`, `f32`/`float32`/`float`). Spacing 1, little-endian, no header:
    /// a starting point for a user to check, never read without asking.
    pub fn guess_from_name(name: &str) -> Option<Self> {
        let stem = name.split('.').next().unwrap_or(name);
        let tokens: Vec<&str> = stem.split(['_', '-', ' ']).collect();
        let dims = tokens.iter().find_map(|t| {
            let parts: Vec<u64> = t
                .split(['x', 'X'])
                .map(str::parse)
                .collect::<Result<_, _>>()
                .ok()?;
            <[u64; 3]>::try_from(parts)
                .ok()
                .filter(|d| d.iter().all(|&n| n > 0))
        })?;
        let dtype = match tokens.iter().find_map(|t| parse_dtype(t))? {
            VoxelType::U8 => "uint8",
            VoxelType::U16 => "uint16",
            VoxelType::I16 => "int16",
            VoxelType::F32 => "float32",
        };
        Some(Self {
            file: None,
            dims,
            dtype: dtype.into(),
            spacing: unit_spacing(),
            endianness: Endianness::Little,
            origin: [0.0; 3],
            direction: None,
            header_bytes: 0,
            components: 1,
            kind: None,
        })
    }

    /// Reads the raw (optionally gzipped) file `path` as this sidecar describes,
    /// checking its size first.
    pub fn read_file(&self, path: &Path) -> Result<Volume, VolumeError> {
        self.read(Payload::open(path)?)
    }
}

fn sidecar_candidates(path: &Path) -> Vec<PathBuf> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut out = vec![path.with_file_name(format!("{name}.json"))];
    for suffix in [".raw.gz", ".raw", ".gz"] {
        if let Some(stem) = name.strip_suffix(suffix) {
            out.push(path.with_file_name(format!("{stem}.json")));
            break;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn sidecar(dims: [u64; 3], dtype: &str) -> RawSidecar {
        RawSidecar {
            file: None,
            dims,
            dtype: dtype.into(),
            spacing: [1.0, 2.0, 3.0],
            endianness: Endianness::Little,
            origin: [0.0; 3],
            direction: None,
            header_bytes: 0,
            components: 1,
            kind: None,
        }
    }

    #[test]
    fn guesses_dims_and_type_from_names() {
        let g = RawSidecar::guess_from_name("neghip_66x66x66_uint8.raw.gz").unwrap();
        assert_eq!(g.dims, [66, 66, 66]);
        assert_eq!(g.dtype, "uint8");
        let g = RawSidecar::guess_from_name("scan-512x512x300-int16.raw").unwrap();
        assert_eq!((g.dims, g.dtype.as_str()), ([512, 512, 300], "int16"));
        let g = RawSidecar::guess_from_name("hydrogen_64x64x64_float32.raw.gz").unwrap();
        assert_eq!(g.dtype, "float32");
        // Spellings are normalised to the four the dialog offers.
        let g = RawSidecar::guess_from_name("a_8x8x8_f32.raw").unwrap();
        assert_eq!(g.dtype, "float32");
        assert!(RawSidecar::guess_from_name("volume.raw").is_none());
        assert!(RawSidecar::guess_from_name("a_64x64_uint8.raw").is_none());
        assert!(RawSidecar::guess_from_name("a_0x64x64_uint8.raw").is_none());
        assert!(RawSidecar::guess_from_name("a_64x64x64_complex.raw").is_none());
    }

    #[test]
    fn decodes_plain_and_gzip_with_both_endiannesses() {
        let values: Vec<u16> = (0..24).map(|i| i * 1000).collect();
        let le: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let be: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        gz.write_all(&le).unwrap();
        let gz = gz.finish().unwrap();
        let s = sidecar([2, 3, 4], "uint16");
        let path = Path::new("test.raw");
        for bytes in [&le, &gz] {
            let v = s.decode(path, bytes).unwrap();
            assert_eq!(v.data(), &VoxelData::U16(values.clone()));
            assert_eq!(v.spacing(), Vec3::new(1.0, 2.0, 3.0));
        }
        let mut big = s.clone();
        big.endianness = Endianness::Big;
        assert_eq!(
            big.decode(path, &be).unwrap().data(),
            &VoxelData::U16(values)
        );
    }

    #[test]
    fn short_data_is_truncated_not_a_panic() {
        let s = sidecar([4, 4, 4], "f32");
        let err = s.decode(Path::new("short.raw"), &[0u8; 100]).unwrap_err();
        assert!(
            matches!(
                err,
                VolumeError::Truncated {
                    expected: 256,
                    found: 100,
                    ..
                }
            ),
            "{err}"
        );
    }

    #[test]
    fn terabyte_claims_do_not_allocate() {
        let s = sidecar([100_000, 100_000, 100], "u8");
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        gz.write_all(&[0u8; 1000]).unwrap();
        let gz = gz.finish().unwrap();
        let err = s.decode(Path::new("huge.raw.gz"), &gz).unwrap_err();
        assert!(matches!(err, VolumeError::ImplausibleSize { .. }), "{err}");
        let err = s.decode(Path::new("huge.raw"), &[0u8; 1000]).unwrap_err();
        assert!(matches!(err, VolumeError::Truncated { .. }), "{err}");
    }

    #[test]
    fn bad_sidecars_are_typed_errors() {
        let p = Path::new("x.json");
        assert!(matches!(
            RawSidecar::from_json(p, "{"),
            Err(VolumeError::InvalidHeader { .. })
        ));
        let s = sidecar([1, 1, 1], "complex128");
        assert!(matches!(
            s.decode(p, &[0; 16]),
            Err(VolumeError::Unsupported { .. })
        ));
        let s = sidecar([0, 1, 1], "u8");
        assert!(matches!(
            s.decode(p, &[0; 16]),
            Err(VolumeError::InvalidDims { .. })
        ));
    }

    #[test]
    fn finds_sidecar_next_to_the_data() {
        let dir = std::env::temp_dir().join(format!("lumivox-raw-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("cube.raw"), [7u8; 8]).unwrap();
        std::fs::write(
            dir.join("cube.json"),
            r#"{"dims":[2,2,2],"dtype":"u8","file":"cube.raw"}"#,
        )
        .unwrap();
        let a = crate::load(dir.join("cube.raw")).unwrap();
        let b = crate::load(dir.join("cube.json")).unwrap();
        assert_eq!(a.data(), b.data());
        assert!(matches!(
            crate::load(dir.join("missing.raw")),
            Err(VolumeError::MissingSidecar { .. })
        ));
        std::fs::remove_dir_all(dir).ok();
    }
}
