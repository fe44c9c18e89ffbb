//! VTK XML ImageData (`.vti`), after VTK's "VTK File Formats" document.
//!
//! Read: `WholeExtent`, `Origin`, `Spacing`, `Direction` (row-major); the active
//! point scalars (`PointData Scalars=…`, else the first point array) with 1 to 4
//! interleaved components, in `ascii`, `binary` (base64) or `appended` (raw or base64) format,
//! uncompressed or `vtkZLibDataCompressor`, with UInt32 or UInt64 headers and
//! either byte order.
//!
//! A compressed array starts with `[nblocks, block_size, last_block_size,
//! compressed_size × nblocks]`; each block is its own zlib stream. Every size is
//! checked against the bytes present before anything is allocated.

use std::io::Read;
use std::path::Path;

use base64::Engine as _;
use glam::{Mat3, Mat4, Vec3};
use quick_xml::events::{BytesStart, Event};

use super::nrrd::Stored;
use crate::volume::check_dims;
use crate::{Volume, VolumeError, VoxelType};

pub fn load(path: &Path) -> Result<Volume, VolumeError> {
    let bytes = crate::progress::read_file(path).map_err(|e| VolumeError::io(path, e))?;
    parse(path, &bytes)
}

#[derive(Debug, Default)]
struct ArrayInfo {
    stored: Option<Stored>,
    name: String,
    format: String,
    components: u32,
    offset: Option<u64>,
    inline: Vec<u8>,
}

#[derive(Debug)]
struct Document {
    big_endian: bool,
    header_u64: bool,
    compressed: bool,
    extent: [i64; 6],
    origin: Vec3,
    spacing: Vec3,
    direction: Mat3,
    array: ArrayInfo,
    appended: Option<(String, usize)>,
}

fn attr(path: &Path, e: &BytesStart<'_>, name: &str) -> Result<Option<String>, VolumeError> {
    match e.try_get_attribute(name) {
        Ok(Some(a)) => Ok(Some(String::from_utf8_lossy(&a.value).into_owned())),
        Ok(None) => Ok(None),
        Err(err) => Err(VolumeError::header(
            path,
            format!("XML attribute {name}: {err}"),
        )),
    }
}

fn floats<const N: usize>(path: &Path, what: &str, text: &str) -> Result<[f64; N], VolumeError> {
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|t| {
            t.parse::<f64>()
                .map_err(|_| VolumeError::header(path, format!("{what}: {t:?}")))
        })
        .collect::<Result<_, _>>()?;
    <[f64; N]>::try_from(v.as_slice())
        .map_err(|_| VolumeError::header(path, format!("{what}: expected {N} values")))
}

fn vtk_type(path: &Path, name: &str) -> Result<Stored, VolumeError> {
    Ok(match name {
        "Int8" | "Char" => Stored::I8,
        "UInt8" | "UnsignedChar" => Stored::Native(VoxelType::U8),
        "Int16" | "Short" => Stored::Native(VoxelType::I16),
        "UInt16" | "UnsignedShort" => Stored::Native(VoxelType::U16),
        "Int32" | "Int" => Stored::I32,
        "UInt32" | "UnsignedInt" => Stored::U32,
        "Float32" | "Float" => Stored::Native(VoxelType::F32),
        "Float64" | "Double" => Stored::F64,
        other => {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: format!("VTI DataArray type {other}"),
            });
        }
    })
}

fn read_document(path: &Path, bytes: &[u8]) -> Result<Document, VolumeError> {
    let mut reader = quick_xml::Reader::from_reader(bytes);
    let mut buf = Vec::new();
    let mut doc = Document {
        big_endian: false,
        header_u64: false,
        compressed: false,
        extent: [0; 6],
        origin: Vec3::ZERO,
        spacing: Vec3::ONE,
        direction: Mat3::IDENTITY,
        array: ArrayInfo::default(),
        appended: None,
    };
    let (mut in_point_data, mut active, mut have_array, mut in_array, mut seen_image) =
        (false, None::<String>, false, false, false);
    loop {
        let event = reader
            .read_event_into(&mut buf)
            .map_err(|e| VolumeError::header(path, format!("XML: {e}")))?;
        match event {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let empty = matches!(event, Event::Empty(_));
                match e.name().as_ref() {
                    b"VTKFile" => {
                        if attr(path, e, "type")?.as_deref() != Some("ImageData") {
                            return Err(VolumeError::Unsupported {
                                path: path.to_owned(),
                                what: "VTK XML file that is not ImageData".into(),
                            });
                        }
                        doc.big_endian =
                            attr(path, e, "byte_order")?.as_deref() == Some("BigEndian");
                        doc.header_u64 = attr(path, e, "header_type")?.as_deref() == Some("UInt64");
                        doc.compressed = match attr(path, e, "compressor")?.as_deref() {
                            None | Some("") => false,
                            Some("vtkZLibDataCompressor") => true,
                            Some(other) => {
                                return Err(VolumeError::Unsupported {
                                    path: path.to_owned(),
                                    what: format!("VTI compressor {other}"),
                                });
                            }
                        };
                    }
                    b"ImageData" => {
                        seen_image = true;
                        let ext = attr(path, e, "WholeExtent")?.ok_or_else(|| {
                            VolumeError::header(path, "ImageData has no WholeExtent")
                        })?;
                        doc.extent = floats::<6>(path, "WholeExtent", &ext)?.map(|v| v as i64);
                        if let Some(o) = attr(path, e, "Origin")? {
                            doc.origin =
                                Vec3::from(floats::<3>(path, "Origin", &o)?.map(|v| v as f32));
                        }
                        if let Some(s) = attr(path, e, "Spacing")? {
                            doc.spacing =
                                Vec3::from(floats::<3>(path, "Spacing", &s)?.map(|v| v as f32));
                        }
                        if let Some(d) = attr(path, e, "Direction")? {
                            doc.direction = Mat3::from_cols_array(
                                &floats::<9>(path, "Direction", &d)?.map(|v| v as f32),
                            )
                            .transpose();
                        }
                    }
                    b"PointData" => {
                        in_point_data = !empty;
                        active = attr(path, e, "Scalars")?;
                    }
                    b"DataArray" if in_point_data && !have_array => {
                        let name = attr(path, e, "Name")?.unwrap_or_default();
                        if active.as_ref().is_none_or(|a| *a == name) {
                            have_array = true;
                            in_array = !empty;
                            doc.array = ArrayInfo {
                                stored: Some(vtk_type(
                                    path,
                                    &attr(path, e, "type")?.unwrap_or_default(),
                                )?),
                                name,
                                format: attr(path, e, "format")?.unwrap_or_else(|| "ascii".into()),
                                components: attr(path, e, "NumberOfComponents")?.map_or(
                                    Ok(1),
                                    |c| {
                                        c.parse().map_err(|_| {
                                            VolumeError::header(path, "NumberOfComponents")
                                        })
                                    },
                                )?,
                                offset: attr(path, e, "offset")?
                                    .map(|o| {
                                        o.trim()
                                            .parse()
                                            .map_err(|_| VolumeError::header(path, "offset"))
                                    })
                                    .transpose()?,
                                inline: Vec::new(),
                            };
                        }
                    }
                    b"AppendedData" => {
                        let encoding = attr(path, e, "encoding")?.unwrap_or_else(|| "raw".into());
                        let pos = reader.buffer_position() as usize;
                        let start = bytes[pos.min(bytes.len())..]
                            .iter()
                            .position(|&b| b == b'_')
                            .map(|i| pos + i + 1)
                            .ok_or_else(|| VolumeError::header(path, "AppendedData without '_'"))?;
                        doc.appended = Some((encoding, start));
                        break;
                    }
                    _ => {}
                }
            }
            Event::Text(t) if in_array => doc.array.inline.extend_from_slice(t.as_ref()),
            Event::End(ref e) => match e.name().as_ref() {
                b"DataArray" => in_array = false,
                b"PointData" => in_point_data = false,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    if !seen_image {
        return Err(VolumeError::header(path, "no ImageData element"));
    }
    if !have_array {
        return Err(VolumeError::header(path, "no point data array"));
    }
    Ok(doc)
}

/// Reads little- or big-endian unsigned header words.
fn header_words(bytes: &[u8], count: usize, u64_words: bool, big: bool) -> Option<Vec<u64>> {
    let w = if u64_words { 8 } else { 4 };
    let raw = bytes.get(..count.checked_mul(w)?)?;
    Some(
        raw.chunks_exact(w)
            .map(|c| {
                let mut a = [0u8; 8];
                if big {
                    a[8 - w..].copy_from_slice(c);
                    u64::from_be_bytes(a)
                } else {
                    a[..w].copy_from_slice(c);
                    u64::from_le_bytes(a)
                }
            })
            .collect(),
    )
}

/// The array bytes from a binary blob: header, then raw or zlib blocks.
fn decode_blob(
    path: &Path,
    doc: &Document,
    blob: &[u8],
    expected: u64,
) -> Result<Vec<u8>, VolumeError> {
    let w = if doc.header_u64 { 8 } else { 4 };
    let bad = |what: &str| VolumeError::header(path, format!("binary data: {what}"));
    if !doc.compressed {
        let n = header_words(blob, 1, doc.header_u64, doc.big_endian)
            .ok_or_else(|| bad("no size header"))?[0];
        if n != expected {
            return Err(VolumeError::header(
                path,
                format!("array holds {n} bytes, the extent needs {expected}"),
            ));
        }
        let data = blob.get(w..).unwrap_or_default();
        if (data.len() as u64) < n {
            return Err(VolumeError::Truncated {
                path: path.to_owned(),
                expected: n,
                found: data.len() as u64,
            });
        }
        return Ok(data[..n as usize].to_vec());
    }
    let head = header_words(blob, 3, doc.header_u64, doc.big_endian)
        .ok_or_else(|| bad("no compression header"))?;
    let (blocks, block_size, last_size) = (head[0], head[1], head[2]);
    if blocks > blob.len() as u64 {
        return Err(bad("more blocks than bytes"));
    }
    let sizes = header_words(
        &blob[3 * w..],
        blocks as usize,
        doc.header_u64,
        doc.big_endian,
    )
    .ok_or_else(|| bad("truncated block table"))?;
    let total = if blocks == 0 {
        0
    } else {
        (blocks - 1)
            .saturating_mul(block_size)
            .saturating_add(if last_size == 0 {
                block_size
            } else {
                last_size
            })
    };
    if total != expected {
        return Err(VolumeError::header(
            path,
            format!("compressed array holds {total} bytes, the extent needs {expected}"),
        ));
    }
    let mut pos = (3 + blocks as usize) * w;
    let compressed: u64 = sizes.iter().sum();
    if compressed > blob.len().saturating_sub(pos) as u64 {
        return Err(VolumeError::Truncated {
            path: path.to_owned(),
            expected: compressed,
            found: blob.len().saturating_sub(pos) as u64,
        });
    }
    if total > compressed.saturating_mul(1032) + 1024 {
        return Err(VolumeError::ImplausibleSize {
            path: path.to_owned(),
            claimed: total,
            limit: compressed.saturating_mul(1032),
        });
    }
    let mut out = Vec::with_capacity(total as usize);
    for (i, &size) in sizes.iter().enumerate() {
        let want = if i as u64 + 1 == blocks && last_size != 0 {
            last_size
        } else {
            block_size
        };
        let block = &blob[pos..pos + size as usize];
        let before = out.len();
        flate2::read::ZlibDecoder::new(block)
            .take(want)
            .read_to_end(&mut out)
            .map_err(|e| VolumeError::io(path, e))?;
        if (out.len() - before) as u64 != want {
            return Err(bad("a zlib block inflates short"));
        }
        pos += size as usize;
    }
    Ok(out)
}

fn base64_decode(path: &Path, text: &[u8]) -> Result<Vec<u8>, VolumeError> {
    let clean: Vec<u8> = text
        .iter()
        .copied()
        .filter(|b| !b.is_ascii_whitespace())
        .collect();
    base64::engine::general_purpose::STANDARD
        .decode(&clean)
        .map_err(|e| VolumeError::header(path, format!("base64: {e}")))
}

/// Inline compressed base64 encodes the header and the blocks separately.
fn inline_binary(
    path: &Path,
    doc: &Document,
    text: &[u8],
    expected: u64,
) -> Result<Vec<u8>, VolumeError> {
    let clean: Vec<u8> = text
        .iter()
        .copied()
        .filter(|b| !b.is_ascii_whitespace())
        .collect();
    if !doc.compressed {
        return decode_blob(path, doc, &base64_decode(path, &clean)?, expected);
    }
    let w = if doc.header_u64 { 8 } else { 4 };
    let b64_len = |bytes: usize| bytes.div_ceil(3) * 4;
    let first = base64_decode(
        path,
        clean
            .get(..b64_len(3 * w))
            .ok_or_else(|| VolumeError::header(path, "short base64 header"))?,
    )?;
    let blocks = header_words(&first, 1, doc.header_u64, doc.big_endian)
        .ok_or_else(|| VolumeError::header(path, "short base64 header"))?[0];
    if blocks > clean.len() as u64 {
        return Err(VolumeError::header(path, "more blocks than bytes"));
    }
    let header_len = b64_len((3 + blocks as usize) * w);
    let header = base64_decode(
        path,
        clean
            .get(..header_len)
            .ok_or_else(|| VolumeError::header(path, "short base64 header"))?,
    )?;
    let mut blob = header[..(3 + blocks as usize) * w].to_vec();
    blob.extend(base64_decode(path, &clean[header_len..])?);
    decode_blob(path, doc, &blob, expected)
}

pub fn parse(path: &Path, bytes: &[u8]) -> Result<Volume, VolumeError> {
    let doc = read_document(path, bytes)?;
    let e = doc.extent;
    let dims = [e[1] - e[0] + 1, e[3] - e[2] + 1, e[5] - e[4] + 1];
    if dims.iter().any(|&d| d < 1) {
        return Err(VolumeError::header(
            path,
            format!("WholeExtent {e:?} is empty"),
        ));
    }
    let dims = check_dims(dims.map(|d| d as u64))?;
    if !(1..=4).contains(&doc.array.components) {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!(
                "{}-component array {:?} (1 to 4)",
                doc.array.components, doc.array.name
            ),
        });
    }
    let components = doc.array.components as u8;
    let stored = doc.array.stored.expect("set with the array");
    let count = dims.iter().map(|&d| u64::from(d)).product::<u64>() * u64::from(components);
    let expected = count * stored.bytes() as u64;
    let raw = match doc.array.format.as_str() {
        "ascii" => {
            let text = String::from_utf8_lossy(&doc.array.inline);
            let values: Vec<f64> = text
                .split_whitespace()
                .take(count as usize)
                .map(|t| {
                    t.parse()
                        .map_err(|_| VolumeError::header(path, format!("ascii value {t:?}")))
                })
                .collect::<Result<_, _>>()?;
            if (values.len() as u64) < count {
                return Err(VolumeError::Truncated {
                    path: path.to_owned(),
                    expected: count,
                    found: values.len() as u64,
                });
            }
            let data = stored.decode_values(&values);
            return finish(path, &doc, dims, data);
        }
        "binary" => inline_binary(path, &doc, &doc.array.inline, expected)?,
        "appended" => {
            let (encoding, start) = doc
                .appended
                .as_ref()
                .ok_or_else(|| VolumeError::header(path, "appended array without AppendedData"))?;
            let offset = doc.array.offset.unwrap_or(0) as usize;
            let region = bytes
                .get(start + offset..)
                .ok_or_else(|| VolumeError::header(path, "appended offset past the end"))?;
            match encoding.as_str() {
                "raw" => decode_blob(path, &doc, region, expected)?,
                "base64" => {
                    let end = region
                        .iter()
                        .position(|&b| b == b'<')
                        .unwrap_or(region.len());
                    inline_binary(path, &doc, &region[..end], expected)?
                }
                other => {
                    return Err(VolumeError::Unsupported {
                        path: path.to_owned(),
                        what: format!("AppendedData encoding {other}"),
                    });
                }
            }
        }
        other => {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: format!("DataArray format {other}"),
            });
        }
    };
    finish(path, &doc, dims, stored.decode(&raw, doc.big_endian))
}

fn finish(
    _path: &Path,
    doc: &Document,
    dims: [u32; 3],
    data: crate::VoxelData,
) -> Result<Volume, VolumeError> {
    let e = doc.extent;
    let linear = doc.direction * Mat3::from_diagonal(doc.spacing);
    // Index 0 of the array is extent (x0, y0, z0).
    let first = doc.origin + linear * Vec3::new(e[0] as f32, e[2] as f32, e[4] as f32);
    let m = Mat4::from_cols(
        linear.x_axis.extend(0.0),
        linear.y_axis.extend(0.0),
        linear.z_axis.extend(0.0),
        first.extend(1.0),
    );
    Volume::with_components(dims, doc.array.components as u8, data)?.with_world_from_voxel(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::VoxelData;
    use std::io::Write;

    fn vti(compressor: &str, header_type: &str, array: &str, appended: &[u8]) -> Vec<u8> {
        let mut out = format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"{header_type}\"{compressor}>\n<ImageData WholeExtent=\"0 1 0 1 1 1\" Origin=\"10 20 30\" Spacing=\"0.5 1 2\" Direction=\"1 0 0 0 1 0 0 0 1\">\n<Piece Extent=\"0 1 0 1 1 1\"><PointData Scalars=\"v\">{array}</PointData></Piece></ImageData>\n"
        )
        .into_bytes();
        if !appended.is_empty() {
            out.extend_from_slice(b"<AppendedData encoding=\"raw\">\n_");
            out.extend_from_slice(appended);
            out.extend_from_slice(b"\n</AppendedData>\n");
        }
        out.extend_from_slice(b"</VTKFile>\n");
        out
    }

    const VALUES: [i16; 4] = [-5, 0, 7, 1200];

    fn le_bytes() -> Vec<u8> {
        VALUES.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    fn check(v: &Volume) {
        assert_eq!(v.dims(), [2, 2, 1]);
        assert_eq!(v.data(), &VoxelData::I16(VALUES.to_vec()));
        // Extent starts at z = 1: the first voxel sits one z-spacing above the origin.
        assert_eq!(v.origin(), Vec3::new(10.0, 20.0, 32.0));
        assert_eq!(v.spacing(), Vec3::new(0.5, 1.0, 2.0));
    }

    #[test]
    fn ascii_binary_and_appended_arrays() {
        check(
            &parse(
                Path::new("a.vti"),
                &vti(
                    "",
                    "UInt32",
                    "<DataArray type=\"Int16\" Name=\"v\" format=\"ascii\">-5 0 7 1200</DataArray>",
                    &[],
                ),
            )
            .unwrap(),
        );
        let mut blob = 8u32.to_le_bytes().to_vec();
        blob.extend(le_bytes());
        let b64 = base64::engine::general_purpose::STANDARD.encode(&blob);
        check(
            &parse(
                Path::new("b.vti"),
                &vti(
                    "",
                    "UInt32",
                    &format!(
                        "<DataArray type=\"Int16\" Name=\"v\" format=\"binary\">{b64}</DataArray>"
                    ),
                    &[],
                ),
            )
            .unwrap(),
        );
        let mut blob64 = 8u64.to_le_bytes().to_vec();
        blob64.extend(le_bytes());
        check(
            &parse(
                Path::new("c.vti"),
                &vti(
                    "",
                    "UInt64",
                    "<DataArray type=\"Int16\" Name=\"v\" format=\"appended\" offset=\"0\"/>",
                    &blob64,
                ),
            )
            .unwrap(),
        );
    }

    #[test]
    fn zlib_blocks_inline_and_appended() {
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
        z.write_all(&le_bytes()).unwrap();
        let block = z.finish().unwrap();
        let header: Vec<u8> = [1u32, 8, 8, block.len() as u32]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let b64 = format!(
            "{}{}",
            base64::engine::general_purpose::STANDARD.encode(&header),
            base64::engine::general_purpose::STANDARD.encode(&block)
        );
        let zc = " compressor=\"vtkZLibDataCompressor\"";
        check(
            &parse(
                Path::new("z.vti"),
                &vti(
                    zc,
                    "UInt32",
                    &format!(
                        "<DataArray type=\"Int16\" Name=\"v\" format=\"binary\">{b64}</DataArray>"
                    ),
                    &[],
                ),
            )
            .unwrap(),
        );
        let mut raw = header.clone();
        raw.extend(&block);
        check(
            &parse(
                Path::new("za.vti"),
                &vti(
                    zc,
                    "UInt32",
                    "<DataArray type=\"Int16\" Name=\"v\" format=\"appended\" offset=\"0\"/>",
                    &raw,
                ),
            )
            .unwrap(),
        );
        // A header that claims more data than the extent needs is an error.
        let lying: Vec<u8> = [1u32, 800, 800, block.len() as u32]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .chain(block.iter().copied())
            .collect();
        assert!(
            parse(
                Path::new("lie.vti"),
                &vti(
                    zc,
                    "UInt32",
                    "<DataArray type=\"Int16\" Name=\"v\" format=\"appended\" offset=\"0\"/>",
                    &lying
                )
            )
            .is_err()
        );
    }

    #[test]
    fn garbage_is_an_error() {
        for bad in [
            &b"<VTKFile type=\"PolyData\"/>"[..],
            b"not xml at all <<<",
            b"<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 -5 0 0 0 0\"/></VTKFile>",
        ] {
            assert!(parse(Path::new("bad.vti"), bad).is_err());
        }
    }
}
