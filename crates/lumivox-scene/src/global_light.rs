//! Global light propagation by local piecewise integration (Hernell, Ljung &
//! Ynnerman 2008; tutorial, "Global Light Propagation").
//!
//! The key light's transmittance to every point is split at the points
//! s_{k+1} = s_k + L·l (l towards the light, L the segment length):
//!
//! * **local segments**: at every map voxel x, α_lp(x) = 1 − Π_n (1 − α_n) over the
//!   samples of the segment [x, x + L·l], at the map's resolution (stored as the
//!   RGB transmittance T_lp = 1 − α_lp, coloured by `colored_shadows`);
//! * **the shadow volume representation (SVR)**: at coarser points, the global
//!   opacity α_g(x) = 1 − Π_k (1 − α_lp(x + k·L·l)), one lookup per segment instead
//!   of one per sample;
//! * **direct light**: I_d(s0) = I0 (1 − α_g(s1)) (1 − α_lp(s0)), s1 = s0 + L·l: the
//!   segment at s0 at full resolution, the rest from the SVR;
//! * **in-scattering** over J directions ω_j with M samples s_m = s0 + m·(R_Ω/M)·ω_j,
//!   weighted by the phase function φ_j:
//!   I_s(s0) = Σ_j φ_j (1/M) Σ_m I_d(s_m) Π_{i<m} (1 − α(s_i)) / Σ_j φ_j.
//!
//! The ray caster lights each sample with I_bias + (1 − I_bias) I_s as the key
//! light's visibility: `g = (I_bias + (1 − I_bias) I_s) c α` without shading (plus
//! the ambient term), and in place of the key light's shadow with Phong.

use serde::{Deserialize, Serialize};

use crate::SceneError;
use crate::occlusion::{MAX_LAO_DIRECTIONS, Polyhedron};

/// Most samples per in-scattering direction.
pub const MAX_SCATTER_SAMPLES: u32 = 64;
/// Largest |g| of the Henyey–Greenstein phase function.
pub const MAX_ANISOTROPY: f32 = 0.9;

/// Global light propagation's settings (`Lighting::global_light`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GlobalLight {
    /// Light the key light's samples by global light propagation.
    pub enabled: bool,
    /// L, the local segment length in voxels of the finest axis (the tutorial
    /// measures 4–32).
    pub segment_voxels: f32,
    /// The SVR's voxels are this many volume voxels on a side (1..=16).
    pub svr_downsample: u32,
    /// J, in-scattering directions, 1..=64 (faces of a subdivided polyhedron).
    pub directions: u32,
    pub polyhedron: Polyhedron,
    /// M, samples per in-scattering direction.
    pub samples: u32,
    /// R_Ω, the in-scattering radius in voxels of the finest axis.
    pub radius_voxels: f32,
    /// g of the Henyey–Greenstein phase function: 0 isotropic, > 0 forwards
    /// (light keeps its direction, shadows stay sharper).
    pub anisotropy: f32,
    /// I_bias: the least light a sample gets.
    pub bias: f32,
    /// The segment and in-scattering maps at half the volume's resolution.
    pub half_resolution: bool,
    /// One in-scattering direction per frame, blended in, instead of all J at once.
    pub progressive: bool,
}

impl Default for GlobalLight {
    fn default() -> Self {
        Self {
            enabled: false,
            segment_voxels: 16.0,
            svr_downsample: 4,
            directions: 8,
            polyhedron: Polyhedron::Octahedron,
            samples: 8,
            radius_voxels: 8.0,
            anisotropy: 0.3,
            bias: 0.05,
            half_resolution: false,
            progressive: false,
        }
    }
}

impl GlobalLight {
    pub fn validate(&self) -> Result<(), SceneError> {
        let err = |m: String| Err(SceneError::Settings(m));
        if !(self.segment_voxels >= 1.0 && self.segment_voxels <= 128.0) {
            return err(format!(
                "global light segment_voxels {} must be in [1, 128]",
                self.segment_voxels
            ));
        }
        if !(1..=16).contains(&self.svr_downsample) {
            return err(format!(
                "global light svr_downsample {} must be in 1..=16",
                self.svr_downsample
            ));
        }
        if !(1..=MAX_LAO_DIRECTIONS).contains(&self.directions) {
            return err(format!(
                "global light directions {} must be in 1..={MAX_LAO_DIRECTIONS}",
                self.directions
            ));
        }
        if !(1..=MAX_SCATTER_SAMPLES).contains(&self.samples) {
            return err(format!(
                "global light samples {} must be in 1..={MAX_SCATTER_SAMPLES}",
                self.samples
            ));
        }
        if !(self.radius_voxels >= 0.5 && self.radius_voxels <= 256.0) {
            return err(format!(
                "global light radius_voxels {} must be in [0.5, 256]",
                self.radius_voxels
            ));
        }
        if self.anisotropy.is_nan() || self.anisotropy.abs() > MAX_ANISOTROPY {
            return err(format!(
                "global light anisotropy {} must be in [−{MAX_ANISOTROPY}, {MAX_ANISOTROPY}]",
                self.anisotropy
            ));
        }
        if !(0.0..=1.0).contains(&self.bias) {
            return err(format!("global light bias {} must be in [0, 1]", self.bias));
        }
        Ok(())
    }

    /// The segment and in-scattering maps' voxels for a volume of `dims`.
    pub fn map_dims(&self, dims: [u32; 3]) -> [u32; 3] {
        if self.half_resolution {
            dims.map(|n| n.div_ceil(2).max(1))
        } else {
            dims
        }
    }

    /// The SVR's voxels for a volume of `dims`.
    pub fn svr_dims(&self, dims: [u32; 3]) -> [u32; 3] {
        dims.map(|n| n.div_ceil(self.svr_downsample.max(1)).max(1))
    }
}

/// The Henyey–Greenstein phase function's shape, (1 − g²) / (1 + g² − 2g cos θ)^{3/2}
/// (4π times the normalised density: 1 on average over the sphere).
pub fn henyey_greenstein(g: f32, cos_theta: f32) -> f32 {
    (1.0 - g * g) / (1.0 + g * g - 2.0 * g * cos_theta).max(1e-6).powf(1.5)
}
