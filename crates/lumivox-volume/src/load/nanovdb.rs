//! NanoVDB files (`.nvdb`) holding one float grid, densified over the bounding
//! box of its active voxels. Codecs: none, or Blosc (LZ4).
//!
//! File: a 16-byte header (`NanoVDB0` magic, version, grid count, codec), then per
//! grid a 176-byte meta record (grid size, file size, name length, …), the name, and
//! for compressed files an i64 compressed size before the (Blosc) grid buffer.
//!
//! Grid buffer: GridData (672 bytes: magic, sizes, the index→world `Map` with f64
//! matrix and translation at bytes 296+88.., grid type at 636), then TreeData with
//! the byte offset and count of the leaf nodes. A float leaf is 2144 bytes: its
//! origin (3 × i32), a 512-bit active mask at 16 and 512 floats at 96; voxel `n` of
//! a leaf is `(x & 7) << 6 | (y & 7) << 3 | (z & 7)`.
//!
//! Only the leaves are read: values of tiles in the upper tree levels and of
//! inactive voxels are the background, 0. NanoVDB has no anatomical frame: world
//! space is taken as given.

use std::path::Path;

use glam::{DMat3, DVec3, Mat4, Vec4};

use crate::volume::check_dims;
use crate::{Volume, VolumeError, VoxelData};

const FILE_HEADER: usize = 16;
const META: usize = 176;
const GRID_DATA: usize = 672;
const LEAF: usize = 2144;
const GRID_TYPE_FLOAT: u32 = 1;

pub fn load(path: &Path) -> Result<Volume, VolumeError> {
    let bytes = crate::progress::read_file(path).map_err(|e| VolumeError::io(path, e))?;
    parse(path, &bytes)
}

fn err(path: &Path, reason: impl Into<String>) -> VolumeError {
    VolumeError::header(path, format!("NanoVDB: {}", reason.into()))
}

fn get<const N: usize>(path: &Path, b: &[u8], at: usize) -> Result<[u8; N], VolumeError> {
    b.get(
        at..at
            .checked_add(N)
            .ok_or_else(|| err(path, "offset overflow"))?,
    )
    .map(|s| s.try_into().expect("N bytes"))
    .ok_or_else(|| err(path, format!("truncated at byte {at}")))
}

fn u32_at(path: &Path, b: &[u8], at: usize) -> Result<u32, VolumeError> {
    Ok(u32::from_le_bytes(get(path, b, at)?))
}

fn u64_at(path: &Path, b: &[u8], at: usize) -> Result<u64, VolumeError> {
    Ok(u64::from_le_bytes(get(path, b, at)?))
}

fn f64_at(path: &Path, b: &[u8], at: usize) -> Result<f64, VolumeError> {
    Ok(f64::from_le_bytes(get(path, b, at)?))
}

pub fn parse(path: &Path, bytes: &[u8]) -> Result<Volume, VolumeError> {
    if !bytes.starts_with(b"NanoVDB0") {
        return Err(err(path, "missing the NanoVDB0 magic"));
    }
    let grid_count = u16::from_le_bytes(get(path, bytes, 12)?);
    let codec = u16::from_le_bytes(get(path, bytes, 14)?);
    if grid_count != 1 {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!("NanoVDB files with {grid_count} grids (one only)"),
        });
    }
    let meta = FILE_HEADER;
    let grid_size = u64_at(path, bytes, meta)?;
    // The name length sits at byte 148 of the 176-byte meta record.
    let name_len = u32_at(path, bytes, meta + 148)? as usize;
    let mut pos = meta + META + name_len;
    let grid: std::borrow::Cow<'_, [u8]> = match codec {
        0 => bytes
            .get(pos..pos.saturating_add(grid_size as usize))
            .map(Into::into)
            .ok_or_else(|| err(path, "grid buffer truncated"))?,
        2 => {
            let csize = u64_at(path, bytes, pos)? as usize;
            pos += 8;
            let frame = bytes
                .get(pos..pos.saturating_add(csize))
                .ok_or_else(|| err(path, "compressed grid truncated"))?;
            let limit = (grid_size as usize).min(frame.len().saturating_mul(256));
            let out = super::blosc::decompress(frame, limit)
                .map_err(|e| err(path, format!("Blosc: {e}")))?;
            if out.len() as u64 != grid_size {
                return Err(err(
                    path,
                    format!(
                        "grid inflates to {} bytes, the header says {grid_size}",
                        out.len()
                    ),
                ));
            }
            out.into()
        }
        other => {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: format!("NanoVDB codec {other} (none and Blosc only)"),
            });
        }
    };
    read_grid(path, &grid)
}

fn read_grid(path: &Path, g: &[u8]) -> Result<Volume, VolumeError> {
    if !g.starts_with(b"NanoVDB0") {
        return Err(err(path, "the grid buffer lacks its magic"));
    }
    let grid_type = u32_at(path, g, 636)?;
    if grid_type != GRID_TYPE_FLOAT {
        return Err(VolumeError::Unsupported {
            path: path.to_owned(),
            what: format!("NanoVDB grid type {grid_type} (float grids only)"),
        });
    }
    // Map: f32 part (88 bytes), then the f64 matrix (row-major) and translation.
    let map = 296 + 88;
    let m: Vec<f64> = (0..9)
        .map(|i| f64_at(path, g, map + 8 * i))
        .collect::<Result<_, _>>()?;
    let t = DVec3::new(
        f64_at(path, g, map + 144)?,
        f64_at(path, g, map + 152)?,
        f64_at(path, g, map + 160)?,
    );
    let world_from_index = DMat3::from_cols_slice(&m).transpose();

    let tree = GRID_DATA;
    let leaf_offset = u64_at(path, g, tree)? as usize;
    let leaf_count = u32_at(path, g, tree + 32)? as usize;
    let first = tree
        .checked_add(leaf_offset)
        .ok_or_else(|| err(path, "leaf offset overflows"))?;
    let end = leaf_count
        .checked_mul(LEAF)
        .and_then(|n| n.checked_add(first))
        .ok_or_else(|| err(path, "leaf table overflows"))?;
    if end > g.len() {
        return Err(err(
            path,
            format!(
                "{leaf_count} leaves at {first} run past the grid's {} bytes",
                g.len()
            ),
        ));
    }
    let leaves = &g[first..end];
    let origin_of = |leaf: &[u8]| -> [i32; 3] {
        std::array::from_fn(|a| i32::from_le_bytes(leaf[4 * a..4 * a + 4].try_into().expect("4")))
    };
    let active = |leaf: &[u8], n: usize| leaf[16 + n / 8] >> (n % 8) & 1 == 1;
    let (mut lo, mut hi) = ([i32::MAX; 3], [i32::MIN; 3]);
    for leaf in leaves.chunks_exact(LEAF) {
        let o = origin_of(leaf);
        for n in (0..512).filter(|&n| active(leaf, n)) {
            let ijk = [
                o[0] + (n >> 6) as i32,
                o[1] + ((n >> 3) & 7) as i32,
                o[2] + (n & 7) as i32,
            ];
            for a in 0..3 {
                lo[a] = lo[a].min(ijk[a]);
                hi[a] = hi[a].max(ijk[a]);
            }
        }
    }
    if lo[0] > hi[0] {
        return Err(err(path, "the grid has no active voxels"));
    }
    // The root's index bounding box is the grid's own extent; use it when it holds
    // every active voxel, so the dense grid matches what NanoVDB tools report.
    let root = tree
        .checked_add(u64_at(path, g, tree + 24)? as usize)
        .ok_or_else(|| err(path, "root offset overflows"))?;
    let bbox: [i32; 6] =
        std::array::from_fn(|i| u32_at(path, g, root + 4 * i).map(|v| v as i32).unwrap_or(0));
    if (0..3).all(|a| bbox[a] <= lo[a] && hi[a] <= bbox[3 + a]) {
        lo = [bbox[0], bbox[1], bbox[2]];
        hi = [bbox[3], bbox[4], bbox[5]];
    }
    let dims = check_dims(std::array::from_fn(|a| {
        (i64::from(hi[a]) - i64::from(lo[a]) + 1) as u64
    }))?;
    let [nx, ny, nz] = dims.map(|d| d as usize);
    let mut data = vec![0f32; nx * ny * nz];
    for leaf in leaves.chunks_exact(LEAF) {
        let o = origin_of(leaf);
        for n in (0..512).filter(|&n| active(leaf, n)) {
            let (x, y, z) = (
                (o[0] + (n >> 6) as i32 - lo[0]) as usize,
                (o[1] + ((n >> 3) & 7) as i32 - lo[1]) as usize,
                (o[2] + (n & 7) as i32 - lo[2]) as usize,
            );
            let value = f32::from_le_bytes(leaf[96 + 4 * n..100 + 4 * n].try_into().expect("4"));
            data[x + nx * (y + ny * z)] = value;
        }
    }
    let origin =
        world_from_index * DVec3::new(f64::from(lo[0]), f64::from(lo[1]), f64::from(lo[2])) + t;
    let c = |v: DVec3| v.as_vec3().extend(0.0);
    let world_from_voxel = Mat4::from_cols(
        c(world_from_index.x_axis),
        c(world_from_index.y_axis),
        c(world_from_index.z_axis),
        Vec4::from((origin.as_vec3(), 1.0)),
    );
    Volume::new(dims, VoxelData::F32(data))?.with_world_from_voxel(world_from_voxel)
}
