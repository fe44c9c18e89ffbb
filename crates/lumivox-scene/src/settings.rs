//! Per-frame render settings.

use lumivox_volume::ValueRange;
use serde::{Deserialize, Serialize};

use crate::SceneError;
use crate::lighting::Lighting;

/// How samples along a ray become a pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RenderMode {
    /// Emission–absorption direct volume rendering, composited front to back.
    #[default]
    Dvr,
    /// Maximum intensity projection.
    Mip,
    /// Minimum intensity projection.
    Minip,
    /// Average of the scalar along the ray, weighted by segment length.
    Avg,
    /// Shaded isosurfaces (`RenderSettings::isosurfaces`), first hit refined; several
    /// semi-transparent ones nest.
    Iso,
    /// Isosurfaces over unshaded DVR: behind each surface the DVR continues,
    /// weighted by (1 − surface opacity).
    Hybrid,
}

impl RenderMode {
    pub const ALL: [RenderMode; 6] = [
        Self::Dvr,
        Self::Mip,
        Self::Minip,
        Self::Avg,
        Self::Iso,
        Self::Hybrid,
    ];

    /// The id the WGSL kernels know the mode by (`override RENDER_MODE`).
    pub fn shader_id(self) -> u32 {
        match self {
            Self::Dvr => 0,
            Self::Mip => 1,
            Self::Minip => 2,
            Self::Avg => 3,
            Self::Iso => 4,
            Self::Hybrid => 5,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Dvr => "dvr",
            Self::Mip => "mip",
            Self::Minip => "minip",
            Self::Avg => "avg",
            Self::Iso => "iso",
            Self::Hybrid => "hybrid",
        }
    }

    /// Whether samples are composited with opacity (and so need a step-corrected table).
    pub fn composites(self) -> bool {
        matches!(self, Self::Dvr | Self::Hybrid)
    }

    /// What decides a brick's occupancy for empty-space skipping in this mode.
    pub fn classify_by(self) -> crate::gpu_data::ClassifyBy {
        use crate::gpu_data::ClassifyBy;
        match (self.composites(), self.draws_isosurfaces()) {
            (true, true) => ClassifyBy::OpacityOrIsovalues,
            (false, true) => ClassifyBy::Isovalues,
            (true, false) => ClassifyBy::Opacity,
            (false, false) => ClassifyBy::Everything,
        }
    }

    /// Whether the mode draws `RenderSettings::isosurfaces`.
    pub fn draws_isosurfaces(self) -> bool {
        matches!(self, Self::Iso | Self::Hybrid)
    }
}

impl std::str::FromStr for RenderMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown mode {s:?} (dvr, mip, minip, avg, iso, hybrid)"))
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderSettings {
    pub mode: RenderMode,
    /// Distance between samples, in voxels: units of the smallest voxel side in the
    /// world, the same world distance along every direction
    /// (`VolumeGeometry::voxels_from_tex`).
    pub step_len_voxels: f32,
    /// Stop a ray once its accumulated opacity reaches this; above 1 disables it.
    pub ert_threshold: f32,
    /// Offset each ray's first sample by a per-pixel pseudo-random fraction of a step.
    pub jitter: bool,
    /// Linear, premultiplied RGBA behind the volume.
    pub background: [f32; 4],
    /// Seeds the jitter sequence (vary it to accumulate frames).
    pub frame_index: u32,
    /// Data values mapped to normalised 0 and 1: `[lo, hi]`, `"type"` (the default:
    /// the voxel type's range, data min/max for floats), `"data"`, `"auto"`
    /// (0.5–99.5th percentile), `"pLO,HI"`, or a CT window such as `"lung"`.
    pub value_range: ValueRange,
    /// Jump over bricks whose values the TF maps to zero opacity (DVR). It does not
    /// change the image; off is for measuring what it saves.
    pub skip: bool,
    /// Up to [`MAX_CLIP_PLANES`] world-space planes; each keeps the side its normal
    /// points to.
    pub clip_planes: Vec<ClipPlane>,
    /// Keep only this box of voxels.
    pub crop: Option<CropBox>,
    /// The surfaces of the `iso` and `hybrid` modes, at most [`MAX_ISOSURFACES`].
    pub isosurfaces: Vec<IsoSurface>,
    /// Iso mode, adaptive sampling: inside bricks that hold a surface each step is
    /// cut into this many parts (1: off), so that thin features are not stepped over.
    pub iso_substeps: u32,
    /// Iso mode: the ray pass only finds and refines the first hit into a G-buffer,
    /// and a separate pass shades it, once per pixel (tutorial, "Deferred Isosurface
    /// Shading"). Shows the first surface only, opaque over the background.
    pub deferred_shading: bool,
    /// With deferred shading: colour the surface by its mean curvature (from the
    /// Hessian), blue concave, white flat, red convex.
    pub curvature_color: bool,
    /// Shading, lights and shadows ([`Lighting`]).
    pub lighting: Lighting,
    /// Display: the linear image is scaled by 2^exposure_stops, then tone-mapped
    /// (`tone_map`) and sRGB-encoded. The linear image (EXR output) is untouched.
    pub exposure_stops: f32,
    pub tone_map: ToneMap,
    /// Who lights the frame: the mode's ray casting with `lighting`, or the path
    /// tracer (DVR mode only) with `path_tracing`.
    pub illumination: crate::path_tracing::Illumination,
    pub path_tracing: crate::path_tracing::PathTracing,
    /// Monte-Carlo isosurface ray casting (`illumination: mc-iso`).
    pub mc_iso: crate::mc_iso::McIso,
    /// Sampling of multiresolution volumes (interblock interpolation, adaptive
    /// steps); plain volumes ignore it.
    pub multires: crate::multires::MultiresSampling,
}

/// Most stops of exposure either way.
pub const MAX_EXPOSURE_STOPS: f32 = 16.0;

/// How linear radiance becomes display values in [0, 1] (before sRGB encoding).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ToneMap {
    /// Clamp each channel to [0, 1] (LDR renders look as they are).
    #[default]
    Clamp,
    /// Reinhard et al. 2002's global operator on luminance, L_d = L / (1 + L), the
    /// colour scaled by L_d / L (hue kept; channels clamped after).
    Reinhard,
    /// Narkowicz's 2015 fit of the ACES filmic curve, per channel:
    /// x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14).
    Aces,
}

impl ToneMap {
    pub const ALL: [ToneMap; 3] = [Self::Clamp, Self::Reinhard, Self::Aces];

    /// The id `display.wgsl` knows the operator by.
    pub fn shader_id(self) -> u32 {
        match self {
            Self::Clamp => 0,
            Self::Reinhard => 1,
            Self::Aces => 2,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Clamp => "clamp",
            Self::Reinhard => "reinhard",
            Self::Aces => "aces",
        }
    }
}

impl std::str::FromStr for ToneMap {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown tone map {s:?} (clamp, reinhard, aces)"))
    }
}

/// Most isosurfaces a frame may have.
pub const MAX_ISOSURFACES: usize = 8;

/// An isosurface: where the data crosses `value` (data units, e.g. HU), drawn in
/// `color` with `opacity`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsoSurface {
    pub value: f32,
    #[serde(default = "IsoSurface::default_color")]
    pub color: [f32; 3],
    #[serde(default = "IsoSurface::default_opacity")]
    pub opacity: f32,
}

impl IsoSurface {
    fn default_color() -> [f32; 3] {
        [0.9, 0.85, 0.75]
    }
    fn default_opacity() -> f32 {
        1.0
    }

    /// Surfaces at `values` with a palette: the highest value opaque, the others
    /// semi-transparent, so nested surfaces show through each other.
    pub fn nested(values: &[f32]) -> Vec<Self> {
        const PALETTE: [[f32; 3]; 6] = [
            [0.35, 0.6, 0.95],
            [0.95, 0.55, 0.35],
            [0.45, 0.85, 0.45],
            [0.9, 0.8, 0.35],
            [0.8, 0.45, 0.85],
            [0.4, 0.85, 0.85],
        ];
        let top = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        values
            .iter()
            .enumerate()
            .map(|(k, &value)| IsoSurface {
                value,
                color: if values.len() == 1 {
                    Self::default_color()
                } else {
                    PALETTE[k % PALETTE.len()]
                },
                opacity: if value == top { 1.0 } else { 0.35 },
            })
            .collect()
    }
}

/// Most clip planes a frame may have.
pub const MAX_CLIP_PLANES: usize = 6;

/// A plane through `point` (world space, mm); the half-space `normal` points into is kept.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipPlane {
    pub point: [f32; 3],
    pub normal: [f32; 3],
}

impl ClipPlane {
    /// `[n, −n·p]`: the kept side is where `plane · (x, y, z, 1) ≥ 0`.
    pub fn equation(&self) -> [f32; 4] {
        let n = glam::Vec3::from(self.normal);
        [n.x, n.y, n.z, -n.dot(glam::Vec3::from(self.point))]
    }
}

/// An axis-aligned box of voxel index space: voxels `min ..< max` per axis are kept
/// (fractions allowed; voxel `i` spans `[i, i + 1)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CropBox {
    pub min: [f32; 3],
    pub max: [f32; 3],
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            mode: RenderMode::Dvr,
            step_len_voxels: 0.5,
            ert_threshold: 0.99,
            jitter: true,
            background: [0.0, 0.0, 0.0, 1.0],
            frame_index: 0,
            value_range: ValueRange::Default,
            skip: true,
            clip_planes: Vec::new(),
            crop: None,
            isosurfaces: Vec::new(),
            iso_substeps: 4,
            deferred_shading: false,
            curvature_color: false,
            lighting: Lighting::default(),
            exposure_stops: 0.0,
            tone_map: ToneMap::Clamp,
            illumination: crate::path_tracing::Illumination::Raycast,
            path_tracing: crate::path_tracing::PathTracing::default(),
            mc_iso: crate::mc_iso::McIso::default(),
            multires: crate::multires::MultiresSampling::default(),
        }
    }
}

impl RenderSettings {
    pub fn validate(&self) -> Result<(), SceneError> {
        if !(self.step_len_voxels >= 1e-3 && self.step_len_voxels <= 64.0) {
            return Err(SceneError::Settings(format!(
                "step_len_voxels {} must be in [0.001, 64]",
                self.step_len_voxels
            )));
        }
        if self.ert_threshold.is_nan() || self.ert_threshold <= 0.0 {
            return Err(SceneError::Settings(format!(
                "ert_threshold {} must be positive",
                self.ert_threshold
            )));
        }
        if self.exposure_stops.is_nan() || self.exposure_stops.abs() > MAX_EXPOSURE_STOPS {
            return Err(SceneError::Settings(format!(
                "exposure_stops {} must be in [−{MAX_EXPOSURE_STOPS}, {MAX_EXPOSURE_STOPS}]",
                self.exposure_stops
            )));
        }
        if self.background.iter().any(|c| !c.is_finite()) {
            return Err(SceneError::Settings("background must be finite".into()));
        }
        if let ValueRange::Explicit([lo, hi]) = self.value_range
            && !(lo.is_finite() && hi.is_finite() && hi > lo)
        {
            return Err(SceneError::Settings(format!(
                "value_range [{lo}, {hi}] must have hi > lo"
            )));
        }
        if self.clip_planes.len() > MAX_CLIP_PLANES {
            return Err(SceneError::Settings(format!(
                "{} clip planes; at most {MAX_CLIP_PLANES}",
                self.clip_planes.len()
            )));
        }
        for p in &self.clip_planes {
            let n = glam::Vec3::from(p.normal);
            if !(n.is_finite() && glam::Vec3::from(p.point).is_finite() && n.length() > 0.0) {
                return Err(SceneError::Settings(format!(
                    "clip plane {p:?} needs a finite point and a non-zero normal"
                )));
            }
        }
        if let Some(c) = self.crop
            && !(0..3).all(|a| c.min[a].is_finite() && c.max[a].is_finite() && c.max[a] > c.min[a])
        {
            return Err(SceneError::Settings(format!(
                "crop box {c:?} must have max > min on every axis"
            )));
        }
        if self.isosurfaces.len() > MAX_ISOSURFACES {
            return Err(SceneError::Settings(format!(
                "{} isosurfaces; at most {MAX_ISOSURFACES}",
                self.isosurfaces.len()
            )));
        }
        if self.mode.draws_isosurfaces() && self.isosurfaces.is_empty() {
            return Err(SceneError::Settings(format!(
                "mode {} needs isosurfaces (e.g. --iso 0.5, or \"isosurfaces\" in the scene)",
                self.mode.name()
            )));
        }
        if !(1..=16).contains(&self.iso_substeps) {
            return Err(SceneError::Settings(format!(
                "iso_substeps {} must be in 1..=16",
                self.iso_substeps
            )));
        }
        if self.deferred_shading && self.mode != RenderMode::Iso {
            return Err(SceneError::Settings(format!(
                "deferred shading is for the iso mode, not {}",
                self.mode.name()
            )));
        }
        if self.curvature_color && !self.deferred_shading {
            return Err(SceneError::Settings(
                "curvature colouring needs deferred shading (--deferred)".into(),
            ));
        }
        self.lighting.validate()?;
        self.path_tracing.validate()?;
        if self.lighting.environment.enabled
            && self.lighting.shading == crate::Shading::None
            && !matches!(
                self.illumination,
                crate::path_tracing::Illumination::Pathtrace
                    | crate::path_tracing::Illumination::McIso
            )
        {
            return Err(SceneError::Settings(
                "environment light needs shading (--shading phong), the path tracer \
                 (--illumination pathtrace) or Monte-Carlo iso (--illumination mc-iso)"
                    .into(),
            ));
        }
        if self.illumination == crate::path_tracing::Illumination::Pathtrace
            && self.mode != RenderMode::Dvr
        {
            return Err(SceneError::Settings(format!(
                "the path tracer renders the TF's medium: use mode dvr, not {}",
                self.mode.name()
            )));
        }
        self.mc_iso.validate()?;
        self.multires.validate()?;
        if self.illumination == crate::path_tracing::Illumination::McIso {
            if self.mode != RenderMode::Iso {
                return Err(SceneError::Settings(format!(
                    "Monte-Carlo isosurface ray casting needs mode iso, not {}",
                    self.mode.name()
                )));
            }
            if !self.lighting.environment.enabled {
                return Err(SceneError::Settings(
                    "Monte-Carlo isosurface ray casting is lit by the environment: give one \
                     (--env FILE.exr or --env sky)"
                        .into(),
                ));
            }
            if self.curvature_color {
                return Err(SceneError::Settings(
                    "curvature colouring is for deferred shading, not mc-iso".into(),
                ));
            }
        }
        if self.illumination == crate::path_tracing::Illumination::Lightmap {
            if !self.mode.composites() {
                return Err(SceneError::Settings(format!(
                    "the light map lights composited samples: use mode dvr or hybrid, not {}",
                    self.mode.name()
                )));
            }
            let sweepable = matches!(
                self.lighting.lights.first(),
                Some(crate::Light::Directional { angular_radius_deg, .. })
                    if *angular_radius_deg <= crate::MAX_SWEEP_ANGLE_DEG
            );
            if !sweepable {
                return Err(SceneError::Settings(format!(
                    "the light map is swept towards the first light: make it directional \
                     (e.g. --light dir:1,-1,0), at most {}° wide",
                    crate::MAX_SWEEP_ANGLE_DEG
                )));
            }
            if self.lighting.global_light.enabled {
                return Err(SceneError::Settings(
                    "the light map and global light both light the key light: choose one".into(),
                ));
            }
        }
        for iso in &self.isosurfaces {
            if !(iso.value.is_finite()
                && (0.0..=1.0).contains(&iso.opacity)
                && iso.color.iter().all(|c| c.is_finite() && *c >= 0.0))
            {
                return Err(SceneError::Settings(format!(
                    "isosurface {iso:?}: value finite, opacity in [0, 1], colour non-negative"
                )));
            }
        }
        Ok(())
    }

    pub fn value_range(&self) -> ValueRange {
        self.value_range
    }

    /// The `RENDER_MODE` of the ray-casting pipeline: the mode's own id, or 6 for the
    /// G-buffer pass of deferred iso shading (and of Monte-Carlo iso ray casting).
    pub fn raycast_kernel_id(&self) -> u32 {
        let deferred =
            self.deferred_shading || self.illumination == crate::path_tracing::Illumination::McIso;
        if deferred && self.mode == RenderMode::Iso {
            6
        } else {
            self.mode.shader_id()
        }
    }
}
