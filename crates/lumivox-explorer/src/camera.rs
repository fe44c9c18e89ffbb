//! The viewport camera: orbit around a target, or fly through the volume.
//!
//! Orbit keeps a target, a distance and two angles (the parametrisation of
//! [`Camera::orbit`]: azimuth 0 looks from +Y, elevation lifts the eye towards +Z).
//! Dragging turns the angles, panning moves the target in the image plane by the
//! distance a pixel covers there (`2 d tan(fov/2) / height`), and zooming scales the
//! distance. Fly mode (endoscopy) keeps an eye and a heading (yaw, pitch): the
//! mouse turns the heading and W/A/S/D/Q/E move the eye along it.

use glam::Vec3;
use lumivox::{Camera, Projection};

/// The standard views a radiologist asks for (RAS: +X right, +Y anterior, +Z up).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisView {
    Anterior,
    Posterior,
    Left,
    Right,
    Superior,
    Inferior,
}

impl AxisView {
    pub const ALL: [AxisView; 6] = [
        Self::Anterior,
        Self::Posterior,
        Self::Left,
        Self::Right,
        Self::Superior,
        Self::Inferior,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Self::Anterior => "A",
            Self::Posterior => "P",
            Self::Left => "L",
            Self::Right => "R",
            Self::Superior => "S",
            Self::Inferior => "I",
        }
    }

    pub fn tooltip(self) -> &'static str {
        match self {
            Self::Anterior => "view from the front (anterior, +Y)",
            Self::Posterior => "view from the back (posterior, −Y)",
            Self::Left => "view from the patient's left (−X)",
            Self::Right => "view from the patient's right (+X)",
            Self::Superior => "view from above (superior, +Z)",
            Self::Inferior => "view from below (inferior, −Z)",
        }
    }

    /// (azimuth, elevation) in degrees.
    fn angles(self) -> (f32, f32) {
        match self {
            Self::Anterior => (0.0, 0.0),
            Self::Posterior => (180.0, 0.0),
            Self::Left => (-90.0, 0.0),
            Self::Right => (90.0, 0.0),
            Self::Superior => (0.0, MAX_ELEVATION),
            Self::Inferior => (0.0, -MAX_ELEVATION),
        }
    }
}

/// Elevation stays short of the poles, where the up vector (+Z) would be parallel
/// to the view direction.
const MAX_ELEVATION: f32 = 89.5;
const DEGREES_PER_PIXEL: f32 = 0.4;

/// An eye that flies: position and heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fly {
    pub eye: Vec3,
    pub yaw_deg: f32,
    pub pitch_deg: f32,
}

impl Fly {
    pub fn forward(&self) -> Vec3 {
        let (yaw, pitch) = (self.yaw_deg.to_radians(), self.pitch_deg.to_radians());
        Vec3::new(
            yaw.sin() * pitch.cos(),
            yaw.cos() * pitch.cos(),
            pitch.sin(),
        )
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewCamera {
    pub target: Vec3,
    pub distance: f32,
    pub azimuth_deg: f32,
    pub elevation_deg: f32,
    pub vfov_deg: f32,
    pub orthographic: bool,
    /// `Some` in fly mode.
    pub fly: Option<Fly>,
}

impl Default for ViewCamera {
    fn default() -> Self {
        Self::from_camera(&Camera::framing_unit_volume())
    }
}

impl ViewCamera {
    /// Orbit parameters that reproduce `camera`'s eye and target.
    pub fn from_camera(camera: &Camera) -> Self {
        let offset = camera.eye - camera.target;
        let distance = offset.length().max(1e-3);
        let dir = offset / distance;
        let (vfov_deg, orthographic) = match camera.projection {
            Projection::Perspective { vfov_deg } => (vfov_deg, false),
            Projection::Orthographic { height } => {
                ((height / (2.0 * distance)).atan().to_degrees() * 2.0, true)
            }
        };
        Self {
            target: camera.target,
            distance,
            azimuth_deg: dir.x.atan2(dir.y).to_degrees(),
            // A camera looking straight down would have its +Z up along the view.
            elevation_deg: dir
                .z
                .clamp(-1.0, 1.0)
                .asin()
                .to_degrees()
                .clamp(-MAX_ELEVATION, MAX_ELEVATION),
            vfov_deg: vfov_deg.clamp(1.0, 150.0),
            orthographic,
            fly: None,
        }
    }

    /// The renderer's camera.
    pub fn camera(&self) -> Camera {
        if let Some(fly) = &self.fly {
            let mut c = Camera::orbit(fly.eye, 1.0, 0.0, 0.0, self.vfov_deg);
            c.eye = fly.eye;
            c.target = fly.eye + fly.forward();
            return c;
        }
        let mut c = Camera::orbit(
            self.target,
            self.distance,
            self.azimuth_deg,
            self.elevation_deg,
            self.vfov_deg,
        );
        if self.orthographic {
            c.projection = Projection::Orthographic {
                height: 2.0 * self.distance * (self.vfov_deg.to_radians() / 2.0).tan(),
            };
        }
        c
    }

    /// Turns the view by a drag of `(dx, dy)` pixels.
    pub fn rotate(&mut self, dx: f32, dy: f32) {
        if let Some(fly) = &mut self.fly {
            fly.yaw_deg += dx * DEGREES_PER_PIXEL * 0.5;
            fly.pitch_deg =
                (fly.pitch_deg - dy * DEGREES_PER_PIXEL * 0.5).clamp(-MAX_ELEVATION, MAX_ELEVATION);
            return;
        }
        self.azimuth_deg = (self.azimuth_deg - dx * DEGREES_PER_PIXEL).rem_euclid(360.0);
        self.elevation_deg =
            (self.elevation_deg + dy * DEGREES_PER_PIXEL).clamp(-MAX_ELEVATION, MAX_ELEVATION);
    }

    /// Moves the target (or the flying eye) with a drag of `(dx, dy)` pixels in a
    /// viewport `height` pixels high, so that the point under the cursor follows it.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let basis = match self.camera().basis(1, 1) {
            Ok(b) => b,
            Err(_) => return,
        };
        let units_per_pixel =
            2.0 * self.distance * (self.vfov_deg.to_radians() / 2.0).tan() / height.max(1.0);
        let shift = (-dx * basis.right + dy * basis.up) * units_per_pixel;
        match &mut self.fly {
            Some(fly) => fly.eye += shift,
            None => self.target += shift,
        }
    }

    /// Zooms by `factor` (> 1 moves closer); in fly mode, moves along the heading.
    pub fn zoom(&mut self, factor: f32) {
        match &mut self.fly {
            Some(fly) => fly.eye += fly.forward() * (factor.ln() * 0.2),
            None => self.distance = (self.distance / factor).clamp(0.05, 50.0),
        }
    }

    /// Flies `(forward, right, up)` scene units along the heading.
    pub fn fly_move(&mut self, forward: f32, right: f32, up: f32) {
        if let Some(fly) = &mut self.fly {
            let f = fly.forward();
            let r = f.cross(Vec3::Z).normalize_or_zero();
            fly.eye += f * forward + r * right + Vec3::Z * up;
        }
    }

    /// Fly mode on (from the current eye and view direction) or off (orbit around a
    /// point a distance ahead).
    pub fn set_fly(&mut self, on: bool) {
        match (on, self.fly) {
            (true, None) => {
                let c = self.camera();
                let dir = (c.target - c.eye).normalize_or_zero();
                self.fly = Some(Fly {
                    eye: c.eye,
                    yaw_deg: dir.x.atan2(dir.y).to_degrees(),
                    pitch_deg: dir.z.clamp(-1.0, 1.0).asin().to_degrees(),
                });
                self.orthographic = false;
            }
            (false, Some(fly)) => {
                let mut c = Camera::orbit(Vec3::ZERO, 1.0, 0.0, 0.0, self.vfov_deg);
                c.eye = fly.eye;
                c.target = fly.eye + fly.forward() * self.distance;
                let vfov = self.vfov_deg;
                *self = Self::from_camera(&c);
                self.vfov_deg = vfov;
            }
            _ => {}
        }
    }

    pub fn axis_view(&mut self, view: AxisView) {
        self.set_fly(false);
        let (az, el) = view.angles();
        self.azimuth_deg = az;
        self.elevation_deg = el;
    }

    /// Back to the framing view of the whole volume, keeping the projection.
    pub fn reset(&mut self) {
        let orthographic = self.orthographic;
        *self = Self::default();
        self.orthographic = orthographic;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_camera_reproduces_the_camera() {
        let c = Camera::orbit(Vec3::new(0.1, -0.2, 0.05), 2.5, 37.0, -20.0, 40.0);
        let v = ViewCamera::from_camera(&c);
        let back = v.camera();
        assert!((back.eye - c.eye).length() < 1e-4);
        assert!((back.target - c.target).length() < 1e-6);
    }

    #[test]
    fn a_top_down_camera_stays_renderable() {
        let mut c = Camera::orbit(Vec3::ZERO, 2.0, 0.0, 0.0, 30.0);
        c.eye = Vec3::new(0.0, 0.0, 2.0);
        let v = ViewCamera::from_camera(&c);
        assert!(v.camera().basis(64, 64).is_ok());
        assert!((v.camera().eye - c.eye).length() < 0.02);
    }

    #[test]
    fn fly_round_trip_keeps_the_eye() {
        let mut v = ViewCamera::default();
        let eye = v.camera().eye;
        v.set_fly(true);
        assert!((v.camera().eye - eye).length() < 1e-5);
        v.fly_move(0.3, 0.0, 0.0);
        let moved = v.camera().eye;
        assert!((moved - eye).length() > 0.29);
        v.set_fly(false);
        assert!((v.camera().eye - moved).length() < 1e-4);
    }

    #[test]
    fn pan_moves_the_target_in_the_image_plane() {
        let mut v = ViewCamera::default();
        let before = v.camera();
        v.pan(100.0, 0.0, 500.0);
        let after = v.camera();
        let basis = before.basis(1, 1).unwrap();
        let shift = after.target - before.target;
        assert!(shift.dot(basis.right) < 0.0);
        assert!(shift.dot(basis.forward).abs() < 1e-5);
    }
}
