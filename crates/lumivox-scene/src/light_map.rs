//! 3D light maps for translucency (Kniss, Premože, Hansen & Ebert 2002; tutorial,
//! Rezk-Salama's part, "Light Maps" and "Translucency").
//!
//! The key light is swept slice by slice through a volume at the shadow volume's
//! resolution, in the order the light meets the slices (as the shadow-volume sweep,
//! `shadow_volume_sweep.wgsl`). Each voxel p of slice k looks back one slice to q
//! and carries two lights:
//!
//! * direct: T_d(p) = T_d(q) · exp(−τ(p → q)), the shadow volume's transmittance;
//! * indirect, forward-scattered light: I(p) = B_r[I](q) · exp(−τ_i(p → q)), the
//!   previous slice blurred over a disc of radius r = tan(θ_blur) · |p − q| (the
//!   cone light spreads into per slice), attenuated by the chromatic extinction
//!   τ_i,c = τ · (1 − s · c_c), with c the TF colour and s the scattering share:
//!   light of the material's colour goes deeper, so it bleeds through thin parts
//!   and takes their colour.
//!
//! A sample is lit by L = mix(T_d, I, s): s = 0 is the plain shadow volume.

use serde::{Deserialize, Serialize};

use crate::SceneError;

/// Widest blur cone, degrees.
pub const MAX_BLUR_DEG: f32 = 60.0;

/// The light map's settings (`Lighting::light_map`), used with
/// `Illumination::Lightmap`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightMap {
    /// s ∈ [0, 1]: how much of the light scatters forwards (0: shadows only).
    pub scattering: f32,
    /// θ_blur: the half-angle of the cone the indirect light spreads into.
    pub blur_deg: f32,
}

impl Default for LightMap {
    fn default() -> Self {
        Self {
            scattering: 0.7,
            blur_deg: 25.0,
        }
    }
}

impl LightMap {
    pub fn validate(&self) -> Result<(), SceneError> {
        if !(0.0..=1.0).contains(&self.scattering) {
            return Err(SceneError::Settings(format!(
                "light map scattering {} must be in [0, 1]",
                self.scattering
            )));
        }
        if !(0.0..=MAX_BLUR_DEG).contains(&self.blur_deg) {
            return Err(SceneError::Settings(format!(
                "light map blur_deg {} must be in [0, {MAX_BLUR_DEG}]",
                self.blur_deg
            )));
        }
        Ok(())
    }
}
