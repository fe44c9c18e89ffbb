//! Host twins of the WGSL uniform blocks.
//!
//! Keep in sync with `shaders/common/raycast_uniforms.wgsl`; the `lumivox-shaders`
//! tests compare every member offset and the total size against the WGSL struct.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};

pub use crate::global_light_data::GlobalUniforms;
pub use crate::light_data::{GpuLight, LightingUniforms, perpendicular_basis, specular_power_bits};
pub use crate::occlusion_data::LaoUniforms;
pub use crate::path_data::{McIsoUniforms, PathUniforms};

use crate::bricks::BrickLayout;
use crate::{CameraBasis, MAX_CLIP_PLANES, MAX_ISOSURFACES, RenderSettings, VolumeGeometry};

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
    /// 1: skip bricks the occupancy grid marks empty.
    pub skip: u32,
    /// The crop box in texture space.
    pub crop_min: [f32; 3],
    pub clip_count: u32,
    pub crop_max: [f32; 3],
    pub brick_size: u32,
    pub brick_grid: [u32; 3],
    pub iso_count: u32,
    /// Kept half-spaces `p · (x, y, z, 1) ≥ 0` in texture space.
    pub clip_planes: [[f32; 4]; MAX_CLIP_PLANES],
    /// Normalised isovalues, four per vector.
    pub iso_values: [[f32; 4]; 2],
    /// Colour (rgb) and opacity of each isosurface.
    pub iso_colors: [[f32; 4]; MAX_ISOSURFACES],
    /// 1: deferred iso shading (the ray pass fills the G-buffer only).
    pub deferred: u32,
    /// 1: deferred shading colours by mean curvature.
    pub curvature_color: u32,
    /// 1: rays stop at the host's geometry depth and composite over its colour.
    pub geometry: u32,
    /// Iso mode: parts each step is cut into inside bricks that hold a surface (1 for
    /// other modes).
    pub iso_substeps: u32,
    /// The near and far planes the geometry's depth buffer was made with.
    pub geometry_near: f32,
    pub geometry_far: f32,
    /// 1: camera rays pass through a random point of their pixel each frame
    /// (Monte-Carlo iso ray casting's primary rays).
    pub pixel_jitter: u32,
    /// Workgroup row r of the per-pixel kernels renders tile row
    /// `(r · tile_row_step) mod rows` (`tile_pixel` in `raycast_bindings.wgsl`):
    /// 1 keeps the rows in order; [`interleaved_tile_row_step`] spreads them.
    pub tile_row_step: u32,
    /// `VolumeGeometry::voxels_from_tex`, its columns padded to four.
    pub voxels_from_tex: [[f32; 4]; 3],
}

impl RaycastUniforms {
    /// `iso_normalised`: `settings.isosurfaces`' values mapped to `[0, 1]` by the
    /// frame's value range.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        geometry: &VolumeGeometry,
        bricks: &BrickLayout,
        camera: &CameraBasis,
        settings: &RenderSettings,
        image_size: [u32; 2],
        value_scale: f32,
        value_offset: f32,
        iso_normalised: &[f32],
    ) -> Self {
        let tex_from_scene: Mat4 = geometry.tex_from_scene();
        let [nx, ny, nz] = geometry.dims;
        let n = Vec3::new(nx as f32, ny as f32, nz as f32);
        let (crop_min, crop_max) = match settings.crop {
            Some(c) => (
                (Vec3::from(c.min) / n).clamp(Vec3::ZERO, Vec3::ONE),
                (Vec3::from(c.max) / n).clamp(Vec3::ZERO, Vec3::ONE),
            ),
            None => (Vec3::ZERO, Vec3::ONE),
        };
        // A plane transforms by the transpose of the point transform's inverse:
        // p_tex = p_world · world_from_tex.
        let world_from_tex = geometry.world_from_tex();
        let mut clip_planes = [[0.0; 4]; MAX_CLIP_PLANES];
        for (out, plane) in clip_planes.iter_mut().zip(&settings.clip_planes) {
            let p = world_from_tex.transpose() * Vec4::from(plane.equation());
            // Scaled to a unit normal in texture space, so the sign test is well-conditioned.
            *out = (p / p.truncate().length().max(f32::MIN_POSITIVE)).to_array();
        }
        let iso_count = settings
            .isosurfaces
            .len()
            .min(iso_normalised.len())
            .min(MAX_ISOSURFACES);
        let mut iso_values = [[0.0; 4]; 2];
        let mut iso_colors = [[0.0; 4]; MAX_ISOSURFACES];
        for k in 0..iso_count {
            iso_values[k / 4][k % 4] = iso_normalised[k];
            let iso = &settings.isosurfaces[k];
            iso_colors[k] = [iso.color[0], iso.color[1], iso.color[2], iso.opacity];
        }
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
            skip: u32::from(
                settings.skip && (settings.mode.composites() || settings.mode.draws_isosurfaces()),
            ),
            crop_min: crop_min.to_array(),
            clip_count: settings.clip_planes.len().min(MAX_CLIP_PLANES) as u32,
            crop_max: crop_max.to_array(),
            brick_size: bricks.size,
            brick_grid: bricks.grid,
            iso_count: iso_count as u32,
            clip_planes,
            iso_values,
            iso_colors,
            deferred: u32::from(settings.raycast_kernel_id() == 6),
            curvature_color: u32::from(settings.curvature_color),
            geometry: 0,
            iso_substeps: if settings.mode == crate::RenderMode::Iso {
                settings.iso_substeps.max(1)
            } else {
                1
            },
            geometry_near: 0.0,
            geometry_far: 0.0,
            pixel_jitter: u32::from(
                settings.illumination == crate::path_tracing::Illumination::McIso,
            ),
            tile_row_step: 1,
            voxels_from_tex: {
                let m = geometry.voxels_from_tex();
                [m.x_axis, m.y_axis, m.z_axis].map(|c| c.extend(0.0).to_array())
            },
        }
    }

    /// The length in voxels of texture-space displacement `d` (`voxels_along` in
    /// `raycast_bindings.wgsl`).
    pub fn voxels_along(&self, d: Vec3) -> f32 {
        let [x, y, z] = self.voxels_from_tex.map(|c| Vec3::new(c[0], c[1], c[2]));
        (x * d.x + y * d.y + z * d.z).length()
    }
}

/// The step for [`RaycastUniforms::tile_row_step`] that spreads every run of
/// consecutive workgroup rows evenly over `rows` tile rows: the integer nearest
/// `rows · (√5 − 1) / 2` that is coprime with `rows`, so that `r ↦ r · step mod rows`
/// is a permutation (the golden-ratio sequence, whose every run of points is spread
/// evenly). A CPU device that hands each thread a contiguous run of a dispatch's
/// workgroups then gives every thread a share of every part of the image.
pub fn interleaved_tile_row_step(rows: u32) -> u32 {
    if rows <= 2 {
        return 1;
    }
    let golden = (f64::from(rows) * (5f64.sqrt() - 1.0) / 2.0).round() as u32;
    // A coprime step lies within a few of it (1 and rows − 1 always are).
    (0..rows)
        .flat_map(|d| [golden.saturating_sub(d), golden + d])
        .find(|&step| (1..rows).contains(&step) && gcd(step, rows) == 1)
        .unwrap_or(1)
}

fn gcd(mut a: u32, mut b: u32) -> u32 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// How `brick_classify.wgsl` decides that a brick is occupied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ClassifyBy {
    /// Some sample in it gets opacity > 0 from the TF table.
    Opacity,
    /// Some isovalue lies within its range.
    Isovalues,
    /// Always (skipping off, or a mode that must see every sample).
    Everything,
    /// Either of `Opacity` and `Isovalues` (hybrid iso + DVR).
    OpacityOrIsovalues,
}

/// `BrickUniforms` in WGSL (`shaders/common/brick_uniforms.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct BrickUniforms {
    pub volume_dims: [u32; 3],
    pub brick_size: u32,
    pub brick_grid: [u32; 3],
    /// 0 opacity, 1 isovalues, 2 everything, 3 opacity or isovalues ([`ClassifyBy`]).
    pub classify_by: u32,
    pub value_scale: f32,
    pub value_offset: f32,
    pub iso_count: u32,
    pub _pad0: u32,
    pub iso_values: [[f32; 4]; 2],
}

impl BrickUniforms {
    /// The classification a ray-casting frame with uniforms `u` needs: its value map
    /// and its (already normalised) isovalues.
    pub fn for_frame(bricks: &BrickLayout, classify_by: ClassifyBy, u: &RaycastUniforms) -> Self {
        Self {
            iso_count: u.iso_count,
            iso_values: u.iso_values,
            ..Self::new(bricks, classify_by, u.value_scale, u.value_offset, &[])
        }
    }

    pub fn new(
        bricks: &BrickLayout,
        classify_by: ClassifyBy,
        value_scale: f32,
        value_offset: f32,
        isovalues: &[f32],
    ) -> Self {
        let mut iso_values = [[0.0; 4]; 2];
        for (k, v) in isovalues.iter().take(MAX_ISOSURFACES).enumerate() {
            iso_values[k / 4][k % 4] = *v;
        }
        Self {
            volume_dims: bricks.dims,
            brick_size: bricks.size,
            brick_grid: bricks.grid,
            classify_by: match classify_by {
                ClassifyBy::Opacity => 0,
                ClassifyBy::Isovalues => 1,
                ClassifyBy::Everything => 2,
                ClassifyBy::OpacityOrIsovalues => 3,
            },
            value_scale,
            value_offset,
            iso_count: isovalues.len().min(MAX_ISOSURFACES) as u32,
            _pad0: 0,
            iso_values,
        }
    }
}

/// `DisplayUniforms` of `shaders/display.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct DisplayUniforms {
    /// Frames in the running mean, this one included (≥ 1).
    pub samples: u32,
    /// `ToneMap::shader_id`.
    pub tone_map: u32,
    /// 2^exposure_stops.
    pub exposure: f32,
    pub _pad: u32,
}

impl DisplayUniforms {
    pub fn new(samples: u32, settings: &RenderSettings) -> Self {
        Self {
            samples,
            tone_map: settings.tone_map.shader_id(),
            exposure: settings.exposure_stops.exp2(),
            _pad: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interleaved_tile_rows_are_a_permutation_spread_over_the_image() {
        for rows in 1..=600u32 {
            let step = interleaved_tile_row_step(rows);
            let mut seen = vec![false; rows as usize];
            for r in 0..rows {
                let tile_row = (r * step) % rows;
                assert!(
                    !seen[tile_row as usize],
                    "rows {rows}, step {step}: {tile_row} twice"
                );
                seen[tile_row as usize] = true;
            }
            // Each half of the workgroup rows (what each of two threads takes)
            // covers both halves of the image about equally.
            if rows >= 16 {
                let first_half_on_top = (0..rows / 2)
                    .filter(|r| (r * step) % rows < rows / 2)
                    .count() as f64;
                let share = first_half_on_top / f64::from(rows / 2);
                assert!(
                    (0.35..=0.65).contains(&share),
                    "rows {rows}, step {step}: {share}"
                );
            }
        }
        assert_eq!(interleaved_tile_row_step(64), 39);
    }
}
