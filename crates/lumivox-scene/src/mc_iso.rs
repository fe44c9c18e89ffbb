//! Monte-Carlo isosurface ray casting (Rezk-Salama 2007, "GPU-Based Monte-Carlo
//! Volume Raycasting"; tutorial, Rezk-Salama's part, "GPU Ray-Casting",
//! "Deferred Shading", "Scattering Pass", "Path Tracing").
//!
//! A primary ray per pixel and frame, through a random point of the pixel, finds
//! the first isosurface hit (the deferred G-buffer pass); a second pass shades it
//! with S secondary rays from the environment:
//!
//! * diffuse: D(n), the irradiance map at the normal;
//! * specular: the mean environment radiance over S directions drawn from the
//!   Phong lobe around the reflected view ray (θ = acos ξ₁^(1/(n+1)), φ = 2π ξ₂);
//! * scattering restricted to the isosurfaces: S paths enter through the surface
//!   into the transmissive lobe around −n (exponent m), travel with absorption to
//!   the next isosurface, scatter there into the lobe around their direction, and
//!   on leaving the volume sample the environment (a path out of events takes the
//!   irradiance around its last direction). Inside the outermost surface
//!   light keeps c^(a·d) of each channel after d voxels (c the surface colour, a
//!   the absorption), so white surfaces are clear and coloured ones tint the light.
//!   With `squared_absorption` the path instead stops at the next surface and
//!   takes T_in² · D(n), the tutorial's "absorption in = absorption out".
//!
//! The pixel is c_out = (1 − k_t) k_d c D + k_t c M + k_s S with M the paths' mean
//! and k_t the translucency. Frames accumulate, so P frames of S secondary rays are
//! the tutorial's P × S budgets (1 × 64, 8 × 8, 64 × 1).

use serde::{Deserialize, Serialize};

use crate::SceneError;

/// Most secondary rays per primary ray.
pub const MAX_SECONDARY: u32 = 256;
/// Most scattering events on isosurfaces per path.
pub const MAX_EVENTS: u32 = 16;

/// Monte-Carlo isosurface ray casting's settings (`RenderSettings::mc_iso`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct McIso {
    /// S: secondary rays per primary ray (per pixel and frame).
    pub secondary: u32,
    /// k_t ∈ [0, 1]: the share of the diffuse light that enters the surface and
    /// scatters inside.
    pub translucency: f32,
    /// a ≥ 0: light inside keeps c^(a·d) after d voxels.
    pub absorption: f32,
    /// m: the transmissive lobe's Phong exponent (higher: a narrower cone).
    pub lobe_exponent: f32,
    /// Scattering events on isosurfaces per path.
    pub max_events: u32,
    /// The tutorial's approximation: stop at the next surface and square the
    /// absorption, instead of tracing the path out.
    pub squared_absorption: bool,
}

impl Default for McIso {
    fn default() -> Self {
        Self {
            secondary: 8,
            translucency: 0.5,
            absorption: 0.05,
            lobe_exponent: 4.0,
            max_events: 4,
            squared_absorption: false,
        }
    }
}

impl McIso {
    pub fn validate(&self) -> Result<(), SceneError> {
        let err = |m: String| Err(SceneError::Settings(m));
        if !(1..=MAX_SECONDARY).contains(&self.secondary) {
            return err(format!(
                "mc-iso secondary rays {} must be in 1..={MAX_SECONDARY}",
                self.secondary
            ));
        }
        if !(0.0..=1.0).contains(&self.translucency) {
            return err(format!(
                "mc-iso translucency {} must be in [0, 1]",
                self.translucency
            ));
        }
        if !(self.absorption >= 0.0 && self.absorption <= 100.0) {
            return err(format!(
                "mc-iso absorption {} must be in [0, 100]",
                self.absorption
            ));
        }
        if !(self.lobe_exponent >= 0.0 && self.lobe_exponent <= 10000.0) {
            return err(format!(
                "mc-iso lobe_exponent {} must be in [0, 10000]",
                self.lobe_exponent
            ));
        }
        if !(1..=MAX_EVENTS).contains(&self.max_events) {
            return err(format!(
                "mc-iso max_events {} must be in 1..={MAX_EVENTS}",
                self.max_events
            ));
        }
        Ok(())
    }
}
