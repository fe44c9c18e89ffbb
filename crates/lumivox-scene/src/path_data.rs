//! The path tracer's uniform block (`shaders/common/path_bindings.wgsl`).

use bytemuck::{Pod, Zeroable};

use crate::RenderSettings;
use crate::environment_sampling::EnvironmentImportance;

/// `PathUniforms` in WGSL.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct PathUniforms {
    /// g of the Henyey–Greenstein phase function.
    pub anisotropy: f32,
    pub max_bounces: u32,
    pub roulette_bounces: u32,
    /// 1: the environment lights the medium (next-event estimation and escaping
    /// paths, combined by multiple importance sampling).
    pub environment: u32,
    /// The environment's radiance scale.
    pub env_intensity: f32,
    /// The environment's importance grid (`EnvironmentImportance`).
    pub env_grid_w: u32,
    pub env_grid_h: u32,
    /// 1 / Δ: σ_t = −ln(1 − α) / Δ per voxel for the table's opacities α.
    pub sigma_per_depth: f32,
}

impl PathUniforms {
    /// The block for a frame of `settings` whose table opacities are for steps of
    /// `table_step_voxels`, with `importance` the environment's (if any).
    pub fn new(
        settings: &RenderSettings,
        table_step_voxels: f32,
        importance: Option<&EnvironmentImportance>,
    ) -> Self {
        let p = &settings.path_tracing;
        let env = &settings.lighting.environment;
        let (w, h) = importance.map_or((1, 1), |i| (i.width, i.height));
        Self {
            anisotropy: p.anisotropy,
            max_bounces: p.max_bounces,
            roulette_bounces: p.roulette_bounces,
            environment: u32::from(env.enabled && importance.is_some()),
            env_intensity: env.intensity,
            env_grid_w: w,
            env_grid_h: h,
            sigma_per_depth: 1.0 / table_step_voxels.max(1e-6),
        }
    }
}

/// `McIsoUniforms` in WGSL (`shaders/mc_iso.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct McIsoUniforms {
    pub secondary: u32,
    pub max_events: u32,
    pub squared_absorption: u32,
    pub _pad0: u32,
    pub translucency: f32,
    pub absorption: f32,
    pub lobe_exponent: f32,
    pub _pad1: f32,
}

impl McIsoUniforms {
    pub fn new(mc: &crate::mc_iso::McIso) -> Self {
        Self {
            secondary: mc.secondary,
            max_events: mc.max_events,
            squared_absorption: u32::from(mc.squared_absorption),
            _pad0: 0,
            translucency: mc.translucency,
            absorption: mc.absorption,
            lobe_exponent: mc.lobe_exponent,
            _pad1: 0.0,
        }
    }
}
