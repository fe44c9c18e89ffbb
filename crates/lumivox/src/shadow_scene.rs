//! The shadow test scene: a dense sphere over a receiver sphere over a floor slab,
//! lit by a directional light from the upper left and seen from straight above.
//! Its geometry is known in closed form, so where each shadow must fall can be
//! derived (the tests do); the docs' shadow pictures use it too.
//!
//! Coordinates are texture coordinates of the cube `[0, 1]³` (y up); the volume has
//! unit spacing, so the scene's axes are the volume's.

use glam::Vec3;
use lumivox_scene::{Camera, Light, Projection, TransferFunction};
use lumivox_volume::{Volume, VoxelData};

/// Centre and radius of the dense (occluding) sphere.
pub const DENSE: (Vec3, f32) = (Vec3::new(0.24, 0.82, 0.5), 0.08);
/// Centre and radius of the receiver sphere below it.
pub const RECEIVER: (Vec3, f32) = (Vec3::new(0.5, 0.42, 0.5), 0.14);
/// The floor slab spans y in `[FLOOR_BOTTOM, FLOOR_TOP]`.
pub const FLOOR_TOP: f32 = 0.2;
pub const FLOOR_BOTTOM: f32 = 0.08;
/// Where the light travels.
pub const LIGHT_TRAVEL: [f32; 3] = [0.5, -1.0, 0.0];

/// 1 inside, 0 outside, a linear ramp over one and a half voxels across the
/// surface (`distance` is signed, in voxels), so that gradients are smooth normals
/// rather than the steps of a binary voxelisation.
fn coverage(distance: f32) -> f32 {
    (0.5 - distance / 1.5).clamp(0.0, 1.0)
}

/// The scene sampled on `n³` voxels (f32): dense sphere 1, receiver and floor 0.5,
/// air 0, edges antialiased.
pub fn volume(n: u32) -> Volume {
    let nf = n as f32;
    let sphere = |p: Vec3, (c, r): (Vec3, f32)| coverage(((p - c).length() - r) * nf);
    let mut data = Vec::with_capacity((n * n * n) as usize);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let p = (Vec3::new(x as f32, y as f32, z as f32) + 0.5) / nf;
                let floor = coverage((p.y - FLOOR_TOP).max(FLOOR_BOTTOM - p.y) * nf);
                let soft = sphere(p, RECEIVER).max(floor);
                data.push((0.5 * soft).max(sphere(p, DENSE)));
            }
        }
    }
    Volume::new([n; 3], VoxelData::F32(data)).expect("a cube of f32 voxels")
}

/// White receiver and floor at opacity 0.5 per voxel, the dense sphere in
/// `dense_color` at `dense_alpha`.
pub fn transfer_function(dense_color: [f32; 3], dense_alpha: f32) -> TransferFunction {
    let [r, g, b] = dense_color;
    TransferFunction {
        name: Some("shadow-scene".into()),
        points: vec![
            [0.0, 1.0, 1.0, 1.0, 0.0],
            [0.3, 1.0, 1.0, 1.0, 0.0],
            [0.45, 1.0, 1.0, 1.0, 0.5],
            [0.6, 1.0, 1.0, 1.0, 0.5],
            [0.8, r, g, b, dense_alpha],
            [1.0, r, g, b, dense_alpha],
        ],
        opacity_unit_voxels: 1.0,
        emission: Vec::new(),
    }
}

/// Orthographic, straight down the −y axis, the whole floor in view.
pub fn camera() -> Camera {
    Camera {
        projection: Projection::Orthographic { height: 1.0 },
        eye: Vec3::new(0.0, 3.0, 0.0),
        target: Vec3::ZERO,
        up: Vec3::new(0.0, 0.0, -1.0),
        near: 1e-3,
    }
}

pub fn light() -> Light {
    Light::directional(LIGHT_TRAVEL)
}
