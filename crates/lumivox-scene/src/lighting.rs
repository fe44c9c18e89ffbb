//! Local illumination and shadows: which lights, how samples are shaded, and how
//! light is attenuated on its way to them (tutorial, "Light Interaction").
//!
//! - Shading: Blinn–Phong on the gradient of the normalised scalar; the directional
//!   terms are weighted by the gradient magnitude, so that homogeneous regions get a
//!   flat (still lit and shadowed) colour instead of sparkling noise.
//! - Shadows ([`ShadowMode`]): shadow rays per sample (semi-transparent or opaque),
//!   or one of three caches of the light's transmittance built once per light, TF
//!   and volume: a shadow volume (Behrens & Ratering 1998), a shadow map (Williams
//!   1978) and a deep shadow map (Lokovic & Veach 2000; on the GPU as in Hadwiger et
//!   al. 2006).
//!
//! In JSON (`settings.lighting` of a scene):
//! ```json
//! "lighting": { "shading": "phong", "shadows": "deep",
//!   "lights": [ { "kind": "directional", "direction": [-0.4, -1, -0.6] },
//!               { "kind": "point", "position": [0, 300, 0], "color": [1, 0.9, 0.8],
//!                 "intensity": 0.5, "radius": 20 },
//!               { "kind": "headlight", "intensity": 0.3 } ] }
//! ```

use serde::{Deserialize, Serialize};

use crate::SceneError;
use crate::environment::EnvironmentLight;
use crate::global_light::GlobalLight;
use crate::occlusion::{AmbientOcclusion, DynamicOcclusion, LocalOcclusion};

/// Most lights a frame may have.
pub const MAX_LIGHTS: usize = 4;
/// Most key (depth, transmittance) pairs per deep-shadow-map texel.
pub const MAX_DSM_KEYS: u32 = 16;
/// Most light samples per shadow query (soft shadows).
pub const MAX_SOFT_SAMPLES: u32 = 64;
/// Widest light the shadow-volume sweep takes, in degrees of angular radius: the
/// sweep axis is the light's main axis, at least 35° from the slices, so every disc
/// direction still crosses them forwards.
pub const MAX_SWEEP_ANGLE_DEG: f32 = 30.0;

/// A light source. Colours are linear RGB, scaled by `intensity`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Light {
    /// Parallel light travelling along `direction` (world space, towards the scene).
    /// `angular_radius_deg` > 0 makes it a disc seen under that angle (soft shadows).
    Directional {
        direction: [f32; 3],
        #[serde(default = "white")]
        color: [f32; 3],
        #[serde(default = "unit")]
        intensity: f32,
        #[serde(default)]
        angular_radius_deg: f32,
    },
    /// Light from `position` (world space, mm), no fall-off. `radius` > 0 (mm) makes
    /// it a sphere (soft shadows).
    Point {
        position: [f32; 3],
        #[serde(default = "white")]
        color: [f32; 3],
        #[serde(default = "unit")]
        intensity: f32,
        #[serde(default)]
        radius: f32,
    },
    /// A directional light that travels along the view direction, from the camera.
    Headlight {
        #[serde(default = "white")]
        color: [f32; 3],
        #[serde(default = "unit")]
        intensity: f32,
    },
}

fn white() -> [f32; 3] {
    [1.0; 3]
}

fn unit() -> f32 {
    1.0
}

impl Light {
    pub fn directional(direction: [f32; 3]) -> Self {
        Self::Directional {
            direction,
            color: white(),
            intensity: 1.0,
            angular_radius_deg: 0.0,
        }
    }

    pub fn point(position: [f32; 3]) -> Self {
        Self::Point {
            position,
            color: white(),
            intensity: 1.0,
            radius: 0.0,
        }
    }

    pub fn headlight() -> Self {
        Self::Headlight {
            color: white(),
            intensity: 1.0,
        }
    }

    /// Colour × intensity.
    pub fn radiance(&self) -> [f32; 3] {
        let (c, i) = match *self {
            Self::Directional {
                color, intensity, ..
            }
            | Self::Point {
                color, intensity, ..
            }
            | Self::Headlight { color, intensity } => (color, intensity),
        };
        c.map(|c| c * i)
    }

    /// Parses the CLI's `dir:X,Y,Z[:R,G,B[:INTENSITY[:ANGLE_DEG]]]`,
    /// `point:X,Y,Z[:R,G,B[:INTENSITY[:RADIUS]]]` or `headlight[:R,G,B[:INTENSITY]]`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut parts = text.split(':');
        let kind = parts.next().unwrap_or_default();
        // An empty field keeps its default: `headlight::0.3`.
        let triple = |s: Option<&str>, what: &str| -> Result<Option<[f32; 3]>, String> {
            let Some(s) = s.filter(|s| !s.is_empty()) else {
                return Ok(None);
            };
            let v: Vec<f32> = s
                .split(',')
                .map(|x| x.trim().parse::<f32>())
                .collect::<Result<_, _>>()
                .map_err(|e| format!("{what} {s:?} in light {text:?}: {e}"))?;
            <[f32; 3]>::try_from(v)
                .map(Some)
                .map_err(|_| format!("{what} {s:?} in light {text:?} needs three numbers"))
        };
        let scalar = |s: Option<&str>, what: &str| -> Result<Option<f32>, String> {
            s.filter(|s| !s.is_empty())
                .map(|s| {
                    s.trim()
                        .parse::<f32>()
                        .map_err(|e| format!("{what} {s:?} in light {text:?}: {e}"))
                })
                .transpose()
        };
        let light = match kind {
            "dir" | "directional" => {
                let direction = triple(parts.next(), "direction")?
                    .ok_or_else(|| format!("light {text:?}: dir:X,Y,Z needs a direction"))?;
                Self::Directional {
                    direction,
                    color: triple(parts.next(), "colour")?.unwrap_or(white()),
                    intensity: scalar(parts.next(), "intensity")?.unwrap_or(1.0),
                    angular_radius_deg: scalar(parts.next(), "angular radius")?.unwrap_or(0.0),
                }
            }
            "point" => {
                let position = triple(parts.next(), "position")?
                    .ok_or_else(|| format!("light {text:?}: point:X,Y,Z needs a position"))?;
                Self::Point {
                    position,
                    color: triple(parts.next(), "colour")?.unwrap_or(white()),
                    intensity: scalar(parts.next(), "intensity")?.unwrap_or(1.0),
                    radius: scalar(parts.next(), "radius")?.unwrap_or(0.0),
                }
            }
            "headlight" => Self::Headlight {
                color: triple(parts.next(), "colour")?.unwrap_or(white()),
                intensity: scalar(parts.next(), "intensity")?.unwrap_or(1.0),
            },
            other => {
                return Err(format!(
                    "unknown light kind {other:?} (dir:X,Y,Z, point:X,Y,Z, headlight)"
                ));
            }
        };
        if parts.next().is_some() {
            return Err(format!("light {text:?} has too many ':' fields"));
        }
        Ok(light)
    }

    fn validate(&self) -> Result<(), SceneError> {
        let finite3 = |v: [f32; 3]| v.iter().all(|x| x.is_finite());
        let ok = match *self {
            Self::Directional {
                direction,
                color,
                intensity,
                angular_radius_deg,
            } => {
                finite3(direction)
                    && glam::Vec3::from(direction).length() > 0.0
                    && (0.0..45.0).contains(&angular_radius_deg)
                    && finite3(color)
                    && intensity.is_finite()
            }
            Self::Point {
                position,
                color,
                intensity,
                radius,
            } => {
                finite3(position)
                    && radius.is_finite()
                    && radius >= 0.0
                    && finite3(color)
                    && intensity.is_finite()
            }
            Self::Headlight { color, intensity } => finite3(color) && intensity.is_finite(),
        };
        let non_negative = self.radiance().iter().all(|c| *c >= 0.0);
        if ok && non_negative {
            Ok(())
        } else {
            Err(SceneError::Settings(format!(
                "light {self:?}: finite values, a non-zero direction, non-negative colour \
                 and intensity, angular radius in [0, 45) degrees, radius ≥ 0"
            )))
        }
    }
}

/// Whether samples are lit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shading {
    /// Emission–absorption only (isosurfaces keep their fixed headlight shading).
    #[default]
    None,
    /// Blinn–Phong with the frame's lights, in every compositing mode (DVR, iso, hybrid).
    Phong,
}

/// How the gradient, the normal of shading, is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GradientFilter {
    /// Central differences, one voxel apart (6 fetches).
    #[default]
    Central,
    /// The 3×3×3 Sobel operator (smoother; 26 fetches).
    Sobel,
}

/// How light reaches a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShadowMode {
    /// Unattenuated light.
    #[default]
    None,
    /// A shadow ray per sample and light, accumulating (coloured) transmittance.
    Rays,
    /// A shadow ray per sample and light that stops at the first opaque sample.
    RaysOpaque,
    /// Transmittance cached in a 3D texture (Behrens & Ratering).
    Volume,
    /// First-hit depth from the light, filtered by percentage closer filtering.
    Map,
    /// Piecewise-linear transmittance per texel from the light (Lokovic & Veach).
    Deep,
}

impl ShadowMode {
    pub const ALL: [ShadowMode; 6] = [
        Self::None,
        Self::Rays,
        Self::RaysOpaque,
        Self::Volume,
        Self::Map,
        Self::Deep,
    ];

    /// The id the WGSL kernels know the mode by (`override SHADOWS`).
    pub fn shader_id(self) -> u32 {
        match self {
            Self::None => 0,
            Self::Rays => 1,
            Self::RaysOpaque => 2,
            Self::Volume => 3,
            Self::Map => 4,
            Self::Deep => 5,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Rays => "rays",
            Self::RaysOpaque => "rays-opaque",
            Self::Volume => "volume",
            Self::Map => "map",
            Self::Deep => "deep",
        }
    }

    /// Whether the mode reads a cache built per light, TF and volume.
    pub fn is_cached(self) -> bool {
        matches!(self, Self::Volume | Self::Map | Self::Deep)
    }
}

impl std::str::FromStr for ShadowMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!("unknown shadow mode {s:?} (none, rays, rays-opaque, volume, map, deep)")
            })
    }
}

/// How the shadow volume is filled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShadowVolumeBuild {
    /// Sweep for directional lights up to [`MAX_SWEEP_ANGLE_DEG`] (and the headlight),
    /// rays for point lights and wider ones.
    #[default]
    Auto,
    /// Slice by slice away from the light, each slice attenuating the one before
    /// (directional lights only).
    Sweep,
    /// A shadow ray from every voxel.
    Rays,
}

/// Everything about light in a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Lighting {
    pub shading: Shading,
    /// At most [`MAX_LIGHTS`].
    pub lights: Vec<Light>,
    pub gradient: GradientFilter,
    /// Read gradients from a volume computed once per volume (one fetch per sample
    /// instead of 6 or 26).
    pub precomputed_gradients: bool,
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
    pub shininess: f32,
    /// Light surfaces seen from behind as if from the front.
    pub two_sided: bool,
    /// Gradient magnitude (normalised value per voxel) from which a sample is fully
    /// shaded; with weaker gradients the directional terms fade to a flat, still lit
    /// and shadowed colour. 0: always fully shaded.
    pub gradient_threshold: f32,
    pub shadows: ShadowMode,
    /// Step of shadow rays and of cache construction, in voxels. The deep shadow map
    /// interpolates transmittance linearly between steps, so steps much longer than
    /// the primary rays' show as faint bands where its depth grid and a surface meet
    /// at a slant.
    pub shadow_step_voxels: f32,
    /// Opacity (per opacity unit of the TF) that stops an opaque shadow ray and marks
    /// the first hit of a shadow map.
    pub opaque_threshold: f32,
    /// Light samples per shadow query for lights with a size (soft shadows), in the
    /// ray and shadow-volume modes.
    pub soft_samples: u32,
    /// 0: grey shadows; up to 1: light through coloured material takes its colour
    /// (per-channel extinction σ_c = σ · (1 + b · (mean(c) − c_c))).
    pub colored_shadows: f32,
    /// The shadow volume's voxels are this many volume voxels on a side (1, 2, 4).
    pub shadow_volume_downsample: u32,
    pub shadow_volume_build: ShadowVolumeBuild,
    /// Texels on a side of the shadow map and of the deep shadow map.
    pub shadow_map_size: u32,
    /// Percentage-closer filtering over a box of (2r + 1)² texels, its edges weighted
    /// by coverage (0: bilinear over 4 texels).
    pub pcf_radius: u32,
    /// Self-shadowing offset of the opaque modes (opaque shadow rays and the shadow
    /// map), in voxels: an opaque hit must be this far beyond a sample to shadow it,
    /// so that samples just inside an opaque surface are not shadowed by it.
    pub shadow_bias_voxels: f32,
    /// Key (depth, transmittance) pairs per deep-shadow-map texel, at most [`MAX_DSM_KEYS`].
    pub dsm_keys: u32,
    /// Largest error of the deep shadow map's piecewise-linear transmittance.
    pub dsm_epsilon: f32,
    /// The ambient light: constant, or local ambient occlusion from a map.
    pub ambient_occlusion: AmbientOcclusion,
    /// Local ambient occlusion's settings (read with `ambient_occlusion: "lao"`).
    pub lao: LocalOcclusion,
    /// Dynamic ambient occlusion's settings (read with `ambient_occlusion: "dao"`).
    pub dao: DynamicOcclusion,
    /// Global light propagation of the key light (Hernell et al. 2008): its
    /// samples' light from the in-scattering map instead of shadows.
    pub global_light: GlobalLight,
    /// Environment light on shaded samples (the map: `Renderer::set_environment`).
    pub environment: EnvironmentLight,
    /// The 3D light map of `Illumination::Lightmap` (translucency).
    pub light_map: crate::light_map::LightMap,
}

impl Default for Lighting {
    fn default() -> Self {
        Self {
            shading: Shading::None,
            lights: vec![Light::headlight()],
            gradient: GradientFilter::Central,
            precomputed_gradients: true,
            ambient: 0.15,
            diffuse: 0.75,
            specular: 0.3,
            shininess: 40.0,
            two_sided: true,
            gradient_threshold: 0.01,
            shadows: ShadowMode::None,
            shadow_step_voxels: 0.5,
            opaque_threshold: 0.5,
            soft_samples: 8,
            colored_shadows: 0.0,
            shadow_volume_downsample: 2,
            shadow_volume_build: ShadowVolumeBuild::Auto,
            shadow_map_size: 512,
            pcf_radius: 0,
            shadow_bias_voxels: 2.0,
            dsm_keys: 8,
            dsm_epsilon: 0.02,
            ambient_occlusion: AmbientOcclusion::None,
            lao: LocalOcclusion::default(),
            dao: DynamicOcclusion::default(),
            global_light: GlobalLight::default(),
            environment: EnvironmentLight::default(),
            light_map: crate::light_map::LightMap::default(),
        }
    }
}

impl Lighting {
    /// The lights' kinds, sizes and numbers must be usable, shadows need shading and a
    /// light to cast them, and the caches need sizes the GPU can hold (checked again
    /// against the device's limits by the renderer).
    pub fn validate(&self) -> Result<(), SceneError> {
        let err = |m: String| Err(SceneError::Settings(m));
        if self.lights.len() > MAX_LIGHTS {
            return err(format!(
                "{} lights; at most {MAX_LIGHTS}",
                self.lights.len()
            ));
        }
        for light in &self.lights {
            light.validate()?;
        }
        for (name, v) in [
            ("ambient", self.ambient),
            ("diffuse", self.diffuse),
            ("specular", self.specular),
            ("gradient_threshold", self.gradient_threshold),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return err(format!("lighting {name} {v} must be finite and ≥ 0"));
            }
        }
        if !(self.shininess >= 1.0 && self.shininess <= 4096.0) {
            return err(format!("shininess {} must be in [1, 4096]", self.shininess));
        }
        if self.shadows != ShadowMode::None {
            if self.shading == Shading::None {
                return err(format!(
                    "shadows {} need shading (--shading phong)",
                    self.shadows.name()
                ));
            }
            if self.lights.is_empty() {
                return err("shadows need a light (--light dir:X,Y,Z)".into());
            }
        }
        if !(self.shadow_step_voxels >= 0.1 && self.shadow_step_voxels <= 16.0) {
            return err(format!(
                "shadow_step_voxels {} must be in [0.1, 16]",
                self.shadow_step_voxels
            ));
        }
        if !(self.opaque_threshold > 0.0 && self.opaque_threshold <= 1.0) {
            return err(format!(
                "opaque_threshold {} must be in (0, 1]",
                self.opaque_threshold
            ));
        }
        if !(1..=MAX_SOFT_SAMPLES).contains(&self.soft_samples) {
            return err(format!(
                "soft_samples {} must be in 1..={MAX_SOFT_SAMPLES}",
                self.soft_samples
            ));
        }
        if !(0.0..=1.0).contains(&self.colored_shadows) {
            return err(format!(
                "colored_shadows {} must be in [0, 1]",
                self.colored_shadows
            ));
        }
        if ![1, 2, 4].contains(&self.shadow_volume_downsample) {
            return err(format!(
                "shadow_volume_downsample {} must be 1, 2 or 4",
                self.shadow_volume_downsample
            ));
        }
        if !(16..=4096).contains(&self.shadow_map_size) {
            return err(format!(
                "shadow_map_size {} must be in 16..=4096",
                self.shadow_map_size
            ));
        }
        if self.pcf_radius > 4 {
            return err(format!("pcf_radius {} must be at most 4", self.pcf_radius));
        }
        if !(self.shadow_bias_voxels.is_finite() && self.shadow_bias_voxels >= 0.0) {
            return err(format!(
                "shadow_bias_voxels {} must be ≥ 0",
                self.shadow_bias_voxels
            ));
        }
        if !(2..=MAX_DSM_KEYS).contains(&self.dsm_keys) {
            return err(format!(
                "dsm_keys {} must be in 2..={MAX_DSM_KEYS}",
                self.dsm_keys
            ));
        }
        if !(self.dsm_epsilon > 0.0 && self.dsm_epsilon < 1.0) {
            return err(format!(
                "dsm_epsilon {} must be in (0, 1)",
                self.dsm_epsilon
            ));
        }
        if self.environment.enabled {
            self.environment.validate()?;
        }
        self.light_map.validate()?;
        if self.global_light.enabled {
            self.global_light.validate()?;
            if self.lights.is_empty() {
                return err("global light needs a light (--light dir:X,Y,Z or point:X,Y,Z)".into());
            }
            if self.shadows.is_cached() {
                return err(format!(
                    "global light already shadows the key light; use shadows none or rays, not {}",
                    self.shadows.name()
                ));
            }
        }
        match self.ambient_occlusion {
            AmbientOcclusion::Lao => self.lao.validate()?,
            AmbientOcclusion::Dao => self.dao.validate()?,
            AmbientOcclusion::None => {}
        }
        if self.shadows.is_cached() && self.shadow_volume_build == ShadowVolumeBuild::Sweep {
            match self.lights[0] {
                Light::Point { .. } => {
                    return err(
                        "the shadow-volume sweep needs a directional light first in `lights` \
                         (use shadow_volume_build \"rays\" for a point light)"
                            .into(),
                    );
                }
                Light::Directional {
                    angular_radius_deg, ..
                } if angular_radius_deg > MAX_SWEEP_ANGLE_DEG => {
                    return err(format!(
                        "the shadow-volume sweep takes lights up to {MAX_SWEEP_ANGLE_DEG}° in \
                         angular radius, not {angular_radius_deg}° (use shadow_volume_build \
                         \"rays\")"
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// How many lights the frame lights with: the first [`MAX_LIGHTS`] (the
    /// kernels' `light_count` and their `LIGHT_COUNT` constant).
    pub fn light_count(&self) -> u32 {
        self.lights.len().min(MAX_LIGHTS) as u32
    }

    /// Whether any light is a point light (else every light is a direction, and the
    /// kernels are built without the point-light code: `POINT_LIGHTS`).
    pub fn has_point_lights(&self) -> bool {
        self.lights.iter().any(|l| matches!(l, Light::Point { .. }))
    }

    /// Whether the shadow volume of this frame is built by the sweep.
    pub fn sweeps_shadow_volume(&self) -> bool {
        let sweepable = match self.lights.first() {
            Some(Light::Point { .. }) => false,
            Some(Light::Directional {
                angular_radius_deg, ..
            }) => *angular_radius_deg <= MAX_SWEEP_ANGLE_DEG,
            _ => true,
        };
        match self.shadow_volume_build {
            ShadowVolumeBuild::Auto => sweepable,
            ShadowVolumeBuild::Sweep => true,
            ShadowVolumeBuild::Rays => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lights_parse_from_the_command_line_form() {
        assert_eq!(
            Light::parse("dir:0,-1,0").unwrap(),
            Light::directional([0.0, -1.0, 0.0])
        );
        assert_eq!(
            Light::parse("point:1,2,3:1,0.5,0:2:4").unwrap(),
            Light::Point {
                position: [1.0, 2.0, 3.0],
                color: [1.0, 0.5, 0.0],
                intensity: 2.0,
                radius: 4.0
            }
        );
        assert_eq!(Light::parse("headlight").unwrap(), Light::headlight());
        assert_eq!(
            Light::parse("headlight::0.3").unwrap(),
            Light::Headlight {
                color: [1.0; 3],
                intensity: 0.3
            }
        );
        for bad in [
            "dir",
            "dir:1,2",
            "spot:1,2,3",
            "dir:1,2,3:1:2",
            "headlight:1,1,1:1:3",
        ] {
            assert!(Light::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn lighting_reads_from_json_and_is_validated() {
        let l: Lighting = serde_json::from_str(
            r#"{ "shading": "phong", "shadows": "rays-opaque",
                 "lights": [ { "kind": "directional", "direction": [0, -1, 0] },
                             { "kind": "point", "position": [0, 9, 0], "radius": 2 } ] }"#,
        )
        .unwrap();
        assert_eq!(l.shadows, ShadowMode::RaysOpaque);
        assert_eq!(l.lights.len(), 2);
        l.validate().unwrap();
        let no_shading = Lighting {
            shadows: ShadowMode::Rays,
            ..Lighting::default()
        };
        assert!(no_shading.validate().is_err());
        let sweep_point = Lighting {
            shading: Shading::Phong,
            shadows: ShadowMode::Volume,
            shadow_volume_build: ShadowVolumeBuild::Sweep,
            lights: vec![Light::point([0.0; 3])],
            ..Lighting::default()
        };
        assert!(sweep_point.validate().is_err());
        // A light wider than the sweep takes: refused for the sweep, rays under auto.
        let wide = |build| Lighting {
            shading: Shading::Phong,
            shadows: ShadowMode::Volume,
            shadow_volume_build: build,
            lights: vec![Light::Directional {
                direction: [0.0, -1.0, 0.0],
                color: [1.0; 3],
                intensity: 1.0,
                angular_radius_deg: 40.0,
            }],
            ..Lighting::default()
        };
        assert!(wide(ShadowVolumeBuild::Sweep).validate().is_err());
        let auto = wide(ShadowVolumeBuild::Auto);
        auto.validate().unwrap();
        assert!(!auto.sweeps_shadow_volume());
        assert!(Lighting::default().sweeps_shadow_volume());
        assert!(serde_json::from_str::<Lighting>(r#"{ "shadows": "soft" }"#).is_err());
    }
}
