//! How a frame is illuminated, and the settings of the volumetric path tracer
//! (tutorial, Rezk-Salama's part, "Monte-Carlo Ray-Casting"; Pharr, Jakob &
//! Humphreys, *Physically Based Rendering*, ch. "Volume Scattering" and "Light
//! Transport II: Volume Rendering").
//!
//! The path tracer reads the transfer function as a heterogeneous medium: at a
//! sample of table opacity α (for a step of Δ voxels) the extinction per voxel is
//!     σ_t = −ln(1 − α) / Δ,
//! the same optical depth the emission–absorption ray caster composites, and the
//! single-scattering albedo is the TF colour c. Light scatters with the
//! Henyey–Greenstein phase function of anisotropy g. Distances are sampled by delta
//! tracking and shadow rays use ratio tracking, both against a piecewise-constant
//! majorant: per brick, σ of the largest opacity the TF gives any value in the
//! brick's min–max range, so empty bricks cost one step and thin ones few.
//!
//! Light units follow the ray caster's lit samples: a light of colour × intensity I
//! scatters I · c · α · f(θ) from a sample, with f = 4π p_HG the phase function
//! normalised to 1 for isotropic scattering (so a light's irradiance is 4π I). The
//! environment is radiance, so an albedo-1 medium in a uniform environment L shows L
//! (the white furnace).

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::SceneError;
use crate::environment::basis_around;
use crate::global_light::henyey_greenstein;

/// Which renderer lights the frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Illumination {
    /// The render mode's own ray casting, with the lighting settings.
    #[default]
    Raycast,
    /// Monte-Carlo path tracing of the TF's medium ([`PathTracing`]).
    Pathtrace,
    /// The key light from a 3D light map with forward-scattered, blurred light
    /// (`Lighting::light_map`; translucency).
    Lightmap,
    /// Monte-Carlo isosurface ray casting (iso mode; `RenderSettings::mc_iso`).
    McIso,
}

impl Illumination {
    pub const ALL: [Illumination; 4] =
        [Self::Raycast, Self::Pathtrace, Self::Lightmap, Self::McIso];

    pub fn name(self) -> &'static str {
        match self {
            Self::Raycast => "raycast",
            Self::Pathtrace => "pathtrace",
            Self::Lightmap => "lightmap",
            Self::McIso => "mc-iso",
        }
    }

    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|m| m.name()).collect();
                format!("unknown illumination {s:?} ({})", names.join(", "))
            })
    }

    /// Whether every frame is a Monte-Carlo estimate to be refined.
    pub fn is_stochastic(self) -> bool {
        matches!(self, Self::Pathtrace | Self::McIso)
    }
}

impl std::str::FromStr for Illumination {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::parse(s)
    }
}

/// Largest |g| of the path tracer's phase function.
pub const MAX_PHASE_ANISOTROPY: f32 = 0.95;
/// Most scattering events on a path.
pub const MAX_BOUNCES: u32 = 1024;

/// The path tracer's settings (`RenderSettings::path_tracing`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PathTracing {
    /// g of the Henyey–Greenstein phase function, in (−1, 1): 0 isotropic, > 0
    /// forwards.
    pub anisotropy: f32,
    /// Most scattering events on a path: 1 is single scattering.
    pub max_bounces: u32,
    /// Russian roulette from this many scattering events on: a path goes on with
    /// probability q = min(max throughput, 0.95) and its weight is divided by q.
    pub roulette_bounces: u32,
}

impl Default for PathTracing {
    fn default() -> Self {
        Self {
            anisotropy: 0.0,
            max_bounces: 64,
            roulette_bounces: 3,
        }
    }
}

impl PathTracing {
    pub fn validate(&self) -> Result<(), SceneError> {
        let err = |m: String| Err(SceneError::Settings(m));
        if self.anisotropy.is_nan() || self.anisotropy.abs() > MAX_PHASE_ANISOTROPY {
            return err(format!(
                "path tracing anisotropy (phase g) {} must be in [−{MAX_PHASE_ANISOTROPY}, {MAX_PHASE_ANISOTROPY}]",
                self.anisotropy
            ));
        }
        if !(1..=MAX_BOUNCES).contains(&self.max_bounces) {
            return err(format!(
                "path tracing max_bounces {} must be in 1..={MAX_BOUNCES}",
                self.max_bounces
            ));
        }
        Ok(())
    }
}

/// The Henyey–Greenstein density per steradian of the scattering angle with cosine
/// μ (between the propagation directions before and after).
pub fn henyey_greenstein_pdf(g: f32, mu: f32) -> f32 {
    henyey_greenstein(g, mu) / (4.0 * std::f32::consts::PI)
}

/// A direction scattered from the propagation direction `d` with density
/// [`henyey_greenstein_pdf`], from ξ ∈ [0, 1)², by inverting the CDF of μ:
///     μ = (1 + g² − ((1 − g²) / (1 − g + 2gξ₁))²) / (2g)   (μ = 1 − 2ξ₁ for g ≈ 0),
///     φ = 2π ξ₂.
pub fn sample_henyey_greenstein(g: f32, d: Vec3, xi1: f32, xi2: f32) -> Vec3 {
    let mu = if g.abs() < 1e-3 {
        1.0 - 2.0 * xi1
    } else {
        let s = (1.0 - g * g) / (1.0 - g + 2.0 * g * xi1);
        (1.0 + g * g - s * s) / (2.0 * g)
    }
    .clamp(-1.0, 1.0);
    let sin = (1.0 - mu * mu).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * xi2;
    let (t, b) = basis_around(d);
    sin * phi.cos() * t + sin * phi.sin() * b + mu * d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_directions_have_the_mean_cosine_g_and_unit_length() {
        let d = Vec3::new(0.3, -0.5, 0.8).normalize();
        for g in [-0.7f32, 0.0, 0.4, 0.9] {
            let n = 4096;
            let mut mean = 0.0f64;
            for k in 0..n {
                let (x, y) = crate::environment::hammersley(k, n);
                let w = sample_henyey_greenstein(g, d, x, y);
                assert!((w.length() - 1.0).abs() < 1e-4);
                mean += f64::from(w.dot(d));
            }
            let mean = mean / f64::from(n);
            // The mean cosine of the Henyey–Greenstein distribution is g.
            assert!((mean - f64::from(g)).abs() < 0.01, "g {g}: mean cos {mean}");
        }
    }

    #[test]
    fn the_density_integrates_to_one() {
        for g in [-0.5f32, 0.0, 0.8] {
            let n = 20000;
            let integral: f64 = (0..n)
                .map(|k| {
                    let mu = -1.0 + 2.0 * (k as f32 + 0.5) / n as f32;
                    f64::from(henyey_greenstein_pdf(g, mu)) * 2.0 / f64::from(n)
                })
                .sum::<f64>()
                * std::f64::consts::TAU;
            assert!((integral - 1.0).abs() < 1e-3, "g {g}: {integral}");
        }
    }

    #[test]
    fn names_round_trip_and_bad_settings_are_refused() {
        for m in Illumination::ALL {
            assert_eq!(Illumination::parse(m.name()), Ok(m));
        }
        assert!(Illumination::parse("radiosity").is_err());
        for bad in [
            PathTracing {
                anisotropy: 0.99,
                ..Default::default()
            },
            PathTracing {
                anisotropy: f32::NAN,
                ..Default::default()
            },
            PathTracing {
                max_bounces: 0,
                ..Default::default()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
        assert!(PathTracing::default().validate().is_ok());
    }
}
