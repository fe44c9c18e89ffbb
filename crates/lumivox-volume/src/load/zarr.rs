//! Zarr v2/v3 arrays and OME-Zarr multiscale images (feature `zarr`), read with
//! the zarrs crate: one resolution level and, if asked, a sub-region, without
//! reading the rest of the array.
//!
//! - A path whose root is an array is read as it is (spacing 1).
//! - A group with OME-Zarr `multiscales` metadata (v0.4 in the attributes, v0.5
//!   under `ome`) is read at `datasets[level]`, with its `scale` and `translation`
//!   coordinate transformations (dataset and multiscale level) as spacing and origin.
//! - Arrays have 3 to 5 dimensions; the last three are `z, y, x` (x fastest, as
//!   lumivox stores voxels); leading `t`/`c` axes are fixed at `time`/`channel`.
//! - `region` selects `[x0, x1) × [y0, y1) × [z0, z1)` voxels of the chosen level.
//!
//! Zarr carries no anatomical frame: world space is the OME coordinate space.
//! Writing (`lumivox convert IN out.zarr`) creates a Zarr v3 OME-Zarr image with one
//! level, gzip-compressed 64³ chunks.

use std::ops::Range;
use std::path::Path;
use std::sync::Arc;

use glam::{Mat4, Vec3};
use serde_json::{Value, json};
use zarrs::array::{Array, ArrayBuilder, ArraySubset};
use zarrs::filesystem::FilesystemStore;
use zarrs::group::{Group, GroupBuilder};
use zarrs::storage::ReadableStorage;

use crate::volume::check_dims;
use crate::{Volume, VolumeError, VoxelData, VoxelType};

/// Which part of a Zarr image to read.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ZarrOptions {
    /// Resolution level of an OME-Zarr multiscale image (0: full resolution).
    pub level: usize,
    /// Voxel ranges `[x, y, z]` of the chosen level; `None`: all of it.
    pub region: Option<[Range<u64>; 3]>,
    /// Index on a leading time axis.
    pub time: u64,
    /// Index on a leading channel axis.
    pub channel: u64,
}

/// The most voxels one read may return (16 Gi): beyond it, choose a level or region.
const MAX_VOXELS: u64 = 1 << 34;

fn err(path: &Path, reason: impl std::fmt::Display) -> VolumeError {
    VolumeError::header(path, format!("Zarr: {reason}"))
}

/// Whether `path` looks like a Zarr hierarchy (a folder with zarr.json, .zarray or .zgroup).
pub fn is_zarr(path: &Path) -> bool {
    path.is_dir()
        && ["zarr.json", ".zarray", ".zgroup"]
            .iter()
            .any(|f| path.join(f).is_file())
}

struct Level {
    array_path: String,
    scale: [f64; 3],
    translation: [f64; 3],
}

/// `scale`/`translation` of a list of coordinate transformations, for the last three axes.
fn transforms(list: Option<&Value>, scale: &mut [f64; 3], translation: &mut [f64; 3]) {
    for t in list.and_then(Value::as_array).into_iter().flatten() {
        let values: Vec<f64> = t
            .get(t.get("type").and_then(Value::as_str).unwrap_or(""))
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(Value::as_f64).collect())
            .unwrap_or_default();
        if values.len() < 3 {
            continue;
        }
        let last3 = &values[values.len() - 3..];
        match t.get("type").and_then(Value::as_str) {
            // Stored z, y, x; kept x, y, z.
            Some("scale") => (0..3).for_each(|a| scale[a] *= last3[2 - a]),
            Some("translation") => {
                (0..3).for_each(|a| translation[a] = translation[a] * 1.0 + last3[2 - a])
            }
            _ => {}
        }
    }
}

fn find_level(path: &Path, store: &ReadableStorage, level: usize) -> Result<Level, VolumeError> {
    if Array::open(store.clone(), "/").is_ok() {
        if level != 0 {
            return Err(err(
                path,
                format!("level {level} requested of a single array"),
            ));
        }
        return Ok(Level {
            array_path: "/".into(),
            scale: [1.0; 3],
            translation: [0.0; 3],
        });
    }
    let group = Group::open(store.clone(), "/").map_err(|e| err(path, e))?;
    let attrs = group.attributes();
    let multiscales = attrs
        .get("ome")
        .and_then(|o| o.get("multiscales"))
        .or_else(|| attrs.get("multiscales"))
        .and_then(Value::as_array)
        .and_then(|m| m.first())
        .ok_or_else(|| err(path, "the root group has no OME-Zarr multiscales metadata"))?;
    if let Some(axes) = multiscales.get("axes").and_then(Value::as_array) {
        let names: Vec<&str> = axes
            .iter()
            .map(|a| {
                a.get("name")
                    .and_then(Value::as_str)
                    .or_else(|| a.as_str())
                    .unwrap_or("")
            })
            .collect();
        if names.len() < 3 || names[names.len() - 3..] != ["z", "y", "x"] {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: format!("OME-Zarr axes {names:?} (the last three must be z, y, x)"),
            });
        }
    }
    let datasets = multiscales
        .get("datasets")
        .and_then(Value::as_array)
        .ok_or_else(|| err(path, "multiscales without datasets"))?;
    let dataset = datasets.get(level).ok_or_else(|| {
        err(
            path,
            format!(
                "level {level} requested, the image has {} (0..{})",
                datasets.len(),
                datasets.len().saturating_sub(1)
            ),
        )
    })?;
    let sub = dataset
        .get("path")
        .and_then(Value::as_str)
        .ok_or_else(|| err(path, "dataset without a path"))?;
    let (mut scale, mut translation) = ([1.0; 3], [0.0; 3]);
    transforms(
        dataset.get("coordinateTransformations"),
        &mut scale,
        &mut translation,
    );
    let (mut global_scale, mut global_translation) = ([1.0; 3], [0.0; 3]);
    transforms(
        multiscales.get("coordinateTransformations"),
        &mut global_scale,
        &mut global_translation,
    );
    for a in 0..3 {
        translation[a] = translation[a] * global_scale[a] + global_translation[a];
        scale[a] *= global_scale[a];
    }
    Ok(Level {
        array_path: format!("/{}", sub.trim_start_matches('/')),
        scale,
        translation,
    })
}

/// Reads a Zarr hierarchy from a local folder.
pub fn load(path: &Path, options: &ZarrOptions) -> Result<Volume, VolumeError> {
    let store: ReadableStorage = Arc::new(FilesystemStore::new(path).map_err(|e| err(path, e))?);
    load_from_store(path, store, options)
}

/// The voxels per axis (x, y, z) of the level `options.level` of a local Zarr
/// hierarchy, from its metadata alone: what `region`s of [`load`] may cover, so
/// that an array larger than memory is read a slab at a time.
pub fn dims(path: &Path, options: &ZarrOptions) -> Result<[u32; 3], VolumeError> {
    let store: ReadableStorage = Arc::new(FilesystemStore::new(path).map_err(|e| err(path, e))?);
    let level = find_level(path, &store, options.level)?;
    let array = Array::open(store, &level.array_path).map_err(|e| err(path, e))?;
    let shape = array.shape();
    if !(3..=5).contains(&shape.len()) {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!("{}-dimensional Zarr array (3 to 5)", shape.len()),
        });
    }
    let lead = shape.len() - 3;
    check_dims([shape[lead + 2], shape[lead + 1], shape[lead]])
}

/// Reads a Zarr hierarchy rooted at `store`; `path` names it in errors.
pub(crate) fn load_from_store(
    path: &Path,
    store: ReadableStorage,
    options: &ZarrOptions,
) -> Result<Volume, VolumeError> {
    let level = find_level(path, &store, options.level)?;
    let array = Array::open(store, &level.array_path).map_err(|e| err(path, e))?;
    let shape = array.shape().to_vec();
    if !(3..=5).contains(&shape.len()) {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!("{}-dimensional Zarr array (3 to 5)", shape.len()),
        });
    }
    let lead = shape.len() - 3;
    let full = [shape[lead + 2], shape[lead + 1], shape[lead]];
    let region = options
        .region
        .clone()
        .unwrap_or([0..full[0], 0..full[1], 0..full[2]]);
    for a in 0..3 {
        if region[a].start >= region[a].end || region[a].end > full[a] {
            return Err(err(
                path,
                format!(
                    "region {:?} on axis {} lies outside 0..{}",
                    region[a],
                    ["x", "y", "z"][a],
                    full[a]
                ),
            ));
        }
    }
    let dims = check_dims(std::array::from_fn(|a| region[a].end - region[a].start))?;
    let count: u64 = dims.iter().map(|&d| u64::from(d)).product();
    if count > MAX_VOXELS {
        return Err(VolumeError::ImplausibleSize {
            path: path.to_owned(),
            claimed: count,
            limit: MAX_VOXELS,
        });
    }
    // Leading axes: t then c for 5D, the one given for 4D.
    let mut ranges: Vec<Range<u64>> = Vec::new();
    let fixed = match lead {
        0 => vec![],
        1 => vec![options.channel.max(options.time)],
        _ => vec![options.time, options.channel],
    };
    for (i, &v) in fixed.iter().enumerate() {
        if v >= shape[i] {
            return Err(err(
                path,
                format!("index {v} on leading axis {i} of size {}", shape[i]),
            ));
        }
        ranges.push(v..v + 1);
    }
    ranges.push(region[2].clone());
    ranges.push(region[1].clone());
    ranges.push(region[0].clone());
    let subset = ArraySubset::new_with_ranges(&ranges);
    let type_name = array.data_type().to_string();
    let type_name = type_name.split(" / ").next().unwrap_or("").to_owned();
    let read_err = |e: zarrs::array::ArrayError| err(path, e);
    let data = match type_name.as_str() {
        "uint8" => VoxelData::U8(
            array
                .retrieve_array_subset::<Vec<u8>>(&subset)
                .map_err(read_err)?,
        ),
        "uint16" => VoxelData::U16(
            array
                .retrieve_array_subset::<Vec<u16>>(&subset)
                .map_err(read_err)?,
        ),
        "int16" => VoxelData::I16(
            array
                .retrieve_array_subset::<Vec<i16>>(&subset)
                .map_err(read_err)?,
        ),
        "float32" => VoxelData::F32(
            array
                .retrieve_array_subset::<Vec<f32>>(&subset)
                .map_err(read_err)?,
        ),
        "int8" => VoxelData::I16(
            array
                .retrieve_array_subset::<Vec<i8>>(&subset)
                .map_err(read_err)?
                .into_iter()
                .map(i16::from)
                .collect(),
        ),
        "int32" => VoxelData::F32(
            array
                .retrieve_array_subset::<Vec<i32>>(&subset)
                .map_err(read_err)?
                .into_iter()
                .map(|v| v as f32)
                .collect(),
        ),
        "uint32" => VoxelData::F32(
            array
                .retrieve_array_subset::<Vec<u32>>(&subset)
                .map_err(read_err)?
                .into_iter()
                .map(|v| v as f32)
                .collect(),
        ),
        "float64" => VoxelData::F32(
            array
                .retrieve_array_subset::<Vec<f64>>(&subset)
                .map_err(read_err)?
                .into_iter()
                .map(|v| v as f32)
                .collect(),
        ),
        other => {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: format!("Zarr data type {other}"),
            });
        }
    };
    let spacing = Vec3::new(
        level.scale[0] as f32,
        level.scale[1] as f32,
        level.scale[2] as f32,
    );
    let origin = Vec3::new(
        (level.translation[0] + level.scale[0] * region[0].start as f64) as f32,
        (level.translation[1] + level.scale[1] * region[1].start as f64) as f32,
        (level.translation[2] + level.scale[2] * region[2].start as f64) as f32,
    );
    let m = Mat4::from_translation(origin) * Mat4::from_scale(spacing);
    Volume::new(dims, data)?.with_world_from_voxel(m)
}

/// Writes an OME-Zarr (Zarr v3) image with one level, `0`, in gzip-compressed
/// 64³ chunks. Oblique or rotated volumes are refused: OME-Zarr 0.5 has only
/// scale and translation.
pub fn save(volume: &Volume, path: &Path) -> Result<(), VolumeError> {
    if volume.components() > 1 {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: "writing multi-component volumes to OME-Zarr".into(),
        });
    }
    let m = volume.world_from_voxel();
    let s = volume.spacing();
    if (m.x_axis.truncate() - Vec3::X * s.x).length() > 1e-4
        || (m.y_axis.truncate() - Vec3::Y * s.y).length() > 1e-4
        || (m.z_axis.truncate() - Vec3::Z * s.z).length() > 1e-4
    {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: "writing a rotated or flipped volume to OME-Zarr (scale and translation only)"
                .into(),
        });
    }
    let o = volume.origin();
    std::fs::create_dir_all(path).map_err(|e| VolumeError::io(path, e))?;
    let store = Arc::new(FilesystemStore::new(path).map_err(|e| err(path, e))?);
    let attrs = json!({ "ome": { "version": "0.5", "multiscales": [{
        "name": "lumivox",
        "axes": [{"name": "z", "type": "space"}, {"name": "y", "type": "space"}, {"name": "x", "type": "space"}],
        "datasets": [{ "path": "0", "coordinateTransformations": [
            {"type": "scale", "scale": [s.z, s.y, s.x]},
            {"type": "translation", "translation": [o.z, o.y, o.x]}
        ]}]
    }]}});
    let Value::Object(attrs) = attrs else {
        unreachable!("a JSON object")
    };
    GroupBuilder::new()
        .attributes(attrs)
        .build(store.clone(), "/")
        .map_err(|e| err(path, e))?
        .store_metadata()
        .map_err(|e| err(path, e))?;
    let [nx, ny, nz] = volume.dims().map(u64::from);
    let type_name = match volume.voxel_type() {
        VoxelType::U8 => "uint8",
        VoxelType::U16 => "uint16",
        VoxelType::I16 => "int16",
        VoxelType::F32 => "float32",
    };
    // 0 is a valid fill value for every type written.
    let fill: zarrs::metadata::FillValueMetadata =
        serde_json::from_value(json!(0)).map_err(|e| err(path, e))?;
    let chunk = [nz.min(64), ny.min(64), nx.min(64)];
    let gzip = zarrs::array::codec::GzipCodec::new(5).map_err(|e| err(path, e))?;
    let array = ArrayBuilder::new(vec![nz, ny, nx], chunk, type_name, fill)
        .bytes_to_bytes_codecs(vec![Arc::new(gzip)])
        .build(store, "/0")
        .map_err(|e| err(path, e))?;
    array.store_metadata().map_err(|e| err(path, e))?;
    let all = ArraySubset::new_with_ranges(&[0..nz, 0..ny, 0..nx]);
    let write_err = |e: zarrs::array::ArrayError| err(path, e);
    match volume.data() {
        VoxelData::U8(v) => array
            .store_array_subset(&all, v.as_slice())
            .map_err(write_err)?,
        VoxelData::U16(v) => array
            .store_array_subset(&all, v.as_slice())
            .map_err(write_err)?,
        VoxelData::I16(v) => array
            .store_array_subset(&all, v.as_slice())
            .map_err(write_err)?,
        VoxelData::F32(v) => array
            .store_array_subset(&all, v.as_slice())
            .map_err(write_err)?,
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Volume {
        Volume::new(
            [5, 4, 3],
            VoxelData::U16((0..60).map(|i| i * 100).collect()),
        )
        .unwrap()
        .with_geometry(
            Vec3::new(0.5, 0.25, 2.0),
            Vec3::new(10.0, 20.0, -30.0),
            glam::Mat3::IDENTITY,
        )
        .unwrap()
    }

    #[test]
    fn plain_zarr_v2_array() {
        let dir = std::env::temp_dir().join(format!("lumivox-zarr2-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        std::fs::create_dir_all(&dir).unwrap();
        let zarray = r#"{"zarr_format":2,"shape":[2,3,4],"chunks":[2,3,4],"dtype":"<u2","compressor":null,"fill_value":0,"order":"C","filters":null}"#;
        std::fs::write(dir.join(".zarray"), zarray).unwrap();
        let values: Vec<u8> = (0..24u16).flat_map(|v| (v * 7).to_le_bytes()).collect();
        std::fs::write(dir.join("0.0.0"), values).unwrap();
        let v = load(&dir, &ZarrOptions::default()).unwrap();
        // Shape (z, y, x) = (2, 3, 4): x fastest, as stored.
        assert_eq!(v.dims(), [4, 3, 2]);
        assert_eq!(v.get(1, 0, 0), 7.0);
        assert_eq!(v.get(0, 1, 0), 28.0);
        assert_eq!(v.get(0, 0, 1), 84.0);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn ome_zarr_round_trip_and_sub_region() {
        let dir = std::env::temp_dir().join(format!("lumivox-zarr-{}.zarr", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        let v = sample();
        save(&v, &dir).unwrap();
        assert!(is_zarr(&dir));
        let back = load(&dir, &ZarrOptions::default()).unwrap();
        assert_eq!(back.data(), v.data());
        assert!(
            back.world_from_voxel()
                .abs_diff_eq(v.world_from_voxel(), 1e-5)
        );
        // x 1..3, y 2..4, z 1..2: 2 x 2 x 1 voxels, the origin moved accordingly.
        let part = load(
            &dir,
            &ZarrOptions {
                region: Some([1..3, 2..4, 1..2]),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(part.dims(), [2, 2, 1]);
        assert_eq!(part.get(0, 0, 0), v.get(1, 2, 1));
        assert_eq!(part.get(1, 1, 0), v.get(2, 3, 1));
        assert_eq!(part.origin(), Vec3::new(10.5, 20.5, -28.0));
        assert!(
            load(
                &dir,
                &ZarrOptions {
                    level: 1,
                    ..Default::default()
                }
            )
            .is_err()
        );
        assert!(
            load(
                &dir,
                &ZarrOptions {
                    region: Some([0..9, 0..1, 0..1]),
                    ..Default::default()
                }
            )
            .is_err()
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
