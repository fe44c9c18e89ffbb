//! The global-light kernels' uniform block (`shaders/common/global_uniforms.wgsl`).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::VolumeGeometry;
use crate::global_light::GlobalLight;
use crate::occlusion::MAX_LAO_DIRECTIONS;

/// `GlobalUniforms` in WGSL. Vectors of three are padded by the scalar after them.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GlobalUniforms {
    /// ω_j, the in-scattering directions, unit vectors in scene space (w unused).
    pub directions: [[f32; 4]; MAX_LAO_DIRECTIONS as usize],
    /// The segment and in-scattering maps' voxels.
    pub map_dims: [u32; 3],
    /// In-scattering directions already in the map.
    pub first: u32,
    /// The SVR's voxels.
    pub svr_dims: [u32; 3],
    /// In-scattering directions this dispatch adds.
    pub count: u32,
    /// M.
    pub samples: u32,
    /// L and R_Ω, scene units.
    pub segment_scene: f32,
    pub radius_scene: f32,
    /// g of the Henyey–Greenstein phase function.
    pub anisotropy: f32,
    /// The step, in voxels, the TF table's opacities are for.
    pub table_step_voxels: f32,
    /// Volume voxels per SVR voxel.
    pub svr_downsample: f32,
    pub _pad1: u32,
    pub _pad2: u32,
}

impl GlobalUniforms {
    /// The block for adding `count` in-scattering directions after `first`, for a
    /// volume placed by `geometry` whose TF table is baked for `table_step_voxels`.
    pub fn new(
        global: &GlobalLight,
        geometry: &VolumeGeometry,
        table_step_voxels: f32,
        first: u32,
        count: u32,
    ) -> Self {
        let mut u = Self::zeroed();
        for (out, d) in u
            .directions
            .iter_mut()
            .zip(global.polyhedron.directions(global.directions))
        {
            *out = d.extend(0.0).to_array();
        }
        let spacing = geometry.finest_spacing();
        u.map_dims = global.map_dims(geometry.dims);
        u.svr_dims = global.svr_dims(geometry.dims);
        u.first = first;
        u.count = count;
        u.samples = global.samples;
        u.segment_scene = global.segment_voxels * spacing;
        u.radius_scene = global.radius_voxels * spacing;
        u.anisotropy = global.anisotropy;
        u.table_step_voxels = table_step_voxels;
        u.svr_downsample = global.svr_downsample.max(1) as f32;
        u
    }

    pub fn direction(&self, j: usize) -> Vec3 {
        Vec3::from_slice(&self.directions[j][..3])
    }
}
