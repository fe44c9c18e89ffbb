//! NIfTI-1 and NIfTI-2 single-file images (`.nii`, `.nii.gz`).
//!
//! The header (348 bytes for NIfTI-1, 540 for NIfTI-2, told apart by `sizeof_hdr`,
//! either byte order) is read field by field at the offsets of `nifti1.h` and
//! `nifti2.h`. Geometry, in the standard's order of preference:
//! 1. `sform_code > 0`: `world = srow · [i j k 1]`;
//! 2. `qform_code > 0`: `world = R(b,c,d) · [i·dx, j·dy, k·dz·qfac] + qoffset`, with the
//!    rotation from the unit quaternion `(a,b,c,d)`, `a = sqrt(1 − b² − c² − d²)`;
//! 3. otherwise the voxel sizes `pixdim[1..3]` alone.
//!
//! World space is the scanner's RAS+ millimetres. `scl_slope`/`scl_inter` are
//! applied (to f32) unless they are the identity. Of a 4D (or higher) file one frame
//! is read, the first by default ([`NiftiOptions::frame`]).

use std::path::Path;

use glam::{Mat3, Mat4, Vec3, Vec4};

use super::nrrd::Stored;
use super::payload::{Encoding, Payload};
use crate::volume::check_dims;
use crate::{Volume, VolumeError, VoxelData, VoxelType};

const HEADER_LEN_V1: usize = 348;
const HEADER_LEN_V2: usize = 540;

/// Which frame of a 4D (or higher) file to read, and similar choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NiftiOptions {
    /// Index over all dimensions beyond the third, flattened (0: the first frame).
    pub frame: u64,
}

/// Loads a `.nii` or `.nii.gz` file (NIfTI-1 or NIfTI-2), its first frame.
pub fn load(path: &Path) -> Result<Volume, VolumeError> {
    load_with(path, NiftiOptions::default())
}

pub fn load_with(path: &Path, options: NiftiOptions) -> Result<Volume, VolumeError> {
    read(Payload::open(path)?, options)
}

/// Parses NIfTI bytes (plain or gzip); `path` only labels errors.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Volume, VolumeError> {
    read(
        Payload::from_bytes(path, bytes, Encoding::Auto),
        NiftiOptions::default(),
    )
}

/// The header fields lumivox uses, widened to the NIfTI-2 types.
#[derive(Debug, Clone)]
struct Header {
    big_endian: bool,
    dim: [i64; 8],
    datatype: i16,
    intent_code: i32,
    pixdim: [f64; 8],
    vox_offset: f64,
    scl_slope: f64,
    scl_inter: f64,
    qform_code: i32,
    sform_code: i32,
    quatern: [f64; 3],
    qoffset: [f64; 3],
    srow: [[f64; 4]; 3],
}

struct Fields<'a> {
    bytes: &'a [u8],
    big: bool,
}

impl Fields<'_> {
    fn word<const N: usize>(&self, at: usize) -> [u8; N] {
        let mut b: [u8; N] = self.bytes[at..at + N].try_into().expect("in the header");
        if self.big {
            b.reverse();
        }
        b
    }
    fn i16(&self, at: usize) -> i16 {
        i16::from_le_bytes(self.word(at))
    }
    fn i32(&self, at: usize) -> i32 {
        i32::from_le_bytes(self.word(at))
    }
    fn i64(&self, at: usize) -> i64 {
        i64::from_le_bytes(self.word(at))
    }
    fn f32(&self, at: usize) -> f64 {
        f64::from(f32::from_le_bytes(self.word(at)))
    }
    fn f64(&self, at: usize) -> f64 {
        f64::from_le_bytes(self.word(at))
    }
}

/// The NIfTI version and byte order from `sizeof_hdr` (348: v1, 540: v2).
fn version(path: &Path, first: [u8; 4]) -> Result<(u8, bool), VolumeError> {
    match (i32::from_le_bytes(first), i32::from_be_bytes(first)) {
        (348, _) => Ok((1, false)),
        (_, 348) => Ok((1, true)),
        (540, _) => Ok((2, false)),
        (_, 540) => Ok((2, true)),
        (n, _) => Err(VolumeError::header(
            path,
            format!("sizeof_hdr is {n}, neither 348 (NIfTI-1) nor 540 (NIfTI-2)"),
        )),
    }
}

impl Header {
    /// NIfTI-1 field offsets (nifti1.h).
    fn parse_v1(path: &Path, bytes: &[u8], big: bool) -> Result<Self, VolumeError> {
        let magic = &bytes[344..348];
        if magic == b"ni1\0" {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: "two-file NIfTI (.hdr/.img); use a single .nii".into(),
            });
        }
        if magic != b"n+1\0" {
            return Err(VolumeError::header(
                path,
                format!("magic {magic:?} is not \"n+1\""),
            ));
        }
        let f = Fields { bytes, big };
        Ok(Self {
            big_endian: big,
            dim: std::array::from_fn(|i| i64::from(f.i16(40 + 2 * i))),
            datatype: f.i16(70),
            intent_code: i32::from(f.i16(68)),
            pixdim: std::array::from_fn(|i| f.f32(76 + 4 * i)),
            vox_offset: f.f32(108),
            scl_slope: f.f32(112),
            scl_inter: f.f32(116),
            qform_code: i32::from(f.i16(252)),
            sform_code: i32::from(f.i16(254)),
            quatern: [f.f32(256), f.f32(260), f.f32(264)],
            qoffset: [f.f32(268), f.f32(272), f.f32(276)],
            srow: std::array::from_fn(|r| std::array::from_fn(|c| f.f32(280 + 16 * r + 4 * c))),
        })
    }

    /// NIfTI-2 field offsets (nifti2.h): 64-bit dims and offsets, f64 geometry.
    fn parse_v2(path: &Path, bytes: &[u8], big: bool) -> Result<Self, VolumeError> {
        let magic = &bytes[4..8];
        if magic == b"ni2\0" {
            return Err(VolumeError::Unsupported {
                path: path.to_owned(),
                what: "two-file NIfTI-2 (.hdr/.img); use a single .nii".into(),
            });
        }
        if magic != b"n+2\0" {
            return Err(VolumeError::header(
                path,
                format!("magic {magic:?} is not \"n+2\""),
            ));
        }
        let f = Fields { bytes, big };
        Ok(Self {
            big_endian: big,
            dim: std::array::from_fn(|i| f.i64(16 + 8 * i)),
            datatype: f.i16(12),
            intent_code: f.i32(504),
            pixdim: std::array::from_fn(|i| f.f64(104 + 8 * i)),
            vox_offset: f.i64(168) as f64,
            scl_slope: f.f64(176),
            scl_inter: f.f64(184),
            qform_code: f.i32(344),
            sform_code: f.i32(348),
            quatern: [f.f64(352), f.f64(360), f.f64(368)],
            qoffset: [f.f64(376), f.f64(384), f.f64(392)],
            srow: std::array::from_fn(|r| std::array::from_fn(|c| f.f64(400 + 32 * r + 8 * c))),
        })
    }

    /// The three spatial dims and the number of frames beyond them.
    fn dims(&self, path: &Path) -> Result<([u64; 3], u64), VolumeError> {
        let rank = self.dim[0];
        if !(1..=7).contains(&rank) {
            return Err(VolumeError::header(
                path,
                format!("dim[0] = {rank}, must be 1..7"),
            ));
        }
        let mut all = [1u64; 7];
        for (axis, d) in all.iter_mut().enumerate().take(rank as usize) {
            let n = self.dim[axis + 1];
            if n < 1 {
                return Err(VolumeError::header(
                    path,
                    format!("dim[{}] = {n}, must be positive", axis + 1),
                ));
            }
            *d = n as u64;
        }
        let frames = all[3..]
            .iter()
            .try_fold(1u64, |acc, &d| acc.checked_mul(d))
            .ok_or_else(|| VolumeError::header(path, "the frame count overflows"))?;
        Ok(([all[0], all[1], all[2]], frames))
    }

    /// The stored type and its size in bytes.
    /// The stored type, the bytes per voxel and the components per voxel.
    fn voxel_type(&self, path: &Path) -> Result<(Stored, usize, u8), VolumeError> {
        match self.datatype {
            128 => return Ok((Stored::Native(VoxelType::U8), 3, 3)),
            2304 => return Ok((Stored::Native(VoxelType::U8), 4, 4)),
            _ => {}
        }
        let stored = match self.datatype {
            2 => Stored::Native(VoxelType::U8),
            4 => Stored::Native(VoxelType::I16),
            512 => Stored::Native(VoxelType::U16),
            16 => Stored::Native(VoxelType::F32),
            256 => Stored::I8,
            8 => Stored::I32,
            768 => Stored::U32,
            64 => Stored::F64,
            other => {
                return Err(VolumeError::Unsupported {
                    path: path.to_owned(),
                    what: format!("NIfTI datatype {other}"),
                });
            }
        };
        Ok((stored, stored.bytes(), 1))
    }

    fn world_from_voxel(&self) -> Mat4 {
        if self.sform_code > 0 {
            let [x, y, z] = self.srow.map(|r| r.map(|v| v as f32));
            return Mat4::from_cols(
                Vec4::new(x[0], y[0], z[0], 0.0),
                Vec4::new(x[1], y[1], z[1], 0.0),
                Vec4::new(x[2], y[2], z[2], 0.0),
                Vec4::new(x[3], y[3], z[3], 1.0),
            );
        }
        let spacing = Vec3::new(
            self.pixdim[1] as f32,
            self.pixdim[2] as f32,
            self.pixdim[3] as f32,
        )
        .abs()
        .map(|s| if s.is_finite() && s > 0.0 { s } else { 1.0 });
        if self.qform_code > 0 {
            let [b, c, d] = self.quatern.map(|v| v as f32);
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
                Vec3::from(self.qoffset.map(|v| v as f32)).extend(1.0),
            );
        }
        Mat4::from_scale(spacing)
    }
}

fn read(mut payload: Payload<'_>, options: NiftiOptions) -> Result<Volume, VolumeError> {
    let path = payload.path().to_owned();
    let short = |e: VolumeError| match e {
        VolumeError::Truncated { found, .. } => VolumeError::header(
            &path,
            format!("only {found} more bytes: shorter than a NIfTI header"),
        ),
        other => other,
    };
    let first: [u8; 4] = payload
        .read_vec(4)
        .map_err(short)?
        .try_into()
        .expect("4 bytes");
    let (version, big) = version(&path, first)?;
    let header_len = if version == 1 {
        HEADER_LEN_V1
    } else {
        HEADER_LEN_V2
    };
    let mut head = first.to_vec();
    head.extend(payload.read_vec(header_len as u64 - 4).map_err(short)?);
    let header = if version == 1 {
        Header::parse_v1(&path, &head, big)?
    } else {
        Header::parse_v2(&path, &head, big)?
    };
    let (dims, frames) = header.dims(&path)?;
    let dims = check_dims(dims)?;
    if options.frame >= frames {
        return Err(VolumeError::header(
            &path,
            format!("frame {} requested, the file has {frames}", options.frame),
        ));
    }
    let (stored, bytes_per_voxel, components) = header.voxel_type(&path)?;
    let offset = header.vox_offset;
    if !offset.is_finite() || offset < header_len as f64 || offset > 1e15 {
        return Err(VolumeError::header(
            &path,
            format!("vox_offset {offset} is invalid"),
        ));
    }
    let count = dims.iter().map(|&d| d as u64).product::<u64>();
    let frame_bytes = count * bytes_per_voxel as u64;
    let skip = (offset as u64 - header_len as u64)
        .checked_add(
            options
                .frame
                .checked_mul(frame_bytes)
                .ok_or_else(|| VolumeError::header(&path, "frame offset overflows"))?,
        )
        .ok_or_else(|| VolumeError::header(&path, "frame offset overflows"))?;
    payload.skip(skip)?;
    let raw = payload.read_vec(frame_bytes)?;
    let data = apply_scaling(
        stored.decode(&raw, header.big_endian),
        header.scl_slope,
        header.scl_inter,
    );
    let volume = Volume::with_components(dims, components, data)?;
    let volume = if header.intent_code == INTENT_LABEL
        && components == 1
        && volume.voxel_type() != VoxelType::F32
    {
        volume.with_kind(crate::VolumeKind::Labels)?
    } else {
        volume
    };
    volume.with_world_from_voxel(header.world_from_voxel())
}

/// NIFTI_INTENT_LABEL: the values are indices into a set of labels.
const INTENT_LABEL: i32 = 1002;

/// `v · slope + inter`, unless the scaling is absent (slope 0 or non-finite) or the identity.
fn apply_scaling(data: VoxelData, slope: f64, inter: f64) -> VoxelData {
    let absent = slope == 0.0 || !slope.is_finite() || !inter.is_finite();
    if absent || (slope == 1.0 && inter == 0.0) {
        return data;
    }
    let n = data.len();
    VoxelData::F32(
        (0..n)
            .map(|i| (data.get_f64(i) * slope + inter) as f32)
            .collect(),
    )
}

/// Writes a minimal NIfTI-1 file. Colour (3 or 4 u8 components) becomes RGB24 or
/// RGBA32; labels carry NIFTI_INTENT_LABEL. Other multi-component volumes have no
/// interleaved NIfTI form: [`crate::save`] refuses them.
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
    let (code, bits) = match (volume.voxel_type(), volume.components()) {
        (VoxelType::U8, 3) => (128, 24),
        (VoxelType::U8, 4) => (2304, 32),
        (VoxelType::U8, _) => (2, 8),
        (VoxelType::I16, _) => (4, 16),
        (VoxelType::U16, _) => (512, 16),
        (VoxelType::F32, _) => (16, 32),
    };
    put_i16(&mut h, 70, code);
    if volume.kind() == crate::VolumeKind::Labels {
        put_i16(&mut h, 68, INTENT_LABEL as i16);
    }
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

    /// The same volume as a NIfTI-2 file, fields at their nifti2.h offsets.
    fn encode_v2(v: &Volume, frames: &[&VoxelData]) -> Vec<u8> {
        let mut h = vec![0u8; 544];
        h[0..4].copy_from_slice(&540i32.to_le_bytes());
        h[4..12].copy_from_slice(b"n+2\0\r\n\x1a\n");
        h[12..14].copy_from_slice(&4i16.to_le_bytes());
        h[14..16].copy_from_slice(&16i16.to_le_bytes());
        let [nx, ny, nz] = v.dims();
        let rank = if frames.len() > 1 { 4 } else { 3 };
        for (i, d) in [
            rank,
            nx as i64,
            ny as i64,
            nz as i64,
            frames.len() as i64,
            1,
            1,
            1,
        ]
        .into_iter()
        .enumerate()
        {
            h[16 + 8 * i..24 + 8 * i].copy_from_slice(&d.to_le_bytes());
        }
        h[168..176].copy_from_slice(&544i64.to_le_bytes());
        h[176..184].copy_from_slice(&1f64.to_le_bytes());
        h[348..352].copy_from_slice(&1i32.to_le_bytes());
        let m = v.world_from_voxel();
        for r in 0..3 {
            for c in 0..4 {
                h[400 + 32 * r + 8 * c..408 + 32 * r + 8 * c]
                    .copy_from_slice(&f64::from(m.col(c)[r]).to_le_bytes());
            }
        }
        for f in frames {
            h.extend_from_slice(f.as_bytes());
        }
        h
    }

    #[test]
    fn nifti2_reads_geometry_and_a_chosen_frame() {
        let v = sample();
        let second = VoxelData::I16((0..60).map(|i| 1000 - i).collect());
        let bytes = encode_v2(&v, &[v.data(), &second]);
        let first = parse(Path::new("v2.nii"), &bytes).unwrap();
        assert_eq!(first.data(), v.data());
        assert!(
            first
                .world_from_voxel()
                .abs_diff_eq(v.world_from_voxel(), 1e-5)
        );
        let dir = std::env::temp_dir().join(format!("lumivox-nii2-{}.nii", std::process::id()));
        std::fs::write(&dir, &bytes).unwrap();
        let frame1 = load_with(&dir, NiftiOptions { frame: 1 }).unwrap();
        assert_eq!(frame1.data(), &second);
        assert!(load_with(&dir, NiftiOptions { frame: 2 }).is_err());
        std::fs::remove_file(dir).ok();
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
