//! How the renderer samples a multiresolution volume (tutorial, "Memory
//! Management": intrablock sampling, interblock interpolation, adaptive sampling;
//! Ljung, Lundström & Ynnerman 2006, "Multiresolution Interblock Interpolation in
//! Direct Volume Rendering").
//!
//! Each block holds e samples per axis at block-local positions (i + ½)/e, so its
//! samples end δ = 1/(2e) of a block short of each face (δ(l) = 1/2^(1+l) for the
//! tutorial's e = 2^l). Between the sample boundaries of neighbouring blocks lies the
//! interblock region. A value there is the normalised sum over the eight blocks
//! around the nearest block corner,
//!     φ(p) = Σ_b ω_b φ_b(p) / Σ_b ω_b,
//! with φ_b block b's sample at p clamped to its sample boundary, and ω_b the
//! product over the three axes of the weight of the edge that joins b to its
//! neighbour along that axis. An edge between a lower block i and an upper block j
//! with insets δ_i, δ_j (in voxels), at signed distance ρ from their common face,
//! gives j the weight e(ρ) and i the weight 1 − e(ρ):
//!
//! * minimum distance: e = C₀¹((ρ + δ_min) / (2 δ_min)), δ_min = min(δ_i, δ_j):
//!   the finer block's samples reach its face, the transition is the narrowest;
//! * boundary split: e = ½ C₀¹((ρ + δ_i)/δ_i) for ρ < 0, ½ + ½ C₀¹(ρ/δ_j) for ρ ≥ 0:
//!   each block blends over its own inset, meeting at ½ on the face;
//! * maximum distance: e = C₀¹((ρ + δ_i)/(δ_i + δ_j)): linear between the two
//!   sample boundaries, the widest and smoothest transition.
//!
//! Where both blocks have the same level all three are the linear interpolation
//! between their boundary samples, so a volume kept at one level samples exactly
//! like a trilinear texture of that level. Intrablock sampling (the nearest block
//! only) is kept for comparison: it shows seams at block faces.
//!
//! **Adaptive sampling.** A block at level l has samples 2^l voxels apart; the ray
//! caster then takes steps of min(2^l, `adaptive_steps`) × Δ in it, with the opacity
//! of the longer step, 1 − (1 − α)^k.

use serde::{Deserialize, Serialize};

use crate::SceneError;

/// Longest adaptive step, in base steps.
pub const MAX_ADAPTIVE_STEPS: u32 = 16;

/// How samples between blocks are reconstructed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BlockInterpolation {
    /// The nearest block only, clamped to its sample boundary (seams at faces).
    Intrablock,
    /// Interblock interpolation with the minimum-distance edge weight.
    MinimumDistance,
    /// Interblock interpolation with the boundary-split edge weight.
    BoundarySplit,
    /// Interblock interpolation with the maximum-distance edge weight.
    #[default]
    MaximumDistance,
}

impl BlockInterpolation {
    pub const ALL: [Self; 4] = [
        Self::Intrablock,
        Self::MinimumDistance,
        Self::BoundarySplit,
        Self::MaximumDistance,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Self::Intrablock => "intrablock",
            Self::MinimumDistance => "minimum-distance",
            Self::BoundarySplit => "boundary-split",
            Self::MaximumDistance => "maximum-distance",
        }
    }

    /// The shaders' `MULTIRES` constant for a multiresolution volume (0 is a plain
    /// volume texture).
    pub fn shader_id(self) -> u32 {
        match self {
            Self::Intrablock => 1,
            Self::MinimumDistance => 2,
            Self::BoundarySplit => 3,
            Self::MaximumDistance => 4,
        }
    }

    /// The weight of the upper block j of an edge at signed distance ρ (voxels)
    /// from the face it shares with the lower block i; δ_i, δ_j their insets in
    /// voxels. (Intrablock sampling takes the nearer block: 0 or 1.)
    pub fn edge_weight(self, rho: f32, delta_i: f32, delta_j: f32) -> f32 {
        let c = |x: f32| x.clamp(0.0, 1.0);
        match self {
            Self::Intrablock => {
                if rho >= 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            Self::MinimumDistance => {
                let d = delta_i.min(delta_j);
                c((rho + d) / (2.0 * d))
            }
            Self::BoundarySplit => {
                if rho < 0.0 {
                    0.5 * c((rho + delta_i) / delta_i)
                } else {
                    0.5 + 0.5 * c(rho / delta_j)
                }
            }
            Self::MaximumDistance => c((rho + delta_i) / (delta_i + delta_j)),
        }
    }
}

impl std::str::FromStr for BlockInterpolation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown block interpolation {s:?} (intrablock, minimum-distance, \
                 boundary-split, maximum-distance)"
                )
            })
    }
}

/// Multiresolution sampling (`RenderSettings::multires`); read only for volumes
/// uploaded from a multiresolution atlas.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MultiresSampling {
    pub interpolation: BlockInterpolation,
    /// Longest step in coarse blocks, in base steps (1: every block at Δ).
    pub adaptive_steps: u32,
}

impl Default for MultiresSampling {
    fn default() -> Self {
        Self {
            interpolation: BlockInterpolation::MaximumDistance,
            adaptive_steps: 4,
        }
    }
}

impl MultiresSampling {
    pub fn validate(&self) -> Result<(), SceneError> {
        if !(1..=MAX_ADAPTIVE_STEPS).contains(&self.adaptive_steps) {
            return Err(SceneError::Settings(format!(
                "multires.adaptive_steps {} must be in 1..={MAX_ADAPTIVE_STEPS}",
                self.adaptive_steps
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_levels_interpolate_linearly_and_weights_are_monotone() {
        for m in BlockInterpolation::ALL.into_iter().skip(1) {
            for k in 0..=20 {
                let rho = -2.0 + 4.0 * k as f32 / 20.0;
                let w = m.edge_weight(rho, 2.0, 2.0);
                assert!((w - ((rho + 2.0) / 4.0)).abs() < 1e-6, "{m:?} {rho} {w}");
            }
            // Coarse i (δ 8), fine j (δ 0.5): monotone from 0 to 1.
            let mut last = 0.0;
            for k in 0..=100 {
                let rho = -9.0 + 10.0 * k as f32 / 100.0;
                let w = m.edge_weight(rho, 8.0, 0.5);
                assert!(w >= last - 1e-6 && (0.0..=1.0).contains(&w));
                last = w;
            }
            assert_eq!(m.edge_weight(-8.0, 8.0, 0.5), 0.0);
            assert_eq!(m.edge_weight(0.5, 8.0, 0.5), 1.0);
        }
        let md = BlockInterpolation::MinimumDistance;
        assert_eq!(md.edge_weight(-0.5, 8.0, 0.5), 0.0);
        assert_eq!(
            BlockInterpolation::BoundarySplit.edge_weight(0.0, 8.0, 0.5),
            0.5
        );
        assert!("boundary-split".parse::<BlockInterpolation>().is_ok());
        assert!("x".parse::<BlockInterpolation>().is_err());
    }
}
