//! Pinhole (perspective) and parallel (orthographic) cameras.
//!
//! A camera is an eye, a target and an up hint. [`Camera::basis`] turns it into an
//! orthonormal frame `forward`, `right`, `up` plus the half extents of the image
//! plane at distance 1 (perspective: `tan(fov/2)`) or in world units (orthographic).
//! Pixel `(x, y)`, y down, maps to `ndc = (2(x+½)/W − 1, 1 − 2(y+½)/H)`, and the ray is
//! - perspective: from `eye` along `normalize(forward + ndc.x·hw·right + ndc.y·hh·up)`;
//! - orthographic: from `eye + ndc.x·hw·right + ndc.y·hh·up` along `forward`.
//!
//! Rays start at the near plane, so a camera inside the volume sees from where it is.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::SceneError;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Projection {
    /// Vertical field of view in degrees.
    Perspective { vfov_deg: f32 },
    /// Height of the view in world units.
    Orthographic { height: f32 },
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    pub projection: Projection,
    pub eye: Vec3,
    pub target: Vec3,
    #[serde(default = "default_up")]
    pub up: Vec3,
    /// Distance of the near plane from the eye, in world units.
    #[serde(default = "default_near")]
    pub near: f32,
}

fn default_up() -> Vec3 {
    Vec3::Z
}

fn default_near() -> f32 {
    1e-3
}

/// The orthonormal frame of a camera, ready for ray generation (and, for hosts that
/// draw geometry with the same camera, [`CameraBasis::view_matrix`] and
/// [`CameraBasis::projection_matrix`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraBasis {
    pub eye: Vec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    /// Half width and half height of the image plane (see module docs).
    pub half_extent: [f32; 2],
    pub orthographic: bool,
    pub near: f32,
}

impl Camera {
    /// A perspective camera on a sphere around `target`: azimuth 0 looks from +Y
    /// towards −Y (an anterior view in RAS), elevation lifts the eye towards +Z.
    pub fn orbit(
        target: Vec3,
        distance: f32,
        azimuth_deg: f32,
        elevation_deg: f32,
        vfov_deg: f32,
    ) -> Self {
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        let dir = Vec3::new(az.sin() * el.cos(), az.cos() * el.cos(), el.sin());
        Self {
            projection: Projection::Perspective { vfov_deg },
            eye: target + distance * dir,
            target,
            up: Vec3::Z,
            near: default_near(),
        }
    }

    /// A perspective view that frames the scene's unit volume (largest extent 1,
    /// centred at the origin) from the front and slightly above.
    pub fn framing_unit_volume() -> Self {
        let vfov = 30.0f32;
        let radius = 3f32.sqrt() / 2.0;
        Self::orbit(
            Vec3::ZERO,
            radius / (vfov.to_radians() / 2.0).sin(),
            20.0,
            15.0,
            vfov,
        )
    }

    pub fn basis(&self, width: u32, height: u32) -> Result<CameraBasis, SceneError> {
        if width == 0 || height == 0 {
            return Err(SceneError::Camera(format!(
                "image size {width}x{height} is empty"
            )));
        }
        if !(self.eye.is_finite() && self.target.is_finite() && self.up.is_finite()) {
            return Err(SceneError::Camera(
                "eye, target and up must be finite".into(),
            ));
        }
        let forward = (self.target - self.eye).normalize_or_zero();
        if forward == Vec3::ZERO {
            return Err(SceneError::Camera("eye and target coincide".into()));
        }
        let side = forward.cross(self.up.normalize_or_zero());
        if side.length() < 1e-4 {
            return Err(SceneError::Camera(
                "up is zero or parallel to the view direction".into(),
            ));
        }
        let right = side.normalize();
        let up = right.cross(forward);
        let aspect = width as f32 / height as f32;
        let (half_height, orthographic) = match self.projection {
            Projection::Perspective { vfov_deg } => {
                if !(vfov_deg > 0.0 && vfov_deg < 179.0) {
                    return Err(SceneError::Camera(format!(
                        "vfov_deg {vfov_deg} must be in (0, 179)"
                    )));
                }
                ((vfov_deg.to_radians() / 2.0).tan(), false)
            }
            Projection::Orthographic { height } => {
                if !(height > 0.0 && height.is_finite()) {
                    return Err(SceneError::Camera(format!(
                        "orthographic height {height} must be positive"
                    )));
                }
                (height / 2.0, true)
            }
        };
        if !(self.near >= 0.0 && self.near.is_finite()) {
            return Err(SceneError::Camera(format!(
                "near {} must be non-negative",
                self.near
            )));
        }
        Ok(CameraBasis {
            eye: self.eye,
            forward,
            right,
            up,
            half_extent: [half_height * aspect, half_height],
            orthographic,
            near: self.near,
        })
    }
}

impl CameraBasis {
    /// View matrix (world/scene → camera, right-handed, looking down −Z) of this frame.
    pub fn view_matrix(&self) -> glam::Mat4 {
        glam::Mat4::look_to_rh(self.eye, self.forward, self.up)
    }

    /// Projection to wgpu clip space (depth 0 at `near`, 1 at `far`) that puts every
    /// pixel's centre exactly where the ray casting shoots its ray: a host that
    /// rasterises geometry with `projection_matrix · view_matrix` can hand its depth
    /// buffer to `Renderer::render_with_geometry`.
    pub fn projection_matrix(&self, near: f32, far: f32) -> glam::Mat4 {
        let [hw, hh] = self.half_extent;
        if self.orthographic {
            glam::Mat4::orthographic_rh(-hw, hw, -hh, hh, near, far)
        } else {
            glam::Mat4::frustum_rh(-hw * near, hw * near, -hh * near, hh * near, near, far)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_puts_pixel_centres_on_their_rays() {
        for camera in [
            Camera::orbit(Vec3::ZERO, 3.0, 30.0, 20.0, 40.0),
            Camera {
                projection: Projection::Orthographic { height: 1.5 },
                ..Camera::orbit(Vec3::ZERO, 3.0, -10.0, 5.0, 40.0)
            },
        ] {
            let b = camera.basis(64, 48).unwrap();
            let clip = b.projection_matrix(0.5, 10.0) * b.view_matrix();
            // Pixel (x, y): ndc = (2(x+½)/W − 1, 1 − 2(y+½)/H); a point along its ray.
            let (x, y) = (10.0f32, 40.0f32);
            let ndc = glam::Vec2::new(2.0 * (x + 0.5) / 64.0 - 1.0, 1.0 - 2.0 * (y + 0.5) / 48.0);
            let plane = ndc.x * b.half_extent[0] * b.right + ndc.y * b.half_extent[1] * b.up;
            let point = if b.orthographic {
                b.eye + plane + 2.0 * b.forward
            } else {
                b.eye + 2.0 * (b.forward + plane)
            };
            let p = clip.project_point3(point);
            assert!(
                (p.x - ndc.x).abs() < 1e-5 && (p.y - ndc.y).abs() < 1e-5,
                "{p} vs {ndc}"
            );
            assert!(p.z > 0.0 && p.z < 1.0);
        }
    }

    #[test]
    fn basis_is_orthonormal_and_right_handed() {
        let b = Camera::orbit(Vec3::ZERO, 3.0, 30.0, 20.0, 40.0)
            .basis(200, 100)
            .unwrap();
        assert!((b.forward.length() - 1.0).abs() < 1e-6);
        assert!(b.forward.dot(b.right).abs() < 1e-6 && b.forward.dot(b.up).abs() < 1e-6);
        assert!((b.right.cross(b.up) + b.forward).length() < 1e-5);
        assert!((b.half_extent[0] / b.half_extent[1] - 2.0).abs() < 1e-6);
    }

    #[test]
    fn front_view_puts_patient_right_on_viewer_left() {
        let b = Camera::orbit(Vec3::ZERO, 3.0, 0.0, 0.0, 30.0)
            .basis(64, 64)
            .unwrap();
        // RAS: +X is the patient's right; the viewer's right must be the patient's left.
        assert!((b.right - Vec3::NEG_X).length() < 1e-6);
        assert!((b.up - Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn degenerate_cameras_are_errors() {
        let mut c = Camera::framing_unit_volume();
        c.up = c.target - c.eye;
        assert!(c.basis(8, 8).is_err());
        c = Camera::framing_unit_volume();
        c.target = c.eye;
        assert!(c.basis(8, 8).is_err());
        assert!(Camera::framing_unit_volume().basis(0, 8).is_err());
        let json =
            r#"{"projection":{"kind":"orthographic","height":1.5},"eye":[0,3,0],"target":[0,0,0]}"#;
        let c: Camera = serde_json::from_str(json).unwrap();
        assert!(c.basis(8, 8).unwrap().orthographic);
    }
}
