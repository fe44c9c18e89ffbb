//! The scene file: one JSON document that the CLI, the tests and the explorer read.
//!
//! ```json
//! {
//!   "volume": "chest.json",
//!   "transfer_function": "ct-skin-bone",
//!   "camera": { "projection": { "kind": "perspective", "vfov_deg": 30 },
//!               "eye": [0.9, 3.2, 0.9], "target": [0, 0, 0], "up": [0, 0, 1] },
//!   "settings": { "mode": "dvr", "step_len_voxels": 0.5,
//!     "lighting": { "shading": "phong", "shadows": "volume",
//!       "lights": [ { "kind": "directional", "direction": [-0.3, -1, -0.5] } ] } },
//!   "size": [512, 512]
//! }
//! ```
//! `settings` holds every field of [`RenderSettings`], e.g. for surfaces and cuts:
//! ```json
//! "settings": { "mode": "hybrid", "skip": true,
//!   "isosurfaces": [ { "value": 60, "color": [0.9, 0.7, 0.6], "opacity": 0.4 } ],
//!   "clip_planes": [ { "point": [0, 200, 0], "normal": [0, 1, 0] } ],
//!   "crop": { "min": [0, 0, 10], "max": [256, 256, 120] } }
//! ```
//! `transfer_function` is a preset name, a path to a TF JSON file, or an inline TF.
//! Relative paths are relative to the scene file. `settings.lighting` holds the lights,
//! shading and shadows ([`crate::Lighting`]); the projections do not use them.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{Camera, Preset, RenderSettings, SceneError, TransferFunction};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TransferFunctionSource {
    /// A preset name (`ct-bone`, ...) or a path ending in `.json`.
    Named(String),
    Inline(TransferFunction),
}

impl Default for TransferFunctionSource {
    fn default() -> Self {
        Self::Named(Preset::Generic.name().into())
    }
}

impl TransferFunctionSource {
    /// Resolves presets and files (relative to `base`) into a validated TF.
    pub fn resolve(&self, base: &Path) -> Result<TransferFunction, SceneError> {
        let tf = match self {
            Self::Inline(tf) => tf.clone(),
            Self::Named(name) if name.to_ascii_lowercase().ends_with(".json") => {
                let path = base.join(name);
                let text = std::fs::read_to_string(&path).map_err(|source| SceneError::Io {
                    path: path.clone(),
                    source,
                })?;
                TransferFunction::from_json(&text)
                    .map_err(|source| SceneError::Json { path, source })?
            }
            Self::Named(name) => Preset::from_name(name)?.transfer_function(),
        };
        tf.validate()?;
        Ok(tf)
    }
}

fn default_size() -> [u32; 2] {
    [512, 512]
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The volume file; relative to the scene file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub volume: Option<PathBuf>,
    #[serde(default)]
    pub transfer_function: TransferFunctionSource,
    /// `None`: [`Camera::framing_unit_volume`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<Camera>,
    #[serde(default)]
    pub settings: RenderSettings,
    #[serde(default = "default_size")]
    pub size: [u32; 2],
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            volume: None,
            transfer_function: TransferFunctionSource::default(),
            camera: None,
            settings: RenderSettings::default(),
            size: default_size(),
        }
    }
}

impl Scene {
    /// Parses a scene; relative paths are resolved against `base`.
    pub fn from_json(text: &str, base: &Path) -> Result<Self, SceneError> {
        let mut scene: Scene = serde_json::from_str(text).map_err(|source| SceneError::Json {
            path: base.into(),
            source,
        })?;
        scene.volume = scene.volume.map(|v| base.join(v));
        if let TransferFunctionSource::Named(name) = &scene.transfer_function
            && name.to_ascii_lowercase().ends_with(".json")
        {
            scene.transfer_function =
                TransferFunctionSource::Named(base.join(name).to_string_lossy().into_owned());
        }
        scene.settings.validate()?;
        Ok(scene)
    }

    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.into(),
            source,
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::from_json(&text, base).map_err(|e| match e {
            SceneError::Json { source, .. } => SceneError::Json {
                path: path.into(),
                source,
            },
            other => other,
        })
    }

    pub fn camera(&self) -> Camera {
        self.camera.unwrap_or_else(Camera::framing_unit_volume)
    }

    pub fn transfer_function(&self) -> Result<TransferFunction, SceneError> {
        self.transfer_function.resolve(Path::new(""))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_documented_example() {
        let text = r#"{
          "volume": "chest.json",
          "transfer_function": "ct-skin-bone",
          "camera": { "projection": { "kind": "perspective", "vfov_deg": 30 },
                      "eye": [0.9, 3.2, 0.9], "target": [0, 0, 0], "up": [0, 0, 1] },
          "settings": { "mode": "mip", "step_len_voxels": 0.25,
            "lighting": { "shading": "phong", "shadows": "deep",
              "lights": [ { "kind": "directional", "direction": [-0.3, -1, -0.5] } ] } },
          "size": [320, 200]
        }"#;
        let s = Scene::from_json(text, Path::new("/data")).unwrap();
        assert_eq!(s.volume.as_deref(), Some(Path::new("/data/chest.json")));
        assert_eq!(s.settings.mode, crate::RenderMode::Mip);
        assert_eq!(s.settings.step_len_voxels, 0.25);
        assert_eq!(s.size, [320, 200]);
        assert_eq!(s.settings.lighting.lights.len(), 1);
        assert_eq!(s.settings.lighting.shadows, crate::ShadowMode::Deep);
        assert_eq!(
            s.transfer_function().unwrap().name.as_deref(),
            Some("ct-skin-bone")
        );
    }

    #[test]
    fn surfaces_cuts_and_skipping_come_from_the_settings() {
        let s = Scene::from_json(
            r#"{"settings": { "mode": "iso", "skip": false, "iso_substeps": 2,
                "deferred_shading": true, "curvature_color": true,
                "isosurfaces": [ { "value": 60, "color": [0.9, 0.7, 0.6], "opacity": 0.4 },
                                 { "value": 150 } ],
                "clip_planes": [ { "point": [0, 200, 0], "normal": [0, 1, 0] } ],
                "crop": { "min": [0, 0, 10], "max": [256, 256, 120] } }}"#,
            Path::new("."),
        )
        .unwrap();
        let st = &s.settings;
        assert_eq!(st.mode, crate::RenderMode::Iso);
        assert!(!st.skip && st.deferred_shading && st.curvature_color);
        assert_eq!(st.iso_substeps, 2);
        assert_eq!(st.isosurfaces.len(), 2);
        assert_eq!(st.isosurfaces[1].opacity, 1.0, "opacity defaults to 1");
        assert_eq!(st.clip_planes[0].equation(), [0.0, 1.0, 0.0, -200.0]);
        assert_eq!(st.crop.unwrap().max, [256.0, 256.0, 120.0]);
        // Round trip.
        let back: RenderSettings =
            serde_json::from_str(&serde_json::to_string(st).unwrap()).unwrap();
        assert_eq!(&back, st);
        // Inconsistent choices are refused with a reason.
        for bad in [
            r#"{"settings": {"mode": "iso"}}"#,
            r#"{"settings": {"mode": "dvr", "deferred_shading": true}}"#,
            r#"{"settings": {"clip_planes": [{"point": [0,0,0], "normal": [0,0,0]}]}}"#,
            r#"{"settings": {"crop": {"min": [5,0,0], "max": [1,1,1]}}}"#,
        ] {
            assert!(Scene::from_json(bad, Path::new(".")).is_err(), "{bad}");
        }
    }

    #[test]
    fn inline_tf_and_bad_settings() {
        let s = Scene::from_json(
            r#"{"transfer_function":{"points":[[0,1,1,1,0.5]]}}"#,
            Path::new("."),
        )
        .unwrap();
        assert_eq!(s.transfer_function().unwrap().points.len(), 1);
        assert!(Scene::from_json(r#"{"settings":{"step_len_voxels":0}}"#, Path::new(".")).is_err());
        assert!(Scene::from_json(r#"{"setings":{}}"#, Path::new(".")).is_err());
    }
}
