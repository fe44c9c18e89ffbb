//! 1D transfer functions: piecewise-linear control points `[v, r, g, b, a]`.
//!
//! `v` is the normalised scalar in `[0, 1]`; `r, g, b` are linear colour; `a` is the
//! opacity of a slab `opacity_unit_voxels` voxels thick. Outside the first and last
//! points the end values hold.
//!
//! Ray casting takes steps of `Δ` voxels, so the table it samples is baked with
//! opacity correction (tutorial, "Ray-Casting Basics"; Engel et al., *Real-Time
//! Volume Graphics*, §1.4.3):
//!
//! ```text
//! a' = 1 − (1 − a)^(Δ / unit)
//! ```
//!
//! which makes the transmittance of a homogeneous segment independent of `Δ`.
//! The table has [`TF_TABLE_LEN`] entries at `v = i / (N − 1)` and is read at the
//! entry nearest the sample's value: 4096 entries put it within `1 / 8190` of the
//! value, finer than an 8-bit volume resolves.

use serde::{Deserialize, Serialize};

use crate::SceneError;

/// The largest emission strength (the LAO map stores emitted light in f16).
pub const MAX_EMISSION: f32 = 1000.0;

/// Entries of a baked transfer-function table.
pub const TF_TABLE_LEN: usize = 4096;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransferFunction {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Control points `[v, r, g, b, a]`, sorted by `v`.
    pub points: Vec<[f32; 5]>,
    /// The slab thickness, in voxels (units of the smallest voxel side in the world),
    /// that a point's opacity `a` refers to.
    #[serde(default = "one")]
    pub opacity_unit_voxels: f32,
    /// Emission `[v, e]`, sorted by `v` (none: no emission): material at `v` emits
    /// `e` times its colour, lighting its neighbourhood in local ambient occlusion
    /// (c_E of Hernell et al. 2007).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub emission: Vec<[f32; 2]>,
}

fn one() -> f32 {
    1.0
}

/// Built-in transfer functions, over the volume's normalised value range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Preset {
    CtBone,
    CtSkinBone,
    CtSoftTissue,
    MrBrain,
    Generic,
    /// Transparent black to opaque white; the natural choice for MIP/MinIP/average.
    GreyRamp,
}

impl Preset {
    pub const ALL: [Preset; 6] = [
        Self::CtBone,
        Self::CtSkinBone,
        Self::CtSoftTissue,
        Self::MrBrain,
        Self::Generic,
        Self::GreyRamp,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Self::CtBone => "ct-bone",
            Self::CtSkinBone => "ct-skin-bone",
            Self::CtSoftTissue => "ct-soft-tissue",
            Self::MrBrain => "mr-brain",
            Self::Generic => "generic",
            Self::GreyRamp => "grey-ramp",
        }
    }

    pub fn from_name(name: &str) -> Result<Self, SceneError> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| SceneError::UnknownPreset {
                name: name.into(),
                known: Self::ALL.map(Self::name).join(", "),
            })
    }

    /// The preset's control points, over normalised values. The CT presets are
    /// tuned on the default dataset (8-bit CT: air ≈ 0, fat and skin ≈ 0.07–0.16,
    /// contrast blood ≈ 0.45–0.6, bone above 0.6). For CT in HU, pick a
    /// `value_range` that puts tissues at those fractions.
    pub fn transfer_function(self) -> TransferFunction {
        let points: &[[f32; 5]] = match self {
            Self::CtBone => &[
                [0.00, 0.0, 0.0, 0.0, 0.0],
                [0.50, 0.70, 0.50, 0.35, 0.0],
                [0.62, 0.92, 0.84, 0.70, 0.30],
                [0.80, 1.00, 0.97, 0.90, 0.80],
                [1.00, 1.00, 1.00, 1.00, 0.95],
            ],
            Self::CtSkinBone => &[
                [0.00, 0.0, 0.0, 0.0, 0.0],
                [0.07, 0.60, 0.30, 0.20, 0.0],
                [0.10, 0.88, 0.58, 0.45, 0.04],
                [0.16, 0.88, 0.58, 0.45, 0.0],
                [0.50, 0.90, 0.30, 0.25, 0.0],
                [0.75, 0.95, 0.90, 0.80, 0.30],
                [1.00, 1.00, 1.00, 0.95, 0.90],
            ],
            Self::CtSoftTissue => &[
                [0.00, 0.0, 0.0, 0.0, 0.0],
                [0.07, 0.40, 0.08, 0.05, 0.0],
                [0.14, 0.75, 0.25, 0.18, 0.02],
                [0.40, 0.90, 0.45, 0.35, 0.05],
                [0.55, 1.00, 0.80, 0.70, 0.25],
                [1.00, 1.00, 1.00, 1.00, 0.50],
            ],
            Self::MrBrain => &[
                [0.00, 0.0, 0.0, 0.0, 0.0],
                [0.10, 0.20, 0.20, 0.25, 0.0],
                [0.30, 0.55, 0.50, 0.50, 0.03],
                [0.60, 0.90, 0.85, 0.80, 0.12],
                [1.00, 1.00, 1.00, 1.00, 0.40],
            ],
            // The lowest tenth (air, background noise) stays transparent.
            Self::Generic => &[
                [0.00, 0.05, 0.10, 0.40, 0.0],
                [0.10, 0.05, 0.10, 0.40, 0.0],
                [0.25, 0.10, 0.40, 0.80, 0.02],
                [0.50, 0.30, 0.80, 0.50, 0.08],
                [0.75, 0.95, 0.75, 0.20, 0.25],
                [1.00, 1.00, 0.25, 0.10, 0.60],
            ],
            Self::GreyRamp => &[[0.0, 0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 1.0, 1.0, 1.0]],
        };
        TransferFunction {
            name: Some(self.name().into()),
            points: points.to_vec(),
            opacity_unit_voxels: 1.0,
            emission: Vec::new(),
        }
    }
}

impl TransferFunction {
    /// A ramp from transparent black at `v = 0` to opaque white at `v = 1`.
    pub fn grey_ramp() -> Self {
        Preset::GreyRamp.transfer_function()
    }

    /// One colour and opacity for every value.
    pub fn constant(rgb: [f32; 3], alpha: f32) -> Self {
        let [r, g, b] = rgb;
        Self {
            name: None,
            points: vec![[0.0, r, g, b, alpha], [1.0, r, g, b, alpha]],
            opacity_unit_voxels: 1.0,
            emission: Vec::new(),
        }
    }

    pub fn from_json(text: &str) -> Result<Self, serde_json::Error> {
        serde_json::from_str(text)
    }

    pub fn validate(&self) -> Result<(), SceneError> {
        let err = |m: String| Err(SceneError::TransferFunction(m));
        if self.points.is_empty() {
            return err("needs at least one control point".into());
        }
        if !(self.opacity_unit_voxels > 0.0 && self.opacity_unit_voxels.is_finite()) {
            return err(format!(
                "opacity_unit_voxels {} must be positive",
                self.opacity_unit_voxels
            ));
        }
        for (i, p) in self.emission.iter().enumerate() {
            if !(p[0].is_finite() && (0.0..=MAX_EMISSION).contains(&p[1])) {
                return err(format!(
                    "emission point {i} must be finite with e in [0, {MAX_EMISSION}]"
                ));
            }
            if i > 0 && p[0] < self.emission[i - 1][0] {
                return err(format!(
                    "emission points must be sorted by value (point {i})"
                ));
            }
        }
        for (i, p) in self.points.iter().enumerate() {
            if p.iter().any(|c| !c.is_finite()) {
                return err(format!("point {i} is not finite"));
            }
            if p[1..4].iter().any(|&c| c < 0.0) || !(0.0..=1.0).contains(&p[4]) {
                return err(format!(
                    "point {i}: colour must be >= 0 and alpha in [0, 1]"
                ));
            }
            if i > 0 && p[0] < self.points[i - 1][0] {
                return err(format!("points must be sorted by value (point {i})"));
            }
        }
        Ok(())
    }

    /// The un-corrected `[r, g, b, a]` at normalised value `v`.
    pub fn eval(&self, v: f32) -> [f32; 4] {
        let pts = &self.points;
        let rgba = |p: &[f32; 5]| [p[1], p[2], p[3], p[4]];
        let Some(first) = pts.first() else {
            return [0.0; 4];
        };
        if v <= first[0] {
            return rgba(first);
        }
        for w in pts.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if v <= b[0] {
                let span = b[0] - a[0];
                let t = if span > 0.0 { (v - a[0]) / span } else { 1.0 };
                return std::array::from_fn(|c| a[c + 1] + t * (b[c + 1] - a[c + 1]));
            }
        }
        rgba(pts.last().expect("non-empty"))
    }

    /// The emission strength at normalised value `v` (0 without emission points).
    pub fn eval_emission(&self, v: f32) -> f32 {
        let pts = &self.emission;
        let Some(first) = pts.first() else {
            return 0.0;
        };
        if v <= first[0] {
            return first[1];
        }
        for w in pts.windows(2) {
            let (a, b) = (w[0], w[1]);
            if v <= b[0] {
                let span = b[0] - a[0];
                let t = if span > 0.0 { (v - a[0]) / span } else { 1.0 };
                return a[1] + t * (b[1] - a[1]);
            }
        }
        pts.last().expect("non-empty")[1]
    }

    /// [`crate::occlusion::EMISSION_TABLE_LEN`] emission strengths at
    /// `v = i / (N − 1)`, read with linear interpolation.
    pub fn bake_emission(&self) -> Vec<f32> {
        let n = crate::occlusion::EMISSION_TABLE_LEN;
        (0..n)
            .map(|i| self.eval_emission(i as f32 / (n - 1) as f32))
            .collect()
    }

    /// The table the ray caster samples for steps of `step_len_voxels`, with
    /// `a' = 1 − (1 − a)^(step / unit)`. `None` bakes the plain opacity (for the
    /// projection modes, which do not composite).
    pub fn bake(&self, step_len_voxels: Option<f32>) -> Vec<[f32; 4]> {
        let exponent = step_len_voxels.map(|s| s / self.opacity_unit_voxels);
        (0..TF_TABLE_LEN)
            .map(|i| {
                let [r, g, b, a] = self.eval(i as f32 / (TF_TABLE_LEN - 1) as f32);
                let a = match exponent {
                    Some(e) => 1.0 - (1.0 - a.min(1.0)).powf(e),
                    None => a,
                };
                [r, g, b, a]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_named() {
        for p in Preset::ALL {
            p.transfer_function().validate().unwrap();
            assert_eq!(Preset::from_name(p.name()).unwrap(), p);
        }
        assert!(matches!(
            Preset::from_name("nope"),
            Err(SceneError::UnknownPreset { .. })
        ));
    }

    #[test]
    fn eval_interpolates_and_clamps() {
        let tf = TransferFunction {
            name: None,
            points: vec![[0.2, 0.0, 0.0, 0.0, 0.0], [0.6, 1.0, 0.5, 0.0, 0.8]],
            opacity_unit_voxels: 1.0,
            emission: Vec::new(),
        };
        assert_eq!(tf.eval(0.0), [0.0; 4]);
        assert_eq!(tf.eval(1.0), [1.0, 0.5, 0.0, 0.8]);
        let mid = tf.eval(0.4);
        assert!((mid[0] - 0.5).abs() < 1e-6 && (mid[3] - 0.4).abs() < 1e-6);
    }

    #[test]
    fn opacity_correction_preserves_transmittance() {
        let tf = TransferFunction::constant([1.0; 3], 0.3);
        for step in [0.25f32, 0.5, 1.0, 2.0] {
            let a = tf.bake(Some(step))[500][3];
            let steps_per_voxel = 1.0 / step;
            let t = (1.0 - a).powf(steps_per_voxel);
            assert!((t - 0.7).abs() < 1e-5, "step {step}: {t}");
        }
    }

    #[test]
    fn invalid_functions_are_rejected() {
        let mut tf = TransferFunction::grey_ramp();
        tf.points.swap(0, 1);
        assert!(tf.validate().is_err());
        let mut tf = TransferFunction::grey_ramp();
        tf.points[1][4] = 1.5;
        assert!(tf.validate().is_err());
        assert!(TransferFunction::from_json(r#"{"points":[[0,0,0,0,0]],"bogus":1}"#).is_err());
    }
}
