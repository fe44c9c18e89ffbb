//! MetaImage (ITK/VTK): `.mhd` header with a raw or zlib (`.zraw`) data file, or
//! `.mha` with the data after the header (`ElementDataFile = LOCAL`).
//!
//! Read: `NDims` (2 or 3), `DimSize`, `ElementType`, `ElementSpacing`,
//! `Offset`/`Position`/`Origin`, `TransformMatrix`/`Rotation`/`Orientation` (the axis
//! directions, one axis after another), `ElementByteOrderMSB`/`BinaryDataByteOrderMSB`,
//! `CompressedData`, `HeaderSize`, `ElementNumberOfChannels` (1 to 4, interleaved), `ElementDataFile`.
//!
//! Compressed data is inflated to the end of its zlib stream: `CompressedDataSize`
//! is not trusted (files in the wild carry stale values). World space is RAS+; the
//! header's space is ITK's LPS, so x and y are negated.

use std::collections::HashMap;
use std::path::Path;

use glam::{Mat3, Mat4, Vec3};

use super::nrrd::Stored;
use super::payload::{Encoding, Payload};
use super::text_header::{key_value, numbers, read_head};
use crate::volume::check_dims;
use crate::{Volume, VolumeError, VoxelType};

fn element_type(path: &Path, name: &str) -> Result<Stored, VolumeError> {
    Ok(match name {
        "MET_CHAR" => Stored::I8,
        "MET_UCHAR" => Stored::Native(VoxelType::U8),
        "MET_SHORT" => Stored::Native(VoxelType::I16),
        "MET_USHORT" => Stored::Native(VoxelType::U16),
        "MET_INT" | "MET_LONG" => Stored::I32,
        "MET_UINT" | "MET_ULONG" => Stored::U32,
        "MET_FLOAT" => Stored::Native(VoxelType::F32),
        "MET_DOUBLE" => Stored::F64,
        other => {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: format!("MetaImage ElementType {other}"),
            });
        }
    })
}

struct Header {
    fields: HashMap<String, String>,
    /// Byte offset just past the `ElementDataFile` line.
    data_offset: usize,
}

fn parse_header(path: &Path, head: &[u8]) -> Result<Header, VolumeError> {
    let mut fields = HashMap::new();
    let mut pos = 0;
    while pos < head.len() {
        let end = head[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(head.len(), |i| pos + i + 1);
        let line = std::str::from_utf8(&head[pos..end])
            .map_err(|_| VolumeError::header(path, "the header is not text"))?;
        pos = end;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (k, v) = key_value(line, "=")
            .ok_or_else(|| VolumeError::header(path, format!("malformed line {line:?}")))?;
        fields.insert(k.to_owned(), v.to_owned());
        if k == "ElementDataFile" {
            return Ok(Header {
                fields,
                data_offset: pos,
            });
        }
    }
    Err(VolumeError::header(
        path,
        "no ElementDataFile line: not a MetaImage header",
    ))
}

fn read(
    path: &Path,
    header: &Header,
    local: impl FnOnce(usize, Encoding) -> Result<Payload<'static>, VolumeError>,
) -> Result<Volume, VolumeError> {
    let f = &header.fields;
    let get = |k: &str| f.get(k).map(String::as_str);
    let require = |k: &str| get(k).ok_or_else(|| VolumeError::header(path, format!("missing {k}")));
    let truthy = |k: &str| get(k).is_some_and(|v| v.eq_ignore_ascii_case("true") || v == "1");
    if get("ObjectType").is_some_and(|t| t != "Image") {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!("MetaImage ObjectType {}", get("ObjectType").unwrap_or("")),
        });
    }
    let ndims: usize = require("NDims")?
        .parse()
        .map_err(|_| VolumeError::header(path, "NDims is not a number"))?;
    if !(2..=3).contains(&ndims) {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!("MetaImage NDims {ndims}"),
        });
    }
    let components: u8 = match get("ElementNumberOfChannels") {
        None => 1,
        Some(c) => match c.parse::<u8>() {
            Ok(n @ 1..=4) => n,
            _ => {
                return Err(VolumeError::Unsupported {
                    path: path.to_owned(),
                    what: format!("ElementNumberOfChannels {c} (1 to 4)"),
                });
            }
        },
    };
    let sizes: Vec<u64> = numbers(path, "DimSize", require("DimSize")?)?;
    if sizes.len() != ndims {
        return Err(VolumeError::header(
            path,
            format!("DimSize has {} values for NDims {ndims}", sizes.len()),
        ));
    }
    let mut dims = [1u64; 3];
    dims[..ndims].copy_from_slice(&sizes);
    let dims = check_dims(dims)?;
    let stored = element_type(path, require("ElementType")?)?;
    let big = truthy("ElementByteOrderMSB") || truthy("BinaryDataByteOrderMSB");
    let encoding = if truthy("CompressedData") {
        Encoding::Zlib
    } else {
        Encoding::Raw
    };
    if get("BinaryData").is_some_and(|v| v.eq_ignore_ascii_case("false")) {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: "ASCII MetaImage data".into(),
        });
    }

    let vec3 = |k: &str, default: f32| -> Result<Vec3, VolumeError> {
        match get(k) {
            None => Ok(Vec3::splat(default)),
            Some(text) => {
                let v: Vec<f32> = numbers(path, k, text)?;
                let mut out = Vec3::splat(default);
                for (i, x) in v.into_iter().take(3).enumerate() {
                    out[i] = x;
                }
                Ok(out)
            }
        }
    };
    let spacing = vec3("ElementSpacing", 1.0)?
        .abs()
        .map(|s| if s.is_finite() && s > 0.0 { s } else { 1.0 });
    let origin_key = ["Offset", "Position", "Origin"]
        .into_iter()
        .find(|k| get(k).is_some())
        .unwrap_or("Offset");
    let origin = vec3(origin_key, 0.0)?;
    let direction = match ["TransformMatrix", "Rotation", "Orientation"]
        .into_iter()
        .find_map(get)
    {
        None => Mat3::IDENTITY,
        Some(text) => {
            let m: Vec<f32> = numbers(path, "TransformMatrix", text)?;
            match ndims {
                3 if m.len() == 9 => Mat3::from_cols_slice(&m),
                2 if m.len() == 4 => Mat3::from_cols(
                    Vec3::new(m[0], m[1], 0.0),
                    Vec3::new(m[2], m[3], 0.0),
                    Vec3::Z,
                ),
                _ => {
                    return Err(VolumeError::header(
                        path,
                        format!("TransformMatrix has {} values", m.len()),
                    ));
                }
            }
        }
    };
    let lps_to_ras = Mat3::from_diagonal(Vec3::new(-1.0, -1.0, 1.0));
    let linear = lps_to_ras * direction * Mat3::from_diagonal(spacing);
    let world_from_voxel = Mat4::from_cols(
        linear.x_axis.extend(0.0),
        linear.y_axis.extend(0.0),
        linear.z_axis.extend(0.0),
        (lps_to_ras * origin).extend(1.0),
    );

    let count = dims.iter().map(|&d| u64::from(d)).product::<u64>() * u64::from(components);
    let bytes = count * stored.bytes() as u64;
    let header_size: i64 = get("HeaderSize").map_or(Ok(0), |v| {
        v.parse()
            .map_err(|_| VolumeError::header(path, "HeaderSize is not a number"))
    })?;
    let file = require("ElementDataFile")?;
    let mut payload = match file {
        "LOCAL" | "Local" | "local" => local(header.data_offset, encoding)?,
        f if f.starts_with("LIST") || f.contains('%') => {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: "multi-file MetaImage data".into(),
            });
        }
        f => {
            let data_path = path.parent().unwrap_or(Path::new(".")).join(f);
            let skip = if header_size == -1 && encoding == Encoding::Raw {
                // -1: the voxels are the last bytes of the file.
                let len = std::fs::metadata(&data_path)
                    .map_err(|e| VolumeError::io(&data_path, e))?
                    .len();
                len.checked_sub(bytes).ok_or(VolumeError::Truncated {
                    path: data_path.clone(),
                    expected: bytes,
                    found: len,
                })?
            } else {
                header_size.max(0) as u64
            };
            Payload::open_at(
                &data_path,
                if encoding == Encoding::Raw { skip } else { 0 },
                encoding,
            )?
        }
    };
    let raw = payload.read_vec(bytes)?;
    Volume::with_components(dims, components, stored.decode(&raw, big))?
        .with_world_from_voxel(world_from_voxel)
}

/// Loads a `.mhd` or `.mha` file.
pub fn load(path: &Path) -> Result<Volume, VolumeError> {
    let head = read_head(path)?;
    let header = parse_header(path, &head)?;
    read(path, &header, |offset, enc| {
        Payload::open_at(path, offset as u64, enc)
    })
}

/// Parses a `.mha` held in memory; `path` labels errors.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Volume, VolumeError> {
    let header = parse_header(
        path,
        &bytes[..bytes.len().min(super::text_header::MAX_HEADER_BYTES)],
    )?;
    if !header
        .fields
        .get("ElementDataFile")
        .is_some_and(|f| f.eq_ignore_ascii_case("local"))
    {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: "a data file outside memory".into(),
        });
    }
    let owned = bytes.to_vec();
    read(path, &header, move |offset, enc| {
        Ok(Payload::from_owned(
            path,
            owned.get(offset..).map(<[u8]>::to_vec).unwrap_or_default(),
            enc,
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::VoxelData;
    use std::io::Write;

    fn mha(extra: &str, data: &[u8]) -> Vec<u8> {
        let mut b = format!("ObjectType = Image\nNDims = 3\nDimSize = 2 2 1\nElementType = MET_USHORT\nElementSpacing = 0.5 0.5 3\nOffset = 1 2 3\n{extra}ElementDataFile = LOCAL\n").into_bytes();
        b.extend_from_slice(data);
        b
    }

    #[test]
    fn local_raw_and_zlib_data() {
        let values: Vec<u8> = [1u16, 2, 3, 65535]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let v = parse(Path::new("a.mha"), &mha("", &values)).unwrap();
        assert_eq!(v.data(), &VoxelData::U16(vec![1, 2, 3, 65535]));
        // LPS origin (1, 2, 3) is RAS (-1, -2, 3).
        assert_eq!(v.origin(), Vec3::new(-1.0, -2.0, 3.0));
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
        z.write_all(&values).unwrap();
        // A stale CompressedDataSize must not matter.
        let v = parse(
            Path::new("z.mha"),
            &mha(
                "CompressedData = True\nCompressedDataSize = 3\n",
                &z.finish().unwrap(),
            ),
        )
        .unwrap();
        assert_eq!(v.data(), &VoxelData::U16(vec![1, 2, 3, 65535]));
    }

    #[test]
    fn bad_headers_are_errors() {
        let p = Path::new("bad.mha");
        assert!(parse(p, b"nothing here").is_err());
        assert!(parse(p, &mha("", &[0u8; 3])).is_err());
        assert!(parse(p, b"NDims = 3\nDimSize = 9999999 9999999 9999\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n").is_err());
        assert!(parse(p, b"NDims = 3\nDimSize = 1 1 1\nElementType = MET_COMPLEX\nElementDataFile = LOCAL\n\0").is_err());
    }
}
