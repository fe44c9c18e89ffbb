//! DICOM: a series of single-slice files in a folder, or one (enhanced)
//! multi-frame file, read with dicom-rs. Uncompressed transfer syntaxes only.
//!
//! - Slices are ordered by `ImagePositionPatient` projected on the slice normal
//!   `n = row × column` (from `ImageOrientationPatient`), never by file name.
//! - The gaps between consecutive slices must agree to 1% (or 0.01 mm); otherwise
//!   loading fails with [`VolumeError::NonUniformSpacing`], naming the smallest and
//!   largest gap, rather than silently stretching anatomy. Duplicate positions fail too.
//! - The slice axis of `world_from_voxel` is the mean step between slice positions,
//!   `(p_last − p_first) / (N − 1)`: with gantry tilt it is not parallel to `n`, and
//!   the matrix carries that shear.
//! - `RescaleSlope`/`RescaleIntercept` are applied, so CT comes out in HU (i16 when
//!   the result is integral and fits, else f32).
//! - A folder with several series needs a choice ([`DicomOptions::series`]): a
//!   `SeriesInstanceUID`, a 1-based index like `#2`, or a description substring.
//! - Enhanced multi-frame files take each frame's position from the
//!   Per-frame Functional Groups, and orientation, pixel spacing and rescale from the
//!   Shared (or per-frame) groups.
//!
//! DICOM's patient space is LPS; lumivox's world is RAS, so x and y are negated.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use dicom_dictionary_std::tags;
use dicom_object::mem::InMemDicomObject;
use glam::{DVec3, Mat4, Vec4};

use crate::volume::check_dims;
use crate::{Volume, VolumeError, VoxelData};

#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DicomOptions {
    /// Which series of a folder: UID, `#N` (1-based) or a description substring.
    pub series: Option<String>,
}

const UNCOMPRESSED: [&str; 2] = ["1.2.840.10008.1.2", "1.2.840.10008.1.2.1"];

/// One image plane: where it is, how it is sampled, and its pixels.
#[derive(Debug, Clone)]
struct Plane {
    position: DVec3,
    row_dir: DVec3,
    col_dir: DVec3,
    /// (between rows, between columns) in mm: `PixelSpacing`.
    spacing: [f64; 2],
    rows: u32,
    cols: u32,
    rescale: (f64, f64),
    signed: bool,
    bits: u16,
    pixels: Vec<u8>,
}

fn dicom_err(path: &Path, reason: impl std::fmt::Display) -> VolumeError {
    VolumeError::header(path, format!("DICOM: {reason}"))
}

fn floats(
    path: &Path,
    obj: &InMemDicomObject,
    tag: dicom_core::Tag,
    name: &str,
) -> Result<Vec<f64>, VolumeError> {
    obj.element(tag)
        .map_err(|_| dicom_err(path, format!("missing {name}")))?
        .to_multi_float64()
        .map_err(|e| dicom_err(path, format!("{name}: {e}")))
}

fn optional_float(obj: &InMemDicomObject, tag: dicom_core::Tag) -> Option<f64> {
    obj.element_opt(tag)
        .ok()
        .flatten()
        .and_then(|e| e.to_float64().ok())
}

fn int(
    path: &Path,
    obj: &InMemDicomObject,
    tag: dicom_core::Tag,
    name: &str,
) -> Result<i64, VolumeError> {
    obj.element(tag)
        .map_err(|_| dicom_err(path, format!("missing {name}")))?
        .to_int::<i64>()
        .map_err(|e| dicom_err(path, format!("{name}: {e}")))
}

fn text(obj: &InMemDicomObject, tag: dicom_core::Tag) -> String {
    obj.element_opt(tag)
        .ok()
        .flatten()
        .and_then(|e| e.to_str().ok().map(|s| s.trim().to_owned()))
        .unwrap_or_default()
}

/// The first item of a sequence, if present.
fn first_item(obj: &InMemDicomObject, tag: dicom_core::Tag) -> Option<&InMemDicomObject> {
    obj.element_opt(tag).ok().flatten()?.items()?.first()
}

fn vec3(path: &Path, v: &[f64], name: &str, at: usize) -> Result<DVec3, VolumeError> {
    v.get(at..at + 3)
        .map(DVec3::from_slice)
        .ok_or_else(|| dicom_err(path, format!("{name} has {} values", v.len())))
}

/// Pixel format and data of an image object, checked against its size.
struct PixelBlock {
    rows: u32,
    cols: u32,
    bits: u16,
    signed: bool,
    frames: u32,
    data: Vec<u8>,
}

fn pixel_block(
    path: &Path,
    file: &dicom_object::DefaultDicomObject,
) -> Result<PixelBlock, VolumeError> {
    let ts = file.meta().transfer_syntax().trim_end_matches('\0');
    if !UNCOMPRESSED.contains(&ts) {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!("DICOM transfer syntax {ts} (uncompressed little-endian only)"),
        });
    }
    let obj: &InMemDicomObject = file;
    let samples = optional_float(obj, tags::SAMPLES_PER_PIXEL).unwrap_or(1.0);
    if samples != 1.0 {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: "colour DICOM images".into(),
        });
    }
    let rows = int(path, obj, tags::ROWS, "Rows")?;
    let cols = int(path, obj, tags::COLUMNS, "Columns")?;
    let bits = int(path, obj, tags::BITS_ALLOCATED, "BitsAllocated")?;
    if !(1..=65535).contains(&rows) || !(1..=65535).contains(&cols) {
        return Err(dicom_err(path, format!("image size {cols}x{rows}")));
    }
    if bits != 8 && bits != 16 {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!("DICOM BitsAllocated {bits}"),
        });
    }
    let signed = optional_float(obj, tags::PIXEL_REPRESENTATION).unwrap_or(0.0) == 1.0;
    let frames = optional_float(obj, tags::NUMBER_OF_FRAMES)
        .unwrap_or(1.0)
        .max(1.0) as u64;
    let need = (rows as u64) * (cols as u64) * (bits as u64 / 8) * frames;
    let data = obj
        .element(tags::PIXEL_DATA)
        .map_err(|_| dicom_err(path, "no PixelData"))?
        .to_bytes()
        .map_err(|e| dicom_err(path, format!("PixelData: {e}")))?;
    if (data.len() as u64) < need {
        return Err(VolumeError::Truncated {
            path: path.to_owned(),
            expected: need,
            found: data.len() as u64,
        });
    }
    Ok(PixelBlock {
        rows: rows as u32,
        cols: cols as u32,
        bits: bits as u16,
        signed,
        frames: frames as u32,
        data: data[..need as usize].to_vec(),
    })
}

fn rescale_of(obj: &InMemDicomObject) -> Option<(f64, f64)> {
    let slope = optional_float(obj, tags::RESCALE_SLOPE)?;
    Some((
        slope,
        optional_float(obj, tags::RESCALE_INTERCEPT).unwrap_or(0.0),
    ))
}

fn orientation(path: &Path, obj: &InMemDicomObject) -> Result<(DVec3, DVec3), VolumeError> {
    let iop = floats(
        path,
        obj,
        tags::IMAGE_ORIENTATION_PATIENT,
        "ImageOrientationPatient",
    )?;
    Ok((
        vec3(path, &iop, "ImageOrientationPatient", 0)?,
        vec3(path, &iop, "ImageOrientationPatient", 3)?,
    ))
}

fn pixel_spacing(path: &Path, obj: &InMemDicomObject) -> Result<[f64; 2], VolumeError> {
    let s = floats(path, obj, tags::PIXEL_SPACING, "PixelSpacing")?;
    match s.as_slice() {
        [r, c, ..] if *r > 0.0 && *c > 0.0 => Ok([*r, *c]),
        _ => Err(dicom_err(path, format!("PixelSpacing {s:?}"))),
    }
}

/// The planes of one file: one for a classic image, one per frame for multi-frame.
fn planes_of_file(path: &Path) -> Result<(Vec<Plane>, String, String), VolumeError> {
    let bytes = std::fs::read(path).map_err(|e| VolumeError::io(path, e))?;
    planes_of_bytes(path, &bytes)
}

/// Parses one DICOM Part 10 file held in memory (preamble and `DICM` included).
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Volume, VolumeError> {
    let (planes, _, _) = planes_of_bytes(path, bytes)?;
    assemble(path, planes)
}

/// Every element length is checked against the bytes present
/// ([`super::dicom_lengths`]) before dicom-rs, which trusts them, reads the file.
fn planes_of_bytes(path: &Path, bytes: &[u8]) -> Result<(Vec<Plane>, String, String), VolumeError> {
    super::dicom_lengths::check(path, bytes)?;
    let file = dicom_object::from_reader(&bytes[128..]).map_err(|e| dicom_err(path, e))?;
    planes_of_object(path, &file)
}

fn planes_of_object(
    path: &Path,
    file: &dicom_object::DefaultDicomObject,
) -> Result<(Vec<Plane>, String, String), VolumeError> {
    let obj: &InMemDicomObject = file;
    let block = pixel_block(path, file)?;
    let series_uid = text(obj, tags::SERIES_INSTANCE_UID);
    let description = text(obj, tags::SERIES_DESCRIPTION);
    let frame_bytes = block.rows as usize * block.cols as usize * (block.bits as usize / 8);
    let make = |position, (row_dir, col_dir), spacing, rescale, frame: usize| Plane {
        position,
        row_dir,
        col_dir,
        spacing,
        rows: block.rows,
        cols: block.cols,
        rescale,
        signed: block.signed,
        bits: block.bits,
        pixels: block.data[frame * frame_bytes..(frame + 1) * frame_bytes].to_vec(),
    };
    let per_frame = obj
        .element_opt(tags::PER_FRAME_FUNCTIONAL_GROUPS_SEQUENCE)
        .ok()
        .flatten()
        .and_then(|e| e.items());
    let planes = match per_frame {
        Some(items) if block.frames > 1 || !items.is_empty() => {
            if items.len() < block.frames as usize {
                return Err(dicom_err(
                    path,
                    format!(
                        "{} frames but {} per-frame groups",
                        block.frames,
                        items.len()
                    ),
                ));
            }
            let shared = first_item(obj, tags::SHARED_FUNCTIONAL_GROUPS_SEQUENCE);
            let group = |frame, tag| functional_group(frame, shared, tag);
            let mut out = Vec::new();
            for (f, frame) in items.iter().take(block.frames as usize).enumerate() {
                let pos_item = group(frame, tags::PLANE_POSITION_SEQUENCE).ok_or_else(|| {
                    dicom_err(path, format!("frame {f} has no PlanePositionSequence"))
                })?;
                let ipp = floats(
                    path,
                    pos_item,
                    tags::IMAGE_POSITION_PATIENT,
                    "ImagePositionPatient",
                )?;
                let orient = group(frame, tags::PLANE_ORIENTATION_SEQUENCE)
                    .ok_or_else(|| dicom_err(path, "no PlaneOrientationSequence"))?;
                let measures = group(frame, tags::PIXEL_MEASURES_SEQUENCE)
                    .ok_or_else(|| dicom_err(path, "no PixelMeasuresSequence"))?;
                let rescale = group(frame, tags::PIXEL_VALUE_TRANSFORMATION_SEQUENCE)
                    .and_then(rescale_of)
                    .or_else(|| rescale_of(obj))
                    .unwrap_or((1.0, 0.0));
                out.push(make(
                    vec3(path, &ipp, "ImagePositionPatient", 0)?,
                    orientation(path, orient)?,
                    pixel_spacing(path, measures)?,
                    rescale,
                    f,
                ));
            }
            out
        }
        _ => {
            let ipp = floats(
                path,
                obj,
                tags::IMAGE_POSITION_PATIENT,
                "ImagePositionPatient",
            )?;
            vec![make(
                vec3(path, &ipp, "ImagePositionPatient", 0)?,
                orientation(path, obj)?,
                pixel_spacing(path, obj)?,
                rescale_of(obj).unwrap_or((1.0, 0.0)),
                0,
            )]
        }
    };
    Ok((planes, series_uid, description))
}

/// A functional group from a frame's own groups, else from the shared ones.
fn functional_group<'a>(
    frame: &'a InMemDicomObject,
    shared: Option<&'a InMemDicomObject>,
    tag: dicom_core::Tag,
) -> Option<&'a InMemDicomObject> {
    first_item(frame, tag).or_else(|| shared.and_then(|s| first_item(s, tag)))
}

/// Whether a file starts like DICOM Part 10 (`DICM` after the 128-byte preamble).
pub fn is_dicom_file(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 132];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && &head[128..132] == b"DICM"
}

/// Loads one DICOM file (a single slice, or every frame of a multi-frame image).
pub fn load_file(path: &Path) -> Result<Volume, VolumeError> {
    let (planes, _, _) = planes_of_file(path)?;
    assemble(path, planes)
}

/// Loads a series from a folder of DICOM files.
pub fn load_dir(dir: &Path, options: &DicomOptions) -> Result<Volume, VolumeError> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| VolumeError::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && is_dicom_file(p))
        .collect();
    entries.sort();
    if entries.is_empty() {
        return Err(dicom_err(
            dir,
            "no DICOM files (with the DICM marker) in this folder",
        ));
    }
    // Series UID → (description, planes, files).
    let mut series: BTreeMap<String, (String, Vec<Plane>, usize)> = BTreeMap::new();
    for path in &entries {
        let (planes, uid, description) = planes_of_file(path)?;
        let entry = series
            .entry(uid)
            .or_insert_with(|| (description, Vec::new(), 0));
        entry.1.extend(planes);
        entry.2 += 1;
    }
    let chosen = choose_series(dir, &series, options.series.as_deref())?;
    let (_, planes, _) = series.remove(&chosen).expect("chosen from the map");
    assemble(dir, planes)
}

/// Picks a series by UID, `#N` or description substring; with no choice, the only one.
fn choose_series(
    dir: &Path,
    series: &BTreeMap<String, (String, Vec<Plane>, usize)>,
    want: Option<&str>,
) -> Result<String, VolumeError> {
    let listing = || {
        series
            .iter()
            .enumerate()
            .map(|(i, (uid, (d, _, n)))| format!("#{} {uid} \"{d}\" ({n} files)", i + 1))
            .collect::<Vec<_>>()
            .join("; ")
    };
    match (want, series.len()) {
        (None, 1) => Ok(series.keys().next().cloned().expect("one series")),
        (None, _) => Err(VolumeError::AmbiguousSeries {
            path: dir.to_owned(),
            series: listing(),
        }),
        (Some(want), _) => {
            let by_index = want
                .strip_prefix('#')
                .and_then(|n| n.parse::<usize>().ok())
                .and_then(|n| series.keys().nth(n.wrapping_sub(1)).cloned());
            by_index
                .or_else(|| series.keys().find(|k| *k == want).cloned())
                .or_else(|| {
                    series
                        .iter()
                        .find(|(_, (d, _, _))| !want.is_empty() && d.contains(want))
                        .map(|(k, _)| k.clone())
                })
                .ok_or_else(|| VolumeError::AmbiguousSeries {
                    path: dir.to_owned(),
                    series: format!("no series matches {want:?}; found {}", listing()),
                })
        }
    }
}

/// Orders planes along the slice normal, checks them, and builds the volume.
fn assemble(path: &Path, mut planes: Vec<Plane>) -> Result<Volume, VolumeError> {
    let first = planes
        .first()
        .ok_or_else(|| dicom_err(path, "no image planes"))?
        .clone();
    let normal = first.row_dir.cross(first.col_dir);
    if normal.length() < 0.5 {
        return Err(dicom_err(
            path,
            "ImageOrientationPatient rows and columns are not orthogonal unit vectors",
        ));
    }
    for p in &planes {
        if p.rows != first.rows
            || p.cols != first.cols
            || p.bits != first.bits
            || p.signed != first.signed
        {
            return Err(dicom_err(path, "the slices differ in size or pixel format"));
        }
        if (p.row_dir - first.row_dir).length() > 1e-3
            || (p.col_dir - first.col_dir).length() > 1e-3
        {
            return Err(dicom_err(
                path,
                "the slices differ in orientation (a localiser mixed in? choose a series)",
            ));
        }
    }
    planes.sort_by(|a, b| a.position.dot(normal).total_cmp(&b.position.dot(normal)));
    let gaps: Vec<f64> = planes
        .windows(2)
        .map(|w| (w[1].position - w[0].position).dot(normal))
        .collect();
    if let Some(dup) = gaps.iter().position(|g| g.abs() < 1e-4) {
        return Err(dicom_err(
            path,
            format!(
                "two slices share position {:?} (several acquisitions or time points?)",
                planes[dup].position.to_array()
            ),
        ));
    }
    if !gaps.is_empty() {
        let (min, max) = gaps.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &g| {
            (lo.min(g), hi.max(g))
        });
        let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
        if max - min > (0.01 * mean).max(0.01) {
            return Err(VolumeError::NonUniformSpacing {
                path: path.to_owned(),
                min,
                max,
            });
        }
    }
    let n = planes.len();
    let k_step = if n > 1 {
        (planes[n - 1].position - planes[0].position) / (n - 1) as f64
    } else {
        normal * first.spacing[0].min(first.spacing[1])
    };
    let [row_spacing, col_spacing] = first.spacing;
    // LPS → RAS.
    let ras = DVec3::new(-1.0, -1.0, 1.0);
    let col = |v: DVec3| (v * ras).as_vec3().extend(0.0);
    let world_from_voxel = Mat4::from_cols(
        col(first.row_dir * col_spacing),
        col(first.col_dir * row_spacing),
        col(k_step),
        Vec4::from(((planes[0].position * ras).as_vec3(), 1.0)),
    );

    let dims = check_dims([u64::from(first.cols), u64::from(first.rows), n as u64])?;
    let data = decode_planes(&planes);
    Volume::new(dims, data)?.with_world_from_voxel(world_from_voxel)
}

fn decode_planes(planes: &[Plane]) -> VoxelData {
    let raw = |p: &Plane| -> Vec<f64> {
        match (p.bits, p.signed) {
            (8, false) => p.pixels.iter().map(|&b| f64::from(b)).collect(),
            (8, true) => p.pixels.iter().map(|&b| f64::from(b as i8)).collect(),
            (_, false) => p
                .pixels
                .chunks_exact(2)
                .map(|c| f64::from(u16::from_le_bytes([c[0], c[1]])))
                .collect(),
            (_, true) => p
                .pixels
                .chunks_exact(2)
                .map(|c| f64::from(i16::from_le_bytes([c[0], c[1]])))
                .collect(),
        }
    };
    let identity = planes.iter().all(|p| p.rescale == (1.0, 0.0));
    if identity {
        let first = &planes[0];
        let bytes: Vec<u8> = planes
            .iter()
            .flat_map(|p| p.pixels.iter().copied())
            .collect();
        return match (first.bits, first.signed) {
            (8, false) => VoxelData::U8(bytes),
            (8, true) => VoxelData::I16(bytes.iter().map(|&b| i16::from(b as i8)).collect()),
            (_, false) => VoxelData::U16(
                bytes
                    .chunks_exact(2)
                    .map(|c| u16::from_le_bytes([c[0], c[1]]))
                    .collect(),
            ),
            (_, true) => VoxelData::I16(
                bytes
                    .chunks_exact(2)
                    .map(|c| i16::from_le_bytes([c[0], c[1]]))
                    .collect(),
            ),
        };
    }
    let values: Vec<f64> = planes
        .iter()
        .flat_map(|p| {
            raw(p)
                .into_iter()
                .map(move |v| v * p.rescale.0 + p.rescale.1)
        })
        .collect();
    let integral = values
        .iter()
        .all(|v| v.fract() == 0.0 && (-32768.0..=32767.0).contains(v));
    if integral {
        VoxelData::I16(values.iter().map(|&v| v as i16).collect())
    } else {
        VoxelData::F32(values.iter().map(|&v| v as f32).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(z: f64, y_shift: f64, value: i16, rescale: (f64, f64)) -> Plane {
        Plane {
            position: DVec3::new(-10.0, -20.0 + y_shift, z),
            row_dir: DVec3::X,
            col_dir: DVec3::Y,
            spacing: [0.8, 0.6],
            rows: 2,
            cols: 3,
            rescale,
            signed: true,
            bits: 16,
            pixels: (0..6).flat_map(|_| value.to_le_bytes()).collect(),
        }
    }

    #[test]
    fn slices_are_ordered_by_position_not_by_input_order() {
        let planes = vec![
            plane(5.0, 0.0, 2, (1.0, 0.0)),
            plane(2.5, 0.0, 1, (1.0, 0.0)),
            plane(7.5, 0.0, 3, (1.0, 0.0)),
        ];
        let v = assemble(Path::new("s"), planes).unwrap();
        assert_eq!(v.dims(), [3, 2, 3]);
        assert_eq!(
            (v.get(0, 0, 0), v.get(0, 0, 1), v.get(0, 0, 2)),
            (1.0, 2.0, 3.0)
        );
        let m = v.world_from_voxel();
        // LPS → RAS: x, y negated; columns spaced 0.6, rows 0.8, slices 2.5.
        assert!(
            m.x_axis.abs_diff_eq(Vec4::new(-0.6, 0.0, 0.0, 0.0), 1e-6),
            "{m}"
        );
        assert!(
            m.y_axis.abs_diff_eq(Vec4::new(0.0, -0.8, 0.0, 0.0), 1e-6),
            "{m}"
        );
        assert!(
            m.z_axis.abs_diff_eq(Vec4::new(0.0, 0.0, 2.5, 0.0), 1e-6),
            "{m}"
        );
        assert!(
            m.w_axis.abs_diff_eq(Vec4::new(10.0, 20.0, 2.5, 1.0), 1e-6),
            "{m}"
        );
    }

    #[test]
    fn gantry_tilt_shears_the_slice_axis() {
        let planes = (0..4)
            .map(|k| plane(k as f64 * 2.0, k as f64 * 0.5, 0, (1.0, 0.0)))
            .collect();
        let m = assemble(Path::new("tilt"), planes)
            .unwrap()
            .world_from_voxel();
        assert!(
            m.z_axis.abs_diff_eq(Vec4::new(0.0, -0.5, 2.0, 0.0), 1e-6),
            "{m}"
        );
    }

    #[test]
    fn non_uniform_and_duplicate_slices_are_errors() {
        let uneven = vec![
            plane(0.0, 0.0, 0, (1.0, 0.0)),
            plane(1.0, 0.0, 0, (1.0, 0.0)),
            plane(3.0, 0.0, 0, (1.0, 0.0)),
        ];
        assert!(
            matches!(assemble(Path::new("u"), uneven), Err(VolumeError::NonUniformSpacing { min, max, .. }) if min == 1.0 && max == 2.0)
        );
        let dup = vec![
            plane(0.0, 0.0, 0, (1.0, 0.0)),
            plane(0.0, 0.0, 0, (1.0, 0.0)),
        ];
        assert!(assemble(Path::new("d"), dup).is_err());
    }

    #[test]
    fn rescale_gives_hounsfield_units() {
        let hu = assemble(
            Path::new("ct"),
            vec![
                plane(0.0, 0.0, 1000, (1.0, -1024.0)),
                plane(1.0, 0.0, 0, (1.0, -1024.0)),
            ],
        )
        .unwrap();
        assert_eq!(
            hu.data(),
            &VoxelData::I16([vec![-24; 6], vec![-1024; 6]].concat())
        );
        let frac = assemble(
            Path::new("pet"),
            vec![
                plane(0.0, 0.0, 3, (0.5, 0.0)),
                plane(1.0, 0.0, 1, (0.5, 0.0)),
            ],
        )
        .unwrap();
        assert_eq!(frac.voxel_type(), crate::VoxelType::F32);
        assert_eq!(frac.get(0, 0, 0), 1.5);
    }

    #[test]
    fn series_are_chosen_by_uid_index_or_description() {
        let mut series = BTreeMap::new();
        series.insert("1.2.3".to_string(), ("AX T1".to_string(), vec![], 10));
        series.insert("1.2.4".to_string(), ("SAG FLAIR".to_string(), vec![], 20));
        let dir = Path::new("study");
        assert!(matches!(
            choose_series(dir, &series, None),
            Err(VolumeError::AmbiguousSeries { .. })
        ));
        assert_eq!(choose_series(dir, &series, Some("#2")).unwrap(), "1.2.4");
        assert_eq!(choose_series(dir, &series, Some("1.2.3")).unwrap(), "1.2.3");
        assert_eq!(choose_series(dir, &series, Some("FLAIR")).unwrap(), "1.2.4");
        assert!(choose_series(dir, &series, Some("#9")).is_err());
    }
}
