//! NRRD (`.nrrd` attached, `.nhdr` + data file detached), after the NRRD0001–0005
//! format definition (teem.sourceforge.net/nrrd/format.html).
//!
//! Read: `type`, `dimension` (2 or 3, or 4 with a leading component axis such as
//! `RGB-color`), `sizes`, `kinds`, `endian`, `encoding` (raw, gzip,
//! ascii), `space` with `space directions` and `space origin` (oblique ones too),
//! or `spacings` without a space, `byte skip`, and `data file` for detached data.
//! The header ends at the first empty line.
//!
//! World space is RAS+: a `left-posterior-superior` (LPS) space, as written by
//! Slicer and ITK, has its x and y negated.

use std::collections::HashMap;
use std::path::Path;

use glam::{Mat4, Vec3, Vec4};

use super::payload::{Encoding, Payload};
use super::raw::decode_voxels;
use super::text_header::{exactly, key_value, numbers, read_head};
use crate::volume::check_dims;
use crate::{Volume, VolumeError, VoxelData, VoxelType};

/// How NRRD `type`s are kept: natively, or widened to a type lumivox stores.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Stored {
    Native(VoxelType),
    I8,
    I32,
    U32,
    F64,
}

impl Stored {
    pub(crate) fn bytes(self) -> usize {
        match self {
            Self::Native(t) => t.size_bytes(),
            Self::I8 => 1,
            Self::I32 | Self::U32 => 4,
            Self::F64 => 8,
        }
    }

    /// Voxels from numbers parsed out of text (ASCII encodings), in the type kept.
    pub(crate) fn decode_values(self, values: &[f64]) -> VoxelData {
        match self {
            Self::Native(VoxelType::U8) => VoxelData::U8(values.iter().map(|&v| v as u8).collect()),
            Self::Native(VoxelType::U16) => {
                VoxelData::U16(values.iter().map(|&v| v as u16).collect())
            }
            Self::Native(VoxelType::I16) | Self::I8 => {
                VoxelData::I16(values.iter().map(|&v| v as i16).collect())
            }
            _ => VoxelData::F32(values.iter().map(|&v| v as f32).collect()),
        }
    }

    /// Decodes stored bytes into voxels, widening where needed.
    pub(crate) fn decode(self, raw: &[u8], big_endian: bool) -> VoxelData {
        let word = |c: &[u8]| -> [u8; 8] {
            let mut w = [0u8; 8];
            w[..c.len()].copy_from_slice(c);
            if big_endian {
                w[..c.len()].reverse();
            }
            w
        };
        match self {
            Self::Native(ty) => decode_voxels(raw, ty, big_endian),
            Self::I8 => VoxelData::I16(raw.iter().map(|&b| i16::from(b as i8)).collect()),
            Self::I32 => VoxelData::F32(
                raw.chunks_exact(4)
                    .map(|c| i32::from_le_bytes(word(c)[..4].try_into().expect("4")) as f32)
                    .collect(),
            ),
            Self::U32 => VoxelData::F32(
                raw.chunks_exact(4)
                    .map(|c| u32::from_le_bytes(word(c)[..4].try_into().expect("4")) as f32)
                    .collect(),
            ),
            Self::F64 => VoxelData::F32(
                raw.chunks_exact(8)
                    .map(|c| f64::from_le_bytes(word(c)) as f32)
                    .collect(),
            ),
        }
    }
}

fn parse_type(path: &Path, name: &str) -> Result<Stored, VolumeError> {
    Ok(match name {
        "signed char" | "int8" | "int8_t" => Stored::I8,
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => Stored::Native(VoxelType::U8),
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => {
            Stored::Native(VoxelType::I16)
        }
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => {
            Stored::Native(VoxelType::U16)
        }
        "int" | "signed int" | "int32" | "int32_t" => Stored::I32,
        "uint" | "unsigned int" | "uint32" | "uint32_t" => Stored::U32,
        "float" => Stored::Native(VoxelType::F32),
        "double" => Stored::F64,
        other => {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: format!("NRRD type {other:?}"),
            });
        }
    })
}

/// A parsed header: its fields and where the data starts (for attached data).
struct Header {
    fields: HashMap<String, String>,
    data_offset: Option<usize>,
}

fn parse_header(path: &Path, head: &[u8]) -> Result<Header, VolumeError> {
    if !head.starts_with(b"NRRD000") {
        return Err(VolumeError::header(path, "missing the NRRD000x magic"));
    }
    // The header ends at the first empty line; without one the file is all header (.nhdr).
    let (text_end, data_offset) = match find_blank_line(head) {
        Some((end, data)) => (end, Some(data)),
        None => (head.len(), None),
    };
    let text = std::str::from_utf8(&head[..text_end])
        .map_err(|_| VolumeError::header(path, "the header is not text"))?;
    let mut fields = HashMap::new();
    for line in text.lines().skip(1) {
        let line = line.trim_end_matches('\r');
        if line.starts_with('#') || line.trim().is_empty() || line.contains(":=") {
            continue; // comments and key/value pairs
        }
        let (k, v) = key_value(line, ":")
            .ok_or_else(|| VolumeError::header(path, format!("malformed line {line:?}")))?;
        fields.insert(k.to_ascii_lowercase(), v.to_owned());
    }
    Ok(Header {
        fields,
        data_offset,
    })
}

fn find_blank_line(head: &[u8]) -> Option<(usize, usize)> {
    let lf = head
        .windows(2)
        .position(|w| w == b"\n\n")
        .map(|i| (i, i + 2));
    let crlf = head
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .map(|i| (i, i + 4));
    match (lf, crlf) {
        (Some(a), Some(b)) => Some(if a.0 < b.0 { a } else { b }),
        (a, b) => a.or(b),
    }
}

/// `(a,b,c)` → the vector; `none` → `None`.
fn parse_vector(path: &Path, field: &str, text: &str) -> Result<Option<Vec3>, VolumeError> {
    let t = text.trim();
    if t == "none" {
        return Ok(None);
    }
    let inner = t
        .strip_prefix('(')
        .and_then(|r| r.strip_suffix(')'))
        .ok_or_else(|| {
            VolumeError::header(path, format!("{field}: expected (x,y,z), found {t:?}"))
        })?;
    let v: [f32; 3] = exactly(path, field, &inner.replace(',', " "))?;
    Ok(Some(Vec3::from(v)))
}

fn parse_vectors(path: &Path, field: &str, text: &str) -> Result<Vec<Option<Vec3>>, VolumeError> {
    let mut out = Vec::new();
    let mut rest = text.trim();
    while !rest.is_empty() {
        let (item, tail) = if rest.starts_with('(') {
            let close = rest
                .find(')')
                .ok_or_else(|| VolumeError::header(path, format!("{field}: unclosed '('")))?;
            rest.split_at(close + 1)
        } else {
            rest.split_at(rest.find(char::is_whitespace).unwrap_or(rest.len()))
        };
        out.push(parse_vector(path, field, item)?);
        rest = tail.trim_start();
    }
    Ok(out)
}

/// The sign flips that take the header's space to RAS.
fn to_ras(path: &Path, space: Option<&str>) -> Result<Vec3, VolumeError> {
    Ok(match space.map(str::to_ascii_lowercase).as_deref() {
        None | Some("right-anterior-superior" | "ras" | "scanner-xyz" | "3d-right-handed") => {
            Vec3::ONE
        }
        Some("left-posterior-superior" | "lps") => Vec3::new(-1.0, -1.0, 1.0),
        Some("left-anterior-superior" | "las") => Vec3::new(-1.0, 1.0, 1.0),
        Some(other) => {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: format!("NRRD space {other:?}"),
            });
        }
    })
}

fn read(
    path: &Path,
    header: &Header,
    attached: impl FnOnce(usize, Encoding) -> Result<Payload<'static>, VolumeError>,
) -> Result<Volume, VolumeError> {
    let f = &header.fields;
    let get = |k: &str| f.get(k).map(String::as_str);
    let require = |k: &str| {
        get(k).ok_or_else(|| VolumeError::header(path, format!("missing required field {k:?}")))
    };
    let stored = parse_type(path, require("type")?)?;
    let dimension: usize = require("dimension")?
        .parse()
        .map_err(|_| VolumeError::header(path, "dimension is not a number"))?;
    let mut sizes: Vec<u64> = numbers(path, "sizes", require("sizes")?)?;
    if sizes.len() != dimension {
        return Err(VolumeError::header(
            path,
            format!(
                "sizes has {} entries for dimension {dimension}",
                sizes.len()
            ),
        ));
    }
    // A leading non-spatial axis of at most 4 samples holds the components of a voxel
    // (RGB colour, vectors): kinds such as `RGB-color` or `vector`, or `none` as its
    // space direction.
    let kinds: Vec<&str> = get("kinds")
        .map(|k| k.split_whitespace().collect())
        .unwrap_or_default();
    let first_kind = kinds.first().copied().unwrap_or("");
    let component_kinds = [
        "RGB-color",
        "RGBA-color",
        "3-color",
        "4-color",
        "vector",
        "covariant-vector",
        "normal",
        "2-vector",
        "3-vector",
        "4-vector",
        "list",
        "point",
        "quaternion",
    ];
    let first_direction_none =
        get("space directions").is_some_and(|d| d.trim_start().starts_with("none"));
    let (components, color) =
        if dimension == 4 && (component_kinds.contains(&first_kind) || first_direction_none) {
            let c = sizes.remove(0);
            if !(1..=4).contains(&c) {
                return Err(VolumeError::Unsupported {
                    path: path.to_owned(),
                    what: format!("{c} components per voxel (1 to 4)"),
                });
            }
            (c as u8, first_kind.ends_with("-color"))
        } else {
            (1, false)
        };
    let dimension = sizes.len();
    if !(2..=3).contains(&dimension) {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!(
                "NRRD dimension {dimension} (2 or 3 spatial axes, plus an optional component axis)"
            ),
        });
    }
    let mut dims = [1u64; 3];
    dims[..dimension].copy_from_slice(&sizes);
    let dims = check_dims(dims)?;
    let big = match get("endian") {
        None | Some("little") => false,
        Some("big") => true,
        Some(other) => return Err(VolumeError::header(path, format!("endian {other:?}"))),
    };
    let encoding = match require("encoding")? {
        "raw" => Encoding::Raw,
        "gzip" | "gz" => Encoding::Gzip,
        "ascii" | "text" | "txt" => Encoding::Raw,
        other => {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: format!("NRRD encoding {other:?} (raw, gzip, ascii)"),
            });
        }
    };
    let ascii = matches!(get("encoding"), Some("ascii" | "text" | "txt"));
    if get("line skip").is_some_and(|v| v != "0") {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: "NRRD line skip".into(),
        });
    }
    let byte_skip: u64 = match get("byte skip") {
        None => 0,
        Some(v) => v.parse().map_err(|_| VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!("byte skip {v:?}"),
        })?,
    };

    // Geometry.
    let flip = to_ras(path, get("space"))?;
    let mut linear = [Vec3::X, Vec3::Y, Vec3::Z];
    if let Some(dirs) = get("space directions") {
        let mut dirs = parse_vectors(path, "space directions", dirs)?;
        if components > 1 && dirs.first().is_some_and(Option::is_none) {
            dirs.remove(0);
        }
        if dirs.len() != dimension || dirs.iter().any(Option::is_none) {
            return Err(VolumeError::header(
                path,
                "space directions must give one vector per spatial axis",
            ));
        }
        for (axis, d) in dirs.into_iter().enumerate() {
            linear[axis] = d.expect("checked") * flip;
        }
        if dimension == 2 {
            linear[2] = linear[0].cross(linear[1]).normalize_or_zero();
        }
    } else if let Some(s) = get("spacings") {
        let s: Vec<f32> = s
            .split_whitespace()
            .map(|t| t.parse().unwrap_or(1.0))
            .map(|v: f32| if v.is_finite() && v > 0.0 { v } else { 1.0 })
            .collect();
        for (axis, v) in s
            .into_iter()
            .skip(usize::from(components > 1))
            .take(3)
            .enumerate()
        {
            linear[axis] *= v;
        }
    }
    let origin = match get("space origin") {
        Some(o) => parse_vector(path, "space origin", o)?.unwrap_or(Vec3::ZERO) * flip,
        None => Vec3::ZERO,
    };
    let world_from_voxel = Mat4::from_cols(
        linear[0].extend(0.0),
        linear[1].extend(0.0),
        linear[2].extend(0.0),
        Vec4::from((origin, 1.0)),
    );

    // Data.
    let count = dims.iter().map(|&d| u64::from(d)).product::<u64>() * u64::from(components);
    let data = match get("data file").or(get("datafile")) {
        Some(file) if file.contains('%') || file.starts_with("LIST") => {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: "multi-file NRRD data".into(),
            });
        }
        Some(file) => {
            let data_path = path.parent().unwrap_or(Path::new(".")).join(file);
            let mut p = Payload::open_at(&data_path, 0, encoding)?;
            read_voxels(&mut p, stored, count, byte_skip, big, ascii)?
        }
        None => {
            let offset = header.data_offset.ok_or_else(|| {
                VolumeError::header(
                    path,
                    "no data: neither a blank line before attached data nor a data file",
                )
            })?;
            let mut p = attached(offset, encoding)?;
            read_voxels(&mut p, stored, count, byte_skip, big, ascii)?
        }
    };
    let volume = Volume::with_components(dims, components, data)?;
    let volume = if color {
        volume.with_kind(crate::VolumeKind::Color)?
    } else {
        volume
    };
    volume.with_world_from_voxel(world_from_voxel)
}

fn read_voxels(
    p: &mut Payload<'_>,
    stored: Stored,
    count: u64,
    skip: u64,
    big: bool,
    ascii: bool,
) -> Result<VoxelData, VolumeError> {
    p.skip(skip)?;
    if ascii {
        return read_ascii(p, stored, count);
    }
    let raw = p.read_vec(count * stored.bytes() as u64)?;
    Ok(stored.decode(&raw, big))
}

/// ASCII data: whitespace-separated numbers. Each takes at least two bytes, which
/// bounds what a header may claim before anything is allocated.
fn read_ascii(p: &mut Payload<'_>, stored: Stored, count: u64) -> Result<VoxelData, VolumeError> {
    let text = p.read_to_end_bounded(count.saturating_mul(64))?;
    let path = p.path().to_owned();
    let text = String::from_utf8(text)
        .map_err(|_| VolumeError::header(&path, "ascii data is not text"))?;
    let values: Vec<f64> = text
        .split_whitespace()
        .take(count as usize)
        .map(|t| {
            t.parse::<f64>()
                .map_err(|_| VolumeError::header(&path, format!("ascii value {t:?}")))
        })
        .collect::<Result<_, _>>()?;
    if (values.len() as u64) < count {
        return Err(VolumeError::Truncated {
            path,
            expected: count,
            found: values.len() as u64,
        });
    }
    Ok(stored.decode_values(&values))
}

/// Loads a `.nrrd` or `.nhdr` file.
pub fn load(path: &Path) -> Result<Volume, VolumeError> {
    let head = read_head(path)?;
    let header = parse_header(path, &head)?;
    read(path, &header, |offset, enc| {
        Payload::open_at(path, offset as u64, enc)
    })
}

/// Parses an attached NRRD held in memory; `path` labels errors.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Volume, VolumeError> {
    let header = parse_header(
        path,
        &bytes[..bytes.len().min(super::text_header::MAX_HEADER_BYTES)],
    )?;
    if header.fields.contains_key("data file") || header.fields.contains_key("datafile") {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: "detached NRRD data from memory".into(),
        });
    }
    let owned = bytes.to_vec();
    read(path, &header, move |offset, enc| {
        let data = owned.get(offset..).map(<[u8]>::to_vec).unwrap_or_default();
        Ok(Payload::from_owned(path, data, enc))
    })
}

/// Writes a volume as an attached, gzip-compressed NRRD in RAS space.
pub fn encode(volume: &Volume) -> Vec<u8> {
    use std::fmt::Write as _;
    use std::io::Write as _;
    let [nx, ny, nz] = volume.dims();
    let c = volume.components();
    let ty = match volume.voxel_type() {
        VoxelType::U8 => "uint8",
        VoxelType::U16 => "uint16",
        VoxelType::I16 => "int16",
        VoxelType::F32 => "float",
    };
    let m = volume.world_from_voxel();
    let v = |c: glam::Vec4| format!("({},{},{})", c.x, c.y, c.z);
    let mut h = String::from("NRRD0004\n# written by lumivox\n");
    // Components lead as their own axis, as NRRD stores interleaved samples.
    let (dimension, sizes, directions, kinds) = if c > 1 {
        let kind = match (volume.kind(), c) {
            (crate::VolumeKind::Color, 3) => "RGB-color",
            (crate::VolumeKind::Color, _) => "RGBA-color",
            _ => "vector",
        };
        (
            4,
            format!("{c} {nx} {ny} {nz}"),
            format!("none {} {} {}", v(m.x_axis), v(m.y_axis), v(m.z_axis)),
            format!("{kind} domain domain domain"),
        )
    } else {
        (
            3,
            format!("{nx} {ny} {nz}"),
            format!("{} {} {}", v(m.x_axis), v(m.y_axis), v(m.z_axis)),
            "domain domain domain".to_owned(),
        )
    };
    let _ = write!(
        h,
        "type: {ty}\ndimension: {dimension}\nspace: right-anterior-superior\nsizes: {sizes}\nspace directions: {directions}\nkinds: {kinds}\nendian: little\nencoding: gzip\nspace origin: {}\n\n",
        v(m.w_axis)
    );
    let mut out = h.into_bytes();
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(volume.data().as_bytes())
        .expect("writing to memory");
    out.extend(gz.finish().expect("writing to memory"));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Volume {
        Volume::new(
            [3, 4, 5],
            VoxelData::I16((0..60).map(|i| i * 11 - 300).collect()),
        )
        .unwrap()
        .with_geometry(
            Vec3::new(0.9, 1.1, 2.0),
            Vec3::new(10.0, -20.0, 30.0),
            glam::Mat3::from_rotation_x(0.4),
        )
        .unwrap()
    }

    #[test]
    fn round_trips_through_encode() {
        let v = sample();
        let back = parse(Path::new("t.nrrd"), &encode(&v)).unwrap();
        assert_eq!(back.data(), v.data());
        assert!(
            back.world_from_voxel()
                .abs_diff_eq(v.world_from_voxel(), 1e-5)
        );
    }

    #[test]
    fn lps_space_is_converted_to_ras_and_raw_big_endian_reads() {
        let mut bytes = b"NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 2 1 1\nspace directions: (1,0,0) (0,2,0) (0,0,3)\nendian: big\nencoding: raw\nspace origin: (5,6,7)\n\n".to_vec();
        bytes.extend_from_slice(&(-2i16).to_be_bytes());
        bytes.extend_from_slice(&300i16.to_be_bytes());
        let v = parse(Path::new("lps.nrrd"), &bytes).unwrap();
        assert_eq!(v.data(), &VoxelData::I16(vec![-2, 300]));
        let m = v.world_from_voxel();
        assert_eq!(m.x_axis.truncate(), Vec3::new(-1.0, 0.0, 0.0));
        assert_eq!(m.y_axis.truncate(), Vec3::new(0.0, -2.0, 0.0));
        assert_eq!(m.w_axis.truncate(), Vec3::new(-5.0, -6.0, 7.0));
    }

    #[test]
    fn rgb_color_axis_becomes_components() {
        let mut bytes = b"NRRD0004\ntype: uchar\ndimension: 4\nspace: RAS\nsizes: 3 2 1 1\nspace directions: none (1,0,0) (0,1,0) (0,0,1)\nkinds: RGB-color domain domain domain\nencoding: raw\n\n".to_vec();
        bytes.extend_from_slice(&[255, 0, 0, 0, 0, 255]);
        let v = parse(Path::new("rgb.nrrd"), &bytes).unwrap();
        assert_eq!(
            (v.dims(), v.components(), v.kind()),
            ([2, 1, 1], 3, crate::VolumeKind::Color)
        );
        assert_eq!(v.get_component(1, 0, 0, 2), 255.0);
        let back = parse(Path::new("rgb2.nrrd"), &encode(&v)).unwrap();
        assert_eq!(
            (back.data(), back.kind()),
            (v.data(), crate::VolumeKind::Color)
        );
    }

    #[test]
    fn ascii_and_spacings() {
        let text = b"NRRD0001\ntype: float\ndimension: 3\nsizes: 2 2 1\nspacings: 0.5 0.5 2\nencoding: ascii\n\n1 2.5\n-3 4\n";
        let v = parse(Path::new("a.nrrd"), text).unwrap();
        assert_eq!(v.data(), &VoxelData::F32(vec![1.0, 2.5, -3.0, 4.0]));
        assert_eq!(v.spacing(), Vec3::new(0.5, 0.5, 2.0));
    }

    #[test]
    fn bad_headers_are_errors() {
        let p = Path::new("bad.nrrd");
        assert!(parse(p, b"hello").is_err());
        assert!(
            parse(
                p,
                b"NRRD0004\ntype: complex\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n\0"
            )
            .is_err()
        );
        assert!(matches!(parse(p, b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 100000 100000 100\nencoding: raw\n\n\0"), Err(VolumeError::Truncated { .. })));
        assert!(
            parse(
                p,
                b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1\nencoding: raw\n\n\0"
            )
            .is_err()
        );
        assert!(
            parse(
                p,
                b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: bzip2\n\n\0"
            )
            .is_err()
        );
    }
}
