//! The volume model: dims, voxel storage, geometry and normalisation.

use glam::{Mat3, Mat4, Vec3};
use serde::{Deserialize, Serialize};

use crate::{ValueRange, ValueSummary, VolumeError};

/// The element type of the stored voxels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VoxelType {
    U8,
    U16,
    I16,
    F32,
}

impl VoxelType {
    pub fn size_bytes(self) -> usize {
        match self {
            Self::U8 => 1,
            Self::U16 | Self::I16 => 2,
            Self::F32 => 4,
        }
    }

    /// The full range of an integer type; `None` for floats.
    pub fn integer_range(self) -> Option<[f64; 2]> {
        match self {
            Self::U8 => Some([0.0, 255.0]),
            Self::U16 => Some([0.0, 65535.0]),
            Self::I16 => Some([-32768.0, 32767.0]),
            Self::F32 => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::U8 => "u8",
            Self::U16 => "u16",
            Self::I16 => "i16",
            Self::F32 => "f32",
        }
    }
}

/// Voxel storage, X fastest, then Y, then Z.
#[derive(Clone, PartialEq)]
pub enum VoxelData {
    U8(Vec<u8>),
    U16(Vec<u16>),
    I16(Vec<i16>),
    F32(Vec<f32>),
}

impl std::fmt::Debug for VoxelData {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "VoxelData::{:?}[{}]", self.voxel_type(), self.len())
    }
}

impl VoxelData {
    pub fn voxel_type(&self) -> VoxelType {
        match self {
            Self::U8(_) => VoxelType::U8,
            Self::U16(_) => VoxelType::U16,
            Self::I16(_) => VoxelType::I16,
            Self::F32(_) => VoxelType::F32,
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Self::U8(v) => v.len(),
            Self::U16(v) => v.len(),
            Self::I16(v) => v.len(),
            Self::F32(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The value of voxel `index` (linear, X fastest) as f64.
    #[inline]
    pub fn get_f64(&self, index: usize) -> f64 {
        match self {
            Self::U8(v) => f64::from(v[index]),
            Self::U16(v) => f64::from(v[index]),
            Self::I16(v) => f64::from(v[index]),
            Self::F32(v) => f64::from(v[index]),
        }
    }

    /// The raw bytes, in native (little-endian on every supported target) order.
    pub fn as_bytes(&self) -> &[u8] {
        match self {
            Self::U8(v) => v,
            Self::U16(v) => bytemuck::cast_slice(v),
            Self::I16(v) => bytemuck::cast_slice(v),
            Self::F32(v) => bytemuck::cast_slice(v),
        }
    }
}

/// What the values of a volume mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VolumeKind {
    /// Measurements (CT numbers, MR intensities, densities); with several
    /// components, independent channels.
    #[default]
    Scalar,
    /// A segmentation: integer labels, to be shown with a colour per label and
    /// never interpolated.
    Labels,
    /// RGB or RGBA colour per voxel (3 or 4 components).
    Color,
}

impl VolumeKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Scalar => "scalar",
            Self::Labels => "labels",
            Self::Color => "color",
        }
    }
}

/// A regular 3D grid of values with its place in world space.
///
/// Voxels hold `components` values each (1 for scalars and labels, 3 or 4 for
/// colour), interleaved: component `c` of voxel `v` is element `v · components + c`.
#[derive(Debug, Clone)]
pub struct Volume {
    dims: [u32; 3],
    data: VoxelData,
    components: u8,
    kind: VolumeKind,
    world_from_voxel: Mat4,
    data_range: [f64; 2],
    non_finite: usize,
}

/// Largest supported extent along one axis; far above any GPU texture limit, and
/// small enough that index arithmetic can never overflow.
const MAX_AXIS: u64 = 1 << 20;

pub(crate) fn check_dims(dims: [u64; 3]) -> Result<[u32; 3], VolumeError> {
    if dims.contains(&0) {
        return Err(VolumeError::InvalidDims {
            dims,
            reason: "every dimension must be at least 1".into(),
        });
    }
    if dims.iter().any(|&d| d > MAX_AXIS) {
        return Err(VolumeError::InvalidDims {
            dims,
            reason: format!("a dimension exceeds {MAX_AXIS}"),
        });
    }
    let count = dims[0]
        .checked_mul(dims[1])
        .and_then(|v| v.checked_mul(dims[2]))
        .filter(|&v| usize::try_from(v).is_ok());
    if count.is_none() {
        return Err(VolumeError::InvalidDims {
            dims,
            reason: "the voxel count overflows".into(),
        });
    }
    Ok([dims[0] as u32, dims[1] as u32, dims[2] as u32])
}

impl Volume {
    /// A scalar volume with unit spacing, its first voxel centre at the origin.
    pub fn new(dims: [u32; 3], data: VoxelData) -> Result<Self, VolumeError> {
        Self::with_components(dims, 1, data)
    }

    /// A volume of `components` interleaved values per voxel (1 to 4).
    pub fn with_components(
        dims: [u32; 3],
        components: u8,
        data: VoxelData,
    ) -> Result<Self, VolumeError> {
        let dims = check_dims(dims.map(u64::from))?;
        if !(1..=4).contains(&components) {
            return Err(VolumeError::InvalidDims {
                dims: dims.map(u64::from),
                reason: format!("{components} components per voxel (1 to 4)"),
            });
        }
        let expected = dims.iter().map(|&d| d as usize).product::<usize>() * components as usize;
        if data.len() != expected {
            return Err(VolumeError::DataLength {
                dims,
                expected,
                found: data.len(),
            });
        }
        let (data_range, non_finite) = scan_range(&data);
        let kind = if components >= 3 && data_kind_hint(&data) {
            VolumeKind::Color
        } else {
            VolumeKind::Scalar
        };
        Ok(Self {
            dims,
            data,
            components,
            kind,
            world_from_voxel: Mat4::IDENTITY,
            data_range,
            non_finite,
        })
    }

    /// Sets the voxel spacing, keeping the origin and axis directions.
    pub fn with_spacing(self, spacing: Vec3) -> Result<Self, VolumeError> {
        let (origin, direction) = (self.origin(), self.direction());
        self.with_geometry(spacing, origin, direction)
    }

    /// Sets spacing, origin (world position of voxel 0's centre) and the direction
    /// cosines (columns: the world directions of the i, j and k axes).
    pub fn with_geometry(
        self,
        spacing: Vec3,
        origin: Vec3,
        direction: Mat3,
    ) -> Result<Self, VolumeError> {
        let linear = direction * Mat3::from_diagonal(spacing);
        let m = Mat4::from_cols(
            linear.x_axis.extend(0.0),
            linear.y_axis.extend(0.0),
            linear.z_axis.extend(0.0),
            origin.extend(1.0),
        );
        self.with_world_from_voxel(m)
    }

    /// Sets the affine map from voxel index to world space.
    pub fn with_world_from_voxel(mut self, world_from_voxel: Mat4) -> Result<Self, VolumeError> {
        let linear = Mat3::from_mat4(world_from_voxel);
        let det = linear.determinant();
        if !world_from_voxel.is_finite() || det.abs() < 1e-12 {
            return Err(VolumeError::InvalidGeometry(format!(
                "world_from_voxel must be finite and invertible (determinant {det})"
            )));
        }
        if world_from_voxel.row(3) != glam::Vec4::W {
            return Err(VolumeError::InvalidGeometry(
                "world_from_voxel must be affine".into(),
            ));
        }
        self.world_from_voxel = world_from_voxel;
        Ok(self)
    }

    pub fn dims(&self) -> [u32; 3] {
        self.dims
    }

    pub fn voxel_count(&self) -> usize {
        self.data.len() / self.components as usize
    }

    pub fn components(&self) -> u8 {
        self.components
    }

    pub fn kind(&self) -> VolumeKind {
        self.kind
    }

    /// Declares what the values mean: labels need one integer component, colour
    /// three or four components.
    pub fn with_kind(mut self, kind: VolumeKind) -> Result<Self, VolumeError> {
        let ok = match kind {
            VolumeKind::Scalar => true,
            VolumeKind::Labels => self.components == 1 && self.voxel_type() != VoxelType::F32,
            VolumeKind::Color => matches!(self.components, 3 | 4),
        };
        if !ok {
            return Err(VolumeError::InvalidGeometry(format!(
                "a {} volume with {} component(s) cannot be {}",
                self.voxel_type().name(),
                self.components,
                kind.name()
            )));
        }
        self.kind = kind;
        Ok(self)
    }

    pub fn voxel_type(&self) -> VoxelType {
        self.data.voxel_type()
    }

    pub fn data(&self) -> &VoxelData {
        &self.data
    }

    pub fn world_from_voxel(&self) -> Mat4 {
        self.world_from_voxel
    }

    /// Voxel size along i, j and k, in world units.
    pub fn spacing(&self) -> Vec3 {
        let m = Mat3::from_mat4(self.world_from_voxel);
        Vec3::new(m.x_axis.length(), m.y_axis.length(), m.z_axis.length())
    }

    /// World position of the centre of voxel (0, 0, 0).
    pub fn origin(&self) -> Vec3 {
        self.world_from_voxel.w_axis.truncate()
    }

    /// Unit world directions of the i, j and k axes (columns).
    pub fn direction(&self) -> Mat3 {
        let m = Mat3::from_mat4(self.world_from_voxel);
        Mat3::from_cols(
            m.x_axis.normalize(),
            m.y_axis.normalize(),
            m.z_axis.normalize(),
        )
    }

    /// Physical size of the grid, `dims * spacing`.
    pub fn extent(&self) -> Vec3 {
        Vec3::new(
            self.dims[0] as f32,
            self.dims[1] as f32,
            self.dims[2] as f32,
        ) * self.spacing()
    }

    /// Min and max of the finite data values.
    pub fn data_range(&self) -> [f64; 2] {
        self.data_range
    }

    /// How many voxels are NaN or infinite (always 0 for integer types).
    pub fn non_finite_count(&self) -> usize {
        self.non_finite
    }

    /// The data values that map to normalised 0 and 1 (percentile ranges scan the
    /// data; keep a [`ValueSummary`] to resolve many ranges).
    pub fn normalization_range(&self, range: ValueRange) -> [f64; 2] {
        match range {
            ValueRange::Default => self.voxel_type().integer_range().unwrap_or(self.data_range),
            ValueRange::Data => self.data_range,
            ValueRange::Explicit(r) => r,
            ValueRange::Window(w) => w.range(),
            ValueRange::Percentiles(_) => range.resolve(&ValueSummary::of(self)),
        }
    }

    /// Value of voxel (i, j, k) in data units (its first component).
    #[inline]
    pub fn get(&self, i: u32, j: u32, k: u32) -> f64 {
        self.get_component(i, j, k, 0)
    }

    /// Component `c` of voxel (i, j, k).
    #[inline]
    pub fn get_component(&self, i: u32, j: u32, k: u32, c: u8) -> f64 {
        let [nx, ny, _] = self.dims;
        let voxel = i as usize + nx as usize * (j as usize + ny as usize * k as usize);
        self.data
            .get_f64(voxel * self.components as usize + c as usize)
    }
}

/// 8-bit data with 3 or 4 components is taken as colour unless a loader says otherwise.
fn data_kind_hint(data: &VoxelData) -> bool {
    matches!(data, VoxelData::U8(_))
}

fn scan_range(data: &VoxelData) -> ([f64; 2], usize) {
    fn minmax<T: Copy + PartialOrd + Into<f64>>(v: &[T]) -> [f64; 2] {
        let mut it = v.iter().copied();
        let first = it.next().map(Into::into).unwrap_or(0.0);
        let (lo, hi) = it.fold((first, first), |(lo, hi), x| {
            let x: f64 = x.into();
            (lo.min(x), hi.max(x))
        });
        [lo, hi]
    }
    match data {
        VoxelData::U8(v) => (minmax(v), 0),
        VoxelData::U16(v) => (minmax(v), 0),
        VoxelData::I16(v) => (minmax(v), 0),
        VoxelData::F32(v) => {
            let mut lo = f32::INFINITY;
            let mut hi = f32::NEG_INFINITY;
            let mut bad = 0;
            for &x in v {
                if x.is_finite() {
                    lo = lo.min(x);
                    hi = hi.max(x);
                } else {
                    bad += 1;
                }
            }
            if lo > hi {
                ([0.0, 0.0], bad)
            } else {
                ([f64::from(lo), f64::from(hi)], bad)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_zero_and_overflowing_dims() {
        assert!(matches!(
            Volume::new([0, 4, 4], VoxelData::U8(vec![])),
            Err(VolumeError::InvalidDims { .. })
        ));
        assert!(check_dims([(1 << 20) + 1, 1, 1]).is_err());
        assert!(check_dims([1 << 20, 1 << 20, 1 << 20]).is_ok());
        assert!(matches!(
            Volume::new([2, 2, 2], VoxelData::U8(vec![0; 7])),
            Err(VolumeError::DataLength { .. })
        ));
    }

    #[test]
    fn geometry_round_trips_through_world_from_voxel() {
        let v = Volume::new([2, 3, 4], VoxelData::U8(vec![0; 24])).unwrap();
        let dir = Mat3::from_rotation_z(0.3);
        let v = v
            .with_geometry(Vec3::new(0.5, 1.0, 2.5), Vec3::new(-10.0, 3.0, 7.0), dir)
            .unwrap();
        assert!((v.spacing() - Vec3::new(0.5, 1.0, 2.5)).abs().max_element() < 1e-6);
        assert_eq!(v.origin(), Vec3::new(-10.0, 3.0, 7.0));
        assert!((v.direction().x_axis - dir.x_axis).abs().max_element() < 1e-6);
        assert!((v.extent() - Vec3::new(1.0, 3.0, 10.0)).abs().max_element() < 1e-5);
    }

    #[test]
    fn normalisation_defaults_follow_the_type() {
        let v = Volume::new([2, 1, 1], VoxelData::I16(vec![-1000, 2000])).unwrap();
        assert_eq!(
            v.normalization_range(ValueRange::Default),
            [-32768.0, 32767.0]
        );
        assert_eq!(v.data_range(), [-1000.0, 2000.0]);
        let f = Volume::new([3, 1, 1], VoxelData::F32(vec![0.25, f32::NAN, 4.0])).unwrap();
        assert_eq!(f.normalization_range(ValueRange::Default), [0.25, 4.0]);
        assert_eq!(f.non_finite_count(), 1);
        assert_eq!(
            f.normalization_range(ValueRange::Explicit([0.0, 1.0])),
            [0.0, 1.0]
        );
    }

    #[test]
    fn components_and_kinds() {
        let rgb =
            Volume::with_components([2, 1, 1], 3, VoxelData::U8(vec![1, 2, 3, 4, 5, 6])).unwrap();
        assert_eq!((rgb.voxel_count(), rgb.kind()), (2, VolumeKind::Color));
        assert_eq!(rgb.get_component(1, 0, 0, 2), 6.0);
        assert!(Volume::with_components([2, 1, 1], 3, VoxelData::U8(vec![0; 5])).is_err());
        let labels = Volume::new([2, 1, 1], VoxelData::U8(vec![0, 7]))
            .unwrap()
            .with_kind(VolumeKind::Labels)
            .unwrap();
        assert_eq!(labels.kind(), VolumeKind::Labels);
        assert!(
            Volume::new([1, 1, 1], VoxelData::F32(vec![0.5]))
                .unwrap()
                .with_kind(VolumeKind::Labels)
                .is_err()
        );
        assert!(rgb.with_kind(VolumeKind::Labels).is_err());
    }

    #[test]
    fn singular_geometry_is_rejected() {
        let v = Volume::new([1, 1, 1], VoxelData::U8(vec![0])).unwrap();
        assert!(v.with_spacing(Vec3::new(1.0, 0.0, 1.0)).is_err());
    }
}
