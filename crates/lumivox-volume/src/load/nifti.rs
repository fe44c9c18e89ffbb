//! NIfTI-1 single-file images (`.nii`, `.nii.gz`).
//!
//! The 348-byte header is read field by field (offsets from the NIfTI-1 standard,
//! `nifti1.h`). Geometry, in the standard's order of preference:
//! 1. `sform_code > 0`: `world = srow · [i j k 1]`;
//! 2. `qform_code > 0`: `world = R(b,c,d) · [i·dx, j·dy, k·dz·qfac] + qoffset`, with the
//!    rotation from the unit quaternion `(a,b,c,d)`, `a = sqrt(1 − b² − c² − d²)`;
//! 3. otherwise the voxel sizes `pixdim[1..3]` alone.
//!
//! World space is the scanner's RAS+ millimetres. `scl_slope`/`scl_inter` are
//! applied (to f32) unless they are the identity. Of a 4D file, the first frame is read.

use std::path::Path;

use glam::{Mat3, Mat4, Vec3, Vec4};

use super::payload::{Encoding, Payload};
use super::raw::decode_voxels;
use crate::volume::check_dims;
use crate::{Volume, VolumeError, VoxelData, VoxelType};

const HEADER_LEN: usize = 348;

/// Loads a `.nii` or `.nii.gz` file.
pub fn load(path: &Path) -> Result<Volume, VolumeError> {
    read(Payload::open(path)?)
}

/// Parses NIfTI-1 bytes (plain or gzip); `path` only labels errors.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Volume, VolumeError> {
    read(Payload::from_bytes(path, bytes, Encoding::Auto))
}

/// The NIfTI-1 header fields lumivox uses.
#[derive(Debug, Clone)]
struct Header {
    big_endian: bool,
    dim: [i16; 8],
    datatype: i16,
    pixdim: [f32; 8],
    vox_offset: f32,
    scl_slope: f32,
    scl_inter: f32,
    qform_code: i16,
    sform_code: i16,
    quatern: [f32; 3],
    qoffset: [f32; 3],
    srow: [[f32; 4]; 3],
    magic: [u8; 4],
}

struct Fields<'a> {
    bytes: &'a [u8],
    big: bool,
}

impl Fields<'_> {
    fn i16(&self, at: usize) -> i16 {
        let b = [self.bytes[at], self.bytes[at + 1]];
        if self.big {
            i16::from_be_bytes(b)
        } else {
            i16::from_le_bytes(b)
        }
    }
    fn i32(&self, at: usize) -> i32 {
        let b: [u8; 4] = self.bytes[at..at + 4].try_into().expect("4 bytes");
        if self.big {
            i32::from_be_bytes(b)
        } else {
            i32::from_le_bytes(b)
        }
    }
    fn f32(&self, at: usize) -> f32 {
        f32::from_bits(self.i32(at) as u32)
    }
}

impl Header {
    fn parse(path: &Path, bytes: &[u8]) -> Result<Self, VolumeError> {
        if bytes.len() < HEADER_LEN {
            return Err(VolumeError::header(
                path,
                format!("{} bytes, a NIfTI-1 header needs 348", bytes.len()),
            ));
        }
        let big = match (
            i32::from_le_bytes(bytes[0..4].try_into().expect("4")),
            i32::from_be_bytes(bytes[0..4].try_into().expect("4")),
        ) {
            (348, _) => false,
            (_, 348) => true,
            (540, _) | (_, 540) => {
                return Err(VolumeError::Unsupported {
                    path: path.to_owned(),
                    what: "NIfTI-2 header (NIfTI-1 only for now)".into(),
                });
            }
            (n, _) => {
                return Err(VolumeError::header(
                    path,
                    format!("sizeof_hdr is {n}, not 348: not a NIfTI-1 file"),
                ));
            }
        };
        let f = Fields { bytes, big };
        let mut dim = [0i16; 8];
        let mut pixdim = [0f32; 8];
        for i in 0..8 {
            dim[i] = f.i16(40 + 2 * i);
            pixdim[i] = f.f32(76 + 4 * i);
        }
        let mut srow = [[0f32; 4]; 3];
        for (r, row) in srow.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = f.f32(280 + 16 * r + 4 * c);
            }
        }
        Ok(Self {
            big_endian: big,
            dim,
            datatype: f.i16(70),
            pixdim,
            vox_offset: f.f32(108),
            scl_slope: f.f32(112),
            scl_inter: f.f32(116),
            qform_code: f.i16(252),
            sform_code: f.i16(254),
            quatern: [f.f32(256), f.f32(260), f.f32(264)],
            qoffset: [f.f32(268), f.f32(272), f.f32(276)],
            srow,
            magic: bytes[344..348].try_into().expect("4"),
        })
    }

    fn dims(&self, path: &Path) -> Result<[u64; 3], VolumeError> {
        let rank = self.dim[0];
        if !(1..=7).contains(&rank) {
            return Err(VolumeError::header(
                path,
                format!("dim[0] = {rank}, must be 1..7"),
            ));
        }
        let mut dims = [1u64; 3];
        for (axis, d) in dims.iter_mut().enumerate() {
            if axis < rank as usize {
                let n = self.dim[axis + 1];
                if n < 1 {
                    return Err(VolumeError::header(
                        path,
                        format!("dim[{}] = {n}, must be positive", axis + 1),
                    ));
                }
                *d = n as u64;
            }
        }
        Ok(dims)
    }

    /// The stored type, and the type lumivox keeps it as.
    fn voxel_type(&self, path: &Path) -> Result<(Stored, usize), VolumeError> {
        Ok(match self.datatype {
            2 => (Stored::Native(VoxelType::U8), 1),
            4 => (Stored::Native(VoxelType::I16), 2),
            512 => (Stored::Native(VoxelType::U16), 2),
            16 => (Stored::Native(VoxelType::F32), 4),
            256 => (Stored::I8, 1),
            8 => (Stored::I32, 4),
            768 => (Stored::U32, 4),
            64 => (Stored::F64, 8),
            other => {
                return Err(VolumeError::Unsupported {
                    path: path.to_owned(),
                    what: format!("NIfTI datatype {other}"),
                });
            }
        })
    }

    fn world_from_voxel(&self) -> Mat4 {
        if self.sform_code > 0 {
            let [x, y, z] = self.srow;
            return Mat4::from_cols(
                Vec4::new(x[0], y[0], z[0], 0.0),
                Vec4::new(x[1], y[1], z[1], 0.0),
                Vec4::new(x[2], y[2], z[2], 0.0),
                Vec4::new(x[3], y[3], z[3], 1.0),
            );
        }
        let spacing = Vec3::new(self.pixdim[1], self.pixdim[2], self.pixdim[3])
            .abs()
            .map(|s| if s.is_finite() && s > 0.0 { s } else { 1.0 });
        if self.qform_code > 0 {
            let [b, c, d] = self.quatern;
            let a = (1.0 - (b * b + c * c + d * d)).max(0.0).sqrt();
            let rotation = Mat3::from_cols(
                Vec3::new(
                    a * a + b * b - c * c - d * d,
                    2.0 * (b * c + a * d),
                    2.0 * (b * d - a * c),
                ),
                Vec3::new(
                    2.0 * (b * c - a * d),
                    a * a + c * c - b * b - d * d,
                    2.0 * (c * d + a * b),
                ),
                Vec3::new(
                    2.0 * (b * d + a * c),
                    2.0 * (c * d - a * b),
                    a * a + d * d - c * c - b * b,
                ),
            );
            let qfac = if self.pixdim[0] < 0.0 { -1.0 } else { 1.0 };
            let linear = rotation * Mat3::from_diagonal(spacing * Vec3::new(1.0, 1.0, qfac));
            return Mat4::from_cols(
                linear.x_axis.extend(0.0),
                linear.y_axis.extend(0.0),
                linear.z_axis.extend(0.0),
                Vec3::from(self.qoffset).extend(1.0),
            );
        }
        Mat4::from_scale(spacing)
    }
}

enum Stored {
    Native(VoxelType),
    I8,
    I32,
    U32,
    F64,
}

fn read(mut payload: Payload<'_>) -> Result<Volume, VolumeError> {
    let path = payload.path().to_owned();
    let head = payload.read_vec(HEADER_LEN as u64).map_err(|e| match e {
        VolumeError::Truncated { found, .. } => VolumeError::header(
            &path,
            format!("file is {found} bytes, shorter than a NIfTI-1 header"),
        ),
        other => other,
    })?;
    let header = Header::parse(&path, &head)?;
    if &header.magic != b"n+1\0" {
        return Err(if &header.magic == b"ni1\0" {
            VolumeError::Unsupported {
                path,
                what: "two-file NIfTI (.hdr/.img); use a single .nii".into(),
            }
        } else {
            VolumeError::header(&path, format!("magic {:?} is not \"n+1\"", header.magic))
        });
    }
    let dims = check_dims(header.dims(&path)?)?;
    let (stored, bytes_per_voxel) = header.voxel_type(&path)?;
    let offset = header.vox_offset;
    if !offset.is_finite() || offset < HEADER_LEN as f32 || offset > 1e12 {
        return Err(VolumeError::header(
            &path,
            format!("vox_offset {offset} is invalid"),
        ));
    }
    payload.skip(offset as u64 - HEADER_LEN as u64)?;
    let count = dims.iter().map(|&d| d as u64).product::<u64>();
    let raw = payload.read_vec(count * bytes_per_voxel as u64)?;
    let big = header.big_endian;
    let data = match stored {
        Stored::Native(ty) => decode_voxels(&raw, ty, big),
        Stored::I8 => VoxelData::I16(raw.iter().map(|&b| i16::from(b as i8)).collect()),
        Stored::I32 | Stored::U32 | Stored::F64 => VoxelData::F32(
            raw.chunks_exact(bytes_per_voxel)
                .map(|c| {
                    let mut w = c.to_vec();
                    if big {
                        w.reverse();
                    }
                    match stored {
                        Stored::I32 => i32::from_le_bytes(w[..4].try_into().expect("4")) as f32,
                        Stored::U32 => u32::from_le_bytes(w[..4].try_into().expect("4")) as f32,
                        _ => f64::from_le_bytes(w[..8].try_into().expect("8")) as f32,
                    }
                })
                .collect(),
        ),
    };
    let data = apply_scaling(data, header.scl_slope, header.scl_inter);
    Volume::new(dims, data)?.with_world_from_voxel(header.world_from_voxel())
}

/// `v · slope + inter`, unless the scaling is absent (slope 0 or non-finite) or the identity.
fn apply_scaling(data: VoxelData, slope: f32, inter: f32) -> VoxelData {
    let absent = slope == 0.0 || !slope.is_finite() || !inter.is_finite();
    if absent || (slope == 1.0 && inter == 0.0) {
        return data;
    }
    let n = data.len();
    VoxelData::F32(
        (0..n)
            .map(|i| data.get_f64(i) as f32 * slope + inter)
            .collect(),
    )
}

/// Writes a minimal NIfTI-1 file; used by tests and by `lumivox` tools.
pub fn encode(volume: &Volume) -> Vec<u8> {
    let mut h = vec![0u8; 352];
    let put_i16 =
        |h: &mut Vec<u8>, at: usize, v: i16| h[at..at + 2].copy_from_slice(&v.to_le_bytes());
    let put_f32 =
        |h: &mut Vec<u8>, at: usize, v: f32| h[at..at + 4].copy_from_slice(&v.to_le_bytes());
    h[0..4].copy_from_slice(&348i32.to_le_bytes());
    let [nx, ny, nz] = volume.dims();
    for (i, d) in [3, nx as i16, ny as i16, nz as i16, 1, 1, 1, 1]
        .into_iter()
        .enumerate()
    {
        put_i16(&mut h, 40 + 2 * i, d);
    }
    let (code, bits) = match volume.voxel_type() {
        VoxelType::U8 => (2, 8),
        VoxelType::I16 => (4, 16),
        VoxelType::U16 => (512, 16),
        VoxelType::F32 => (16, 32),
    };
    put_i16(&mut h, 70, code);
    put_i16(&mut h, 72, bits);
    let s = volume.spacing();
    for (i, v) in [1.0, s.x, s.y, s.z].into_iter().enumerate() {
        put_f32(&mut h, 76 + 4 * i, v);
    }
    put_f32(&mut h, 108, 352.0);
    put_f32(&mut h, 112, 1.0);
    put_i16(&mut h, 254, 1);
    let m = volume.world_from_voxel();
    for r in 0..3 {
        for c in 0..4 {
            put_f32(&mut h, 280 + 16 * r + 4 * c, m.col(c)[r]);
        }
    }
    h[344..348].copy_from_slice(b"n+1\0");
    h.extend_from_slice(volume.data().as_bytes());
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Volume {
        let data: Vec<i16> = (0..60).map(|i| i * 7 - 100).collect();
        Volume::new([3, 4, 5], VoxelData::I16(data))
            .unwrap()
            .with_geometry(
                Vec3::new(0.5, 0.75, 2.0),
                Vec3::new(-90.0, 120.0, -60.0),
                Mat3::from_rotation_y(0.2),
            )
            .unwrap()
    }

    #[test]
    fn round_trips_data_and_sform() {
        let v = sample();
        let bytes = encode(&v);
        let back = parse(Path::new("t.nii"), &bytes).unwrap();
        assert_eq!(back.dims(), [3, 4, 5]);
        assert_eq!(back.data(), v.data());
        assert!(
            back.world_from_voxel()
                .abs_diff_eq(v.world_from_voxel(), 1e-5)
        );
    }

    #[test]
    fn qform_is_used_without_sform() {
        let mut bytes = encode(&sample());
        bytes[254..256].copy_from_slice(&0i16.to_le_bytes());
        bytes[252..254].copy_from_slice(&1i16.to_le_bytes());
        // 180° about z: quaternion (0, 0, 0, 1) → b = c = 0, d = 1.
        bytes[264..268].copy_from_slice(&1f32.to_le_bytes());
        bytes[268..272].copy_from_slice(&10f32.to_le_bytes());
        let v = parse(Path::new("q.nii"), &bytes).unwrap();
        let m = v.world_from_voxel();
        assert!(
            m.x_axis.abs_diff_eq(Vec4::new(-0.5, 0.0, 0.0, 0.0), 1e-6),
            "{m}"
        );
        assert!(
            m.y_axis.abs_diff_eq(Vec4::new(0.0, -0.75, 0.0, 0.0), 1e-6),
            "{m}"
        );
        assert!(
            m.z_axis.abs_diff_eq(Vec4::new(0.0, 0.0, 2.0, 0.0), 1e-6),
            "{m}"
        );
        assert_eq!(m.w_axis.x, 10.0);
    }

    #[test]
    fn scaling_converts_to_float() {
        let mut bytes = encode(&sample());
        bytes[112..116].copy_from_slice(&2f32.to_le_bytes());
        bytes[116..120].copy_from_slice(&(-1f32).to_le_bytes());
        let v = parse(Path::new("s.nii"), &bytes).unwrap();
        assert_eq!(v.voxel_type(), VoxelType::F32);
        assert_eq!(v.get(0, 0, 0), -201.0);
    }

    #[test]
    fn garbage_gives_errors_not_panics() {
        let good = encode(&sample());
        for cut in [0, 10, 347, 352, 400] {
            assert!(
                parse(Path::new("cut.nii"), &good[..cut]).is_err(),
                "cut at {cut}"
            );
        }
        let mut huge = good.clone();
        for i in 1..4 {
            huge[40 + 2 * i..42 + 2 * i].copy_from_slice(&32767i16.to_le_bytes());
        }
        assert!(matches!(
            parse(Path::new("huge.nii"), &huge),
            Err(VolumeError::Truncated { .. })
        ));
        let mut bad = good.clone();
        bad[70..72].copy_from_slice(&1536i16.to_le_bytes());
        assert!(matches!(
            parse(Path::new("bad.nii"), &bad),
            Err(VolumeError::Unsupported { .. })
        ));
        let mut neg = good;
        neg[42..44].copy_from_slice(&(-3i16).to_le_bytes());
        assert!(matches!(
            parse(Path::new("neg.nii"), &neg),
            Err(VolumeError::InvalidHeader { .. })
        ));
    }

    proptest::proptest! {
        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..1200), patch in 0usize..348) {
            let mut b = bytes;
            if b.len() >= 348 {
                b[0..4].copy_from_slice(&348i32.to_le_bytes());
                b[344..348].copy_from_slice(b"n+1\0");
                b[patch] ^= 0x55;
            }
            let _ = parse(Path::new("fuzz.nii"), &b);
        }
    }
}
