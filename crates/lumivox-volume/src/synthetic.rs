//! Deterministic procedural volumes for benchmarks and tests.

use glam::Vec3;

use crate::{Volume, VoxelData};

/// An `n³` u8 volume: a ball whose density falls off from the centre, modulated by
/// sinusoidal lobes. Smooth, not empty, and the same on every machine.
pub fn lobed_ball(n: u32) -> Volume {
    let n = n.max(1);
    let mut data = Vec::with_capacity((n as usize).pow(3));
    let inv = 1.0 / n as f32;
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let p = Vec3::new(x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5) * inv * 2.0 - 1.0;
                let lobes = (p.x * 9.0).sin() * (p.y * 7.0).sin() * (p.z * 5.0).sin();
                let v = (1.0 - p.length()).max(0.0) * (0.6 + 0.4 * lobes);
                data.push((v.clamp(0.0, 1.0) * 255.0) as u8);
            }
        }
    }
    Volume::new([n, n, n], VoxelData::U8(data)).expect("dims are valid")
}
