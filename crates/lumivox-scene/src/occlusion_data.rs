//! The LAO kernel's uniform block (`shaders/common/lao_uniforms.wgsl`).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::occlusion::{EMISSION_TABLE_LEN, LightContribution, LocalOcclusion, MAX_LAO_DIRECTIONS};
use crate::{TransferFunction, VolumeGeometry};

/// `LaoUniforms` in WGSL. Vectors of three are padded by the scalar after them.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LaoUniforms {
    /// ω_k, unit vectors in scene space (w unused).
    pub directions: [[f32; 4]; MAX_LAO_DIRECTIONS as usize],
    /// The TF's emission strengths, four entries per element.
    pub emission: [[f32; 4]; EMISSION_TABLE_LEN / 4],
    pub map_dims: [u32; 3],
    /// Directions already blended into the map (j − 1 for the first one added now).
    pub first: u32,
    /// Directions this dispatch adds.
    pub count: u32,
    /// M.
    pub samples: u32,
    /// 1: light enters at the sphere's boundary only.
    pub boundary: u32,
    /// R_Ω and a, in scene units.
    pub radius_scene: f32,
    pub start_scene: f32,
    /// The step, in voxels, the TF table's opacities are for: the ray step when the
    /// mode composites (opacity-corrected), the TF's opacity unit otherwise.
    pub table_step_voxels: f32,
    pub _pad1: u32,
    pub _pad2: u32,
}

impl LaoUniforms {
    /// The block for adding `count` directions after `first` to the map of a volume
    /// placed by `geometry`, the TF table baked for steps of `table_step_voxels`.
    pub fn new(
        lao: &LocalOcclusion,
        tf: &TransferFunction,
        geometry: &VolumeGeometry,
        table_step_voxels: f32,
        first: u32,
        count: u32,
    ) -> Self {
        let mut u = Self::zeroed();
        for (out, d) in u
            .directions
            .iter_mut()
            .zip(lao.polyhedron.directions(lao.directions))
        {
            *out = d.extend(0.0).to_array();
        }
        for (i, e) in tf.bake_emission().into_iter().enumerate() {
            u.emission[i / 4][i % 4] = e;
        }
        let spacing = geometry.finest_spacing();
        u.map_dims = lao.map_dims(geometry.dims);
        u.first = first;
        u.count = count;
        u.samples = lao.samples;
        u.boundary = u32::from(lao.contribution == LightContribution::Boundary);
        u.radius_scene = lao.radius_voxels * spacing;
        u.start_scene = lao.start_voxels * spacing;
        u.table_step_voxels = table_step_voxels;
        u
    }

    pub fn direction(&self, k: usize) -> Vec3 {
        Vec3::from_slice(&self.directions[k][..3])
    }
}
