//! Host twins of the WGSL uniform blocks.
//!
//! Keep in sync with `shaders/common/raycast_uniforms.wgsl`; the `lumivox-shaders`
//! tests compare every member offset and the total size against the WGSL struct.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use crate::{CameraBasis, RenderSettings, VolumeGeometry};

/// `RaycastUniforms` in WGSL. Vectors of three are padded by the scalar after them.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct RaycastUniforms {
    pub tex_from_scene: [[f32; 4]; 4],
    pub eye: [f32; 3],
    /// 0 perspective, 1 orthographic.
    pub orthographic: u32,
    pub forward: [f32; 3],
    pub near: f32,
    pub right: [f32; 3],
    pub half_width: f32,
    pub up: [f32; 3],
    pub half_height: f32,
    pub volume_dims: [f32; 3],
    pub step_len_voxels: f32,
    pub background: [f32; 4],
    pub image_size: [u32; 2],
    pub frame_index: u32,
    /// 1: jitter each ray's first sample; 0: sample segment midpoints.
    pub jitter: u32,
    pub value_scale: f32,
    pub value_offset: f32,
    pub ert_threshold: f32,
    pub _pad0: f32,
}

impl RaycastUniforms {
    pub fn new(
        geometry: &VolumeGeometry,
        camera: &CameraBasis,
        settings: &RenderSettings,
        image_size: [u32; 2],
        value_scale: f32,
        value_offset: f32,
    ) -> Self {
        let tex_from_scene: Mat4 = geometry.tex_from_scene();
        let [nx, ny, nz] = geometry.dims;
        Self {
            tex_from_scene: tex_from_scene.to_cols_array_2d(),
            eye: camera.eye.to_array(),
            orthographic: u32::from(camera.orthographic),
            forward: camera.forward.to_array(),
            near: camera.near,
            right: camera.right.to_array(),
            half_width: camera.half_extent[0],
            up: camera.up.to_array(),
            half_height: camera.half_extent[1],
            volume_dims: Vec3::new(nx as f32, ny as f32, nz as f32).to_array(),
            step_len_voxels: settings.step_len_voxels,
            background: settings.background,
            image_size,
            frame_index: settings.frame_index,
            jitter: u32::from(settings.jitter),
            value_scale,
            value_offset,
            ert_threshold: settings.ert_threshold,
            _pad0: 0.0,
        }
    }
}
