//! The lighting uniform block (`shaders/common/lighting_uniforms.wgsl`): the frame's
//! lights in scene space and the key light's view of the volume for the shadow caches.

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4, Vec3};

use crate::gpu_data::ClassifyBy;
use crate::lighting::{Light, MAX_LIGHTS};
use crate::{CameraBasis, RenderSettings, SceneError, VolumeGeometry};

/// `GpuLight` in WGSL.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    /// Towards the light (w = 0, unit) or its position (w = 1), scene space.
    pub vector: [f32; 4],
    /// Colour × intensity; a: tan(angular radius), or the radius in scene units.
    pub radiance: [f32; 4],
}

/// `LightingUniforms` in WGSL. Vectors of three are padded by the scalar after them.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LightingUniforms {
    pub lights: [GpuLight; MAX_LIGHTS],
    pub scene_from_tex: [[f32; 4]; 4],
    pub light_count: u32,
    pub two_sided: u32,
    pub soft_samples: u32,
    pub shadow_skip: u32,
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
    pub shininess: f32,
    pub gradient_threshold: f32,
    pub shadow_step_voxels: f32,
    pub opaque_alpha: f32,
    pub colored_shadows: f32,
    pub light_origin: [f32; 3],
    pub light_perspective: u32,
    pub light_u: [f32; 3],
    pub light_extent: f32,
    pub light_v: [f32; 3],
    pub map_size: u32,
    pub light_w: [f32; 3],
    pub dsm_keys: u32,
    pub shadow_volume_scale: [f32; 3],
    pub pcf_radius: u32,
    pub shadow_volume_dims: [u32; 3],
    pub sweep_axis: u32,
    pub shadow_volume_downsample: f32,
    pub map_bias: f32,
    pub dsm_epsilon: f32,
    pub opaque_bias_voxels: f32,
    /// I_bias of local or dynamic ambient occlusion.
    pub ao_bias: f32,
    /// Dynamic ambient occlusion: the share of the environment's colour bled in.
    pub ao_bleeding: f32,
    /// I_bias of global light propagation.
    pub global_bias: f32,
    /// The step, in voxels, the TF table's opacities are for (the ray step when the
    /// mode composites, the TF's opacity unit otherwise).
    pub table_step_voxels: f32,
    /// Dynamic ambient occlusion: histogram point g = p · dao_grid_scale −
    /// dao_grid_offset at texture position p.
    pub dao_grid_scale: [f32; 3],
    pub dao_grid_offset: f32,
    /// Environment light: the map's mean radiance (the diffuse light where the
    /// gradient is too weak for a normal), times the intensity.
    pub env_mean: [f32; 3],
    pub env_intensity: f32,
    /// Specular directions per sample and frame.
    pub env_samples: u32,
    /// 0 lobe importance sampling, 1 cone blend.
    pub env_sampling: u32,
    /// 1: the lobe's exponent follows the gradient's confidence.
    pub env_gradient_shininess: u32,
    /// The cone blend's α for `shininess`.
    pub env_cone_alpha: f32,
    /// Light map: s, the scattering share, and tan θ_blur, the indirect light's
    /// spread per unit of distance (lumivox_scene::light_map).
    pub light_map_scattering: f32,
    pub light_map_spread: f32,
    pub _lm_pad0: u32,
    pub _lm_pad1: u32,
}

/// Half the diagonal of the texture cube, a little enlarged: the sphere the shadow
/// maps' views cover.
const COVER_RADIUS: f32 = 0.8660254 * 1.01;

/// Two unit vectors that make an orthonormal basis with unit `w`.
pub fn perpendicular_basis(w: Vec3) -> (Vec3, Vec3) {
    let helper = if w.x.abs() > 0.7 { Vec3::Y } else { Vec3::X };
    let u = w.cross(helper).normalize();
    (u, w.cross(u))
}

/// `SHININESS_BITS` of the lit kernels (`common/illumination.wgsl`): for a whole
/// shininess s (1 ≤ s ≤ 4096, the range lighting accepts) the number of bits of s,
/// and the kernels take the specular power x^s by that many squarings of x; 0 for
/// any other shininess, which the kernels raise to by `pow`.
pub fn specular_power_bits(shininess: f32) -> u32 {
    if shininess.fract() == 0.0 && (1.0..=4096.0).contains(&shininess) {
        u32::BITS - (shininess as u32).leading_zeros()
    } else {
        0
    }
}

impl LightingUniforms {
    /// The block for a frame of a volume placed by `geometry`, seen by `camera`, its
    /// TF table baked for steps of `table_step_voxels`. Fails where the key light
    /// cannot be cached: a point light inside the volume's bounding sphere with a
    /// shadow map or deep shadow map.
    pub fn new(
        settings: &RenderSettings,
        geometry: &VolumeGeometry,
        camera: &CameraBasis,
        table_step_voxels: f32,
    ) -> Result<Self, SceneError> {
        let l = &settings.lighting;
        let scene_from_world = geometry.scene_from_world;
        let scale = scene_from_world.transform_vector3(Vec3::X).length();
        let mut lights = [GpuLight::zeroed(); MAX_LIGHTS];
        for (out, light) in lights.iter_mut().zip(&l.lights) {
            let [r, g, b] = light.radiance();
            let (vector, size) = match *light {
                Light::Directional {
                    direction,
                    angular_radius_deg,
                    ..
                } => {
                    let towards = -scene_from_world
                        .transform_vector3(Vec3::from(direction))
                        .normalize();
                    (towards.extend(0.0), angular_radius_deg.to_radians().tan())
                }
                Light::Point {
                    position, radius, ..
                } => (
                    scene_from_world
                        .transform_point3(Vec3::from(position))
                        .extend(1.0),
                    radius * scale,
                ),
                Light::Headlight { .. } => ((-camera.forward).extend(0.0), 0.0),
            };
            *out = GpuLight {
                vector: vector.to_array(),
                radiance: [r, g, b, size],
            };
        }
        let tex_from_scene = geometry.tex_from_scene();
        let dims = Vec3::new(
            geometry.dims[0] as f32,
            geometry.dims[1] as f32,
            geometry.dims[2] as f32,
        );
        let downsample = l.shadow_volume_downsample.max(1);
        let sv_dims = geometry.dims.map(|n| n.div_ceil(downsample).max(1));
        let sv_dims_f = Vec3::new(sv_dims[0] as f32, sv_dims[1] as f32, sv_dims[2] as f32);
        let mut u = Self {
            lights,
            scene_from_tex: geometry.scene_from_tex.to_cols_array_2d(),
            light_count: l.light_count(),
            two_sided: u32::from(l.two_sided),
            soft_samples: l.soft_samples.max(1),
            shadow_skip: u32::from(
                settings.skip
                    && matches!(
                        settings.mode.classify_by(),
                        ClassifyBy::Opacity | ClassifyBy::OpacityOrIsovalues
                    ),
            ),
            ambient: l.ambient,
            diffuse: l.diffuse,
            specular: l.specular,
            shininess: l.shininess,
            gradient_threshold: l.gradient_threshold,
            shadow_step_voxels: l.shadow_step_voxels,
            // A per-voxel opacity o is 1 − (1 − o)^Δ for the table's step of Δ voxels.
            opaque_alpha: 1.0 - (1.0 - l.opaque_threshold).powf(table_step_voxels),
            colored_shadows: l.colored_shadows,
            light_origin: [0.0; 3],
            light_perspective: 0,
            light_u: [1.0, 0.0, 0.0],
            light_extent: 1.0,
            light_v: [0.0, 1.0, 0.0],
            map_size: l.shadow_map_size,
            light_w: [0.0, 0.0, 1.0],
            dsm_keys: l.dsm_keys,
            shadow_volume_scale: (dims / (sv_dims_f * downsample as f32)).to_array(),
            pcf_radius: l.pcf_radius,
            shadow_volume_dims: sv_dims,
            sweep_axis: 0,
            shadow_volume_downsample: downsample as f32,
            map_bias: 0.0,
            dsm_epsilon: l.dsm_epsilon,
            opaque_bias_voxels: l.shadow_bias_voxels,
            ao_bias: match l.ambient_occlusion {
                crate::AmbientOcclusion::Dao => l.dao.bias,
                _ => l.lao.bias,
            },
            ao_bleeding: l.dao.color_bleeding,
            global_bias: l.global_light.bias,
            table_step_voxels,
            // Point g sits at voxel g · step + ⌊(step − 1) / 2⌋, texture position
            // (g · step + ⌊(step − 1) / 2⌋ + ½) / dims (LocalHistograms).
            dao_grid_scale: (dims / l.dao.grid_step.max(1) as f32).to_array(),
            dao_grid_offset: ((l.dao.grid_step.max(1) - 1) / 2) as f32
                / l.dao.grid_step.max(1) as f32
                + 0.5 / l.dao.grid_step.max(1) as f32,
            // The mean is the renderer's to fill in from the map it holds.
            env_mean: [0.0; 3],
            env_intensity: l.environment.intensity,
            env_samples: l.environment.samples,
            env_sampling: u32::from(
                l.environment.sampling == crate::environment::SpecularSampling::Cone,
            ),
            env_gradient_shininess: u32::from(l.environment.shininess_from_gradient),
            env_cone_alpha: if l.environment.enabled
                && l.environment.sampling == crate::environment::SpecularSampling::Cone
            {
                crate::environment::cone_blend_alpha(l.shininess)
            } else {
                0.0
            },
            light_map_scattering: l.light_map.scattering,
            light_map_spread: l.light_map.blur_deg.to_radians().tan(),
            _lm_pad0: 0,
            _lm_pad1: 0,
        };
        if u.light_count > 0 {
            let key = u.lights[0];
            u.set_key_light_view(&key, tex_from_scene, dims, l.shadow_bias_voxels, settings)?;
        }
        Ok(u)
    }

    fn set_key_light_view(
        &mut self,
        key: &GpuLight,
        tex_from_scene: Mat4,
        dims: Vec3,
        bias_voxels: f32,
        settings: &RenderSettings,
    ) -> Result<(), SceneError> {
        let centre = Vec3::splat(0.5);
        let m3 = Mat3::from_mat4(tex_from_scene);
        let v = Vec3::new(key.vector[0], key.vector[1], key.vector[2]);
        let w = if key.vector[3] > 0.5 {
            let p = tex_from_scene.transform_point3(v);
            let d = (centre - p).length();
            if d <= COVER_RADIUS {
                if matches!(
                    settings.lighting.shadows,
                    crate::ShadowMode::Map | crate::ShadowMode::Deep
                ) {
                    return Err(SceneError::Settings(
                        "a shadow map needs the point light outside the volume's bounding \
                         sphere; move it out or use the rays or volume shadows"
                            .into(),
                    ));
                }
                return Ok(());
            }
            self.light_perspective = 1;
            self.light_origin = p.to_array();
            self.light_extent = COVER_RADIUS / (d * d - COVER_RADIUS * COVER_RADIUS).sqrt();
            (centre - p) / d
        } else {
            // The light travels against `vector`.
            let w = -(m3 * v).normalize();
            self.light_perspective = 0;
            self.light_origin = (centre - COVER_RADIUS * w).to_array();
            self.light_extent = COVER_RADIUS;
            // The sweep's axis: the one the light travels most along, in shadow voxels.
            let travel = w * dims / self.shadow_volume_downsample;
            let a = travel.abs();
            self.sweep_axis = if a.x >= a.y && a.x >= a.z {
                0
            } else if a.y >= a.z {
                1
            } else {
                2
            };
            w
        };
        let (lu, lv) = perpendicular_basis(w);
        self.light_u = lu.to_array();
        self.light_v = lv.to_array();
        self.light_w = w.to_array();
        self.map_bias = bias_voxels / (w * dims).length();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_shininesses_are_taken_by_as_many_squarings_as_they_have_bits() {
        for (shininess, bits) in [
            (1.0, 1),
            (2.0, 2),
            (7.0, 3),
            (16.0, 5),
            (40.0, 6),
            (255.0, 8),
            (4096.0, 13),
            (12.5, 0),
            (0.5, 0),
            (4097.0, 0),
            (f32::NAN, 0),
        ] {
            assert_eq!(specular_power_bits(shininess), bits, "{shininess}");
        }
    }
}
