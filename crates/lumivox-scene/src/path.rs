//! Camera paths for fly-throughs (virtual endoscopy).
//!
//! A path is a list of keyframes (eye, target, up) in world space (mm, the volume's
//! `world_from_voxel` frame) or scene space, and a number of frames. Frame `i` of `n`
//! sits at parameter `u = i / (n − 1) · (k − 1)` along the `k` keyframes; eye and
//! target follow uniform Catmull–Rom splines through the keyframes
//! (the end tangents mirror the neighbouring segment), so the camera moves smoothly
//! and passes through every keyframe. Up vectors are interpolated linearly.
//!
//! ```json
//! { "frames": 48, "vfov_deg": 100, "space": "world",
//!   "keyframes": [ { "eye": [-180, 180, -40], "target": [-180, 185, -80] }, ... ] }
//! ```

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::{Camera, Projection, SceneError, VolumeGeometry};

/// Which frame keyframe coordinates are in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PathSpace {
    /// The volume's world space (mm).
    #[default]
    World,
    /// The scene (the volume centred, largest extent 1).
    Scene,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    pub eye: [f32; 3],
    pub target: [f32; 3],
    #[serde(default = "Keyframe::default_up")]
    pub up: [f32; 3],
}

impl Keyframe {
    fn default_up() -> [f32; 3] {
        [0.0, 0.0, 1.0]
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraPath {
    pub keyframes: Vec<Keyframe>,
    pub frames: u32,
    /// Vertical field of view; endoscopy wants it wide (up to 120° and more).
    #[serde(default = "CameraPath::default_vfov")]
    pub vfov_deg: f32,
    #[serde(default)]
    pub space: PathSpace,
    /// Near-plane distance in scene units (the scene's largest extent is 1).
    #[serde(default = "CameraPath::default_near")]
    pub near: f32,
}

/// Uniform Catmull–Rom between `p1` and `p2` at `t ∈ [0, 1]`.
fn catmull_rom(p0: Vec3, p1: Vec3, p2: Vec3, p3: Vec3, t: f32) -> Vec3 {
    let (t2, t3) = (t * t, t * t * t);
    0.5 * ((2.0 * p1)
        + (p2 - p0) * t
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2
        + (3.0 * p1 - p0 - 3.0 * p2 + p3) * t3)
}

/// A point on the spline through `points` at parameter `u ∈ [0, len − 1]`.
fn spline(points: &[Vec3], u: f32) -> Vec3 {
    let last = points.len() - 1;
    let segment = (u.floor() as usize).min(last.saturating_sub(1));
    let t = u - segment as f32;
    let at = |i: isize| -> Vec3 {
        if i < 0 {
            2.0 * points[0] - points[1]
        } else if i as usize > last {
            2.0 * points[last] - points[last - 1]
        } else {
            points[i as usize]
        }
    };
    let s = segment as isize;
    catmull_rom(at(s - 1), at(s), at(s + 1), at(s + 2), t)
}

impl CameraPath {
    fn default_vfov() -> f32 {
        90.0
    }
    fn default_near() -> f32 {
        1e-3
    }

    pub fn from_json(text: &str) -> Result<Self, SceneError> {
        let path: Self = serde_json::from_str(text)
            .map_err(|e| SceneError::Camera(format!("camera path: {e}")))?;
        path.validate()?;
        Ok(path)
    }

    pub fn validate(&self) -> Result<(), SceneError> {
        if self.keyframes.len() < 2 {
            return Err(SceneError::Camera(format!(
                "a camera path needs at least 2 keyframes, this one has {}",
                self.keyframes.len()
            )));
        }
        if self.frames == 0 || self.frames > 100_000 {
            return Err(SceneError::Camera(format!(
                "frames {} must be in 1..=100000",
                self.frames
            )));
        }
        for (i, k) in self.keyframes.iter().enumerate() {
            let (eye, target) = (Vec3::from(k.eye), Vec3::from(k.target));
            if !(eye.is_finite() && target.is_finite()) || eye.distance(target) <= 0.0 {
                return Err(SceneError::Camera(format!(
                    "keyframe {i}: eye and target must be finite and distinct"
                )));
            }
        }
        // The projection is checked like any camera's.
        self.camera(0, None)?.basis(1, 1)?;
        Ok(())
    }

    /// The camera of frame `index` (0-based), in scene space; `geometry` converts
    /// world-space keyframes (required for [`PathSpace::World`]).
    pub fn camera(
        &self,
        index: u32,
        geometry: Option<&VolumeGeometry>,
    ) -> Result<Camera, SceneError> {
        let to_scene = |p: [f32; 3]| -> Result<Vec3, SceneError> {
            match (self.space, geometry) {
                (PathSpace::Scene, _) => Ok(Vec3::from(p)),
                (PathSpace::World, Some(g)) => {
                    Ok(g.scene_from_world.transform_point3(Vec3::from(p)))
                }
                (PathSpace::World, None) => Ok(Vec3::from(p)),
            }
        };
        let eyes = self
            .keyframes
            .iter()
            .map(|k| to_scene(k.eye))
            .collect::<Result<Vec<_>, _>>()?;
        let targets = self
            .keyframes
            .iter()
            .map(|k| to_scene(k.target))
            .collect::<Result<Vec<_>, _>>()?;
        let span = (self.keyframes.len() - 1) as f32;
        let u = if self.frames > 1 {
            index.min(self.frames - 1) as f32 / (self.frames - 1) as f32 * span
        } else {
            0.0
        };
        let segment = (u.floor() as usize).min(self.keyframes.len() - 2);
        let t = u - segment as f32;
        let up = Vec3::from(self.keyframes[segment].up)
            .lerp(Vec3::from(self.keyframes[segment + 1].up), t);
        Ok(Camera {
            projection: Projection::Perspective {
                vfov_deg: self.vfov_deg,
            },
            eye: spline(&eyes, u),
            target: spline(&targets, u),
            up,
            near: self.near,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path() -> CameraPath {
        CameraPath::from_json(
            r#"{"frames": 5, "vfov_deg": 120, "space": "scene", "keyframes": [
                {"eye": [0, 0, 0], "target": [1, 0, 0]},
                {"eye": [1, 0, 0], "target": [2, 0, 0]},
                {"eye": [2, 1, 0], "target": [2, 2, 0]}]}"#,
        )
        .unwrap()
    }

    #[test]
    fn frames_pass_through_the_keyframes_smoothly() {
        let p = path();
        assert_eq!(p.camera(0, None).unwrap().eye, Vec3::ZERO);
        // Frame 2 of 5 is keyframe 1; the last frame is the last keyframe.
        assert!(p.camera(2, None).unwrap().eye.abs_diff_eq(Vec3::X, 1e-6));
        assert!(
            p.camera(4, None)
                .unwrap()
                .eye
                .abs_diff_eq(Vec3::new(2.0, 1.0, 0.0), 1e-6)
        );
        // Between keyframes the spline stays near the polyline.
        let mid = p.camera(1, None).unwrap().eye;
        assert!(mid.x > 0.3 && mid.x < 0.7 && mid.y.abs() < 0.2, "{mid}");
    }

    #[test]
    fn bad_paths_are_refused_with_a_reason() {
        for (text, want) in [
            (
                r#"{"frames": 3, "keyframes": [{"eye":[0,0,0],"target":[1,0,0]}]}"#,
                "at least 2",
            ),
            (
                r#"{"frames": 0, "keyframes": [{"eye":[0,0,0],"target":[1,0,0]},{"eye":[1,0,0],"target":[2,0,0]}]}"#,
                "frames",
            ),
            (
                r#"{"frames": 3, "keyframes": [{"eye":[0,0,0],"target":[0,0,0]},{"eye":[1,0,0],"target":[2,0,0]}]}"#,
                "distinct",
            ),
            (
                r#"{"frames": 3, "vfov_deg": 200, "keyframes": [{"eye":[0,0,0],"target":[1,0,0]},{"eye":[1,0,0],"target":[2,0,0]}]}"#,
                "vfov",
            ),
            (r#"{"frames": 3, "keyframes": [], "zoom": 2}"#, "zoom"),
        ] {
            let e = CameraPath::from_json(text).unwrap_err().to_string();
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}
